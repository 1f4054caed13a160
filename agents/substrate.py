"""The glass at z = 0: cell-glass repulsion, JKR-like adhesion and contact area; gel-glass bonds.

Cell-glass law (docs/agents.md, section "Substrate"). Along the centre line of a cell the overlap with
the glass is ``delta(s) = R - z(s)``, linear in ``s``. Each line element ``ds`` carries the energy

    e(delta) ds = [F_H(delta) - 2 sigma0 sqrt(R) w(delta)] ds,

where ``F_H`` is the two-layer Hertz law of eq. (1) with ``R_eq = R`` (so that a vertical cell meets the
glass exactly like a sphere obeys eq. (1)), and ``2 sqrt(R delta)`` is the contact width of a cylinder
with the seed's relation ``a = sqrt(delta R)`` (adhesion = sigma0 times the contact area), so
``w(delta) = sqrt(delta)``, except below ``delta_r = ADHESION_REGULARISATION`` where w is the quadratic
with the same value and slope at delta_r, (3/2) delta / sqrt(delta_r) - delta^2 / (2 delta_r^1.5):
the square root's infinite stiffness at first contact would otherwise set the time step. delta_r is
below the adhesive equilibrium overlap 4 sigma0 / (15 E0) = 6.8e-3 um, which is unchanged. Because
``delta`` is linear in ``s``, the energy of the cell is ``U = l (E(d+) - E(d-)) / (d+ - d-)`` with ``E`` the
antiderivative of ``e`` and ``d+-`` the overlaps of the two ends; the force is the exact gradient of U,
returned as two vertical forces at the ends of the centre line.
"""

import math

import numba as nb

from agents.contacts import hertz_two_layer_energy, hertz_two_layer_force

__all__ = ["adhesion_width", "line_energy_density", "cell_glass_end_forces",
           "cell_glass_contact_area", "cell_glass_contact", "gel_glass_bond", "cubic_envelope",
           "gel_glass_cubic_bond", "gel_glass_repulsion"]

# Overlap (um) below which the adhesive contact width is regularised (see the module docstring).
ADHESION_REGULARISATION = 3.0e-3

# Relative half-width below which divided differences switch to their Taylor series (avoids the
# cancellation for cells lying flat, whose two ends have nearly equal overlaps).
_SERIES_BELOW = 1.0e-4


@nb.njit(cache=True)
def adhesion_width(delta):
    """Regularised square root w(delta) and its first three derivatives (module docstring)."""
    dr = ADHESION_REGULARISATION
    if delta >= dr:
        root = math.sqrt(delta)
        return root, 0.5 / root, -0.25 / (delta * root), 0.375 / (delta * delta * root)
    rr = math.sqrt(dr)
    return (1.5 * delta / rr - 0.5 * delta * delta / (dr * rr), 1.5 / rr - delta / (dr * rr),
            -1.0 / (dr * rr), 0.0)


@nb.njit(cache=True)
def _adhesion_width_antiderivative(delta):
    dr = ADHESION_REGULARISATION
    rr = math.sqrt(dr)
    if delta <= dr:
        return 0.75 * delta * delta / rr - delta ** 3 / (6.0 * dr * rr)
    return 0.75 * dr * rr - dr * rr / 6.0 + (2.0 / 3.0) * (delta ** 1.5 - dr * rr)


@nb.njit(cache=True)
def _line_energy_antiderivative(delta, R, E0, Ec, d_core, sigma0):
    if delta <= 0.0:
        return 0.0
    return (hertz_two_layer_energy(delta, R, E0, Ec, d_core)
            - 2.0 * sigma0 * math.sqrt(R) * _adhesion_width_antiderivative(delta))


@nb.njit(cache=True)
def line_energy_density(delta, R, E0, Ec, d_core, sigma0):
    """Energy per unit centre-line length ``e(delta)`` of the cell-glass contact (pN)."""
    if delta <= 0.0:
        return 0.0
    return (hertz_two_layer_force(delta, R, E0, Ec, d_core)
            - 2.0 * sigma0 * math.sqrt(R) * adhesion_width(delta)[0])


@nb.njit(cache=True)
def _line_energy_derivatives(delta, R, E0, Ec, d_core, sigma0):
    """First three derivatives of ``e`` (used only by the Taylor branch, delta > 0 off the kinks)."""
    root = math.sqrt(R)
    if delta < d_core:
        k = E0 * root
        x = delta
    else:
        k = Ec * root
        x = delta - d_core
    w, w1, w2, w3 = adhesion_width(delta)
    a = 2.0 * sigma0 * root
    e1 = 3.75 * k * math.sqrt(x) - a * w1
    e2 = 1.875 * k / math.sqrt(x) - a * w2
    e3 = -0.9375 * k * x ** -1.5 - a * w3
    return e1, e2, e3


@nb.njit(cache=True)
def cell_glass_end_forces(d_plus, d_minus, length, R, E0, Ec, d_core, sigma0):
    """Energy of one cell on the glass and the vertical forces at its two centre-line ends.

    Parameters
    ----------
    d_plus, d_minus : float
        Overlaps ``R - z`` of the ends ``c +- (l/2) n``.
    length : float
        Length of the cylindrical part.

    Returns
    -------
    energy, f_plus, f_minus : float
        ``U`` and ``-dU/dz`` at each end (positive = upwards).
    """
    if d_plus <= 0.0 and d_minus <= 0.0:
        return 0.0, 0.0, 0.0
    c = 0.5 * (d_plus + d_minus)
    h = 0.5 * (d_plus - d_minus)
    away = min(c, abs(c - d_core), abs(c - ADHESION_REGULARISATION))
    if d_plus > 0.0 and d_minus > 0.0 and abs(h) < _SERIES_BELOW * away:
        e0 = line_energy_density(c, R, E0, Ec, d_core, sigma0)
        e1, e2, e3 = _line_energy_derivatives(c, R, E0, Ec, d_core, sigma0)
        phi = e0 + e2 * h * h / 6.0
        dphi_plus = 0.5 * (e1 + e2 * h / 3.0 + e3 * h * h / 6.0)
        dphi_minus = 0.5 * (e1 - e2 * h / 3.0 + e3 * h * h / 6.0)
    else:
        ep = _line_energy_antiderivative(d_plus, R, E0, Ec, d_core, sigma0)
        em = _line_energy_antiderivative(d_minus, R, E0, Ec, d_core, sigma0)
        gap = d_plus - d_minus
        phi = (ep - em) / gap
        dphi_plus = (line_energy_density(d_plus, R, E0, Ec, d_core, sigma0) - phi) / gap
        dphi_minus = (phi - line_energy_density(d_minus, R, E0, Ec, d_core, sigma0)) / gap
    # dU/dz = -dU/ddelta, so the upward force is +l dPhi/ddelta.
    return length * phi, length * dphi_plus, length * dphi_minus


@nb.njit(cache=True)
def cell_glass_contact_area(d_plus, d_minus, length, R):
    """Cell-glass contact area ``int 2 sqrt(R delta(s)) ds`` (um^2), which weights the friction."""
    if d_plus <= 0.0 and d_minus <= 0.0:
        return 0.0
    root = math.sqrt(R)
    c = 0.5 * (d_plus + d_minus)
    h = 0.5 * (d_plus - d_minus)
    if d_plus > 0.0 and d_minus > 0.0 and abs(h) < _SERIES_BELOW * c:
        return length * 2.0 * root * (math.sqrt(c) - h * h * c ** -1.5 / 24.0)
    ap = (4.0 / 3.0) * root * max(d_plus, 0.0) ** 1.5
    am = (4.0 / 3.0) * root * max(d_minus, 0.0) ** 1.5
    return length * (ap - am) / (d_plus - d_minus)


@nb.njit(cache=True)
def cell_glass_contact(ci, ni, li, R, E0, Ec, d_core, sigma0):
    """Force, moment about the centre, energy and contact area of a cell on the glass.

    Returns
    -------
    fz, mx, my, mz, energy, area : float
        The force is vertical; the moment is ``(l/2) n x z (f+ - f-)``.
    """
    half = 0.5 * li
    d_plus = R - (ci[2] + half * ni[2])
    d_minus = R - (ci[2] - half * ni[2])
    energy, fp, fm = cell_glass_end_forces(d_plus, d_minus, li, R, E0, Ec, d_core, sigma0)
    area = cell_glass_contact_area(d_plus, d_minus, li, R)
    lever = half * (fp - fm)
    # n x z = (n_y, -n_x, 0)
    return fp + fm, lever * ni[1], -lever * ni[0], 0.0, energy, area


@nb.njit(cache=True)
def gel_glass_bond(x, y, z, ax, ay, az, k_bond):
    """Linear spring of a bonded gel particle to its anchor on the glass: force and energy."""
    ux = x - ax
    uy = y - ay
    uz = z - az
    return -k_bond * ux, -k_bond * uy, -k_bond * uz, 0.5 * k_bond * (ux * ux + uy * uy + uz * uz)


@nb.njit(cache=True)
def cubic_envelope(kappa, sigma_max, delta_c):
    """(phi, S, dS/dkappa) of the cubic envelope t(k) = (27/4) sigma_max s (1 - s)^2, s = k / delta_c:
    the energy per area phi = (27/4) sigma_max delta_c (s^2/2 - 2 s^3/3 + s^4/4) (Gamma at s = 1),
    the secant stiffness S = t / k = (27/4) (sigma_max / delta_c) (1 - s)^2 and its slope; beyond
    delta_c the interface is broken (phi = Gamma, S = 0). Source: continuum/fem/cohesive_law.py."""
    s = min(kappa / delta_c, 1.0)
    c = 6.75 * sigma_max
    phi = c * delta_c * (0.5 * s * s - 2.0 * s ** 3 / 3.0 + 0.25 * s ** 4)
    return phi, c * (1.0 - s) ** 2 / delta_c, -2.0 * c / (delta_c * delta_c) * (1.0 - s)


@nb.njit(cache=True)
def gel_glass_cubic_bond(x, y, z, ax, ay, az, peak_force, opening):
    """The cubic cohesive bond of a gel particle to its anchor: force and energy.

    :func:`cubic_envelope` carried by one site on the anchor offset u, with the peak force F_max in
    place of the strength: the force -S(|u|) u rises to F_max at |u| = u_c / 3 and falls to zero at
    u_c, where the energy reaches (9/16) F_max u_c = Gamma a^2 and the run breaks the bond. Before
    that it is elastic (it unloads along the same curve): under growth the openings only increase.
    """
    ux = x - ax
    uy = y - ay
    uz = z - az
    energy, S, _ = cubic_envelope(math.sqrt(ux * ux + uy * uy + uz * uz), peak_force, opening)
    return -S * ux, -S * uy, -S * uz, energy


@nb.njit(cache=True)
def gel_glass_repulsion(z, z_wall, k_wall):
    """Linear repulsion keeping a gel particle centre above ``z_wall`` (the bottom layer's height):
    upward force and energy."""
    overlap = z_wall - z
    if overlap <= 0.0:
        return 0.0, 0.0
    return k_wall * overlap, 0.5 * k_wall * overlap * overlap
