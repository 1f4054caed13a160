"""Growth model eq. (14): the basal radius r_b(V) of a biofilm that delaminates a gel from glass.

All quantities are in units of the initial defect r_i (Supplementary Notes 2):

    H dr/dV = M F(V / r^3) / V - 1 / (V r),   r >= 1,   dr/dV >= 0,               eq. (14)

with H = eta g r_i^2 / (4 Gamma) and M = 3 mu r_i / (2 pi Gamma). Eq. (14) is eq. (13) written with
V as the clock, which uses dV/dt = g V (exponential growth): H carries the growth rate g.

Constraint handling (exact, not by penalty):

* While M F(V) <= 1 at r = 1 the drive cannot pay for new interface: r stays exactly 1
  (cavitation). The onset V* is the root of the event function M F(V / r^3) r - 1 on that branch,
  i.e. M F(V*) = 1, found by root finding on the monotone interpolant.
* After onset the right-hand side is positive as long as r is below the quasi-static radius of
  (15), and r cannot overtake it (there the rate vanishes while the quasi-static radius still
  grows), so the ODE is smooth. The rate is nevertheless clipped at 0 (max(., 0)), which is the
  constraint itself: were a table ever to let the drive fall below zero, r would simply stay
  put until it recovers. (A terminal solve_ivp event for that case cost 30 % of the run time for
  a branch that never occurs, so it was dropped.)
* H = 0: there is no ODE. r(V) is the quasi-static root of the Griffith balance (15),
  M F(V / r^3) r = 1, with r >= 1 and irreversibility (r never decreases), by brentq in ln r.

Integrators (one API, :func:`integrate`):

``adaptive``
    scipy ``solve_ivp`` (LSODA by default: Adams/BDF with stiffness detection, given the analytic
    1x1 Jacobian from F'; ``ivp_method='Radau'`` for references) on
    dr/ds = V dr/dV with s = ln V, error-controlled (``rtol``, ``atol``), events as above.
    ln V is the natural clock (V spans many decades); the ODE is stiff for small H (relaxation
    rate 5 / (H r^2) in ln V), hence an implicit method.
``euler``
    forward Euler in V, as in the paper, on a geometric grid V_{k+1} = q V_k with
    ``steps_per_decade`` steps per decade: r_{k+1} = r_k + (V_{k+1} - V_k) dr/dV(V_k, r_k), the
    rate clipped at 0 (the constraint). First order; explicit, so it needs
    steps_per_decade >~ 6 / H to be stable at small H (the clip keeps it bounded regardless).
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from biofilm import validate
from biofilm.errors import SolverError
from biofilm.files import write_csv_atomic
from continuum.model import regimes
from continuum.model.energy_function import load_default

__all__ = ["adhesion_term", "elastic_drive", "growth_rate", "griffith_residual",
           "friction_limited_rate", "contact_angle", "onset_volume", "quasi_static_radius",
           "Trajectory", "check_inputs", "check_tolerances", "integrate", "secant_slope"]

#: Default start volume (units of r_i^3). The interface starts pinned (r = 1) at V0; 1e-6 lies far
#: below the onset V* ~ (4 / (3 M))^(1/2) for every M < 1e12, so the start never affects V*.
DEFAULT_V0 = 1e-6
METHODS = ("adaptive", "euler")
# solve_ivp methods measured on eq. (14) (stand-in F, V* -> 1e3, rtol 1e-8, error vs Radau 1e-12):
#   H=0.1 M=1:     LSODA 1.2 ms (err 7e-9)  RK45 2.9 ms  Radau 24 ms  BDF 16 ms
#   H=1e-3 M=1e3:  LSODA 2.1 ms (err 5e-9)  RK45 180 ms (stiff)  Radau 25 ms  BDF 24 ms
# LSODA switches between Adams (non-stiff) and BDF (stiff, small H) by itself.
DEFAULT_IVP_METHOD = "LSODA"
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-10
#: Tolerances the adaptive integrator accepts. Below 1e-12 (rtol) LSODA stops with "too much
#: accuracy requested"; above 1e-3 the end state is no longer resolved (a 100 x 100 regime map
#: at rtol 1e-2 misclassifies 20 points, at 1e-3 none).
RTOL_RANGE = (1e-12, 1e-3)
ATOL_RANGE = (1e-14, 1e-3)
#: Largest accepted M and H: V0 = 1e-6 lies below the onset for every M < 1e12 (see DEFAULT_V0),
#: and H = 1e12 is thirteen decades above the wild type's 0.1.
M_MAX = 1e12
H_MAX = 1e12
#: Smallest accepted M (its onset V* ~ 2e23 is still finite) and start volume V0 (42 decades below
#: V_MAX_LIMIT: the output grid stays finite).
M_MIN = 1e-12
V0_MIN = 1e-12
#: Largest accepted final volume (units of r_i^3): thirty decades, far beyond any biofilm (1e4 cells
#: at r_i = 5 um is V = 1.7e3), and small enough that ln V, V / r^3 and the output grid stay finite.
V_MAX_LIMIT = 1e30
#: Largest Euler step density: 3.6e6 steps from V0 = 1e-6 to V_MAX_LIMIT.
STEPS_PER_DECADE_MAX = 100_000
DEFAULT_STEPS_PER_DECADE = 1000
#: Output samples per decade of V (the adaptive solver's own steps are independent of this).
DEFAULT_SAMPLES_PER_DECADE = 40
#: Width (decades of V) of the window of the reported end-of-run exponent.
EXPONENT_WINDOW_DECADES = 0.5


def secant_slope(V, r_b, decades=EXPONENT_WINDOW_DECADES):
    """Secant slope of ln r_b against ln V over the last ``decades`` decades of a path (the local
    exponent); a path shorter than ``decades`` uses its whole span, a single volume gives 0."""
    lV = np.log(np.asarray(V, dtype=float))
    lr = np.log(np.asarray(r_b, dtype=float))
    lo = max(lV[-1] - decades * math.log(10.0), lV[0])
    if lV[-1] == lo:
        return 0.0
    return float((lr[-1] - np.interp(lo, lV, lr)) / (lV[-1] - lo))


# --------------------------------------------------------------------------- the equations
def adhesion_term(V, r):
    """Adhesion (toughness) term 1 / (V r) of eq. (14)."""
    return 1.0 / (V * r)


def elastic_drive(V, r, M, F):
    """Elastic drive M F(V / r^3) / V of eq. (14), given F evaluated at x = V / r^3."""
    return M * F / V


def growth_rate(V, r, H, M, F):
    """dr/dV from eq. (14) with the constraint dr/dV >= 0, for H > 0.

    Parameters
    ----------
    V, r : float or ndarray
        Volume and basal radius (units of r_i^3, r_i).
    H, M : float
        Dimensionless friction and modulus.
    F : float or ndarray
        F(V / r^3).
    """
    return np.maximum(elastic_drive(V, r, M, F) - adhesion_term(V, r), 0.0) / H


def griffith_residual(r, M, F):
    """Residual M F r - 1 of the quasi-static balance eq. (15); also the onset event function."""
    return M * F * r - 1.0


def friction_limited_rate(V, H_over_M, F):
    """dr/dV of the friction-elastic balance eq. (16): (H/M) dr/dV = F / V."""
    return F / (V * H_over_M)


def contact_angle(h_over_rb):
    """Contact angle of the spherical cap with apex height h and base radius r_b: 2 atan(h / r_b)."""
    return 2.0 * np.arctan(h_over_rb)


def onset_volume(M, ef=None):
    """Onset of delamination V*: the root of M F(V) = 1 at r = 1 (event of eq. (15)).

    Parameters
    ----------
    M : float
        Dimensionless modulus (> 0).
    ef : EnergyFunction, optional
        Defaults to the shipped FEM table.
    """
    M = validate.positive("M", M)
    ef = load_default() if ef is None else ef
    return ef.inverse_F(1.0 / M)


def quasi_static_radius(V, M, ef=None, r_min=1.0):
    """Radius of the H = 0 limit: root of eq. (15) M F(V / r^3) r = 1, at least ``r_min``.

    r F(V / r^3) decreases with r when F grows faster than x^(1/3) (true for the FEM table: the
    local exponent of F falls from 2 to about 1/2), so the root is unique; it is bracketed in
    ln r by doubling and found with brentq.

    Parameters
    ----------
    V : float
        Volume (units of r_i^3).
    M : float
        Dimensionless modulus.
    ef : EnergyFunction, optional
        Defaults to the shipped table.
    r_min : float
        Lower bound (1, or the previous radius to impose irreversibility).

    Raises
    ------
    ValueError
        V, M or r_min not finite and > 0.
    """
    V = validate.positive("V", V)
    M = validate.positive("M", M)
    r_min = validate.positive("r_min", r_min)
    ef = load_default() if ef is None else ef

    def g(lr):
        r = math.exp(lr)
        return math.log(M) + lr + math.log(ef.F_dF_scalar(V / r**3)[0])

    lo = math.log(r_min)
    if g(lo) <= 0.0:
        return r_min
    hi = lo + 1.0
    while g(hi) > 0.0:
        hi += 2.0 * (hi - lo)
    return math.exp(brentq(g, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps))


# --------------------------------------------------------------------------- the trajectory
@dataclass
class Trajectory:
    """A solution r_b(V) of eq. (14) sampled at volumes V (all in units of r_i).

    Attributes
    ----------
    V, r_b, x, h, theta : ndarray
        Volume, basal radius, x = V / r_b^3, apex height, contact angle (rad).
    exponent : ndarray
        Local exponent d ln r_b / d ln V from the ODE (exact, not a finite difference).
    friction_fraction : ndarray
        Share of the elastic drive taken by friction (see :mod:`continuum.model.regimes`).
    regime : ndarray of str
        Regime label per point.
    V_star : float
        Onset of delamination (nan if it lies beyond V_max).
    """

    H: float
    M: float
    method: str
    V: np.ndarray
    r_b: np.ndarray
    x: np.ndarray
    h: np.ndarray
    theta: np.ndarray
    exponent: np.ndarray
    friction_fraction: np.ndarray
    regime: np.ndarray
    V_star: float
    rhs_evaluations: int
    seconds: float
    options: dict = field(default_factory=dict)

    def slope(self, decades=EXPONENT_WINDOW_DECADES):
        """Secant slope of ln r_b against ln V over the last ``decades`` decades of the run
        (:func:`secant_slope`)."""
        return secant_slope(self.V, self.r_b, decades)

    def summary(self):
        """The end-of-run numbers printed by ``biofilm grow --json``."""
        return {
            "H": self.H, "M": self.M, "method": self.method,
            "regime": str(self.regime[-1]), "exponent": self.slope(),
            "r_b": float(self.r_b[-1]), "theta_deg": math.degrees(float(self.theta[-1])),
            "V_star": self.V_star, "V_max": float(self.V[-1]), "x": float(self.x[-1]),
            "friction_fraction": float(self.friction_fraction[-1]),
            "rhs_evaluations": self.rhs_evaluations, "seconds": self.seconds,
        }

    def columns(self):
        """Column name -> array, in CSV order."""
        return {"V": self.V, "r_b": self.r_b, "x": self.x, "h": self.h, "theta": self.theta,
                "theta_deg": np.degrees(self.theta), "exponent": self.exponent,
                "friction_fraction": self.friction_fraction, "regime": self.regime}

    def to_csv(self, path):
        """Write the trajectory as CSV (atomic: temporary file then os.replace)."""
        cols = self.columns()
        header = [f"# biofilm grow: H={self.H!r} M={self.M!r} method={self.method} "
                  f"V_star={self.V_star!r} units: r_i (lengths), r_i^3 (V), rad (theta)"]
        write_csv_atomic(path, header, list(cols), zip(*cols.values()))


# --------------------------------------------------------------------------- integrators
def check_inputs(H, M, V_max, V0=DEFAULT_V0, method="adaptive", *, names=None):
    """Validate the model inputs; returns floats (0 <= H <= H_MAX, M_MIN <= M <= M_MAX,
    V0_MIN <= V0 < V_max <= V_MAX_LIMIT).

    ``names`` maps ``"H"``, ``"M"``, ``"V_max"``, ``"V0"`` onto the names the messages use (the
    CLI passes its options, ``--V-max``, ...).
    """
    n = {"H": "H", "M": "M", "V_max": "V_max", "V0": "V0", **(names or {})}
    H = validate.at_most(n["H"], validate.non_negative(n["H"], H), H_MAX)
    M = validate.at_most(n["M"], validate.positive(n["M"], M), M_MAX)
    V0 = validate.positive(n["V0"], V0)
    for name, value, bottom in ((n["M"], M, M_MIN), (n["V0"], V0, V0_MIN)):
        if value < bottom:
            raise ValueError(f"{name} must be >= {bottom:g}, got {value!r}")
    V_max = validate.at_most(n["V_max"], validate.finite(n["V_max"], V_max), V_MAX_LIMIT)
    if V_max <= V0:
        raise ValueError(f"{n['V_max']} must be > {n['V0']} = {V0!r}, got {V_max!r}")
    validate.choice("method", method, METHODS)
    return H, M, V_max, V0


def check_tolerances(rtol, atol, *, names=("rtol", "atol")):
    """Validate the adaptive integrator's tolerances against RTOL_RANGE and ATOL_RANGE."""
    rtol = validate.in_range(names[0], rtol, *RTOL_RANGE)
    atol = validate.in_range(names[1], atol, *ATOL_RANGE)
    return rtol, atol


def integrate(H, M, V_max, method="adaptive", *, V0=DEFAULT_V0, ef=None, rtol=DEFAULT_RTOL,
              atol=DEFAULT_ATOL, steps_per_decade=DEFAULT_STEPS_PER_DECADE,
              samples_per_decade=DEFAULT_SAMPLES_PER_DECADE, ivp_method=DEFAULT_IVP_METHOD):
    """Integrate eq. (14) from (V0, r = 1) to V_max.

    Parameters
    ----------
    H : float
        Dimensionless friction, >= 0 (0: quasi-static limit (15), whatever ``method``).
    M : float
        Dimensionless modulus, > 0.
    V_max : float
        Final volume (units of r_i^3), > V0.
    method : {'adaptive', 'euler'}
        Integrator (see the module docstring).
    V0 : float
        Start volume; the interface is pinned there (r = 1).
    ef : EnergyFunction, optional
        Energy function; defaults to the shipped FEM table.
    rtol, atol : float
        Tolerances of the adaptive integrator (on r, per unit ln V).
    steps_per_decade : int
        Euler steps per decade of V.
    ivp_method : str
        solve_ivp method of the adaptive integrator: 'LSODA' (default, fastest measured),
        'Radau' (used for tight-tolerance references), 'BDF', 'RK45', ...
    samples_per_decade : int
        Output density of the adaptive and quasi-static solutions (Euler outputs its iterates,
        thinned to about this density).

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        H < 0, M <= 0, V_max <= V0, non-finite input, unknown method; H > H_MAX, M outside
        [M_MIN, M_MAX], V0 < V0_MIN, V_max > V_MAX_LIMIT; rtol or atol outside RTOL_RANGE, ATOL_RANGE; steps_per_decade
        outside [1, STEPS_PER_DECADE_MAX].

    Warns
    -----
    RangeWarning
        The trajectory reaches x = V / r_b^3 beyond the table's x_max (F and h there come from
        the fitted large-x asymptote).
    SolverError
        The adaptive integrator stopped before V_max (never returned as a result).
    """
    H, M, V_max, V0 = check_inputs(H, M, V_max, V0, method)
    rtol, atol = check_tolerances(rtol, atol)
    steps_per_decade = validate.integer("steps_per_decade", steps_per_decade, minimum=1,
                                        maximum=STEPS_PER_DECADE_MAX)
    ef = load_default() if ef is None else ef
    t0 = time.perf_counter()
    V_star = onset_volume(M, ef)
    grid = _output_grid(V0, V_max, V_star, samples_per_decade)
    if H == 0.0:
        V, r, nfev = _quasi_static(grid, M, ef)
        used = "quasi-static"
    elif method == "euler":
        V, r, nfev, V_star = _euler(H, M, V0, V_max, ef, steps_per_decade, samples_per_decade)
        used = "euler"
    else:
        V, r, nfev = _adaptive(H, M, grid, V_star, ef, rtol, atol, ivp_method)
        used = "adaptive"
    seconds = time.perf_counter() - t0
    if V_star > V_max:
        V_star = math.nan
    ef.warn_beyond_table(V / r**3, f"the trajectory at H={H!r}, M={M!r}")
    return _trajectory(H, M, used, V, r, V_star, nfev, seconds, ef,
                       {"V0": V0, "rtol": rtol, "atol": atol, "ivp_method": ivp_method,
                        "steps_per_decade": steps_per_decade})


def _output_grid(V0, V_max, V_star, samples_per_decade):
    """Log-spaced output volumes, with V*, and the start of the exponent window inserted."""
    n = max(2, int(math.ceil(samples_per_decade * math.log10(V_max / V0))) + 1)
    grid = np.geomspace(V0, V_max, n)
    extra = [V_max * 10.0 ** (-EXPONENT_WINDOW_DECADES)]
    if V0 < V_star < V_max:
        extra.append(V_star)
    extra = np.array([v for v in extra if V0 < v < V_max])
    # drop grid points that (nearly) coincide with an inserted volume, then insert it exactly
    lg = np.log(grid)
    near = np.zeros(grid.size, dtype=bool)
    for v in extra:
        near |= np.abs(lg - math.log(v)) < 1e-9
    near[0] = near[-1] = False
    grid = np.sort(np.concatenate([grid[~near], extra]))
    return grid


def _quasi_static(grid, M, ef):
    """H = 0: r(V) from eq. (15) with r >= 1 and r non-decreasing (irreversibility)."""
    r = np.empty_like(grid)
    r_prev = 1.0
    for i, V in enumerate(grid):
        r_prev = quasi_static_radius(V, M, ef, r_min=r_prev)
        r[i] = r_prev
    return grid, r, 0


def _adaptive(H, M, grid, V_star, ef, rtol, atol, ivp_method):
    """solve_ivp in s = ln V from the onset V* (where r = 1 exactly) to the end of the grid."""
    F_dF = ef.F_dF_scalar
    count = [0]

    def rhs(s, y):
        # dr/ds = V dr/dV of eq. (14); the clip at 0 is the constraint (it never binds after
        # onset for an F growing faster than x^(1/3), see the module docstring).
        count[0] += 1
        r = y[0]
        F = F_dF(math.exp(s) / (r * r * r))[0]
        return [max(M * F - 1.0 / r, 0.0) / H]

    def jac(s, y):
        r = y[0]
        x = math.exp(s) / (r * r * r)
        F, dF = F_dF(x)
        if M * F - 1.0 / r <= 0.0:
            return [[0.0]]
        return [[(-3.0 * M * dF * x / r + 1.0 / (r * r)) / H]]

    s_grid = np.log(grid)
    r_out = np.ones_like(grid)
    # Pinned branch: r = 1 exactly up to the onset event M F(V*) = 1 (root of eq. (15)).
    s_on = max(math.log(V_star), s_grid[0])
    moving = s_grid > s_on
    if not moving.any():
        return grid, r_out, 0
    # The rate vanishes at onset, which fools scipy's initial-step guess: start small.
    first = min(1e-3, 0.5 * (s_grid[-1] - s_on))
    sol = solve_ivp(rhs, (s_on, s_grid[-1]), [1.0], method=ivp_method, jac=jac,
                    t_eval=s_grid[moving], rtol=rtol, atol=atol, first_step=first)
    if sol.status != 0 or sol.y.shape[1] != int(moving.sum()):
        # sol.t is empty when the solver fails before its first output point
        reached = math.exp(sol.t[-1]) if len(sol.t) else math.exp(s_on)
        raise SolverError(f"eq. (14) at H={H!r}, M={M!r}: solve_ivp ({ivp_method}) stopped at "
                          f"V = {reached:.6g} short of V_max: {sol.message}")
    r_out[moving] = sol.y[0]
    return grid, r_out, count[0]


def _euler(H, M, V0, V_max, ef, steps_per_decade, samples_per_decade):
    """Forward Euler in V on a geometric grid; V* from the sign change of the drive on r = 1."""
    n = max(1, int(math.ceil(steps_per_decade * math.log10(V_max / V0))))
    V = np.geomspace(V0, V_max, n + 1)
    stride = max(1, steps_per_decade // max(1, samples_per_decade))
    keep = np.zeros(n + 1, dtype=bool)
    keep[::stride] = True
    keep[-1] = True
    keep[np.searchsorted(V, V_max * 10.0 ** (-EXPONENT_WINDOW_DECADES))] = True
    F_dF = ef.F_dF_scalar
    r = 1.0
    r_all = np.empty(n + 1)
    V_star = math.nan
    g_prev = None
    for k in range(n + 1):
        r_all[k] = r
        if k == n:
            break
        Vk = V[k]
        F = F_dF(Vk / (r * r * r))[0]
        drive = M * F - 1.0 / r
        if math.isnan(V_star) and r == 1.0:
            if drive > 0.0:
                # onset within the last step: linear interpolation of the drive on r = 1
                V_star = Vk if g_prev is None else V[k - 1] + (V[k] - V[k - 1]) * (
                    -g_prev / (drive - g_prev))
            g_prev = drive
        if drive > 0.0:
            r = r + (V[k + 1] - Vk) * drive / (H * Vk)
    if math.isnan(V_star):
        V_star = math.inf
    return V[keep], r_all[keep], n, V_star


def _trajectory(H, M, method, V, r, V_star, nfev, seconds, ef, options):
    x = V / r**3
    F = ef.F(x)
    dF = ef.dF(x)
    h = ef.h(x) * r
    phi = regimes.friction_fraction(M, F, r)
    label = regimes.classify(M, F, r)
    moving = label != regimes.CAVITATION
    if H > 0.0:
        exponent = np.maximum(M * F - 1.0 / r, 0.0) / (H * r)
    else:
        # implicit differentiation of ln M + ln r + ln F(V/r^3) = 0: b / (3 b - 1), b = x F'/F
        b = x * dF / F
        exponent = np.where(moving, b / (3.0 * b - 1.0), 0.0)
    exponent = np.where(moving, exponent, 0.0)
    return Trajectory(H=H, M=M, method=method, V=V, r_b=r, x=x, h=h, theta=contact_angle(h / r),
                      exponent=exponent, friction_fraction=phi, regime=label, V_star=V_star,
                      rhs_evaluations=int(nfev), seconds=seconds, options=options)
