"""Time steppers of the overdamped dynamics (:mod:`agents.dynamics`): explicit and adaptive.

Two steppers advance the packed state y (positions, orientations, mobile gel positions) with the
rate ``f(y)`` of :class:`agents.dynamics.Dynamics`; ``AgentParams.integrator`` picks one.

* :class:`ChebyshevStepper` (``"rkc"``, the default): first-order damped Runge-Kutta-Chebyshev.
  The rigid cores' contact stiffness makes the system stiff (real negative eigenvalues, up to the
  spectral radius rho); an s-stage Chebyshev step is stable for ``rho dt <= beta(s) ~ 1.93 s^2``,
  so a step costs ~sqrt(rho dt) force evaluations instead of the ~rho dt of a classical explicit
  method at the same dt - why it is the default. rho is estimated by a nonlinear power iteration
  (every ``rho_every`` steps and after a rejection) and sets s; the displacement rule and the error
  control set dt.
* :class:`HeunStepper` (``"heun"``): the Heun-Euler embedded pair, two evaluations per attempt,
  ``k1 = f(y), y_E = y + dt k1, k2 = f(y_E), y_H = y + dt (k1 + k2) / 2``; stable only while
  ``rho dt`` is of order one.

Step control, common to both (docs/agents.md, "Time stepping and step control"):

1. displacement rule: no cell end (translation plus rotation) or gel particle may move by more than
   ``max_step_fraction * R`` in a step. Heun rejects a dt whose start speeds break it and caps the
   next dt by the end speeds; RKC caps the first attempt by the start speeds and rejects a step
   that moved anything farther (measured on the step taken), shrinking dt in proportion;
2. error estimate ``err = dt |f(y1) - f(y0)| / 2``, the largest difference of displacement of any
   cell end or particle (um): the step is accepted when ``err <= tolerance`` and the next is
   ``dt min(2, max(0.3, 0.9 sqrt(tolerance / err)))``, at most ``dt_max``. RKC evaluates f(y1) at
   the start state of the next step (lengths grown, orientations renormalised) and reuses it as the
   next step's f(y0) when nothing else changed, checked bit for bit;
3. RKC also rejects a result that is not finite, moves anything by more than twice the limit
   (whatever the displacement rule), or
   detaches from the glass a cell whose overlap exceeded the adhesion's regularisation (the
   adhesion has no range: such a cell would be lost for good), and re-estimates rho after every
   rejection.

A rejected attempt is retried with a smaller dt (not below ``dt_min``), so no step moves anything
by more than a fixed fraction of a cell radius and a run cannot blow up.
"""

import math

import numba as nb
import numpy as np

from agents.substrate import ADHESION_REGULARISATION

__all__ = ["ChebyshevStepper", "HeunStepper", "advance", "chebyshev_coefficients", "chebyshev_stage",
           "largest_motion", "largest_motion_change", "loses_glass_contact", "step_extent",
           "unit_orientations"]


@nb.njit(cache=True)
def advance(cpos, cori, clen, gpos, mobile, vc, wc, vg, dt, out_cpos, out_cori, out_gpos):
    """Explicit update: positions by ``dt v``, orientations rotated by ``dt w`` and renormalised."""
    for i in nb.prange(cpos.shape[0]):
        nx, ny, nz = cori[i, 0], cori[i, 1], cori[i, 2]
        wx, wy, wz = wc[i, 0], wc[i, 1], wc[i, 2]
        ax = nx + dt * (wy * nz - wz * ny)
        ay = ny + dt * (wz * nx - wx * nz)
        az = nz + dt * (wx * ny - wy * nx)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        out_cori[i, 0] = ax / norm
        out_cori[i, 1] = ay / norm
        out_cori[i, 2] = az / norm
        for d in range(3):
            out_cpos[i, d] = cpos[i, d] + dt * vc[i, d]
    out_gpos[:, :] = gpos
    for p in nb.prange(mobile.shape[0]):
        g = mobile[p]
        for d in range(3):
            out_gpos[g, d] = gpos[g, d] + dt * vg[p, d]


@nb.njit(cache=True)
def largest_motion(clen, R, vc, wc, vg):
    """Largest speed of any cell end (translation plus rotation) or gel particle (um/h)."""
    top = 0.0
    for i in range(vc.shape[0]):
        v = math.sqrt(vc[i, 0] ** 2 + vc[i, 1] ** 2 + vc[i, 2] ** 2)
        w = math.sqrt(wc[i, 0] ** 2 + wc[i, 1] ** 2 + wc[i, 2] ** 2)
        top = max(top, v + (0.5 * clen[i] + R) * w)
    for p in range(vg.shape[0]):
        top = max(top, math.sqrt(vg[p, 0] ** 2 + vg[p, 1] ** 2 + vg[p, 2] ** 2))
    return top


@nb.njit(cache=True)
def step_extent(y0, y1, clen, R):
    """Largest displacement from packed state ``y0`` to ``y1`` of any cell end (``|dx| + |dn| (l/2
    + R)``) or gel particle (um), and whether ``y1`` is finite.

    The same bits as ``np.linalg.norm`` of the rows (summed left to right) and ``ndarray.max``
    (NaN propagating), which the tests hold it to, in one pass without temporaries of the whole
    state (0.37 ms with NumPy -> ~0.03 ms at 4226 cells).
    """
    n = clen.shape[0]
    finite = True
    top = -np.inf
    nan = False
    for i in range(n):
        a = y1[3 * i] - y0[3 * i]
        b = y1[3 * i + 1] - y0[3 * i + 1]
        c = y1[3 * i + 2] - y0[3 * i + 2]
        k = 3 * n + 3 * i
        u = y1[k] - y0[k]
        v = y1[k + 1] - y0[k + 1]
        w = y1[k + 2] - y0[k + 2]
        moved = (math.sqrt(a * a + b * b + c * c)
                 + math.sqrt(u * u + v * v + w * w) * (0.5 * clen[i] + R))
        if moved != moved:
            nan = True
        elif moved > top:
            top = moved
        finite = finite and (math.isfinite(y1[3 * i]) and math.isfinite(y1[3 * i + 1])
                             and math.isfinite(y1[3 * i + 2]) and math.isfinite(y1[k])
                             and math.isfinite(y1[k + 1]) and math.isfinite(y1[k + 2]))
    if nan:  # NaN wins, as in ndarray.max
        top = np.nan
    gel = 0.0  # (no gel: the maximum of np.zeros(1))
    nan = False
    for k in range(6 * n, y1.shape[0], 3):
        a = y1[k] - y0[k]
        b = y1[k + 1] - y0[k + 1]
        c = y1[k + 2] - y0[k + 2]
        moved = math.sqrt(a * a + b * b + c * c)
        if moved != moved:
            nan = True
        elif moved > gel:
            gel = moved
        finite = finite and (math.isfinite(y1[k]) and math.isfinite(y1[k + 1])
                             and math.isfinite(y1[k + 2]))
    if nan:
        gel = np.nan
    # max(cells, gel) of two Python floats: the first unless the second is larger
    return (gel if gel > top else top), finite


@nb.njit(cache=True)
def largest_motion_change(clen, R, vc0, wc0, vg0, vc1, wc1, vg1):
    """:func:`largest_motion` of the velocity changes ``v1 - v0`` (the same bits, no temporaries)."""
    top = 0.0
    for i in range(vc0.shape[0]):
        v = math.sqrt((vc1[i, 0] - vc0[i, 0]) ** 2 + (vc1[i, 1] - vc0[i, 1]) ** 2
                      + (vc1[i, 2] - vc0[i, 2]) ** 2)
        w = math.sqrt((wc1[i, 0] - wc0[i, 0]) ** 2 + (wc1[i, 1] - wc0[i, 1]) ** 2
                      + (wc1[i, 2] - wc0[i, 2]) ** 2)
        top = max(top, v + (0.5 * clen[i] + R) * w)
    for p in range(vg0.shape[0]):
        top = max(top, math.sqrt((vg1[p, 0] - vg0[p, 0]) ** 2 + (vg1[p, 1] - vg0[p, 1]) ** 2
                                 + (vg1[p, 2] - vg0[p, 2]) ** 2))
    return top


@nb.njit(cache=True)
def loses_glass_contact(y0, y1, clen, R, regularisation):
    """True if a cell whose glass overlap exceeded the regularisation overlap in the packed state
    ``y0`` has lost all contact in ``y1``. The adhesion has no range, so such an overshoot (which a
    stabilised method with a large step can produce) would detach the cell for good; contacts must
    thin out first."""
    n = clen.shape[0]
    for i in range(n):
        half = 0.5 * clen[i]
        before = R - (y0[3 * i + 2] - half * abs(y0[3 * n + 3 * i + 2]))
        after = R - (y1[3 * i + 2] - half * abs(y1[3 * n + 3 * i + 2]))
        if before > regularisation and after <= 0.0:
            return True
    return False


@nb.njit(cache=True)
def unit_orientations(y, n):
    """Copy of the packed state ``y`` with the orientations of its n cells rescaled to unit length
    (the same bits as dividing by ``np.linalg.norm(ori, axis=1)``)."""
    out = y.copy()
    for i in range(n):
        k = 3 * n + 3 * i
        norm = math.sqrt(y[k] * y[k] + y[k + 1] * y[k + 1] + y[k + 2] * y[k + 2])
        out[k] = y[k] / norm
        out[k + 1] = y[k + 1] / norm
        out[k + 2] = y[k + 2] / norm
    return out


class HeunStepper:
    """The Heun-Euler embedded pair with error and displacement control (the ``"heun"`` integrator).

    Parameters
    ----------
    dynamics : agents.dynamics.Dynamics
    """

    def __init__(self, dynamics):
        self.dyn = dynamics

    def step(self, cells, gpos, mobile, bonded, dt, k1=None):
        """Attempt one Heun-Euler step.

        Returns
        -------
        accepted : bool
        new_pos, new_ori, new_gpos : arrays (the proposal, valid if accepted)
        dt_next : float, the step to use next (or to retry with)
        k1 : the velocities at the start state (reusable after a rejection)
        """
        p = self.dyn.params
        if k1 is None:
            k1 = self.dyn.velocities(cells, gpos, mobile, bonded)
        vc1, wc1, vg1 = k1
        limit = p.max_step_fraction * p.R
        speed = largest_motion(cells.length, p.R, vc1, wc1, vg1)
        if speed * dt > limit:
            return False, None, None, None, max(p.dt_min, 0.9 * limit / speed), k1
        pos_e = np.empty_like(cells.pos)
        ori_e = np.empty_like(cells.ori)
        gpos_e = np.empty_like(gpos)
        advance(cells.pos, cells.ori, cells.length, gpos, mobile, vc1, wc1, vg1, dt, pos_e, ori_e,
                gpos_e)
        trial = type(cells)(pos_e, ori_e, cells.length, cells.birth_length, cells.rate,
                            cells.generation)
        vc2, wc2, vg2 = self.dyn.velocities(trial, gpos_e, mobile, bonded)
        err = 0.5 * dt * largest_motion(cells.length, p.R, vc2 - vc1, wc2 - wc1, vg2 - vg1)
        speed2 = largest_motion(cells.length, p.R, vc2, wc2, vg2)
        grow = 2.0 if err == 0.0 else min(2.0, max(0.3, 0.9 * math.sqrt(p.tolerance / err)))
        dt_next = min(p.dt_max, dt * grow)
        if speed2 > 0.0:
            dt_next = min(dt_next, 0.9 * limit / speed2)
        dt_next = max(dt_next, p.dt_min)
        if err > p.tolerance and dt > p.dt_min:
            return False, None, None, None, min(dt_next, 0.5 * dt), k1
        pos_h = np.empty_like(cells.pos)
        ori_h = np.empty_like(cells.ori)
        gpos_h = np.empty_like(gpos)
        advance(cells.pos, cells.ori, cells.length, gpos, mobile, 0.5 * (vc1 + vc2),
                0.5 * (wc1 + wc2), 0.5 * (vg1 + vg2), dt, pos_h, ori_h, gpos_h)
        return True, pos_h, ori_h, gpos_h, dt_next, None


@nb.njit(cache=True)
def chebyshev_stage(mu, w_prev, nu, w_prev2, h, f):
    """``mu w_prev + nu w_prev2 + h f`` in one pass: the same bits as the NumPy expression
    (evaluated left to right), without its four temporaries of the whole state."""
    out = np.empty_like(w_prev)
    for k in range(w_prev.shape[0]):
        out[k] = mu * w_prev[k] + nu * w_prev2[k] + h * f[k]
    return out


def chebyshev_coefficients(stages, damping):
    """Coefficients of the first-order damped Runge-Kutta-Chebyshev method (Verwer et al.).

    With ``w0 = 1 + damping / s^2`` and ``w1 = T_s(w0) / T_s'(w0)`` the stages are
    ``W_1 = y + mu~_1 dt f(y)``, ``W_j = mu_j W_{j-1} + nu_j W_{j-2} + mu~_j dt f(W_{j-1})``; the
    real stability interval is about ``[-(2 - 4 damping / 3) s^2, 0]``.

    Returns
    -------
    mu, nu, mu_tilde : arrays (s + 1,) (index 0 unused), and the stability bound beta.
    """
    s = stages
    w0 = 1.0 + damping / (s * s)
    # Chebyshev polynomials T_j(w0) and the derivative T_s'(w0)
    t = np.zeros(s + 1)
    dtn = np.zeros(s + 1)
    t[0], t[1] = 1.0, w0
    dtn[0], dtn[1] = 0.0, 1.0
    for j in range(2, s + 1):
        t[j] = 2.0 * w0 * t[j - 1] - t[j - 2]
        dtn[j] = 2.0 * t[j - 1] + 2.0 * w0 * dtn[j - 1] - dtn[j - 2]
    w1 = t[s] / dtn[s]
    b = 1.0 / t
    mu = np.zeros(s + 1)
    nu = np.zeros(s + 1)
    mut = np.zeros(s + 1)
    mut[1] = b[1] * w1
    for j in range(2, s + 1):
        mu[j] = 2.0 * b[j] * w0 / b[j - 1]
        nu[j] = -b[j] / b[j - 2]
        mut[j] = 2.0 * b[j] * w1 / b[j - 1]
    beta = (w0 + 1.0) * dtn[s] / t[s]  # = T_s(w0)... stability bound, ~ (2 - 4 damping / 3) s^2
    return mu, nu, mut, beta


class ChebyshevStepper:
    """Explicit stabilised step (first-order damped Runge-Kutta-Chebyshev) for the stiff contacts.

    The contact stiffness of the rigid cores (Ec) makes the overdamped system stiff, with real
    negative eigenvalues (symmetric stiffness times diagonal mobility). An s-stage Chebyshev method
    is stable for dt * rho <= beta(s) ~ 1.93 s^2, so the cost grows like sqrt(rho dt) instead of
    rho dt. The number of stages follows from the spectral radius rho (the smallest s with
    ``beta(s) >= safety * rho * dt``), estimated with a nonlinear power iteration every
    ``rho_every`` steps and after every rejection; dt from the step control of the module
    docstring.

    Parameters
    ----------
    dynamics : agents.dynamics.Dynamics
    damping : the damping of the Chebyshev polynomial (beta(s) ~ (2 - 4 damping / 3) s^2).
    rho_every : accepted steps between estimates of rho.
    safety : factor on rho dt when choosing the stages.
    error_control : accept by the error estimate (True) or by the displacement rule alone.
    displacement_rule : ``"actual"`` (the displacement of the step taken) or ``"start"`` (dt
        capped by the start speeds alone).
    """

    def __init__(self, dynamics, damping=0.05, rho_every=20, safety=1.2, error_control=True,
                 displacement_rule="actual"):
        self.dyn = dynamics
        self.displacement_rule = displacement_rule
        self.error_control = error_control
        self.damping = damping
        self.rho_every = rho_every
        self.safety = safety
        self.rho = None
        self.since_rho = 0
        self._v = None
        self._coefficients = {}
        self.last_stages = 0
        self._fsal = None
        self.reused = 0
        self.rho_estimates = 0
        self.rho_evaluations = 0  # force evaluations spent on spectral-radius estimates
        # rejected attempts by cause: displacement limit, glass contact lost, error estimate
        self.rejections = {"displacement": 0, "glass": 0, "error": 0}
        # cap the first attempt's dt by the displacement rule at the start speeds (times this
        # factor; 0 disables the cap): after a division the step carried over from the previous
        # state ignores the newborns' speeds, and most displacement rejections were of that kind
        # (183 of 220 attempts rejected in 1500 steps at 4458 cells without the cap, 27 of 42 with it)
        self.start_cap = 1.0
        self.rho_after_rejection = 12
        # re-estimate rho after a division or a release of gel (True), or only every rho_every
        # steps and after rejections (False): the stiffest modes are jammed contacts anywhere in
        # the colony, not the newborns, and an underestimate is caught by the error estimate
        # (-9 % force evaluations per simulated hour at 4801 cells)
        self.rho_on_change = False

    def _chebyshev(self, stages):
        c = self._coefficients.get(stages)
        if c is None:
            c = self._coefficients[stages] = chebyshev_coefficients(stages, self.damping)
        return c

    def _pack(self, cells, gpos, mobile):
        return np.concatenate([cells.pos.ravel(), cells.ori.ravel(), gpos[mobile].ravel()])

    def _unpack(self, y, cells, gpos, mobile):
        """Cells of the packed state y, and its mobile gel positions written into ``gpos``."""
        n = cells.n
        pos = y[:3 * n].reshape(n, 3)
        ori = y[3 * n:6 * n].reshape(n, 3)
        if len(mobile):
            gpos[mobile] = y[6 * n:].reshape(-1, 3)
        trial = type(cells)(pos, ori, cells.length, cells.birth_length, cells.rate,
                            cells.generation)
        return trial, gpos

    def _rate(self, y, cells, gpos, mobile, bonded):
        # gpos is the work array: the kernel reads the mobile rows from y (written into gpos) and
        # the frozen and fixed rows from gpos, which the step never changes
        return self.dyn.packed_rate(y, cells.length, gpos, mobile, bonded)

    def spectral_radius(self, y, f0, cells, gpos, mobile, bonded, iterations=6):
        """Nonlinear power iteration for the largest |eigenvalue| of the Jacobian of f at y (1/h)."""
        # start from f0 (not from the last eigenvector) so that rho is a function of the state alone
        # and a resumed run repeats it bit for bit
        v = f0.copy()
        if not np.any(v):
            v = np.random.default_rng(0).standard_normal(y.shape)
        eta = 1.0e-7 * max(1.0, float(np.abs(y).max()))
        rho = 0.0
        self.rho_estimates += 1
        for _ in range(iterations):
            z = y + eta * v / np.linalg.norm(v)
            fz, _ = self._rate(z, cells, gpos, mobile, bonded)
            self.rho_evaluations += 1
            diff = fz - f0
            rho_new = np.linalg.norm(diff) / np.linalg.norm(z - y)
            if np.linalg.norm(diff) == 0.0:
                break
            v = diff
            converged = rho > 0 and abs(rho_new - rho) < 0.05 * rho
            rho = rho_new
            if converged:
                break
        return rho

    def step(self, cells, gpos, mobile, bonded, dt_hint, structure_changed=False, lengths_after=None):
        """One accepted step; returns (pos, ori, gpos, dt_taken, dt_next, rejected_count).

        ``gpos`` (all gel positions) is updated in place and returned: its mobile rows serve as the
        work array of the stages (a private copy of the 60k-particle array cost two copies per
        step) and hold the end state on return; an exception restores the start state.

        ``lengths_after(dt)``, if given, returns the cylinder lengths the caller will have after
        growing for dt. The error estimate then evaluates the rate at the end state with those
        lengths and the renormalised orientations, which is exactly the start state of the next step
        if nothing else changes (no division, debonding or release of gel): that rate is reused as
        the next step's f(y0) (first same as last). The reuse is checked bit for bit against the
        state, lengths, mobile set and bonds, so it never changes a result.
        """
        start = gpos[mobile]
        try:
            return self._step(cells, gpos, mobile, bonded, dt_hint, structure_changed,
                              lengths_after)
        except BaseException:
            gpos[mobile] = start
            raise

    def _step(self, cells, gpos, mobile, bonded, dt_hint, structure_changed, lengths_after):
        p = self.dyn.params
        limit = p.max_step_fraction * p.R
        y0 = self._pack(cells, gpos, mobile)
        cached = self._fsal
        self._fsal = None
        if (cached is not None and cached[0].shape == y0.shape and np.array_equal(cached[0], y0)
                and np.array_equal(cached[1], cells.length) and cached[2].shape == mobile.shape
                and np.array_equal(cached[2], mobile) and np.array_equal(cached[3], bonded)):
            f0, k0 = cached[4], cached[5]
            self.reused += 1
        else:
            f0, k0 = self._rate(y0, cells, gpos, mobile, bonded)
        if ((structure_changed and self.rho_on_change) or self.rho is None
                or self.since_rho >= self.rho_every):
            self.rho = self.spectral_radius(y0, f0, cells, gpos, mobile, bonded)
            self.since_rho = 0
        self.since_rho += 1
        dt = max(min(p.dt_max, dt_hint), p.dt_min)
        if self.displacement_rule == "start":
            speed = largest_motion(cells.length, p.R, *k0)
            if speed > 0:
                dt = max(min(dt, limit / speed), p.dt_min)
        elif self.start_cap > 0.0:
            speed = largest_motion(cells.length, p.R, *k0)
            if speed > 0:
                dt = max(min(dt, self.start_cap * limit / speed), p.dt_min)
        rejected = 0
        while True:
            stages = 1
            while self._chebyshev(stages)[3] < self.safety * self.rho * dt:
                stages += 1
            self.last_stages = stages
            mu, nu, mut, _ = self._chebyshev(stages)
            w_prev2 = y0
            w_prev = y0 + mut[1] * dt * f0
            for j in range(2, stages + 1):
                fj, _ = self._rate(w_prev, cells, gpos, mobile, bonded)
                w = chebyshev_stage(mu[j], w_prev, nu[j], w_prev2, mut[j] * dt, fj)
                w_prev2, w_prev = w_prev, w
            y1 = w_prev
            moved, finite = step_extent(y0, y1, cells.length, p.R)
            if self.displacement_rule == "actual" and moved > limit and dt > p.dt_min:
                rejected += 1
                self.rejections["displacement"] += 1
                dt = max(0.9 * dt * limit / moved, p.dt_min)
                continue
            if (loses_glass_contact(y0, y1, cells.length, p.R, ADHESION_REGULARISATION)
                    and dt > p.dt_min):
                rejected += 1
                self.rejections["glass"] += 1
                dt = max(0.5 * dt, p.dt_min)
                continue
            err = np.inf
            if finite and moved <= 2.0 * limit and not self.error_control:
                err = 0.0
                break
            if finite and moved <= 2.0 * limit:
                # error estimate of the first-order step, as for Heun-Euler: dt |f(y1) - f(y0)| / 2,
                # at the end state as the next step starts from it (grown, unit orientations)
                y1n = unit_orientations(y1, cells.n)
                if lengths_after is not None:
                    end = type(cells)(cells.pos, cells.ori, lengths_after(dt), cells.birth_length,
                                      cells.rate, cells.generation)
                    f1, k1 = self._rate(y1n, end, gpos, mobile, bonded)
                else:
                    f1, k1 = self._rate(y1n, cells, gpos, mobile, bonded)
                err = 0.5 * dt * largest_motion_change(cells.length, p.R, *k0, *k1)
                if err <= p.tolerance or dt <= p.dt_min:
                    break
            rejected += 1
            self.rejections["error"] += 1
            shrink = 0.5 if not np.isfinite(err) else max(0.2, min(0.5, 0.9 * math.sqrt(p.tolerance / err)))
            dt = max(shrink * dt, p.dt_min)
            self.rho = self.spectral_radius(y0, f0, cells, gpos, mobile, bonded,
                                            iterations=self.rho_after_rejection)
        grow = 2.0 if err == 0.0 else min(2.0, max(0.3, 0.9 * math.sqrt(p.tolerance / err)))
        if self.displacement_rule == "actual" and moved > 0.0:
            grow = min(grow, 0.9 * limit / moved)
        dt_next = max(min(p.dt_max, grow * dt), p.dt_min)
        if self.error_control:
            trial, g = self._unpack(y1n, cells, gpos, mobile)
            ori = trial.ori.copy()
            if lengths_after is not None:
                self._fsal = (y1n, end.length, mobile.copy(), bonded.copy(), f1, k1)
        else:
            trial, g = self._unpack(y1, cells, gpos, mobile)
            ori = trial.ori / np.linalg.norm(trial.ori, axis=1)[:, None]
        return trial.pos.copy(), ori, g, dt, dt_next, rejected
