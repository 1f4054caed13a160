"""The cell-free particle-gel blister: the lattice gel inflated by a pressure over the defect.

Scene (the gel of :mod:`agents.gel` without cells). A simple-cubic block of ``2 n + 1`` by ``2 n + 1``
by ``m + 1`` particles of spacing ``a`` (the springs, weights and stiffness ``k = 2 E a / 5`` of
:func:`agents.gel.lattice_springs`), bottom layer at height ``z0`` above the glass, side and top faces
held fixed as in :func:`agents.gel.build_gel`. Every bottom particle at a distance ``r > r_i`` from
the axis (a site at r = r_i up to round-off counts as inside) is bonded to its reference position
by a linear spring of stiffness ``k_b`` (the bond of :func:`agents.substrate.gel_glass_bond`, here
never broken; by default :func:`agents.forces.bond_stiffness`, k_b u_c^2 / 2 = Gamma a^2), and every
particle is kept above ``z0`` by the linear repulsion of :func:`agents.substrate.gel_glass_repulsion` (stiffness k). The box
half-width is ``n a = box_width r_i`` and its height ``m a = box_height r_i`` (rounded up to whole
spacings).

Load. A pressure ``p`` acts upward on the bottom face over the defect disc r < r_i. It is lumped onto
the bottom particles by area: particle i carries the vertical (dead) force ``p A_i``, where ``A_i`` is
the area of its a-by-a cell of the bottom face ``|x - x_i| < a/2, |y - y_i| < a/2`` that lies inside
the disc (computed exactly), so that ``sum A_i = pi r_i^2``. Rim cells whose particle is bonded
carry their share too; it goes into their bonds. (``load="sites"`` instead puts ``p a^2`` on every
unbonded bottom particle, the lumping of one site one cell.)

Strong form. At equilibrium every mobile particle satisfies

    sum_springs k_s (|x_j - x_i| - l_s) (x_j - x_i) / |x_j - x_i|  - k_b b_i (x_i - X_i)
        + k max(0, z0 - z_i) e_z + p A_i e_z = 0,

with ``b_i = 1`` for a bonded particle and X_i its reference position: the stationarity of the
potential ``U_springs + U_bonds + U_wall - p sum_i A_i (z_i - Z_i)``. The forces are those of the
simulation's kernels (:func:`agents.gel.spring_forces`, :func:`agents.substrate.gel_glass_bond`,
:func:`agents.substrate.gel_glass_repulsion`); :meth:`GelBlister.relax` solves the balance by Newton's
method with conjugate-gradient corrections.

Volume. ``V = sum_i A_i (z_i - Z_i)``, the work conjugate of p (for ``load="sites"``, ``a^2`` times
the uplift summed over the unbonded sites): in the small-strain limit it is the volume between the
bottom face and its reference plane over the disc, and ``p dV`` is the work of the load. At finite
strain the load stays vertical and is not a follower pressure.

Breakable interface (``interface="cohesive"``). The linear bonds are replaced by the cubic,
mixed-mode, irreversible traction-separation law of the finite-element model
(continuum/fem/cohesive_law.py, derived there; the spec's gel-glass adhesion Gamma): each bonded site
(r > r_i) carries the part B_i = a^2 - A_i of its bottom cell outside the disc (a^2 with
``load="sites"``), and, with its opening u = x_i - X_i split into lift-off u_n = u_z and radial
slip u_t = u . e_r (e_r the reference radial direction; the hoop slip, absent from the
axisymmetric model, is free), the energy

    B_i psi(lambda; kappa_i),  lambda = sqrt(<u_n>_+^2 + beta^2 u_t^2),  kappa_i = max(kappa_hist, lambda),
    psi = D(kappa) + S(kappa) lambda^2 / 2,  D = phi - S kappa^2 / 2,
    t(k) = (27/4) sigma_max s (1 - s)^2,  s = k / delta_c,  phi = int_0^k t,  S = t / k,

so that Gamma = phi(delta_c) = (9/16) sigma_max delta_c, the peak traction is sigma_max at delta_c / 3,
and a broken site (kappa >= delta_c) has dissipated D = Gamma per area and holds no traction; below
its history a site unloads along the secant S(kappa) (no healing). Compression is no opening; the gel
is kept out of the glass by the glass repulsion, as everywhere. kappa_hist is updated after every
converged volume step. The law is :func:`cohesive_site` (one site) over :func:`cubic_envelope`.

Where the interface has opened the biofilm fills the gap and the pressure acts there too:
V = sum_i A_i u_z,i + sum_i B_i chi_i u_z,i. ``opened="broken"`` (default): chi_i = 1 once the site has
broken at the last converged state (kappa_hist >= delta_c), else 0, fixed during a step (V is then
linear in x; the pressure on a newly broken site is switched on between steps, which does not
conserve energy to first order in the step). ``opened="softening-history"``: chi_i the smoothstep of
kappa_hist / delta_c from 1/3 to 1 of the finite element's ``opened="softening"``, also fixed during
a step: the finite element's weights one step late, without the pull P u_z chi' / delta_c that a
chi of the current opening exerts on a softening site (docs/agents.md, "Debonding": with it the
lattice's onset and r_b(V) agree with the finite element's to 10 % from l_c / a = 4).
``opened="softening"``: the smoothstep at the current kappa_i, as in the finite element (exact
energy balance, but that pull, comparable with sigma_max when P ~ sigma_max, makes the discrete
sites snap: Newton finds no equilibrium once the first sites pass the peak traction).

Volume control. Past the peak the blister is unstable under a prescribed pressure, so
:meth:`GelBlister.advance` prescribes V with p as Lagrange multiplier, the stationarity of
U(x) - p (V(x) - V_target): bordered Newton (:meth:`GelBlister.solve_volume`), K a = f, K b = dV/dx,
dp = (V_target - V - g.a) / (g.b), K the Hessian of U - p V, which softening makes indefinite:
MINRES (:func:`minres_solve`) with a positive definite block-Jacobi preconditioner. The work sum
(p_n + p_{n+1}) (V_{n+1} - V_n) / 2 over the steps is compared with the stored energy (springs, glass,
interface psi) in the tests. The front r_b (:meth:`GelBlister.front`) is the outermost radius at
which a site has broken.

Units as in :mod:`agents.params`: um, pN, Pa = pN/um^2; V in um^3.
"""

import functools
import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from agents.forces import bond_stiffness
from agents.gel import lattice_springs, spring_constant, spring_forces, springs_to_csr
from agents.params import AgentParams
from agents.substrate import cubic_envelope, gel_glass_bond, gel_glass_repulsion
from biofilm import validate
from biofilm.errors import SolverError

__all__ = ["GelBlister", "BlisterState", "gel_blister", "disc_cell_areas", "OPENED_MODES"]

#: where the pressure acts on the interface (module docstring): the codes of _opened_volume
OPENED_MODES = {"softening": 0, "broken": 1, "softening-history": 2}


def _circle_primitive(x, R):
    """Antiderivative of sqrt(R^2 - x^2) on [-R, R]."""
    x = min(max(x, -R), R)
    return 0.5 * (x * math.sqrt(max(R * R - x * x, 0.0)) + R * R * math.asin(x / R))


def _rectangle_in_disc(x0, x1, y0, y1, R):
    """Exact area of the rectangle [x0, x1] x [y0, y1] inside the disc x^2 + y^2 < R^2."""
    lo, hi = max(x0, -R), min(x1, R)
    if hi <= lo:
        return 0.0
    cuts = {lo, hi}
    for y in (y0, y1):
        if abs(y) < R:
            c = math.sqrt(R * R - y * y)
            cuts.update(v for v in (-c, c) if lo < v < hi)
    cuts = sorted(cuts)
    area = 0.0
    for u, v in zip(cuts[:-1], cuts[1:]):
        m = 0.5 * (u + v)
        s = math.sqrt(max(R * R - m * m, 0.0))
        top, bottom = min(y1, s), max(y0, -s)
        if top <= bottom:
            continue
        arc = _circle_primitive(v, R) - _circle_primitive(u, R)
        area += (arc if top == s else y1 * (v - u)) - (-arc if bottom == -s else y0 * (v - u))
    return area


def disc_cell_areas(x, y, spacing, radius):
    """Areas (um^2) of the a-by-a cells centred at (x, y) that lie inside the disc r < radius."""
    h = 0.5 * spacing
    return np.array([_rectangle_in_disc(xi - h, xi + h, yi - h, yi + h, radius)
                     for xi, yi in zip(np.asarray(x, float), np.asarray(y, float))])


@nb.njit(cache=True)
def _glass_forces(x, bonded, anchor, k_bond, z_wall, k_wall, out):
    """Add the glass bonds and the glass repulsion to ``out``; return their energy."""
    energy = 0.0
    for i in range(x.shape[0]):
        if bonded[i]:
            fx, fy, fz, e = gel_glass_bond(x[i, 0], x[i, 1], x[i, 2], anchor[i, 0], anchor[i, 1],
                                           anchor[i, 2], k_bond)
            out[i, 0] += fx
            out[i, 1] += fy
            out[i, 2] += fz
            energy += e
        up, e = gel_glass_repulsion(x[i, 2], z_wall, k_wall)
        out[i, 2] += up
        energy += e
    return energy


# -- the breakable interface: the cubic cohesive law of continuum/fem/cohesive_law.py -------------

@nb.njit(cache=True)
def cohesive_site(u_n, u_t, kappa_hist, sigma_max, delta_c, beta):
    """The irreversible law at one site, per area: (psi, dissipated D, kappa, T_n, T_t, h_nn, h_nt, h_tt).

    Openings u_n (lift-off) and u_t (radial slip); lambda^2 = <u_n>_+^2 + beta^2 u_t^2, kappa =
    max(kappa_hist, lambda), psi = D(kappa) + S(kappa) lambda^2 / 2 with D = phi - S kappa^2 / 2 (the
    energy dissipated), tractions (T_n, T_t) = d psi / d(u_n, u_t) = S(kappa) (<u_n>_+, beta^2 u_t) and
    the Hessian h: S diag(1_{u_n >= 0}, beta^2), plus on loading (lambda >= kappa_hist, where
    d kappa = d lambda) S'(lambda) / lambda g g^T with g = (<u_n>_+, beta^2 u_t), negative where the
    interface softens. Compression is no opening (the contact is the glass repulsion).
    """
    n = max(u_n, 0.0)
    lam = math.sqrt(n * n + beta * beta * u_t * u_t)
    loading = lam >= kappa_hist
    kappa = lam if loading else kappa_hist
    phi, S, dS = cubic_envelope(kappa, sigma_max, delta_c)
    dissipated = phi - 0.5 * S * kappa * kappa
    psi = dissipated + 0.5 * S * lam * lam
    gn, gt = n, beta * beta * u_t
    h_nn = S if u_n >= 0.0 else 0.0
    h_nt = 0.0
    h_tt = S * beta * beta
    if loading and lam > 0.0:
        w = dS / lam
        h_nn += w * gn * gn
        h_nt += w * gn * gt
        h_tt += w * gt * gt
    return psi, dissipated, kappa, S * gn, S * gt, h_nn, h_nt, h_tt


@nb.njit(cache=True)
def site_opening(x, anchor, radial, i):
    """(u_t, u_n) of site i: its radial slip (along the reference radial direction) and its lift-off."""
    u_t = (x[i, 0] - anchor[i, 0]) * radial[i, 0] + (x[i, 1] - anchor[i, 1]) * radial[i, 1]
    return u_t, x[i, 2] - anchor[i, 2]


@nb.njit(cache=True)
def _cohesive_terms(x, anchor, radial, area, kappa_hist, sigma_max, delta_c, beta, out, blocks,
                    secant):
    """Add the interface forces to ``out`` (and, if ``blocks`` has rows, each site's 3-by-3 Hessian
    to ``blocks`` and its positive secant part to ``secant``); return (psi, dissipated) summed over
    the sites with area."""
    energy = 0.0
    dissipated = 0.0
    for i in range(x.shape[0]):
        if area[i] <= 0.0:
            continue
        ex, ey = radial[i, 0], radial[i, 1]
        u_t, u_n = site_opening(x, anchor, radial, i)
        psi, d, kappa, t_n, t_t, h_nn, h_nt, h_tt = cohesive_site(u_n, u_t, kappa_hist[i], sigma_max,
                                                                  delta_c, beta)
        A = area[i]
        energy += A * psi
        dissipated += A * d
        out[i, 0] -= A * t_t * ex
        out[i, 1] -= A * t_t * ey
        out[i, 2] -= A * t_n
        if blocks.shape[0] > 0:
            # H = h_nn e_z e_z + h_nt (e_z e_r + e_r e_z) + h_tt e_r e_r (e_r the reference radial)
            er = (ex, ey, 0.0)
            for a in range(3):
                za = 1.0 if a == 2 else 0.0
                for b in range(3):
                    zb = 1.0 if b == 2 else 0.0
                    blocks[i, a, b] += A * (h_nn * za * zb + h_nt * (za * er[b] + er[a] * zb)
                                            + h_tt * er[a] * er[b])
            S = cubic_envelope(kappa, sigma_max, delta_c)[1]
            for a in range(3):
                za = 1.0 if a == 2 else 0.0
                for b in range(3):
                    zb = 1.0 if b == 2 else 0.0
                    secant[i, a, b] += A * S * (za * zb + beta * beta * er[a] * er[b])
    return energy, dissipated


@nb.njit(cache=True)
def _opening_history(x, anchor, radial, area, kappa_hist, beta):
    """kappa = max(kappa_hist, lambda) at every site with area (the history after a converged step)."""
    out = kappa_hist.copy()
    for i in range(x.shape[0]):
        if area[i] <= 0.0:
            continue
        u_t, u_n = site_opening(x, anchor, radial, i)
        n = max(u_n, 0.0)
        out[i] = max(out[i], math.sqrt(n * n + beta * beta * u_t * u_t))
    return out


@nb.njit(cache=True)
def softening_indicator(s):
    """(chi, dchi/ds, d2chi/ds2) at s = kappa / delta_c: the smoothstep from 0 at the peak traction
    (s = 1/3) to 1 where the traction is gone (s = 1), chi = q^2 (3 - 2 q), q = (s - 1/3) / (2/3):
    the ``opened="softening"`` of continuum/fem/cohesive_law.py:opened_indicator."""
    q = (s - 1.0 / 3.0) * 1.5
    if q <= 0.0:
        return 0.0, 0.0, 0.0
    if q >= 1.0:
        return 1.0, 0.0, 0.0
    return q * q * (3.0 - 2.0 * q), 9.0 * q * (1.0 - q), 13.5 * (1.0 - 2.0 * q)


@nb.njit(cache=True)
def _opened_volume(x, anchor, radial, area, kappa_hist, delta_c, beta, grad, blocks, P, mode):
    """The opened interface's share of the volume, sum_i B_i chi(kappa_i / delta_c) u_z,i: adds its
    gradient to ``grad`` and, if ``blocks`` has rows, -P times its Hessian to ``blocks``. ``mode``
    (:data:`OPENED_MODES`) 0: the smoothstep at kappa_i = max(kappa_hist_i, lambda_i(x)), the current
    one (as the finite element's chi); 1: 1 once broken at the last converged state; 2: the smoothstep
    at kappa_hist_i. Modes 1 and 2 are fixed during a step (V linear in x).

    d kappa = d lambda on loading, d lambda = g / lambda with g = <u_z>_+ e_z + beta^2 u_r e_r, and
    d2 lambda = (diag(1_{u_z > 0}, beta^2) - d lambda d lambda^T) / lambda (in the e_z, e_r plane).
    """
    total = 0.0
    for i in range(x.shape[0]):
        if area[i] <= 0.0:
            continue
        ex, ey = radial[i, 0], radial[i, 1]
        u_t, u_n = site_opening(x, anchor, radial, i)
        n = max(u_n, 0.0)
        lam = math.sqrt(n * n + beta * beta * u_t * u_t)
        loading = lam >= kappa_hist[i] and lam > 0.0 and mode == 0
        kappa = lam if loading else kappa_hist[i]
        if mode == 1:  # opened once broken at the last converged state: fixed during a step
            chi, dchi, d2chi = (1.0 if kappa_hist[i] >= delta_c else 0.0), 0.0, 0.0
        elif mode == 2:  # the smoothstep of the last converged history: fixed during a step
            chi, dchi, d2chi = softening_indicator(kappa_hist[i] / delta_c)[0], 0.0, 0.0
        else:
            chi, dchi, d2chi = softening_indicator(kappa / delta_c)
        A = area[i]
        total += A * chi * u_n
        # gradient of kappa in the (e_z, e_r) plane
        kz = n / lam if loading else 0.0
        kr = beta * beta * u_t / lam if loading else 0.0
        c1 = A * u_n * dchi / delta_c
        grad[i, 2] += A * chi + c1 * kz
        grad[i, 0] += c1 * kr * ex
        grad[i, 1] += c1 * kr * ey
        if blocks.shape[0] > 0 and loading:
            c2 = A * u_n * d2chi / (delta_c * delta_c)
            cz = A * dchi / delta_c  # from d(u_n) x d(chi)
            hzz = 2.0 * cz * kz + c2 * kz * kz + c1 * ((1.0 if u_n > 0.0 else 0.0) - kz * kz) / lam
            hzr = cz * kr + c2 * kz * kr - c1 * kz * kr / lam
            hrr = c2 * kr * kr + c1 * (beta * beta - kr * kr) / lam
            er = (ex, ey, 0.0)
            for a in range(3):
                za = 1.0 if a == 2 else 0.0
                for b in range(3):
                    zb = 1.0 if b == 2 else 0.0
                    blocks[i, a, b] -= P * (hzz * za * zb + hzr * (za * er[b] + er[a] * zb)
                                            + hrr * er[a] * er[b])
    return total


def minres_solve(operator, rhs, preconditioner, tol, max_iter, callback=None):
    """scipy's MINRES to a residual ``tol`` relative to |rhs|: the one place that knows its keyword
    (``tol`` up to scipy 1.11, Debian 12's 1.10; ``rtol`` from 1.12, Debian 13's 1.15).

    A solve that stops at ``max_iter`` is returned as it is: it is the inner solve of an inexact
    Newton method whose convergence test (the force balance and the volume, :meth:`GelBlister.solve_volume`)
    is what accepts a state."""
    from scipy.sparse.linalg import minres

    solution, _info = minres(operator, rhs, M=preconditioner, maxiter=max_iter, callback=callback,
                             **{_minres_tolerance_keyword(): tol})
    return solution


@functools.cache
def _minres_tolerance_keyword():
    """``rtol`` where scipy's minres takes it, else ``tol``; looked up once, not per solve."""
    import inspect

    from scipy.sparse.linalg import minres

    return "rtol" if "rtol" in inspect.signature(minres).parameters else "tol"


@dataclass
class BlisterState:
    """The relaxed scene at one pressure.

    p (Pa), V (um^3, see the module docstring), apex (um: uplift of the bottom particle nearest the
    axis), iterations (L-BFGS), residual (largest force on a mobile particle, pN), converged.
    """

    p: float
    V: float
    apex: float
    iterations: int
    residual: float
    converged: bool


class GelBlister:
    """The cell-free scene of the module docstring; :meth:`relax` solves it at one pressure.

    Parameters
    ----------
    r_i : float
        Defect radius (um).
    spacing, E, k_bond, z0 : float
        Lattice spacing a (um), Young's modulus (Pa), bond stiffness (pN/um) and height of the bottom
        layer (um); defaults from :class:`agents.params.AgentParams` (k_bond from
        :func:`agents.forces.bond_stiffness` at this spacing: k_b u_c^2 / 2 = Gamma a^2).
    box_width, box_height : float
        Half-width and height of the gel box in units of r_i (at least 2 spacings each).
    load : {"disc", "sites"}
        Lumping of the pressure (module docstring).
    interface : {"bond", "cohesive"}
        The unbreakable linear bonds, or the breakable cubic law (module docstring).
    sigma_max, Gamma, beta : float
        Strength (Pa), fracture energy (pN/um; default ``AgentParams.Gamma``) and slip weight of the
        cubic law (``interface="cohesive"`` only).
    opened : {"broken", "softening", "softening-history"}
        Where the pressure acts on the interface (module docstring).
    """

    def __init__(self, r_i=None, spacing=None, E=None, k_bond=None, z0=None, box_width=4.0,
                 box_height=4.0, load="disc", interface="bond", sigma_max=None, Gamma=None, beta=1.0,
                 opened="broken"):
        defaults = AgentParams()
        self.r_i = validate.positive("r_i", defaults.r_i if r_i is None else r_i)
        self.spacing = a = validate.positive("spacing", defaults.gel_spacing if spacing is None
                                             else spacing)
        self.E = validate.positive("E", defaults.gel_E if E is None else E)
        if k_bond is None:
            k_bond = bond_stiffness(AgentParams(gel_spacing=a))
        self.k_bond = validate.positive("k_bond", k_bond)
        self.z0 = validate.finite("z0", defaults.gel_bottom_height if z0 is None else z0)
        validate.positive("box_width", box_width)
        validate.positive("box_height", box_height)
        validate.choice("load", load, ("disc", "sites"))
        self.load = load
        n = max(2, int(math.ceil(box_width * self.r_i / a - 1e-9)))
        m = max(2, int(math.ceil(box_height * self.r_i / a - 1e-9)))
        nx, nz = 2 * n + 1, m + 1
        idx = np.arange(nx * nx * nz)
        i, j, kk = idx % nx, (idx // nx) % nx, idx // (nx * nx)  # node id = i + nx (j + nx k)
        self.reference = np.stack([(i - n) * a, (j - n) * a, self.z0 + kk * a], axis=1).astype(float)
        pairs, weight = lattice_springs((nx, nx, nz))
        self.k = spring_constant(self.E, a)
        rest = np.linalg.norm(self.reference[pairs[:, 1]] - self.reference[pairs[:, 0]], axis=1)
        self._csr = springs_to_csr(len(idx), pairs, self.k * weight, rest)
        self.fixed = (i == 0) | (i == nx - 1) | (j == 0) | (j == nx - 1) | (kk == nz - 1)
        self.bottom = kk == 0
        r = np.hypot(self.reference[:, 0], self.reference[:, 1])
        # r > r_i as in build_gel; a site at r = r_i up to round-off (r_i a multiple of a) is inside
        self.bonded = self.bottom & (r > self.r_i + 1e-9 * a)
        self.half_width, self.height = n * a, m * a
        self.area = np.zeros(len(idx))
        if load == "disc":
            near = self.bottom & (r < self.r_i + a)
            self.area[near] = disc_cell_areas(self.reference[near, 0], self.reference[near, 1], a,
                                              self.r_i)
        else:
            self.area[self.bottom & ~self.bonded] = a * a
        self._axis = int(np.argmin(np.where(self.bottom, r, np.inf)))
        self.x = self.reference.copy()
        self.interface = validate.choice("interface", interface, ("bond", "cohesive"))
        self.opened = validate.choice("opened", opened, tuple(OPENED_MODES))
        # the breakable interface (module docstring): each bottom cell's part outside the disc
        self.interface_area = np.zeros(len(idx))
        self.kappa = np.zeros(len(idx))
        self.radial = np.zeros((len(idx), 2))
        if interface == "cohesive":
            self.Gamma = validate.positive("Gamma", defaults.Gamma if Gamma is None else Gamma)
            self.sigma_max = validate.positive("sigma_max", sigma_max)
            self.beta = validate.non_negative("beta", beta)
            self.delta_c = 16.0 * self.Gamma / (9.0 * self.sigma_max)
            outside = self.bonded & ~self.fixed
            if load == "disc":
                self.interface_area[outside] = np.maximum(a * a - self.area[outside], 0.0)
            else:
                self.interface_area[self.bonded & ~self.fixed] = a * a
            self.interface_area[self.interface_area < 1e-12 * a * a] = 0.0
            self.bonded = np.zeros_like(self.bonded)
            with np.errstate(invalid="ignore", divide="ignore"):
                self.radial = np.where(r[:, None] > 0, self.reference[:, :2] / r[:, None], 0.0)
        self.work = 0.0
        self.pressure = 0.0
        self.snaps = []  # (V, energy released) of the snap-throughs advance crossed

    @property
    def n(self):
        """Number of particles."""
        return self.reference.shape[0]

    def volume(self, x=None):
        """V = sum_i A_i (z_i - Z_i) (um^3) of the positions ``x`` (default: the current ones)."""
        x = self.x if x is None else x
        return float(self.area @ (x[:, 2] - self.reference[:, 2])) + self._opened(x)[0]

    def _opened(self, x, P=0.0, with_blocks=None):
        """(opened interface volume, its gradient): :func:`_opened_volume` (zero for the bonds);
        ``with_blocks`` receives -P times its Hessian."""
        grad = np.zeros_like(x)
        if self.interface != "cohesive":
            return 0.0, grad
        blocks = np.zeros((0, 3, 3)) if with_blocks is None else with_blocks
        V = _opened_volume(x, self.reference, self.radial, self.interface_area, self.kappa,
                           self.delta_c, self.beta, grad, blocks, P, OPENED_MODES[self.opened])
        return float(V), grad

    def volume_gradient(self, x):
        """dV/dx: A_i e_z on the disc plus the opened interface's gradient."""
        grad = self._opened(x)[1]
        grad[:, 2] += self.area
        return grad

    def stored_energy(self, x=None):
        """Energy (pN um) of the springs, bonds and glass repulsion at ``x`` (default: current)."""
        x = self.x if x is None else x
        start, nbr, kcsr, rest = self._csr
        f = np.zeros_like(x)
        e = spring_forces(x, start, nbr, kcsr, rest, f)
        e += _glass_forces(x, self.bonded, self.reference, self.k_bond, self.z0, self.k, f)
        return float(e + self.interface_energies(x)[0])

    def interface_energies(self, x=None):
        """(psi, dissipated): the breakable interface's energy sum_i B_i psi_i and its dissipated part
        sum_i B_i D(kappa_i) (pN um; zeros for the unbreakable bonds)."""
        x = self.x if x is None else x
        if self.interface != "cohesive":
            return 0.0, 0.0
        none = np.zeros((0, 3, 3))
        psi, dissipated = _cohesive_terms(x, self.reference, self.radial, self.interface_area,
                                          self.kappa, self.sigma_max, self.delta_c, self.beta,
                                          np.zeros_like(x), none, none)
        return float(psi), float(dissipated)

    def forces(self, x, p):
        """Total force (pN) on every particle at positions ``x`` and pressure ``p``: the springs
        (:func:`agents.gel.spring_forces`), the glass bonds and repulsion, and the load p A_i."""
        start, nbr, kcsr, rest = self._csr
        f = np.zeros_like(x)
        spring_forces(x, start, nbr, kcsr, rest, f)
        _glass_forces(x, self.bonded, self.reference, self.k_bond, self.z0, self.k, f)
        if self.interface == "cohesive":
            none = np.zeros((0, 3, 3))
            _cohesive_terms(x, self.reference, self.radial, self.interface_area, self.kappa,
                            self.sigma_max, self.delta_c, self.beta, f, none, none)
        f += p * self.volume_gradient(x)
        return f

    def relax(self, p, gtol=1e-7, max_newton=30, cg_tol=1e-10, max_cg=100000):
        """Relax the scene at pressure ``p`` (Pa) from the current positions; a :class:`BlisterState`.

        Newton's method on the force balance of the module docstring: each correction solves the
        tangent system (the Hessian of the potential at the current positions, applied
        particle by particle without assembling it) by conjugate gradients preconditioned with its
        3-by-3 diagonal blocks, to ``cg_tol`` relative to the residual; a correction is halved
        until it does not increase the largest force. Converged when the largest force component on a
        mobile particle is below ``gtol`` times the load of a full cell, p a^2 (k a at p = 0).
        """
        p = validate.finite("p", p)
        free = ~self.fixed
        start, nbr, kcsr, rest = self._csr
        scale = abs(p) * self.spacing ** 2 if p != 0.0 else self.k * self.spacing
        x = self.x.copy()
        f = self.forces(x, p)
        f[~free] = 0.0
        residual = float(np.abs(f).max())
        iterations = 0
        for _ in range(max_newton):
            if residual <= gtol * scale:
                break
            blocks = self._site_blocks(x, p)[0]
            du, its = _newton_step(x, start, nbr, kcsr, rest, free, blocks, f, cg_tol, max_cg)
            iterations += its
            step = 1.0
            for _halving in range(30):
                trial = x + step * du
                ft = self.forces(trial, p)
                ft[~free] = 0.0
                if float(np.abs(ft).max()) < residual or step < 1e-6:
                    break
                step *= 0.5
            x, f, residual = trial, ft, float(np.abs(ft).max())
        self.x = x
        apex = float(x[self._axis, 2] - self.reference[self._axis, 2])
        return BlisterState(p=p, V=self.volume(), apex=apex, iterations=iterations, residual=residual,
                            converged=bool(residual <= gtol * scale))

    def _site_blocks(self, x, P=0.0):
        """(tangent, secant) 3-by-3 blocks of every particle's own terms (glass bond or breakable
        interface, glass repulsion); the secant ones are positive semi-definite (the preconditioner's)."""
        blocks = _linear_site_blocks(x, self.bonded, self.k_bond, self.z0, self.k)
        secant = blocks.copy()
        if self.interface == "cohesive":
            _cohesive_terms(x, self.reference, self.radial, self.interface_area, self.kappa,
                            self.sigma_max, self.delta_c, self.beta, np.zeros_like(x), blocks, secant)
            self._opened(x, P, blocks)
        return blocks, secant

    def _tangent_solver(self, x, free, tol, max_iter, P=0.0, viscosity=0.0):
        """A function rhs -> K^-1 rhs for the tangent at ``x``: MINRES (K is symmetric but indefinite
        where the interface softens) preconditioned by the inverse 3-by-3 diagonal blocks of the
        springs plus the interface's secant stiffness (positive definite, as MINRES needs)."""
        from scipy.sparse.linalg import LinearOperator

        start, nbr, kcsr, rest = self._csr
        blocks, secant = self._site_blocks(x, P)
        if viscosity > 0.0:
            blocks += viscosity * np.eye(3)
            secant += viscosity * np.eye(3)
        inv = _diagonal_blocks(x, start, nbr, kcsr, rest, free, secant)
        # springs in compression can make a block indefinite: |eigenvalues| keep the preconditioner
        # positive definite
        values, vectors = np.linalg.eigh(0.5 * (inv + inv.transpose(0, 2, 1)))
        inv = np.einsum("nij,nj,nkj->nik", vectors, np.abs(values), vectors)
        n3 = 3 * self.n
        out = np.zeros((self.n, 3))
        fixed = ~free

        def apply(v):
            v = v.reshape(-1, 3)
            _tangent_apply(x, start, nbr, kcsr, rest, free, blocks, v, out)
            out[fixed] = v[fixed]  # identity on the fixed particles keeps K nonsingular
            return out.ravel().copy()

        operator = LinearOperator((n3, n3), matvec=apply, dtype=float)
        preconditioner = LinearOperator(
            (n3, n3), matvec=lambda v: np.einsum("nij,nj->ni", inv, v.reshape(-1, 3)).ravel(),
            dtype=float)
        self.krylov_iterations = getattr(self, "krylov_iterations", 0)

        def solve(rhs):
            counter = [0]

            def count(_xk):
                counter[0] += 1

            sol = minres_solve(operator, rhs.ravel(), preconditioner, tol, max_iter, count)
            self.krylov_iterations += counter[0]
            return sol.reshape(-1, 3)

        return solve

    def solve_volume(self, V_target, gtol=1e-7, vtol=1e-9, max_newton=25, krylov_tol=1e-9,
                     max_krylov=20000, max_move=0.1, viscosity=0.0):
        """Relax the scene at the prescribed volume ``V_target`` (um^3) with the pressure as Lagrange
        multiplier (bordered Newton, module docstring); returns (converged, Newton iterations).

        Each iteration solves K a = f and K b = g (f the force, g = dV/dx = A e_z the load's
        direction) with :meth:`_tangent_solver`, then dP = (V_target - V - g.a) / (g.b), dx = a + dP b,
        the linearised force balance with the volume met. Converged when the largest force on a
        mobile particle is below ``gtol`` max(|p|, sigma_max) a^2 and |V - V_target| below ``vtol``
        pi r_i^2 a. The positions and pressure are kept only if it converged.

        ``viscosity`` c > 0 adds the pseudo-viscous energy c |x - x_start|^2 / 2 of every particle (a
        step of gradient flow, :meth:`relax_volume`), which makes the tangent positive definite.
        """
        x_start = self.x.copy()
        free = ~self.fixed
        x, P = self.x.copy(), self.pressure
        strength = self.sigma_max if self.interface == "cohesive" else 0.0
        v_scale = math.pi * self.r_i ** 2 * self.spacing
        for iteration in range(max_newton + 1):
            f = self.forces(x, P)
            if viscosity > 0.0:
                f -= viscosity * (x - x_start)
            f[~free] = 0.0
            dV = V_target - self.volume(x)
            scale = max(abs(P), strength, 1e-12) * self.spacing ** 2
            if float(np.abs(f).max()) <= gtol * scale and abs(dV) <= vtol * v_scale:
                self.x, self.pressure = x, P
                return True, iteration
            if iteration == max_newton or not np.all(np.isfinite(x)):
                break
            solve = self._tangent_solver(x, free, krylov_tol, max_krylov, P, viscosity)
            g = self.volume_gradient(x)
            g[~free] = 0.0
            a_, b_ = solve(f), solve(g)
            dP = (dV - float(np.sum(g * a_))) / float(np.sum(g * b_))
            dx = a_ + dP * b_
            # a trust region: the lattice (central springs, no volumetric term) has far equilibria
            # with folded cells, and a full step of the indefinite tangent can land on one
            shrink = min(1.0, max_move * self.spacing / max(float(np.abs(dx).max()), 1e-300))
            x = x + shrink * dx
            P = P + shrink * dP
        return False, max_newton

    def accept_step(self, V_before):
        """After a converged volume step from ``V_before`` (the volume of the previous state, with the
        load area of this step): add its work, the trapezoid (p_before + p) dV / 2 (exact to second
        order in the step), then update the history kappa = max(kappa, lambda) (and with it, for
        ``opened="broken"``, where the pressure acts)."""
        self.work += 0.5 * (self._p_before + self.pressure) * (self.volume() - V_before)
        if self.interface == "cohesive":
            self.kappa = _opening_history(self.x, self.reference, self.radial, self.interface_area,
                                          self.kappa, self.beta)
        self._p_before = self.pressure

    def relax_volume(self, V_target, viscosity=None, max_steps=400, **newton):
        """Cross a snap-through at the volume ``V_target``, where Newton from the last state finds no
        equilibrium (a site's softening outruns the gel's stiffness): pseudo-time steps of
        :meth:`solve_volume` with the viscosity c (default 0.01 k, k the lattice spring), each from the
        last, until one moves no particle by more than 1e-6 a, then a plain solve. c is raised
        fourfold when a pseudo-step fails. Returns the pseudo-steps; the energy the snap releases is
        what the work then exceeds the stored energy by. Raises SolverError (a RuntimeError) if it does
        not settle.
        """
        c = 0.01 * self.k if viscosity is None else viscosity
        for step in range(max_steps):
            before = self.x.copy()
            ok, _ = self.solve_volume(V_target, viscosity=c, **newton)
            if not ok:
                c *= 4.0
                continue
            if float(np.abs(self.x - before).max()) < 1e-6 * self.spacing:
                ok, _ = self.solve_volume(V_target, **newton)
                if ok:
                    return step + 1
        raise SolverError(f"relax_volume: no equilibrium at V = {V_target:.6g} um^3")

    def advance(self, V_target, max_step_ratio=1.1, max_cutbacks=12, snaps=False, **newton):
        """Walk from the current volume to ``V_target`` in volume steps of at most ``max_step_ratio``
        (halved on a failed Newton solve, at most ``max_cutbacks`` times in all, grown by half after a
        converged one); the history is updated after each converged step (:meth:`accept_step`).
        Returns the Newton iterations; when the cutbacks run out it raises SolverError, or with
        ``snaps`` crosses the snap-through by :meth:`relax_volume` to 1 % past the last volume and
        appends (V, energy released) to :attr:`snaps`."""
        self._p_before = getattr(self, "_p_before", self.pressure)
        iterations, cutbacks = 0, 0
        ratio = max_step_ratio
        while True:
            V_now = self.volume()
            if V_now >= V_target * (1.0 - 1e-12):
                return iterations
            # from rest, a first step of the same relative size
            step = min(V_target, V_now * ratio if V_now > 0 else V_target * (ratio - 1.0))
            ok, its = self.solve_volume(step, **newton)
            iterations += its
            if ok:
                self.accept_step(V_now)
                ratio = min(max_step_ratio, 1.0 + 1.5 * (ratio - 1.0))
                continue
            cutbacks += 1
            if cutbacks > max_cutbacks or ratio - 1.0 < 1e-6:
                if not snaps:
                    raise SolverError(f"the gel blister did not converge past V = {V_now:.6g} um^3 "
                                       f"toward {step:.6g}")
                # a snap-through: cross it by pseudo-time at 1 % past the last volume
                step = min(V_target, V_now * 1.01)
                gap = self.work - self.stored_energy()
                self.relax_volume(step, **newton)
                self.accept_step(V_now)
                self.snaps.append((step, self.work - self.stored_energy() - gap))
                cutbacks, ratio = 0, max_step_ratio
                continue
            ratio = 1.0 + 0.5 * (ratio - 1.0)

    def opened_fraction(self):
        """max_i kappa_i / delta_c over the interface (>= 1: some site has broken)."""
        sites = self.interface_area > 0
        return float((self.kappa[sites] / self.delta_c).max()) if sites.any() else 0.0

    def front(self):
        """r_b (um): the outermost reference radius at which a site has broken (kappa >= delta_c),
        interpolated linearly in kappa to the next radius outward as
        continuum.fem.cohesive.CohesiveBlister.front does (the largest kappa at each radius, as the
        lattice is not axisymmetric); r_i while nothing has broken."""
        sites = self.interface_area > 0
        r = np.round(np.hypot(self.reference[sites, 0], self.reference[sites, 1]), 9)
        s = self.kappa[sites] / self.delta_c
        radii, inverse = np.unique(r, return_inverse=True)
        level = np.full(radii.size, -np.inf)
        np.maximum.at(level, inverse, s)
        above = np.nonzero(level >= 1.0)[0]
        if above.size == 0:
            return self.r_i
        j = int(above[-1])
        if j == radii.size - 1:
            return float(radii[j])
        k0, k1 = level[j], level[j + 1]
        return float(radii[j] + (radii[j + 1] - radii[j]) * (k0 - 1.0) / (k0 - k1))

    def broken_area(self):
        """Area (um^2) of the interface whose sites have broken (kappa >= delta_c)."""
        return float(self.interface_area[self.kappa >= self.delta_c].sum())


@nb.njit(cache=True)
def _linear_site_blocks(x, bonded, k_bond, z_wall, k_wall):
    """The 3-by-3 Hessian of each particle's own terms: its linear glass bond and the glass repulsion."""
    blocks = np.zeros((x.shape[0], 3, 3))
    for i in range(x.shape[0]):
        if bonded[i]:
            for a in range(3):
                blocks[i, a, a] += k_bond
        if x[i, 2] < z_wall:
            blocks[i, 2, 2] += k_wall
    return blocks


@nb.njit(cache=True)
def _tangent_apply(x, start, nbr, k, rest, free, blocks, v, out):
    """out = K v on the mobile particles, K the Hessian of the potential at x (zero rows elsewhere):
    the springs', assembled pair by pair, plus each particle's own 3-by-3 ``blocks``."""
    for i in range(x.shape[0]):
        out[i, 0] = 0.0
        out[i, 1] = 0.0
        out[i, 2] = 0.0
        if not free[i]:
            continue
        ax = 0.0
        ay = 0.0
        az = 0.0
        for m in range(start[i], start[i + 1]):
            j = nbr[m]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            ex, ey, ez = dx / d, dy / d, dz / d
            ratio = rest[m] / d
            wx = v[i, 0] - (v[j, 0] if free[j] else 0.0)
            wy = v[i, 1] - (v[j, 1] if free[j] else 0.0)
            wz = v[i, 2] - (v[j, 2] if free[j] else 0.0)
            dot = ratio * (ex * wx + ey * wy + ez * wz)
            ax += k[m] * ((1.0 - ratio) * wx + dot * ex)
            ay += k[m] * ((1.0 - ratio) * wy + dot * ey)
            az += k[m] * ((1.0 - ratio) * wz + dot * ez)
        for b in range(3):
            ax += blocks[i, 0, b] * v[i, b]
            ay += blocks[i, 1, b] * v[i, b]
            az += blocks[i, 2, b] * v[i, b]
        out[i, 0] = ax
        out[i, 1] = ay
        out[i, 2] = az


@nb.njit(cache=True)
def _diagonal_blocks(x, start, nbr, k, rest, free, blocks):
    """Inverses of the 3-by-3 diagonal blocks of the tangent, the springs' plus ``blocks``
    (identity on fixed particles)."""
    n = x.shape[0]
    inv = np.zeros((n, 3, 3))
    block = np.zeros((3, 3))
    for i in range(n):
        block[:, :] = 0.0
        if free[i]:
            for m in range(start[i], start[i + 1]):
                j = nbr[m]
                e = np.empty(3)
                for c in range(3):
                    e[c] = x[j, c] - x[i, c]
                d = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
                ratio = rest[m] / d
                for a in range(3):
                    block[a, a] += k[m] * (1.0 - ratio)
                    for b in range(3):
                        block[a, b] += k[m] * ratio * e[a] * e[b] / (d * d)
            block += blocks[i]
        else:
            for a in range(3):
                block[a, a] = 1.0
        inv[i] = np.linalg.inv(block)
    return inv


@nb.njit(cache=True)
def _newton_step(x, start, nbr, k, rest, free, blocks, rhs, tol, max_iter):
    """Solve K du = rhs (K the tangent of :func:`_tangent_apply`) by block-Jacobi preconditioned
    conjugate gradients to |r| <= tol |rhs|; returns du and the iteration count."""
    n = x.shape[0]
    inv = _diagonal_blocks(x, start, nbr, k, rest, free, blocks)
    u = np.zeros((n, 3))
    r = rhs.copy()
    z = np.zeros((n, 3))
    for i in range(n):
        z[i] = inv[i] @ r[i]
    d = z.copy()
    q = np.zeros((n, 3))
    rz = np.sum(r * z)
    target = tol * math.sqrt(np.sum(rhs * rhs))
    for it in range(max_iter):
        if math.sqrt(np.sum(r * r)) <= target:
            return u, it
        _tangent_apply(x, start, nbr, k, rest, free, blocks, d, q)
        curvature = np.sum(d * q)
        if curvature <= 0.0:  # not positive definite along d: keep what has been reached
            return u, it
        alpha = rz / curvature
        u += alpha * d
        r -= alpha * q
        for i in range(n):
            z[i] = inv[i] @ r[i]
        rz_new = np.sum(r * z)
        d = z + (rz_new / rz) * d
        rz = rz_new
    return u, max_iter


def gel_blister(pressures, r_i=None, spacing=None, E=None, box_width=4.0, box_height=4.0, load="disc",
                gtol=1e-7):
    """Cavity volume V (um^3) of the cell-free particle-gel blister at each pressure (Pa).

    Builds :class:`GelBlister` (module docstring: the scene, the load and the strong form) and relaxes
    it at the pressures in the given order, each from the previous solution. Returns the list of
    :class:`BlisterState`; raises SolverError (a RuntimeError) if a relaxation does not reach ``gtol``.
    """
    scene = GelBlister(r_i=r_i, spacing=spacing, E=E, box_width=box_width, box_height=box_height,
                       load=load)
    states = []
    for p in np.atleast_1d(np.asarray(pressures, dtype=float)):
        state = scene.relax(float(p), gtol=gtol)
        if not state.converged:
            raise SolverError(f"the gel blister did not relax at p = {p:g} Pa: largest force "
                               f"{state.residual:.3g} pN after {state.iterations} iterations")
        states.append(state)
    return states
