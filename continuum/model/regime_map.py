"""The regime map: eq. (14) integrated to V_f over a log-spaced (M, H) grid, each end state classified.

:func:`regime_map` integrates every grid point with a Numba-compiled adaptive Rosenbrock integrator
(Kaps-Rentrop 4(3), below) that evaluates F through :func:`continuum.model.energy_function.F_dF_kernel`,
the same compiled evaluator the adaptive integrator of :mod:`continuum.model.growth` calls, so the two
integrators solve the same equation to their tolerances (tests/continuum/model/test_regime_map.py).
The grid is split over MPI ranks when a communicator with several ranks is given; rank 0 gathers
it and :class:`RegimeMap` writes one CSV and one figure. The regimes themselves (:func:`classify`,
the friction fraction) are defined in :mod:`continuum.model.regimes`.
"""

import math
import sys
import time
from dataclasses import dataclass

import numba
import numpy as np

from biofilm import validate
from biofilm.errors import SolverError
from continuum.model.energy_function import F_dF_kernel, load_default
from continuum.model.growth import (ATOL_RANGE, DEFAULT_V0, H_MAX, M_MAX, M_MIN, RTOL_RANGE,
                                    V_MAX_LIMIT, contact_angle)
from continuum.model.regimes import (CAVITATION, REGIMES, classify, friction_fraction,
                                     regime_code)

__all__ = ["RegimeMap", "grid_axis", "final_states", "regime_map", "DEFAULT_M_RANGE",
           "DEFAULT_H_RANGE", "DEFAULT_V_F", "DEFAULT_N", "MAP_RTOL", "MAP_ATOL", "MAP_MAX_STEPS", "MAX_N",
           "check_map_inputs"]

DEFAULT_M_RANGE = (1e-2, 1e3)
DEFAULT_H_RANGE = (1e-3, 1e3)
DEFAULT_V_F = 1e3
DEFAULT_N = 100
MAP_RTOL = 1e-6
MAP_ATOL = 1e-8
#: Step attempts (accepted or rejected) per grid point before the integrator gives up (SolverError).
MAP_MAX_STEPS = 1_000_000
#: Largest number of values per axis (1000 x 1000 points take about 90 s at the default rtol).
MAX_N = 1000


# Why a compiled integrator of our own: scipy's solve_ivp costs 1-5 ms per trajectory in Python
# (LSODA, measured), i.e. 10-50 s for a 100 x 100 map; this kernel integrates the whole grid in
# well under a second and agrees with solve_ivp (tests/continuum/model/test_regime_map.py).
#
# Scheme: the 4(3) Rosenbrock method of Kaps & Rentrop with Shampine's A-stable coefficients
# (Numerical Recipes' "stiff"), on dr/ds = (M F(e^s / r^3) - 1/r) / H with s = ln V, from the
# onset s* = ln V* (r = 1 exactly) to ln V_f. Implicitness matters because the relaxation rate
# 5 / (H r^2) makes the problem stiff at small H; the 1x1 Jacobian and d/ds are exact (from F').
# Measured on the 100 x 100 default grid (analytic stand-in F; error = max over 30 random
# points against solve_ivp Radau at rtol 1e-12):
#   ode23s (Shampine-Reichelt 2(3)): rtol 1e-5 0.21 s  err 8.5e-5 | 1e-7 1.13 s  err 3.9e-6
#   Kaps-Rentrop 4(3):               rtol 1e-5 0.26 s  err 3.0e-6 | 1e-6 0.44 s  err 2.1e-7
# so Kaps-Rentrop at rtol 1e-6 is the default (4x cheaper than ode23s at equal error).
_GAM = 0.5
_A21, _A31, _A32 = 2.0, 48.0 / 25.0, 6.0 / 25.0
_C21, _C31, _C32 = -8.0, 372.0 / 25.0, 12.0 / 5.0
_C41, _C42, _C43 = -112.0 / 125.0, -54.0 / 125.0, -2.0 / 5.0
_B1, _B2, _B3, _B4 = 19.0 / 9.0, 0.5, 25.0 / 108.0, 125.0 / 108.0
_E1, _E2, _E4 = 17.0 / 54.0, 7.0 / 36.0, 125.0 / 108.0
_C1X, _C2X, _C3X, _C4X = 0.5, -1.5, 121.0 / 50.0, 29.0 / 250.0
_A2X, _A3X = 1.0, 0.6


@numba.njit(cache=True)
def _rate(s, r, H, M, breaks, coef, c_small, tail):
    """dr/ds (eq. (14) times V, clipped at 0), and its derivatives d/dr and d/ds."""
    x = math.exp(s) / (r * r * r)
    F, dF = F_dF_kernel(x, breaks, coef, c_small, tail)
    drive = M * F - 1.0 / r
    if drive <= 0.0:
        return 0.0, 0.0, 0.0
    return drive / H, (-3.0 * M * dF * x / r + 1.0 / (r * r)) / H, M * dF * x / H


@numba.njit(cache=True)
def _integrate_grid(M, H, V_start, s_f, breaks, coef, c_small, tail, rtol, atol, max_steps,
                    r_out, steps_out, x_peak_out):
    """Integrate eq. (14) from (log V_start[k], 1) to s_f for each (M[k], H[k]) (Kaps-Rentrop 4(3)).

    The logarithm is taken here, per point, with the scalar libm: numpy's vectorised log differs
    in the last bit between SIMD lanes and the remainder loop, so a start computed on a chunk
    of another size (another MPI split) moved r_b by 1 ulp. ``x_peak_out[k]`` receives the largest
    x = V / r^3 met at the accepted steps (the pinned branch's x = V_start included).
    """
    for k in range(M.size):
        r = 1.0
        s = math.log(V_start[k])
        n = 0
        Hk, Mk = H[k], M[k]
        x_peak = math.exp(min(s, s_f))
        if s < s_f:
            h = min(1e-3, 0.5 * (s_f - s))
            f0, J, T = _rate(s, r, Hk, Mk, breaks, coef, c_small, tail)
            while s < s_f and n < max_steps:
                if s + h > s_f:
                    h = s_f - s
                a = 1.0 / (_GAM * h) - J
                g1 = (f0 + h * _C1X * T) / a
                f1 = _rate(s + _A2X * h, r + _A21 * g1, Hk, Mk, breaks, coef, c_small, tail)[0]
                g2 = (f1 + h * _C2X * T + _C21 * g1 / h) / a
                f2 = _rate(s + _A3X * h, r + _A31 * g1 + _A32 * g2, Hk, Mk, breaks, coef,
                           c_small, tail)[0]
                g3 = (f2 + h * _C3X * T + (_C31 * g1 + _C32 * g2) / h) / a
                g4 = (f2 + h * _C4X * T + (_C41 * g1 + _C42 * g2 + _C43 * g3) / h) / a
                r_new = r + _B1 * g1 + _B2 * g2 + _B3 * g3 + _B4 * g4
                ratio = abs(_E1 * g1 + _E2 * g2 + _E4 * g4) / (
                    atol + rtol * max(abs(r), abs(r_new)))
                n += 1
                if ratio <= 1.0:
                    s += h
                    r = r_new
                    x_peak = max(x_peak, math.exp(s) / (r * r * r))
                    f0, J, T = _rate(s, r, Hk, Mk, breaks, coef, c_small, tail)
                    h *= min(4.0, 0.9 * max(ratio, 1e-12) ** -0.25)
                else:
                    h *= max(0.2, 0.9 * ratio ** (-1.0 / 3.0))
        r_out[k] = r
        x_peak_out[k] = x_peak
        # a point stopped by the step cap is marked -1 (the caller raises): never a result
        steps_out[k] = n if s >= s_f else -1


@dataclass
class RegimeMap:
    """Regime, contact angle, radius and onset at V_f over a (M, H) grid (units of r_i).

    Arrays are shaped (len(H), len(M)): rows are H, columns M.
    """

    M: np.ndarray
    H: np.ndarray
    V_f: float
    regime: np.ndarray
    theta: np.ndarray
    r_b: np.ndarray
    V_star: np.ndarray
    x: np.ndarray
    friction_fraction: np.ndarray
    exponent: np.ndarray
    seconds: float
    steps: int

    def counts(self):
        """Number of grid points per regime."""
        return {name: int(np.sum(self.regime == name)) for name in REGIMES}

    def to_csv(self, path, comments=()):
        """One row per grid point (atomic write)."""
        from biofilm.files import write_csv_atomic

        MM, HH = np.meshgrid(self.M, self.H)
        names = ["M", "H", "H_over_M", "regime", "theta_deg", "r_b", "V_star", "x",
                 "friction_fraction", "exponent"]
        cols = [MM, HH, HH / MM, self.regime, np.degrees(self.theta), self.r_b, self.V_star,
                self.x, self.friction_fraction, self.exponent]
        rows = zip(*(c.ravel() for c in cols))
        head = [f"# biofilm regime-map: V_f={self.V_f!r}, {self.M.size} x {self.H.size} grid, "
                "units of r_i; V_star = nan when onset lies beyond V_f"] + list(comments)
        write_csv_atomic(path, head, names, rows)

    def plot(self, path, *, points=None, annotations=None, title=None, markers=None):
        """Regime colours, theta contours, the H = M diagonal; log axes (atomic write).

        Parameters
        ----------
        path : str
            Image file (format from the suffix).
        points : list of (label, M array, H array), optional
            Curves or points to overlay (e.g. the seed's parameter ranges).
        annotations : list of (text, M, H), optional
            Small labels next to points (e.g. agarose concentrations).
        markers : list of (label, M array, H array, regime labels), optional
            Points of another model drawn as squares in the colour of their own regime, so a square
            that stands out from the map beneath it is a disagreement; a label that is no regime
            (a run that failed) is drawn as a cross.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.colors import BoundaryNorm, ListedColormap
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        colours = ["#9ecae1", "#fdae6b", "#a1d99b"]
        cmap = ListedColormap(colours)
        norm = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3)
        fig, ax = plt.subplots(figsize=(6.4, 5.2), constrained_layout=True)
        code = regime_code(self.regime)
        if self.M.size == 1 or self.H.size == 1:
            # a single row, column or point: pcolormesh cannot size its cells and a contour needs a
            # 2 x 2 grid, so one marker per grid point
            MM, HH = np.meshgrid(self.M, self.H)
            ax.scatter(MM.ravel(), HH.ravel(), c=np.ravel(code), cmap=cmap, norm=norm, s=60,
                       edgecolors="k", linewidths=0.5, zorder=3)
        else:
            ax.pcolormesh(self.M, self.H, code, cmap=cmap, norm=norm, shading="nearest")
            cs = ax.contour(self.M, self.H, np.degrees(self.theta),
                            levels=[5, 10, 20, 45, 90, 120, 150], colors="k", linewidths=0.7)
            ax.clabel(cs, fmt="%g°", fontsize=7)
        lo, hi = max(self.M[0], self.H[0]), min(self.M[-1], self.H[-1])
        ax.plot([lo, hi], [lo, hi], "k--", lw=1.2)
        handles = [Patch(color=c, label=n) for c, n in zip(colours, REGIMES)]
        handles.append(Line2D([], [], color="k", lw=0.7, label="contact angle θ (deg)"))
        handles.append(Line2D([], [], color="k", ls="--", lw=1.2, label="H / M = 1"))
        for label, Mp, Hp in points or ():
            (line,) = ax.plot(Mp, Hp, "o-", ms=3, lw=1.2, label=label)
            handles.append(line)
        for label, Mm, Hm, labels in markers or ():
            Mm, Hm, codes = np.asarray(Mm), np.asarray(Hm), regime_code(np.asarray(labels))
            ok = codes >= 0
            ax.scatter(Mm[ok], Hm[ok], c=codes[ok], cmap=cmap, norm=norm, marker="s",
                       s=90, edgecolors="k", linewidths=1.2, zorder=4, clip_on=False)
            handles.append(Line2D([], [], marker="s", ls="", mfc="w", mec="k", label=label))
            if not ok.all():  # a label that is no regime: a point that has none (a failed run)
                ax.scatter(Mm[~ok], Hm[~ok], marker="x", c="k", s=90, zorder=5, clip_on=False)
                handles.append(Line2D([], [], marker="x", ls="", color="k",
                                      label=f"{label}: no result"))
        for text, Ma, Ha in annotations or ():
            ax.annotate(text, (Ma, Ha), xytext=(0, 6), textcoords="offset points", fontsize=7,
                        ha="center")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("M = 3 μ r_i / (2 π Γ)  (dimensionless modulus)")
        ax.set_ylabel("H = η g r_i² / (4 Γ)  (dimensionless friction)")
        ax.set_title(title or f"regime of eq. (14) at V_f = {self.V_f:g} r_i³")
        ax.legend(handles=handles, loc="lower left", fontsize=7, framealpha=0.9)
        from biofilm.files import save_figure

        save_figure(fig, path)
        plt.close(fig)


_AXIS_MAX = {"M": M_MAX, "H": H_MAX}
#: Smallest H on a regime map (its log axis has no H = 0; eq. (14) with H = 1e-12 is already the
#: quasi-static limit to the map's resolution).
MAP_H_MIN = 1e-12


def grid_axis(name, lo, hi, n, *, names=None):
    """Log-spaced axis with validation (0 < lo < hi <= M_MAX or H_MAX, M >= M_MIN, H >= MAP_H_MIN,
    1 <= n <= MAX_N; n == 1 allows lo == hi).

    ``names`` = (name of lo, name of hi, name of n) for the messages (the CLI's options).
    """
    lo_name, hi_name, n_name = names or (f"{name} minimum", f"{name} maximum",
                                         f"number of {name} values")
    top = _AXIS_MAX.get(name, math.inf)
    # H has the same floor as M on the map: the compiled integrator divides by H, and H = 1e-308
    # (or a subnormal) made it a ZeroDivisionError
    bottom = {"M": M_MIN, "H": MAP_H_MIN}.get(name, 0.0)
    lo = validate.at_most(lo_name, validate.positive(lo_name, lo), top)
    hi = validate.at_most(hi_name, validate.positive(hi_name, hi), top)
    for label, value in ((lo_name, lo), (hi_name, hi)):
        if value < bottom:
            raise ValueError(f"{label} must be >= {bottom:g}, got {value!r}")
    n = validate.integer(n_name, n, minimum=1, maximum=MAX_N)
    if n == 1:
        return np.array([lo])
    if hi <= lo:
        raise ValueError(f"{hi_name} must be > {lo_name} when {n_name} > 1, got {lo!r} .. {hi!r}")
    return np.geomspace(lo, hi, n)


def final_states(M, H, V_f, ef=None, *, V0=None, rtol=MAP_RTOL, atol=MAP_ATOL, V_star=None,
                 max_steps=MAP_MAX_STEPS, x_peak=None):
    """r_b at V_f for paired arrays M[k], H[k] > 0 (compiled Rosenbrock), with V*.

    ``V_star`` (the onset for each M[k]) may be passed when known; it is a function of M only.
    ``x_peak``, an array of M's size, receives the largest x = V / r^3 along each trajectory.

    Returns
    -------
    r_b, V_star, steps : ndarray
        Radius at V_f, onset volume (nan if beyond V_f) and integrator steps per point.
    """
    ef = load_default() if ef is None else ef
    V0 = DEFAULT_V0 if V0 is None else V0
    validate.in_range("rtol", rtol, *RTOL_RANGE)
    validate.in_range("atol", atol, *ATOL_RANGE)
    M = np.ascontiguousarray(M, dtype=float).ravel()
    H = np.ascontiguousarray(H, dtype=float).ravel()
    if not (np.all(np.isfinite(M)) and np.all(M > 0)):
        raise ValueError("M must be finite and > 0")
    if not (np.all(np.isfinite(H)) and np.all(H > 0)):
        raise ValueError("H must be finite and > 0 on a regime map (log axis)")
    for name, values, bottom in (("M", M, M_MIN), ("H", H, MAP_H_MIN)):
        if values.size and values.min() < bottom:
            raise ValueError(f"{name} must be >= {bottom:g} on a regime map, got {values.min()!r}")
    if V_star is None:
        V_star = _onsets(M, ef)
    V_star = np.ascontiguousarray(V_star, dtype=float).ravel()
    V_start = np.maximum(V_star, V0)
    breaks, coef, c_small, tail = ef.kernel_data()
    r = np.empty_like(M)
    steps = np.zeros(M.shape, dtype=np.int64)
    peak = np.empty_like(M)
    _integrate_grid(M, H, V_start, math.log(V_f), breaks, coef, c_small, tail, rtol, atol,
                    int(max_steps), r, steps, peak)
    if x_peak is not None:
        x_peak[...] = peak
    capped = np.flatnonzero(steps < 0)
    if capped.size:
        k = int(capped[0])
        raise SolverError(f"regime-map integrator stopped after {int(max_steps)} steps short of "
                          f"V_f = {V_f!r} at M = {M[k]!r}, H = {H[k]!r} "
                          f"({capped.size} point(s)); loosen rtol or raise max_steps")
    return r, np.where(V_star <= V_f, V_star, np.nan), steps


def check_map_inputs(V_f, rtol=MAP_RTOL, atol=MAP_ATOL, *, names=("V_f", "rtol", "atol")):
    """Validate V_f (DEFAULT_V0 < V_f <= V_MAX_LIMIT) and the tolerances (growth.RTOL_RANGE,
    growth.ATOL_RANGE); return V_f as a float. ``names`` name them in the messages."""
    V_f = validate.at_most(names[0], validate.positive(names[0], V_f), V_MAX_LIMIT)
    if V_f <= DEFAULT_V0:
        raise ValueError(f"{names[0]} must be > V0 = {DEFAULT_V0!r}, got {V_f!r}")
    validate.in_range(names[1], rtol, *RTOL_RANGE)
    validate.in_range(names[2], atol, *ATOL_RANGE)
    return V_f


def _onsets(M, ef):
    """V*(M) = F^-1(1 / M), computed once per distinct M (root finding costs ~50 us each)."""
    uniq, inv = np.unique(M, return_inverse=True)
    return np.asarray(ef.inverse_F(1.0 / uniq), dtype=float).reshape(uniq.shape)[inv]


def regime_map(M_values, H_values, V_f=DEFAULT_V_F, ef=None, *, comm=None, progress=False,
               rtol=MAP_RTOL, atol=MAP_ATOL):
    """Integrate eq. (14) to V_f over the grid M_values x H_values and classify the end state.

    Parameters
    ----------
    M_values, H_values : array_like
        Positive grid axes (typically log-spaced, see :func:`grid_axis`).
    V_f : float
        Final volume in units of r_i^3.
    ef : EnergyFunction, optional
        Defaults to the shipped FEM table.
    comm : mpi4py communicator, optional
        With several ranks the grid points are dealt round-robin over the ranks and gathered on
        rank 0; other ranks return None.
    progress : bool
        Show a tqdm bar on stderr (rank 0).

    Returns
    -------
    RegimeMap or None

    Raises
    ------
    ValueError
        V_f outside (V0, V_MAX_LIMIT], M above M_MAX, H above H_MAX, rtol or atol outside
        RTOL_RANGE, ATOL_RANGE of :mod:`continuum.model.growth`.
    SolverError
        A point reached the step cap MAP_MAX_STEPS short of V_f.

    Warns
    -----
    RangeWarning
        Some trajectory reached x = V / r^3 beyond the table's x_max.
    """
    V_f = check_map_inputs(V_f, rtol, atol)
    ef = load_default() if ef is None else ef
    M_values = np.asarray(M_values, dtype=float)
    H_values = np.asarray(H_values, dtype=float)
    if M_values.size and not np.all(M_values <= M_MAX):
        raise ValueError(f"M values must be <= {M_MAX:g}, got {M_values.max()!r}")
    if H_values.size and not np.all(H_values <= H_MAX):
        raise ValueError(f"H values must be <= {H_MAX:g}, got {H_values.max()!r}")
    MM, HH = np.meshgrid(M_values, H_values)
    M_flat, H_flat = MM.ravel(), HH.ravel()
    V_star = np.broadcast_to(_onsets(M_values, ef), MM.shape).ravel()
    rank, size = (0, 1) if comm is None else (comm.rank, comm.size)
    mine = np.arange(rank, M_flat.size, size)
    t0 = time.perf_counter()
    r_mine = np.empty(mine.size)
    steps_mine = np.zeros(mine.size, dtype=np.int64)
    peak_mine = np.empty(mine.size)
    chunks = np.array_split(np.arange(mine.size), max(1, min(50, mine.size)))
    bar = None
    if progress and rank == 0:
        from tqdm import tqdm

        bar = tqdm(total=mine.size, desc="regime map", unit="pt", file=sys.stderr,
                   leave=False)
    for c in chunks:
        idx = mine[c]
        peak = np.empty(idx.size)
        r_mine[c], _, steps_mine[c] = final_states(M_flat[idx], H_flat[idx], V_f, ef,
                                                   rtol=rtol, atol=atol, V_star=V_star[idx],
                                                   x_peak=peak)
        peak_mine[c] = peak
        if bar is not None:
            bar.update(c.size)
    if bar is not None:
        bar.close()
    r = np.empty(M_flat.size)
    steps = np.zeros(M_flat.size, dtype=np.int64)
    x_peak = np.empty(M_flat.size)
    if size > 1:
        gathered = comm.gather((mine, r_mine, steps_mine, peak_mine), root=0)
        if rank != 0:
            return None
        for idx, rr, st, pk in gathered:
            r[idx] = rr
            steps[idx] = st
            x_peak[idx] = pk
    else:
        r[:] = r_mine
        steps[:] = steps_mine
        x_peak[:] = peak_mine
    V_star = np.where(V_star <= V_f, V_star, np.nan)
    x = V_f / r**3
    far = np.count_nonzero(x_peak > ef.x_max)
    ef.warn_beyond_table(x_peak, f"the regime map ({far} of {x.size} points)")
    F = ef.F(x)
    phi = friction_fraction(M_flat, F, r)
    label = classify(M_flat, F, r)
    exponent = np.where(label == CAVITATION, 0.0, np.maximum(M_flat * F - 1.0 / r, 0.0) /
                        (H_flat * r))
    theta = contact_angle(ef.h(x))
    shape = MM.shape
    return RegimeMap(M=M_values, H=H_values, V_f=V_f, regime=label.reshape(shape),
                     theta=theta.reshape(shape), r_b=r.reshape(shape),
                     V_star=V_star.reshape(shape), x=x.reshape(shape),
                     friction_fraction=phi.reshape(shape), exponent=exponent.reshape(shape),
                     seconds=time.perf_counter() - t0, steps=int(steps.sum()))
