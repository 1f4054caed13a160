"""Contact laws of Supplementary Notes 1: two-layer Hertz (eqs. 1, 3), cell-gel adhesion (eq. 4) and
the moments about the cell centre (eqs. 2, 5, 6).

Scalar laws return the magnitude along the unit vector ``e`` that points from the other body to the
cell (so a positive value pushes the cell away). Each force has its energy, obtained by integrating
the force over the overlap ``delta``; the tests check one against a finite difference of the other.
"""

import math

import numba as nb

from agents.geometry import point_segment, segment_segment

__all__ = ["hertz_two_layer_force", "hertz_two_layer_energy", "cell_gel_adhesion_force",
           "cell_gel_adhesion_energy", "equivalent_radius", "moment_about_centre", "cell_cell_pair",
           "cell_cell_contact", "cell_gel_contact"]

# sin^2 of the angle between two cell axes below which the contact point is blended towards the
# middle of the overlap (about 4 degrees; see cell_cell_contact).
NEARLY_PARALLEL = 5.0e-3


@nb.njit(cache=True, inline="always")
def _pow_1_5(x):
    """x^(3/2) for x >= 0 as x sqrt(x): 1.3 ns against 36 ns for ``x ** 1.5`` (a call to pow) per
    evaluation in a Numba loop on the 2026-12-15 VM; the Hertz laws call it for every contact."""
    return x * math.sqrt(x)


@nb.njit(cache=True)
def hertz_two_layer_force(delta, R_eq, E0, Ec, d_core):
    """Repulsive two-layer Hertz force, eq. (1) (cells, ``R_eq = R``) and eq. (3) (cell-gel).

    Parameters
    ----------
    delta : float
        Overlap (um); no force for ``delta <= 0``.
    R_eq : float
        Radius in the Hertz law (um).
    E0, Ec : float
        Contact stiffnesses of the soft matrix layer and the rigid core (Pa).
    d_core : float
        Thickness ``R - R_c`` of the soft layer (um), where the law switches branch.
    """
    if delta <= 0.0:
        return 0.0
    root = math.sqrt(R_eq)
    if delta < d_core:
        return 2.5 * E0 * root * _pow_1_5(delta)
    return 2.5 * root * (E0 * _pow_1_5(d_core) + Ec * _pow_1_5(delta - d_core))


@nb.njit(cache=True)
def hertz_two_layer_energy(delta, R_eq, E0, Ec, d_core):
    """Energy whose derivative in ``delta`` is eq. (1)/(3): the integral of the force from 0 to delta."""
    if delta <= 0.0:
        return 0.0
    root = math.sqrt(R_eq)
    if delta < d_core:
        return E0 * root * delta * _pow_1_5(delta)
    x = delta - d_core
    return root * (E0 * d_core * _pow_1_5(d_core) + 2.5 * E0 * _pow_1_5(d_core) * x
                   + Ec * x * _pow_1_5(x))


@nb.njit(cache=True)
def cell_gel_adhesion_force(delta, R_eq, gamma):
    """Magnitude of the attractive cell-gel adhesion, eq. (4): pi a^2 gamma with a^2 = delta R_eq."""
    if delta <= 0.0:
        return 0.0
    return math.pi * gamma * R_eq * delta


@nb.njit(cache=True)
def cell_gel_adhesion_energy(delta, R_eq, gamma):
    """Energy of eq. (4): -(pi/2) gamma R_eq delta^2 (its derivative is minus the attraction)."""
    if delta <= 0.0:
        return 0.0
    return -0.5 * math.pi * gamma * R_eq * delta * delta


@nb.njit(cache=True)
def equivalent_radius(R, R_gel):
    """Equivalent contact radius of eq. (3): R_eq = 2 R_gel R / (R + R_gel)."""
    return 2.0 * R_gel * R / (R + R_gel)


@nb.njit(cache=True)
def moment_about_centre(s, nx, ny, nz, fx, fy, fz):
    """Moment ``s n x F`` of a force F applied at arclength ``s`` on the centre line, eqs. (2), (5), (6)."""
    return (s * (ny * fz - nz * fy), s * (nz * fx - nx * fz), s * (nx * fy - ny * fx))


@nb.njit(cache=True)
def cell_cell_pair(ci, ni, li, cj, nj, lj, R, E0, Ec, d_core, with_energy=True):
    """Force on cell i from cell j (eq. 1) and the contact arclengths on both cells.

    Returns
    -------
    fx, fy, fz, s, t, energy, delta : float
        Force on i (j gets the opposite), arclengths ``s`` on i and ``t`` on j of the contact points
        (moments ``s n_i x F`` and ``t n_j x (-F)``, eq. 2), pair energy (0 unless ``with_energy``:
        time stepping needs no energies, and the power costs a sixth of a pair) and overlap
        ``2R - |d|``.
    """
    s, t = segment_segment(ci[0], ci[1], ci[2], ni[0], ni[1], ni[2], 0.5 * li,
                           cj[0], cj[1], cj[2], nj[0], nj[1], nj[2], 0.5 * lj)
    dx = ci[0] + s * ni[0] - cj[0] - t * nj[0]
    dy = ci[1] + s * ni[1] - cj[1] - t * nj[1]
    dz = ci[2] + s * ni[2] - cj[2] - t * nj[2]
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    delta = 2.0 * R - dist
    if delta <= 0.0 or dist == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, delta
    mag = hertz_two_layer_force(delta, R, E0, Ec, d_core)
    sin2 = 1.0 - (ni[0] * nj[0] + ni[1] * nj[1] + ni[2] * nj[2]) ** 2
    if sin2 < NEARLY_PARALLEL:
        # Nearly parallel rods touch along a line, but the closest pair jumps from one end of the
        # overlap to the other as the angle changes sign: a moment arm that swings by l over a
        # fraction of a degree, i.e. a rotational stiffness that sets the time step. Below
        # NEARLY_PARALLEL the contact points are blended linearly towards the middle of the overlap
        # (reached at half the threshold); the overlap still comes from the true shortest
        # distance, the direction from the blended points, so the pair forces stay equal and
        # opposite and collinear (no net torque).
        # the middle of the overlap projected on each rod's own axis, so the construction is the
        # same seen from either cell
        sm = segment_segment(ci[0], ci[1], ci[2], ni[0], ni[1], ni[2], 0.5 * li,
                             cj[0], cj[1], cj[2], nj[0], nj[1], nj[2], 0.5 * lj, True)[0]
        tm = segment_segment(cj[0], cj[1], cj[2], nj[0], nj[1], nj[2], 0.5 * lj,
                             ci[0], ci[1], ci[2], ni[0], ni[1], ni[2], 0.5 * li, True)[0]
        w = min(max((sin2 - 0.5 * NEARLY_PARALLEL) / (0.5 * NEARLY_PARALLEL), 0.0), 1.0)
        s = sm + w * (s - sm)
        t = tm + w * (t - tm)
        bx = ci[0] + s * ni[0] - cj[0] - t * nj[0]
        by = ci[1] + s * ni[1] - cj[1] - t * nj[1]
        bz = ci[2] + s * ni[2] - cj[2] - t * nj[2]
        blen = math.sqrt(bx * bx + by * by + bz * bz)
        if blen > 0.0:
            dx, dy, dz, dist = bx, by, bz, blen
    scale = mag / dist  # one division instead of three
    fx = scale * dx
    fy = scale * dy
    fz = scale * dz
    energy = hertz_two_layer_energy(delta, R, E0, Ec, d_core) if with_energy else 0.0
    return fx, fy, fz, s, t, energy, delta


@nb.njit(cache=True)
def cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, Ec, d_core):
    """Force and moment on cell i from cell j, eqs. (1) and (2); cell j gets the opposite force.

    Parameters
    ----------
    ci, cj : array (3,)
        Cell centres.
    ni, nj : array (3,)
        Unit orientations.
    li, lj : float
        Lengths of the cylindrical parts.

    Returns
    -------
    fx, fy, fz, mx, my, mz, energy, delta : float
        Force and moment about the centre of cell i, pair energy and overlap ``2R - |d|``.
    """
    fx, fy, fz, s, t, energy, delta = cell_cell_pair(ci, ni, li, cj, nj, lj, R, E0, Ec, d_core)
    mx, my, mz = moment_about_centre(s, ni[0], ni[1], ni[2], fx, fy, fz)
    return fx, fy, fz, mx, my, mz, energy, delta


@nb.njit(cache=True)
def cell_gel_contact(ci, ni, li, xk, R, R_gel, E0, Ec, d_core, gamma, with_energy=True):
    """Force and moment on a cell from one gel particle, eqs. (3)-(6); the particle gets -F.

    The overlap is ``R + R_gel - |d|`` with ``d`` from the particle centre to the closest point of the
    cell's centre line; the force is the Hertz repulsion (3) minus the adhesion (4) along ``d``.

    Returns
    -------
    fx, fy, fz, mx, my, mz, energy, delta : float
        (energy 0 unless ``with_energy``)
    """
    s = point_segment(xk[0], xk[1], xk[2], ci[0], ci[1], ci[2], ni[0], ni[1], ni[2], 0.5 * li)
    dx = ci[0] + s * ni[0] - xk[0]
    dy = ci[1] + s * ni[1] - xk[1]
    dz = ci[2] + s * ni[2] - xk[2]
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    delta = R + R_gel - dist
    if delta <= 0.0 or dist == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, delta
    R_eq = equivalent_radius(R, R_gel)
    mag = (hertz_two_layer_force(delta, R_eq, E0, Ec, d_core)
           - cell_gel_adhesion_force(delta, R_eq, gamma))
    scale = mag / dist  # one division instead of three
    fx = scale * dx
    fy = scale * dy
    fz = scale * dz
    mx, my, mz = moment_about_centre(s, ni[0], ni[1], ni[2], fx, fy, fz)
    energy = 0.0
    if with_energy:
        energy = (hertz_two_layer_energy(delta, R_eq, E0, Ec, d_core)
                  + cell_gel_adhesion_energy(delta, R_eq, gamma))
    return fx, fy, fz, mx, my, mz, energy, delta
