"""Observables of a colony: size, shape (basal radius, height, contact angle), order, overlaps.

Definitions (docs/agents.md):

* ``volume``: sum of the cells' spherocylinder volumes (um^3);
* ``r_b``: basal radius, the largest horizontal distance from the basal centroid of any point of a
  cell centre line that touches the glass (delta(s) = R - z(s) > 0);
* ``height``: highest point of any cell above the glass;
* ``theta_deg``: contact angle of the spherical cap with the same apex height and base radius,
  theta = 2 atan(height / r_b);
* ``nematic_order``: largest eigenvalue of Q = <3 n n / 2 - I / 2>;
* ``vertical_fraction``: fraction of cells whose axis makes more than 45 degrees with the glass;
* ``debonded_radius``: largest distance from the origin of a bottom gel particle no longer bonded;
* ``max_overlap_over_R``: largest cell-cell overlap 2R - |d| divided by R.
"""

import math

import numba as nb
import numpy as np

from agents.contacts import cell_cell_contact
from agents.neighbours import bin_coords, build_cell_list, grid_for

__all__ = ["basal_points", "max_cell_overlap", "measure"]


@nb.njit(cache=True)
def max_cell_overlap(cpos, cori, clen, R, E0, Ec, d_core):
    """Largest cell-cell overlap (um), using the same cell lists as the forces."""
    origin, h, shape = grid_for(cpos, clen, R, 0.0, False)
    start, order = build_cell_list(cpos, origin, h, shape)
    top = 0.0
    for i in range(cpos.shape[0]):
        bi, bj, bk = bin_coords(cpos[i, 0], cpos[i, 1], cpos[i, 2], origin, h)
        for a in range(27):
            ii = bi + a % 3 - 1
            jj = bj + (a // 3) % 3 - 1
            kk = bk + a // 9 - 1
            if ii < 0 or jj < 0 or kk < 0 or ii >= shape[0] or jj >= shape[1] or kk >= shape[2]:
                continue
            b = ii + shape[0] * (jj + shape[1] * kk)
            for q in range(start[b], start[b + 1]):
                j = order[q]
                if j <= i:
                    continue
                r = cell_cell_contact(cpos[i], cori[i], clen[i], cpos[j], cori[j], clen[j], R, E0,
                                      Ec, d_core)
                top = max(top, r[7])
    return top


def basal_points(cells, R):
    """Horizontal positions (K, 2) of the centre-line points that touch the glass and their width."""
    half = 0.5 * cells.length
    z_plus = cells.pos[:, 2] + half * cells.ori[:, 2]
    z_minus = cells.pos[:, 2] - half * cells.ori[:, 2]
    pts = []
    for i in np.flatnonzero((z_plus < R) | (z_minus < R)):
        ends = []
        for sign, z in ((1.0, z_plus[i]), (-1.0, z_minus[i])):
            if z < R:
                ends.append(cells.pos[i] + sign * half[i] * cells.ori[i])
            else:
                # the point of the axis where delta(s) = 0
                s = (R - cells.pos[i, 2]) / cells.ori[i, 2]
                ends.append(cells.pos[i] + s * cells.ori[i])
        pts.extend(ends)
    if not pts:
        return np.zeros((0, 2))
    return np.array(pts)[:, :2]


def measure(cells, params, gel=None, lattice=None):
    """Dict of observables of the current scene."""
    R = params.R
    n = cells.n
    out = {"N": n, "volume_um3": float(cells.volumes(R).sum())}
    base = basal_points(cells, R)
    if len(base):
        centre = base.mean(axis=0)
        r_b = float(np.hypot(*(base - centre).T).max())
    else:
        r_b = 0.0
    top = cells.pos[:, 2] + 0.5 * cells.length * np.abs(cells.ori[:, 2]) + R
    height = float(top.max())
    out["r_b_um"] = r_b
    out["height_um"] = height
    out["theta_deg"] = math.degrees(2.0 * math.atan2(height, r_b)) if r_b > 0 else 180.0
    q = 1.5 * np.einsum("ni,nj->ij", cells.ori, cells.ori) / n - 0.5 * np.eye(3)
    out["nematic_order"] = float(np.linalg.eigvalsh(q)[-1])
    out["vertical_fraction"] = float(np.mean(np.abs(cells.ori[:, 2]) > math.sqrt(0.5)))
    if gel is not None and lattice is not None:
        loose = lattice.bottom & ~gel.bonded
        out["debonded_radius_um"] = (float(np.hypot(*lattice.anchor[loose, :2].T).max())
                                     if loose.any() else 0.0)
    else:
        out["debonded_radius_um"] = 0.0
    out["max_overlap_over_R"] = max_cell_overlap(cells.pos, cells.ori, cells.length, R, params.E0,
                                                 params.Ec, R - params.R_c) / R
    return out
