"""Overdamped mobility: velocities from forces through diagonal drag tensors (docs/agents.md).

Cell i (cylinder length l, total length L = l + 2R, glass contact area A from
:func:`agents.substrate.cell_glass_contact_area`):

* ambient (matrix) drag ``xi_a = eta_ambient L``, isotropic;
* substrate friction ``xi_s = eta A`` on motion parallel to the glass (the seed's ``eta v`` per area)
  and ``normal_drag_ratio * xi_s`` on motion normal to it;
* translational drag tensor ``diag(xi_a + xi_s, xi_a + xi_s, xi_a + r_n xi_s)``;
* rotational drag ``(xi_a + xi_s) L^2 / 12`` (a rod whose drag is spread evenly along its length),
  isotropic; the spin about the cell axis is irrelevant and dropped.

A gel particle has the isotropic drag ``gel_drag``; frozen and boundary particles do not move.
"""

import numba as nb

__all__ = ["cell_velocities"]


@nb.njit(cache=True)
def cell_velocities(fc, mc, area, clen, R, eta_ambient, eta, normal_ratio, vc, wc):
    """Linear velocities ``vc`` and angular velocities ``wc`` (perpendicular to the axis) of cells."""
    for i in nb.prange(fc.shape[0]):
        total = clen[i] + 2.0 * R
        xi_a = eta_ambient * total
        xi_s = eta * area[i]
        vc[i, 0] = fc[i, 0] / (xi_a + xi_s)
        vc[i, 1] = fc[i, 1] / (xi_a + xi_s)
        vc[i, 2] = fc[i, 2] / (xi_a + normal_ratio * xi_s)
        xi_r = (xi_a + xi_s) * total * total / 12.0
        wc[i, 0] = mc[i, 0] / xi_r
        wc[i, 1] = mc[i, 1] / xi_r
        wc[i, 2] = mc[i, 2] / xi_r
