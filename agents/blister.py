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

Units as in :mod:`agents.params`: um, pN, Pa = pN/um^2; V in um^3.
"""

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from agents.forces import bond_stiffness
from agents.gel import lattice_springs, spring_constant, spring_forces, springs_to_csr
from agents.params import AgentParams
from agents.substrate import gel_glass_bond, gel_glass_repulsion
from biofilm import validate

__all__ = ["GelBlister", "BlisterState", "gel_blister", "disc_cell_areas"]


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
    """

    def __init__(self, r_i=None, spacing=None, E=None, k_bond=None, z0=None, box_width=4.0,
                 box_height=4.0, load="disc"):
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

    @property
    def n(self):
        """Number of particles."""
        return self.reference.shape[0]

    def volume(self, x=None):
        """V = sum_i A_i (z_i - Z_i) (um^3) of the positions ``x`` (default: the current ones)."""
        x = self.x if x is None else x
        return float(self.area @ (x[:, 2] - self.reference[:, 2]))

    def stored_energy(self, x=None):
        """Energy (pN um) of the springs, bonds and glass repulsion at ``x`` (default: current)."""
        x = self.x if x is None else x
        start, nbr, kcsr, rest = self._csr
        f = np.zeros_like(x)
        e = spring_forces(x, start, nbr, kcsr, rest, f)
        return float(e + _glass_forces(x, self.bonded, self.reference, self.k_bond, self.z0, self.k, f))

    def forces(self, x, p):
        """Total force (pN) on every particle at positions ``x`` and pressure ``p``: the springs
        (:func:`agents.gel.spring_forces`), the glass bonds and repulsion, and the load p A_i."""
        start, nbr, kcsr, rest = self._csr
        f = np.zeros_like(x)
        spring_forces(x, start, nbr, kcsr, rest, f)
        _glass_forces(x, self.bonded, self.reference, self.k_bond, self.z0, self.k, f)
        f[:, 2] += p * self.area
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
            du, its = _newton_step(x, start, nbr, kcsr, rest, self.bonded, self.k_bond, self.z0,
                                   self.k, free, f, cg_tol, max_cg)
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


@nb.njit(cache=True)
def _tangent_apply(x, start, nbr, k, rest, bonded, k_bond, z_wall, k_wall, free, v, out):
    """out = K v on the mobile particles, K the Hessian of the potential at x (zero rows elsewhere)."""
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
        if bonded[i]:
            ax += k_bond * v[i, 0]
            ay += k_bond * v[i, 1]
            az += k_bond * v[i, 2]
        if x[i, 2] < z_wall:
            az += k_wall * v[i, 2]
        out[i, 0] = ax
        out[i, 1] = ay
        out[i, 2] = az


@nb.njit(cache=True)
def _diagonal_blocks(x, start, nbr, k, rest, bonded, k_bond, z_wall, k_wall, free):
    """Inverses of the 3-by-3 diagonal blocks of the tangent (identity on fixed particles)."""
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
            if bonded[i]:
                for a in range(3):
                    block[a, a] += k_bond
            if x[i, 2] < z_wall:
                block[2, 2] += k_wall
        else:
            for a in range(3):
                block[a, a] = 1.0
        inv[i] = np.linalg.inv(block)
    return inv


@nb.njit(cache=True)
def _newton_step(x, start, nbr, k, rest, bonded, k_bond, z_wall, k_wall, free, rhs, tol, max_iter):
    """Solve K du = rhs (K the tangent of :func:`_tangent_apply`) by block-Jacobi preconditioned
    conjugate gradients to |r| <= tol |rhs|; returns du and the iteration count."""
    n = x.shape[0]
    inv = _diagonal_blocks(x, start, nbr, k, rest, bonded, k_bond, z_wall, k_wall, free)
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
        _tangent_apply(x, start, nbr, k, rest, bonded, k_bond, z_wall, k_wall, free, d, q)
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
    :class:`BlisterState`; raises RuntimeError if a relaxation does not reach ``gtol``.
    """
    scene = GelBlister(r_i=r_i, spacing=spacing, E=E, box_width=box_width, box_height=box_height,
                       load=load)
    states = []
    for p in np.atleast_1d(np.asarray(pressures, dtype=float)):
        state = scene.relax(float(p), gtol=gtol)
        if not state.converged:
            raise RuntimeError(f"the gel blister did not relax at p = {p:g} Pa: largest force "
                               f"{state.residual:.3g} pN after {state.iterations} iterations")
        states.append(state)
    return states
