"""Axisymmetric half-space mesh for the blister problem, graded to the crack tip.

The gel occupies z > 0, truncated at R_out; lengths are in units of the basal radius r_b. The mesh is
built by gmsh as a structured triangulation of the rectangle

    0 <= xi <= xi_max,  0 <= eta <= pi/2

of oblate-spheroidal coordinates and mapped by  r + i z = cosh(xi + i eta).  The map sends

* xi = 0      to the delaminated disc  z = 0, 0 <= r <= 1 (``DELAMINATED``),
* eta = 0     to the bonded base       z = 0, 1 <= r <= cosh(xi_max) (``BONDED``),
* eta = pi/2  to the axis              r = 0 (``AXIS``),
* xi = xi_max to a spheroid of equatorial radius R_out = cosh(xi_max) (``FAR``),

and the crack tip (r, z) = (1, 0) to the corner xi = eta = 0. Because the map is conformal, cells stay
shape-regular while their size shrinks like sqrt(distance) toward the tip: the square-root crack-tip
field is a smooth (linear) function of (xi, eta), which is what makes quadratic elements converge at
their full rate. Every cell at the corner is split by the diagonal through the corner, so the map
(locally w -> w^2, which doubles angles there) never flattens a cell.
"""

import math
import numbers

import numpy as np

from meshes._gmsh import session
from meshes.cache import cached_msh

__all__ = ["blister_msh", "square_R_out", "oblate_map", "cells_along", "cell_count", "check_size",
           "describe", "MAX_CELLS"]

DELAMINATED, BONDED, AXIS, FAR = 1, 2, 3, 4
TAGS = {"delaminated": DELAMINATED, "bonded": BONDED, "axis": AXIS, "far": FAR}
#: Largest mesh blister_msh builds. gmsh numbers nodes and cells with C ints and the nodes are mapped
#: one by one in Python; 2^20 cells (level 6 of the default 4-cell family at R_out = 50 has 384000,
#: level 7 1.5 million) keeps a mesh within seconds and a few hundred MB, far below the int limit.
MAX_CELLS = 2**20


def blister_msh(level=0, R_out=50.0, cells_per_quarter=8, order=2, directory=None, xi_cells=None):
    """Path of a cached ``.msh`` of the graded blister mesh.

    Parameters
    ----------
    level : int
        Refinement level; each level halves the cell sizes (doubles the cells along each side).
    R_out : float
        Outer (equatorial) radius of the truncated gel, in units of r_b (> 2).
    cells_per_quarter : int
        Cells along the quarter eta in [0, pi/2] at level 0.
    order : int
        Geometry order. With 2 (default) the mid-edge nodes are mapped too, so each cell is the
        quadratic image of a square-cut triangle of (xi, eta); at the tip, where the map is w -> w^2/2,
        that image is exact and the quadratic displacement contains the sqrt(distance) tip field
        itself (the idea of quarter-point elements). Straight cells (order 1) cap the energy error at
        O(h^2) whatever the polynomial degree, because the tip cell never resolves the singularity.
    xi_cells : int, optional
        Cells along xi at level 0 (doubled per level like ``cells_per_quarter``). By default the
        nearest integer to square cells (:func:`cells_along`), which makes the cell aspect ratio, and
        with it the error constant, jump with the rounding from one ``cells_per_quarter`` to the next.
        With ``R_out = cosh(m pi / 2)`` (:func:`square_R_out`) and ``xi_cells = m * cells_per_quarter``
        the cells are exactly square in (xi, eta) for every ``cells_per_quarter``: the meshes of a
        family are then similar near the tip (clean extrapolation in the cell size), and meshes with
        different ``m`` coincide cell for cell where they overlap (clean truncation studies).
    """
    check_size(level, R_out, cells_per_quarter, xi_cells)
    if int(order) not in (1, 2):
        raise ValueError(f"order must be 1 or 2, got {order!r}")
    params = dict(level=int(level), R_out=float(R_out), n=int(cells_per_quarter) * 2 ** int(level),
                  order=int(order))
    if xi_cells is not None:
        params["n_xi"] = int(xi_cells) * 2 ** int(level)  # absent by default: old cache keys stay valid
    return cached_msh("blister", params,
                      lambda path: _build(path, params["R_out"], params["n"], params["order"],
                                          params.get("n_xi")), directory)


def cell_count(level, R_out, cells_per_quarter, xi_cells=None):
    """Number of triangles of :func:`blister_msh` with these parameters, computed without meshing.

    Exact while the cells along eta are at most :data:`MAX_CELLS`; beyond, a lower bound (4 times
    that number, with the level taken as at most 64 so that a level of 10^400 costs nothing), enough
    to refuse the mesh.
    """
    n = int(cells_per_quarter) * 2 ** min(int(level), 64)
    if n > MAX_CELLS:
        return 4 * n
    n_xi = int(xi_cells) * 2 ** int(level) if xi_cells is not None else cells_along(R_out, n)
    return 2 * n * n_xi


def check_size(level, R_out, cells_per_quarter, xi_cells=None, max_cells=MAX_CELLS, name="level",
               names=None):
    """Check the mesh parameters and that the mesh has at most ``max_cells`` cells (ValueError).

    ``name`` is how the error calls the refinement level (``--level`` on the command line),
    ``names`` maps ``"R_out"``, ``"cells_per_quarter"`` and ``"xi_cells"`` onto theirs.
    """
    n = {"R_out": "R_out", "cells_per_quarter": "cells_per_quarter", "xi_cells": "xi_cells",
         **(names or {})}
    if isinstance(R_out, bool) or not isinstance(R_out, numbers.Real) or not math.isfinite(R_out) \
            or not R_out > 2.0:
        raise ValueError(f"{n['R_out']} must be a finite number > 2 (in units of r_b), got {R_out!r}")
    for key, value, low in ((name, level, 0), (n["cells_per_quarter"], cells_per_quarter, 2),
                            (n["xi_cells"], xi_cells, 2)):
        if value is None and key == n["xi_cells"]:
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or (not isinstance(value, numbers.Integral) and not math.isfinite(value)) \
                or int(value) != value or int(value) < low:
            raise ValueError(f"{key} must be an integer >= {low}, got {value!r}")
    if cell_count(0, R_out, cells_per_quarter, xi_cells) > max_cells:
        # too many already at level 0: the cells a quarter are the option to change, not the level
        shown = str(cells_per_quarter)
        shown = shown if len(shown) <= 20 else f"{float(int(cells_per_quarter)):.3g}" \
            if int(cells_per_quarter) < 10**300 else f"a {len(shown)}-digit number"
        raise ValueError(f"{n['cells_per_quarter']} must be at most {largest_cells_per_quarter(R_out, xi_cells, max_cells)} "
                         f"(R_out = {R_out:g}: more cells than the {max_cells} allowed even at level 0), "
                         f"got {shown}")
    cells = cell_count(level, R_out, cells_per_quarter, xi_cells)
    if cells > max_cells:
        largest = max((lv for lv in range(min(int(level), 64)) if
                       cell_count(lv, R_out, cells_per_quarter, xi_cells) <= max_cells), default=None)
        hint = f"; the largest level here is {largest}" if largest is not None else ""
        many = f"{cells:.3g}" if cells < 1e300 else "more than 1e300"  # a float could not hold it
        raise ValueError(f"{name} {level} with {cells_per_quarter} cells a quarter at level 0 "
                         f"(R_out = {R_out:g}) gives {many} cells, more than the {max_cells} "
                         f"allowed{hint}")
    return cells


def largest_cells_per_quarter(R_out, xi_cells=None, max_cells=MAX_CELLS):
    """The most cells a quarter whose level-0 mesh has at most ``max_cells`` cells (bisection)."""
    lo, hi = 2, 2
    while cell_count(0, R_out, hi * 2, xi_cells) <= max_cells:
        hi *= 2
    hi *= 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if cell_count(0, R_out, mid, xi_cells) <= max_cells else (lo, mid)
    return lo


def square_R_out(m):
    """The truncation radius cosh(m pi / 2) at which ``m * n`` cells along xi are exactly square."""
    return math.cosh(0.5 * math.pi * m)


def oblate_map(xi, eta):
    """(r, z) = (cosh xi cos eta, sinh xi sin eta), the real and imaginary parts of cosh(xi + i eta)."""
    return np.cosh(xi) * np.cos(eta), np.sinh(xi) * np.sin(eta)


def cells_along(R_out, n_eta):
    """Cells along xi for square cells in (xi, eta) when eta has ``n_eta`` cells."""
    xi_max = math.acosh(R_out)
    return max(2, round(xi_max / (0.5 * math.pi) * n_eta))


def _build(path, R_out, n_eta, order, n_xi=None):
    xi_max = math.acosh(R_out)
    n_xi = cells_along(R_out, n_eta) if n_xi is None else n_xi
    with session("blister") as gmsh:
        geo = gmsh.model.geo
        corners = [geo.addPoint(0, 0, 0), geo.addPoint(xi_max, 0, 0),
                   geo.addPoint(xi_max, 0.5 * math.pi, 0), geo.addPoint(0, 0.5 * math.pi, 0)]
        bonded = geo.addLine(corners[0], corners[1])
        far = geo.addLine(corners[1], corners[2])
        axis = geo.addLine(corners[2], corners[3])
        delaminated = geo.addLine(corners[3], corners[0])
        surface = geo.addPlaneSurface([geo.addCurveLoop([bonded, far, axis, delaminated])])
        for curve, n in ((bonded, n_xi), (far, n_eta), (axis, n_xi), (delaminated, n_eta)):
            geo.mesh.setTransfiniteCurve(curve, n + 1)
        # "Right" puts the diagonal of the corner cell through (xi, eta) = (0, 0); see module docstring.
        geo.mesh.setTransfiniteSurface(surface, "Right", corners)
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [surface], 1)
        for curve, tag in ((delaminated, DELAMINATED), (bonded, BONDED), (axis, AXIS), (far, FAR)):
            gmsh.model.addPhysicalGroup(1, [curve], tag)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        coords = coords.reshape(-1, 3)
        r, z = oblate_map(coords[:, 0], coords[:, 1])
        r[np.abs(r) < 1e-15] = 0.0  # cos(pi/2) is 6e-17, not 0: keep the axis exactly at r = 0
        for tag, ri, zi in zip(tags, r, z):
            gmsh.model.mesh.setNode(int(tag), [ri, zi, 0.0], [])
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        gmsh.write(path)


def describe(path):
    """Number of nodes and triangles and the smallest cell area of a blister ``.msh``."""
    with session("describe") as gmsh:
        gmsh.open(str(path))
        _, coords, _ = gmsh.model.mesh.getNodes()
        types, _, nodes = gmsh.model.mesh.getElements(2)
        xy = coords.reshape(-1, 3)[:, :2]
        per_cell = {2: 3, 9: 6}[int(types[0])]
        tri = nodes[0].reshape(-1, per_cell)[:, :3].astype(np.int64) - 1
        tags, _, _ = gmsh.model.mesh.getNodes()
        order = np.empty(int(tags.max()) + 1, dtype=np.int64)
        order[tags.astype(np.int64)] = np.arange(tags.size)
        p = xy[order[tri + 1]]
        area = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                      - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    return {"nodes": int(xy.shape[0]), "cells": int(tri.shape[0]), "min_area": float(np.abs(area).min()),
            "signed_area_min": float(area.min()), "signed_area_max": float(area.max())}
