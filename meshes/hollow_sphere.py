"""Quarter meridian section of a thick-walled hollow sphere (r >= 0, z >= 0, a <= rho <= b).

Used by the Lame smoke test of the dolfinx stack. Physical tags: cells 1; facets INNER, OUTER, AXIS
(r = 0), SYMMETRY (z = 0).
"""

from meshes.cache import cached_msh
from meshes._gmsh import session

__all__ = ["hollow_sphere_msh"]

INNER, OUTER, AXIS, SYMMETRY = 1, 2, 3, 4
TAGS = {"inner": INNER, "outer": OUTER, "axis": AXIS, "symmetry": SYMMETRY}


def hollow_sphere_msh(inner_radius=1.0, outer_radius=2.0, level=0, order=2, directory=None):
    """Path of a cached ``.msh`` of the quarter annulus; each level halves the cell size.

    Parameters
    ----------
    inner_radius, outer_radius : float
        Radii a < b of the sphere.
    level : int
        Refinement level; the cell size is (b - a) / 4 / 2**level.
    order : int
        Geometry order (2 puts the mid-edge nodes on the circles).
    """
    if not 0 < inner_radius < outer_radius:
        raise ValueError("hollow sphere needs 0 < inner_radius < outer_radius")
    params = dict(a=float(inner_radius), b=float(outer_radius), level=int(level), order=int(order))
    return cached_msh("hollow-sphere", params, lambda path: _build(path, **params), directory)


def _build(path, a, b, level, order):
    size = (b - a) / 4.0 / 2 ** level
    with session("hollow_sphere") as gmsh:
        geo = gmsh.model.geo
        centre = geo.addPoint(0, 0, 0, size)
        pa_r, pa_z = geo.addPoint(a, 0, 0, size), geo.addPoint(0, a, 0, size)
        pb_r, pb_z = geo.addPoint(b, 0, 0, size), geo.addPoint(0, b, 0, size)
        inner = geo.addCircleArc(pa_r, centre, pa_z)
        outer = geo.addCircleArc(pb_r, centre, pb_z)
        sym = geo.addLine(pa_r, pb_r)
        axis = geo.addLine(pb_z, pa_z)
        loop = geo.addCurveLoop([sym, outer, axis, -inner])
        surface = geo.addPlaneSurface([loop])
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [surface], 1)
        for curve, tag in ((inner, INNER), (outer, OUTER), (axis, AXIS), (sym, SYMMETRY)):
            gmsh.model.addPhysicalGroup(1, [curve], tag)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(path)
