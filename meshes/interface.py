"""Axisymmetric gel mesh for the cohesive-zone problem, fine along the gel–glass interface.

Lengths are in units of the initial defect radius r_i. The gel fills the quarter disc
r, z >= 0, r^2 + z^2 <= R_out^2. Its base z = 0 is split into

* the initial defect 0 <= r <= 1 (``DEFECT``; free, loaded by the biofilm pressure),
* the interface 1 <= r <= R_out (``INTERFACE``; held by the cohesive law),

and the boundary is closed by the symmetry axis r = 0 (``AXIS``) and the far arc (``FAR``). The tag
numbers equal those of :mod:`meshes.blister` (defect = delaminated face, interface = bonded base).

Unlike the blister mesh, where the crack tip is fixed at r = 1, the tip of a cohesive crack travels
along the base, so the cells must be small along all of 0 <= r <= r_fine, where r_fine bounds the
largest basal radius expected. The cell size grows linearly with the distance d from that segment,
h(d) = min(h_max, h_min + grading d), which keeps the cell count near (r_fine / h_min) / grading.
"""

import math

from meshes._gmsh import session
from meshes.cache import cached_msh

__all__ = ["interface_msh"]

DEFECT, INTERFACE, AXIS, FAR = 1, 2, 3, 4
TAGS = {"defect": DEFECT, "interface": INTERFACE, "axis": AXIS, "far": FAR}


def interface_msh(h_min, r_fine, R_out=400.0, grading=0.25, directory=None):
    """Path of a cached ``.msh`` of the interface-refined gel quarter disc.

    Parameters
    ----------
    h_min : float
        Cell size along the base for r <= r_fine (units of r_i).
    r_fine : float
        End of the uniformly fine part of the base (> 1).
    R_out : float
        Radius of the truncated gel (> 2 r_fine); the far arc is traction-free.
    grading : float
        Growth of the cell size per unit distance from the fine segment (0 < grading <= 1).
    """
    if not (math.isfinite(h_min) and 0.0 < h_min <= 0.5):
        raise ValueError(f"h_min must lie in (0, 0.5], got {h_min!r}")
    if not (math.isfinite(r_fine) and r_fine > 1.0):
        raise ValueError(f"r_fine must be > 1, got {r_fine!r}")
    if not (math.isfinite(R_out) and R_out > 2.0 * r_fine):
        raise ValueError(f"R_out must be > 2 r_fine = {2 * r_fine!r}, got {R_out!r}")
    if not 0.0 < grading <= 1.0:
        raise ValueError(f"grading must lie in (0, 1], got {grading!r}")
    params = dict(h_min=float(h_min), r_fine=float(r_fine), R_out=float(R_out), grading=float(grading))
    return cached_msh("interface", params, lambda path: _build(path, **params), directory)


def _set_distance_sampling(field, gmsh, n):
    # gmsh 4.8 (Debian 12) calls the option NumPointsPerCurve; gmsh >= 4.11 (Debian 13) Sampling.
    for name in ("Sampling", "NumPointsPerCurve"):
        try:
            gmsh.model.mesh.field.setNumber(field, name, n)
            return
        except Exception:  # gmsh raises a bare Exception for an unknown option name
            continue
    raise RuntimeError("gmsh Distance field has neither Sampling nor NumPointsPerCurve")


def _build(path, h_min, r_fine, R_out, grading):
    h_max = R_out / 8.0
    with session("interface") as gmsh:
        geo = gmsh.model.geo
        origin = geo.addPoint(0, 0, 0)
        tip = geo.addPoint(1, 0, 0)
        fine_end = geo.addPoint(r_fine, 0, 0)
        base_end = geo.addPoint(R_out, 0, 0)
        top = geo.addPoint(0, R_out, 0)
        defect = geo.addLine(origin, tip)
        fine = geo.addLine(tip, fine_end)
        coarse = geo.addLine(fine_end, base_end)
        far = geo.addCircleArc(base_end, origin, top)
        axis = geo.addLine(top, origin)
        surface = geo.addPlaneSurface([geo.addCurveLoop([defect, fine, coarse, far, axis])])
        geo.synchronize()
        field = gmsh.model.mesh.field
        distance = field.add("Distance")
        field.setNumbers(distance, "CurvesList", [defect, fine])
        _set_distance_sampling(distance, gmsh, int(math.ceil(r_fine / h_min)) + 2)
        size = field.add("MathEval")
        field.setString(size, "F", f"Min({h_max!r}, {h_min!r} + {grading!r} * F{distance})")
        field.setAsBackgroundMesh(size)
        for option in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints",
                       "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(option, 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)  # frontal-Delaunay: well-shaped graded triangles
        gmsh.model.addPhysicalGroup(2, [surface], 1)
        for curves, tag in (([defect], DEFECT), ([fine, coarse], INTERFACE), ([axis], AXIS),
                            ([far], FAR)):
            gmsh.model.addPhysicalGroup(1, curves, tag)
        gmsh.model.mesh.generate(2)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(path)
