"""Inverse problem: infer r_i, Gamma and eta (with uncertainty) from measured biofilm shapes.

Each measured biofilm (one row of the data) has a gel shear modulus mu (or an agarose
concentration, converted with the agarose law), a volume V, a measured contact angle theta and,
optionally, a basal radius r_b and a group (strain) label. The growth model of
:mod:`continuum.model.growth` predicts theta and r_b from

    M = 3 mu r_i / (2 pi Gamma),   H = eta_group g r_i^2 / (4 Gamma),   V / r_i^3,

with the unknowns r_i, Gamma (shared) and one friction eta per group (eta = 0, the quasi-static
limit H = 0, for a group declared friction-less; or fixed to a given value).

Noise model (documented in docs/fit.md): measured angles are the model's plus independent
Gaussian errors of standard deviation ``sigma_deg``; measured radii are the model's times
exp(e), e Gaussian with standard deviation ``sigma_radius_rel``. The residual vector is

    ((theta_model - theta) / sigma_theta,  (ln r_b,model - ln r_b) / sigma_r)

and the fit minimises its sum of squares over the log-parameters p = (ln r_i, ln Gamma,
ln eta_1, ...) inside bounds, with scipy ``least_squares`` ('trf') from several starts (the best
points of a seeded Latin-hypercube screen of the box, plus the seed's parameter values). Unless
``absolute_sigma`` the sigmas are relative weights and their common scale is estimated from the
residuals, s^2 = chi^2 / (n - p), as in ``curve_fit``.

Uncertainty: Wald intervals p_j +- q sd_j from the covariance s^2 (J^T J)^-1 of the weighted
residual Jacobian in log-parameters (q the Student t quantile with n - p degrees of freedom, or
the normal one with ``absolute_sigma``), exponentiated (so intervals are asymmetric in the
parameters themselves); or, with ``bootstrap = N``, percentile intervals of N seeded
residual-bootstrap refits.

Identifiability: from the singular value decomposition J = U S W^T. The direction w_k of
log-parameter space has standard deviation s / S_k; it is *constrained* when its 95 % interval
spans less than a factor of 10 (1.96 s / S_k < ln(10) / 2). A parameter is identifiable when its
own marginal interval passes the same test and it is not on a bound; otherwise its estimate is
reported as ``None`` with the reason, and the constrained combinations prod_j theta_j^(w_kj)
are reported with their values and intervals instead. Physics behind the usual cases (exact:
eq. (14) in physical units, ``eta g / (4 Gamma) dr_b/dV = (3 mu F(V / r_b^3) / (2 pi Gamma) -
1 / r_b) / V``, contains no r_i): r_i enters only through the pinned start r_b = r_i, so only
cavitating (pinned) or just-delaminated biofilms constrain it; in the friction-limited regime
Gamma drops out as well and only eta (with g) is constrained; on the quasi-static branch
(H = 0) only Gamma is.
"""

import math
import os
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from biofilm import validate
from biofilm.validate import RangeWarning
from continuum.model import parameters, regimes
from continuum.model.energy_function import load_default
from biofilm.files import (jsonable, make_folder, save_figure, transaction, write_csv_atomic,
                           write_json_atomic)
from continuum.model.growth import DEFAULT_V0, quasi_static_radius

__all__ = ["Dataset", "agarose_to_modulus", "make_dataset", "read_csv", "predict_rows", "Problem",
           "FitResult", "fit", "summary", "fitted_rows", "curve_band", "plot", "write_json_atomic",
           "write_outputs", "jsonable", "synthetic"]

UM = 1e-6
UM3 = 1e-18
#: Integrator tolerance of the forward model (Rosenbrock kernel of :mod:`continuum.model.regimes`):
#: tight enough that finite-difference Jacobians with step :data:`DIFF_STEP` are smooth.
FORWARD_RTOL = 1e-8
FORWARD_ATOL = 1e-10
#: Relative finite-difference step in log-parameters (forward-model error 1e-8 -> 1e-4 relative).
DIFF_STEP = 1e-4
#: Default bounds (SI) of the unknowns; the fit works in their logarithms.
BOUNDS = {"r_i": (1e-7, 1e-4), "Gamma": (1e-5, 10.0), "eta": (1e8, 1e16)}
#: Default noise scales: angle sd (degrees) and relative sd of the basal radius.
SIGMA_DEG = 2.0
SIGMA_RADIUS_REL = 0.05
#: A log-parameter direction is constrained when its 95 % interval is narrower than a factor 10.
MAX_LOG_HALF_WIDTH = 0.5 * math.log(10.0)
LEVEL = 0.95
DEFAULT_STARTS = 4
SCREEN_POINTS = 32
DEFAULT_GROUP = "all"
FRICTIONLESS = ("0", "frictionless", "friction-less", "none")

# Accepted CSV columns (case-insensitive) -> (quantity, factor to SI).
COLUMNS = {
    "agarose_percent": ("agarose", 1.0),
    "mu_pa": ("mu", 1.0), "mu_kpa": ("mu", 1e3),
    "volume_um3": ("volume", UM3), "volume_m3": ("volume", 1.0),
    "cells": ("cells", 1.0),
    "cell_volume_um3": ("cell_volume", UM3),
    "cell_density_per_um3": ("cell_density", 1.0 / UM3),
    "theta_deg": ("theta", math.pi / 180.0), "contact_angle_deg": ("theta", math.pi / 180.0),
    "theta_rad": ("theta", 1.0),
    "r_b_um": ("r_b", UM), "r_b_m": ("r_b", 1.0),
    "basal_radius_um": ("r_b", UM), "basal_radius_m": ("r_b", 1.0),
    "group": ("group", None), "strain": ("group", None),
}
_UNITLESS = {"agarose": "agarose_percent", "mu": "mu_Pa or mu_kPa", "volume": "volume_um3 or volume_m3",
             "theta": "theta_deg or theta_rad", "contact_angle": "contact_angle_deg",
             "r_b": "r_b_um or r_b_m", "basal_radius": "basal_radius_um or basal_radius_m"}


# --------------------------------------------------------------------------- data
@dataclass
class Dataset:
    """Measured biofilms, one entry per row (SI units).

    Attributes
    ----------
    mu : ndarray
        Gel shear modulus (Pa).
    agarose_percent : ndarray
        Agarose concentration (percent; nan for rows given by mu).
    volume : ndarray
        Biofilm volume (m^3).
    theta : ndarray
        Measured contact angle (rad).
    r_b : ndarray
        Measured basal radius (m; nan where not measured).
    group : ndarray of str
        Group (strain) label.
    row : ndarray of int
        Line number in the input file (1-based, header = 1), for messages.
    """

    mu: np.ndarray
    agarose_percent: np.ndarray
    volume: np.ndarray
    theta: np.ndarray
    r_b: np.ndarray
    group: np.ndarray
    row: np.ndarray
    source: str = "arrays"

    @property
    def n(self):
        return int(self.mu.size)

    @property
    def groups(self):
        """Group labels in order of first appearance."""
        return list(dict.fromkeys(self.group.tolist()))


def agarose_to_modulus(percent, slope=parameters.AGAROSE_SLOPE,
                       intercept=parameters.AGAROSE_INTERCEPT):
    """mu (Pa) from agarose percent with log10 mu = slope log10(percent / 100) + intercept."""
    return 10.0 ** (slope * np.log10(np.asarray(percent, dtype=float) / 100.0) + intercept)


def make_dataset(theta_deg, volume, *, agarose_percent=None, mu=None, r_b=None, group=None,
                 agarose_law=(parameters.AGAROSE_SLOPE, parameters.AGAROSE_INTERCEPT)):
    """A :class:`Dataset` from arrays (angles in degrees, volume m^3, r_b m, mu Pa).

    Exactly one of ``agarose_percent`` and ``mu`` is given (arrays of the same length).
    """
    theta = np.asarray(theta_deg, dtype=float).ravel() * math.pi / 180.0
    n = theta.size
    volume = np.broadcast_to(np.asarray(volume, dtype=float), (n,)).copy()
    if (agarose_percent is None) == (mu is None):
        raise ValueError("give exactly one of agarose_percent and mu")
    if agarose_percent is not None:
        pct = np.broadcast_to(np.asarray(agarose_percent, dtype=float), (n,)).copy()
        mu = agarose_to_modulus(pct, *agarose_law)
    else:
        pct = np.full(n, np.nan)
        mu = np.broadcast_to(np.asarray(mu, dtype=float), (n,)).copy()
    r_b = np.full(n, np.nan) if r_b is None else np.broadcast_to(
        np.asarray(r_b, dtype=float), (n,)).copy()
    group = np.full(n, DEFAULT_GROUP, dtype=object) if group is None else np.broadcast_to(
        np.asarray(group, dtype=object), (n,)).copy()
    data = Dataset(mu=mu, agarose_percent=pct, volume=volume, theta=theta, r_b=r_b,
                   group=np.asarray([str(g) for g in group]), row=np.arange(2, n + 2))
    _check_dataset(data)
    return data


def _check_dataset(data):
    for i in range(data.n):
        where = f"row {data.row[i]}"
        if not (np.isfinite(data.mu[i]) and data.mu[i] > 0):
            raise ValueError(f"{where}: gel modulus must be finite and > 0")
        if not (np.isfinite(data.volume[i]) and data.volume[i] > 0):
            raise ValueError(f"{where}: volume must be finite and > 0")
        if not (np.isfinite(data.theta[i]) and 0.0 < data.theta[i] < math.pi):
            raise ValueError(f"{where}: contact angle must lie in (0, 180) degrees")
        if not (np.isnan(data.r_b[i]) or (np.isfinite(data.r_b[i]) and data.r_b[i] > 0)):
            raise ValueError(f"{where}: basal radius must be > 0 (or empty)")
    if data.n == 0:
        raise ValueError("no biofilms in the data")


def read_csv(path, *, agarose_law=(parameters.AGAROSE_SLOPE, parameters.AGAROSE_INTERCEPT),
             cell_volume=parameters.CELL_VOLUME):
    """Read measured biofilms from a CSV whose header names the quantities with their units.

    Columns (case-insensitive; see docs/fit.md): ``agarose_percent`` or ``mu_Pa`` / ``mu_kPa``;
    ``volume_um3`` / ``volume_m3`` or ``cells`` (with an optional ``cell_volume_um3`` or
    ``cell_density_per_um3`` column, else ``cell_volume`` m^3 per cell); ``theta_deg`` /
    ``contact_angle_deg`` / ``theta_rad``; optional ``r_b_um`` / ``r_b_m``; optional ``group`` /
    ``strain``. Lines starting with ``#`` and blank lines are skipped; other columns are ignored.

    Raises
    ------
    ValueError
        One line naming the file row (line number) and the problem.
    """
    import csv

    path = os.fspath(path)
    try:
        # utf-8-sig: a spreadsheet's "CSV UTF-8" starts with a byte-order mark, which would
        # otherwise become part of the first column's name
        with open(path, newline="", encoding="utf-8-sig") as fh:
            lines = [(i + 1, line) for i, line in enumerate(fh)]
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    body = [(i, s) for i, s in lines if s.strip() and not s.lstrip().startswith("#")]
    if not body:
        raise ValueError(f"{path}: no header line")
    parsed = list(csv.reader([s for _, s in body]))
    numbers = [i for i, _ in body]
    header = [h.strip() for h in parsed[0]]
    cols = {}
    for j, name in enumerate(header):
        key = name.lower()
        if key in COLUMNS:
            qty = COLUMNS[key][0]
            if qty in cols:
                raise ValueError(f"{path}: two columns give {qty} ({header[cols[qty][0]]}, {name})")
            cols[qty] = (j, COLUMNS[key][1])
        elif key in _UNITLESS:
            raise ValueError(f"{path}: column '{name}' has no unit; use {_UNITLESS[key]}")
    if ("agarose" in cols) == ("mu" in cols):
        raise ValueError(f"{path}: need exactly one of the columns agarose_percent, mu_Pa, mu_kPa")
    if ("volume" in cols) == ("cells" in cols):
        raise ValueError(f"{path}: need exactly one of the columns volume_um3, volume_m3, cells")
    if "theta" not in cols:
        raise ValueError(f"{path}: need a contact angle column theta_deg (or theta_rad)")
    if "cell_volume" in cols and "cell_density" in cols:
        raise ValueError(f"{path}: give cell_volume_um3 or cell_density_per_um3, not both")
    out = {k: [] for k in ("agarose", "mu", "volume", "theta", "r_b", "group", "row")}
    for line_no, fields in zip(numbers[1:], parsed[1:]):
        where = f"{path}: row {line_no}"
        if len(fields) != len(header):
            raise ValueError(f"{where}: {len(fields)} fields, header has {len(header)}")

        def num(qty, required=True):
            if qty not in cols:
                return math.nan
            j, factor = cols[qty]
            text = fields[j].strip()
            if text == "" and not required:
                return math.nan
            try:
                v = float(text)
            except ValueError:
                raise ValueError(f"{where}: {header[j]} is not a number: {text!r}") from None
            if not math.isfinite(v) or v <= 0:
                raise ValueError(f"{where}: {header[j]} must be finite and > 0, got {text!r}")
            return v * factor

        if "agarose" in cols:
            pct = num("agarose")
            if pct >= 100:
                raise ValueError(f"{where}: agarose_percent must be < 100, got {pct!r}")
            out["agarose"].append(pct)
            out["mu"].append(float(agarose_to_modulus(pct, *agarose_law)))
        else:
            out["agarose"].append(math.nan)
            out["mu"].append(num("mu"))
        if "volume" in cols:
            out["volume"].append(num("volume"))
        else:
            per_cell = cell_volume
            if "cell_volume" in cols:
                per_cell = num("cell_volume")
            elif "cell_density" in cols:
                per_cell = 1.0 / num("cell_density")
            out["volume"].append(num("cells") * per_cell)
        theta = num("theta")
        if theta >= math.pi:
            raise ValueError(f"{where}: contact angle must be < 180 degrees")
        out["theta"].append(theta)
        out["r_b"].append(num("r_b", required=False))
        if "group" in cols:
            label = fields[cols["group"][0]].strip()
            if not label:
                raise ValueError(f"{where}: empty group label")
            out["group"].append(label)
        else:
            out["group"].append(DEFAULT_GROUP)
        out["row"].append(line_no)
    if not out["row"]:
        raise ValueError(f"{path}: no data rows")
    lo, hi = parameters.AGAROSE_CALIBRATED
    outside = [(n, c) for n, c in zip(out["row"], out["agarose"]) if not lo <= c <= hi
               and not math.isnan(c)]
    if outside:
        shown = ", ".join(f"row {n}: {c:g} %" for n, c in outside[:5])
        more = f" and {len(outside) - 5} more" if len(outside) > 5 else ""
        warnings.warn(f"{path}: {len(outside)} row(s) with agarose outside the rheology's "
                      f"calibrated range [{lo:g}, {hi:g}] % ({shown}{more}): mu extrapolated",
                      RangeWarning, stacklevel=2)
    data = Dataset(mu=np.array(out["mu"]), agarose_percent=np.array(out["agarose"]),
                   volume=np.array(out["volume"]), theta=np.array(out["theta"]),
                   r_b=np.array(out["r_b"]), group=np.array(out["group"]),
                   row=np.array(out["row"]), source=path)
    _check_dataset(data)
    return data


# --------------------------------------------------------------------------- forward model
def predict_rows(mu, volume, eta, r_i, Gamma, g=parameters.G_SEED, ef=None, *,
                 rtol=FORWARD_RTOL, atol=FORWARD_ATOL, details=False):
    """Growth-model contact angle and basal radius at the end of each biofilm's trajectory.

    Parameters
    ----------
    mu, volume, eta : array_like
        Gel modulus (Pa), biofilm volume (m^3) and friction (Pa s / m, 0 = quasi-static) per row.
    r_i, Gamma, g : float
        Initial defect (m), adhesion energy (N/m), growth rate (1/s).
    ef : EnergyFunction, optional
        Defaults to the shipped FEM table.
    details : bool
        Also return H, M, V / r_i^3, regime labels and friction fractions.

    Returns
    -------
    theta : ndarray
        Contact angle (rad).
    r_b : ndarray
        Basal radius (m).
    info : dict
        Only with ``details``.
    """
    ef = load_default() if ef is None else ef
    mu, volume, eta = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (mu, volume, eta)))
    mu, volume, eta = mu.ravel(), volume.ravel(), eta.ravel()
    M = 3.0 * mu * r_i / (2.0 * math.pi * Gamma)
    H = eta * g * r_i**2 / (4.0 * Gamma)
    V = volume / r_i**3
    V_star = np.asarray(ef.inverse_F(1.0 / M), dtype=float).reshape(M.shape)
    r = np.ones_like(M)
    moving = V > np.maximum(V_star, DEFAULT_V0)
    for k in np.nonzero(moving & (H == 0.0))[0]:
        # r_qs(V) increases with V (docs/growth-model.md), so the end state of the irreversible
        # quasi-static branch is the root at the final volume.
        r[k] = quasi_static_radius(V[k], M[k], ef)
    dyn = np.nonzero(moving & (H > 0.0))[0]
    if dyn.size:
        uniq, inv = np.unique(V[dyn], return_inverse=True)
        for j, V_f in enumerate(uniq):
            idx = dyn[inv == j]
            r[idx] = regimes.final_states(M[idx], H[idx], V_f, ef, rtol=rtol, atol=atol,
                                          V_star=V_star[idx])[0]
    x = V / r**3
    theta = 2.0 * np.arctan(ef.h(x))
    if not details:
        return theta, r * r_i
    F = ef.F(x)
    info = {"H": H, "M": M, "V_over_ri3": V, "regime": regimes.classify(M, F, r),
            "friction_fraction": regimes.friction_fraction(M, F, r)}
    return theta, r * r_i, info


# --------------------------------------------------------------------------- the fit
@dataclass
class Problem:
    """Parameter layout, bounds and weighted residuals of one data set."""

    data: Dataset
    g: float
    fixed_eta: dict
    sigma_theta: float
    sigma_r: float
    ef: object
    bounds: dict = field(default_factory=lambda: dict(BOUNDS))

    def __post_init__(self):
        self.free_groups = [gr for gr in self.data.groups if gr not in self.fixed_eta]
        self.names = ["r_i", "Gamma"] + [f"eta[{gr}]" for gr in self.free_groups]
        lo = [self.bounds["r_i"][0], self.bounds["Gamma"][0]] + [self.bounds["eta"][0]] * len(
            self.free_groups)
        hi = [self.bounds["r_i"][1], self.bounds["Gamma"][1]] + [self.bounds["eta"][1]] * len(
            self.free_groups)
        self.lower, self.upper = np.log(lo), np.log(hi)
        self.group_index = {gr: i for i, gr in enumerate(self.free_groups)}
        self.has_r = np.isfinite(self.data.r_b)
        self.n_res = self.data.n + int(self.has_r.sum())
        if self.n_res <= len(self.names):
            raise ValueError(f"{self.n_res} measurements cannot determine {len(self.names)} "
                             f"unknowns ({', '.join(self.names)})")

    def unpack(self, p):
        """(r_i, Gamma, eta per row) from log-parameters p."""
        r_i, Gamma = math.exp(p[0]), math.exp(p[1])
        eta = np.empty(self.data.n)
        for k, gr in enumerate(self.data.group):
            eta[k] = (self.fixed_eta[gr] if gr in self.fixed_eta
                      else math.exp(p[2 + self.group_index[gr]]))
        return r_i, Gamma, eta

    def predict(self, p, details=False):
        r_i, Gamma, eta = self.unpack(p)
        return predict_rows(self.data.mu, self.data.volume, eta, r_i, Gamma, self.g, self.ef,
                            details=details)

    def residuals(self, p, theta_obs=None, r_obs=None):
        """Weighted residuals (model - measured) / sigma: angles, then ln radii where given."""
        theta_obs = self.data.theta if theta_obs is None else theta_obs
        r_obs = self.data.r_b if r_obs is None else r_obs
        theta, r_b = self.predict(p)
        res = (theta - theta_obs) / self.sigma_theta
        if self.has_r.any():
            res = np.concatenate([res, (np.log(r_b[self.has_r]) - np.log(r_obs[self.has_r]))
                                  / self.sigma_r])
        return res

    def seed_point(self):
        """Log-parameters of the seed (paper) values, clipped into the bounds."""
        p = [math.log(parameters.R_I_SEED), math.log(parameters.GAMMA_SEED)] + [
            math.log(parameters.ETA_WILD_TYPE)] * len(self.free_groups)
        return np.clip(p, self.lower + 1e-9, self.upper - 1e-9)


def _solve(problem, p0, theta_obs=None, r_obs=None, max_nfev=200):
    return least_squares(problem.residuals, p0, bounds=(problem.lower, problem.upper),
                         method="trf", x_scale=1.0, diff_step=DIFF_STEP, max_nfev=max_nfev,
                         xtol=1e-10, ftol=1e-12, gtol=1e-10, kwargs={"theta_obs": theta_obs,
                                                                     "r_obs": r_obs})


def _starts(problem, n_starts, rng):
    """The seed point plus the best points of a Latin-hypercube screen of the log box."""
    starts = [problem.seed_point()]
    if n_starts <= 1:
        return starts
    d = len(problem.names)
    m = max(SCREEN_POINTS, 4 * n_starts)
    # Latin hypercube: one point per stratum and dimension, strata shuffled per dimension
    sample = (np.array([rng.permutation(m) for _ in range(d)]).T + rng.random((m, d))) / m
    pts = problem.lower + sample * (problem.upper - problem.lower)
    costs = np.array([np.sum(problem.residuals(pt) ** 2) for pt in pts])
    for k in np.argsort(costs)[: n_starts - 1]:
        starts.append(pts[k])
    return starts


@dataclass
class FitResult:
    """Estimates, intervals and identifiability of a fit (see :func:`fit` for the fields)."""

    problem: Problem
    p: np.ndarray
    cost: float
    jac: np.ndarray
    scale2: float
    dof: int
    quantile: float
    sd: np.ndarray
    singular_values: np.ndarray
    directions: np.ndarray
    at_bound: np.ndarray
    identifiable: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    interval_method: str
    theta_fit: np.ndarray
    r_b_fit: np.ndarray
    info: dict
    starts: list
    seconds: float
    bootstrap_samples: np.ndarray = None

    @property
    def estimates(self):
        """Parameter name -> estimate (SI)."""
        return dict(zip(self.problem.names, np.exp(self.p)))

    def covariance(self, constrained_only=False):
        """Covariance of the log-parameters, s^2 (J^T J)^-1 by SVD (unconstrained directions
        dropped with ``constrained_only``, infinite variance otherwise)."""
        sd_dir = self.direction_sd()
        keep = np.isfinite(sd_dir)
        if constrained_only:
            keep &= self.quantile * sd_dir < MAX_LOG_HALF_WIDTH
        W = self.directions[:, keep]
        return (W * sd_dir[keep] ** 2) @ W.T

    def direction_sd(self):
        """Standard deviation of each singular direction of the log-parameter space."""
        with np.errstate(divide="ignore"):
            return np.where(self.singular_values > 0,
                            math.sqrt(self.scale2) / self.singular_values, np.inf)

    def combinations(self):
        """Constrained and unconstrained directions as power products of the parameters."""
        sd_dir = self.direction_sd()
        out = {"constrained": [], "unconstrained": []}
        for k in range(sd_dir.size):
            w = self.directions[:, k]
            w = w / w[np.argmax(np.abs(w))]
            w = np.where(np.abs(w) < 0.02, 0.0, w)
            terms = [f"{name}^{wk:.2f}" for name, wk in zip(self.problem.names, w) if wk != 0.0]
            label = " * ".join(terms)
            value = float(np.exp(w @ self.p))
            entry = {"combination": label, "exponents": dict(zip(self.problem.names,
                                                                   map(float, w)))}
            # w = w_k / max|w_k|: the log of the product has sd  sd_k / max|w_k|
            scaled_sd = sd_dir[k] / np.max(np.abs(self.directions[:, k]))
            if self.quantile * scaled_sd < MAX_LOG_HALF_WIDTH:
                half = self.quantile * scaled_sd
                entry.update(value_SI=value, interval_SI=[value * math.exp(-half),
                                                          value * math.exp(half)])
                out["constrained"].append(entry)
            else:
                out["unconstrained"].append(entry)
        return out


def fit(data, *, g=parameters.G_SEED, fixed_eta=None, sigma_deg=SIGMA_DEG,
        sigma_radius_rel=SIGMA_RADIUS_REL, absolute_sigma=False, n_starts=DEFAULT_STARTS,
        bootstrap=0, seed=0, bounds=None, ef=None, level=LEVEL):
    """Least-squares estimate of r_i, Gamma and eta per group, with intervals.

    Parameters
    ----------
    data : Dataset
        Measured biofilms (:func:`read_csv` or :func:`make_dataset`).
    g : float
        Growth rate (1/s).
    fixed_eta : dict, optional
        Group -> fixed friction (Pa s / m); 0 declares a friction-less group (H = 0). Groups not
        listed get a free eta.
    sigma_deg, sigma_radius_rel : float
        Noise scales of the angles (degrees) and of ln r_b (see the module docstring).
    absolute_sigma : bool
        Take the sigmas as known (normal quantiles) instead of estimating their common scale.
    n_starts : int
        Local solves: the seed values and the best ``n_starts - 1`` points of a seeded
        Latin-hypercube screen of the log-parameter box.
    bootstrap : int
        With N > 0, percentile intervals from N residual-bootstrap refits (seeded).
    seed : int
        Seed of the screen and of the bootstrap.
    bounds : dict, optional
        ``{"r_i": (lo, hi), "Gamma": (lo, hi), "eta": (lo, hi)}`` in SI; defaults :data:`BOUNDS`.
    level : float
        Confidence level of the intervals.

    Returns
    -------
    FitResult
    """
    t0 = time.perf_counter()
    fixed_eta = {} if fixed_eta is None else {str(k): validate.non_negative(f"eta of {k}", v)
                                              for k, v in fixed_eta.items()}
    unknown = sorted(set(fixed_eta) - set(data.groups))
    if unknown:
        raise ValueError(f"group(s) not in the data: {', '.join(unknown)} "
                         f"(data has {', '.join(data.groups)})")
    g = validate.positive("g", g)
    sigma_theta = math.radians(validate.positive("sigma_deg", sigma_deg))
    sigma_r = validate.positive("sigma_radius_rel", sigma_radius_rel)
    n_starts = validate.integer("starts", n_starts, minimum=1)
    bootstrap = validate.integer("bootstrap", bootstrap, minimum=0)
    level = validate.in_range("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    b = dict(BOUNDS)
    for key, (lo, hi) in (bounds or {}).items():
        if key not in BOUNDS:
            raise ValueError(f"unknown bound {key!r}; use r_i, Gamma, eta")
        if not (0 < validate.positive(f"{key} lower bound", lo) < validate.positive(
                f"{key} upper bound", hi)):
            raise ValueError(f"{key} bounds must satisfy 0 < lower < upper")
        b[key] = (float(lo), float(hi))
    ef = load_default() if ef is None else ef
    problem = Problem(data, g, fixed_eta, sigma_theta, sigma_r, ef, b)
    rng = np.random.default_rng(seed)
    best = None
    starts = _starts(problem, n_starts, rng)
    for p0 in starts:
        sol = _solve(problem, p0)
        if best is None or sol.cost < best.cost:
            best = sol
    p = best.x
    J = best.jac
    n, d = J.shape
    dof = n - d
    chi2 = 2.0 * best.cost
    scale2 = 1.0 if absolute_sigma else chi2 / dof
    quantile = (stats.norm.ppf(0.5 + level / 2) if absolute_sigma
                else stats.t.ppf(0.5 + level / 2, dof))
    _, S, Wt = np.linalg.svd(J, full_matrices=False)
    tiny = S <= S[0] * 1e-12 if S.size and S[0] > 0 else np.ones_like(S, dtype=bool)
    S = np.where(tiny, 0.0, S)
    with np.errstate(divide="ignore"):
        var = np.where(S > 0, scale2 / S**2, np.inf)
    W = Wt.T
    with np.errstate(invalid="ignore"):
        sd = np.sqrt(np.array([np.sum(np.where(W[j] ** 2 > 0, W[j] ** 2 * var, 0.0))
                               for j in range(d)]))
    span = problem.upper - problem.lower
    at_bound = (p - problem.lower < 1e-3 * span) | (problem.upper - p < 1e-3 * span)
    samples = None
    if bootstrap:
        samples = _bootstrap(problem, p, bootstrap, rng)
        alpha = 100 * (1 - level) / 2
        lo_b, hi_b = np.percentile(samples, [alpha, 100 - alpha], axis=0)
        lower, upper = np.exp(lo_b), np.exp(hi_b)
        method = f"bootstrap (residual resampling, {bootstrap} refits, seed {seed}, percentile)"
        width_ok = (hi_b - lo_b) / 2 < MAX_LOG_HALF_WIDTH
    else:
        with np.errstate(over="ignore"):
            lower, upper = np.exp(p - quantile * sd), np.exp(p + quantile * sd)
        method = ("Wald, s^2 (J^T J)^-1 in log-parameters, "
                  + ("known sigma, normal quantile" if absolute_sigma
                     else f"scale from residuals, t quantile ({dof} dof)"))
        width_ok = np.ones(d, dtype=bool)
    identifiable = (quantile * sd < MAX_LOG_HALF_WIDTH) & ~at_bound & width_ok
    theta_fit, r_fit, info = problem.predict(p, details=True)
    return FitResult(problem=problem, p=p, cost=float(best.cost), jac=J, scale2=float(scale2),
                     dof=dof, quantile=float(quantile), sd=sd, singular_values=S, directions=W,
                     at_bound=at_bound, identifiable=identifiable, lower=lower, upper=upper,
                     interval_method=method, theta_fit=theta_fit, r_b_fit=r_fit, info=info,
                     starts=[np.exp(s).tolist() for s in starts],
                     seconds=time.perf_counter() - t0, bootstrap_samples=samples)


def _bootstrap(problem, p, n, rng):
    """Residual bootstrap: refit n data sets fitted + resampled residuals (from the estimate)."""
    theta_fit, r_fit = problem.predict(p)
    e_theta = problem.data.theta - theta_fit
    has_r = problem.has_r
    e_r = np.log(problem.data.r_b[has_r]) - np.log(r_fit[has_r])
    out = np.empty((n, p.size))
    for b in range(n):
        th = theta_fit + rng.choice(e_theta, e_theta.size, replace=True)
        th = np.clip(th, 1e-6, math.pi - 1e-6)
        r_obs = problem.data.r_b.copy()
        if has_r.any():
            r_obs[has_r] = r_fit[has_r] * np.exp(rng.choice(e_r, e_r.size, replace=True))
        out[b] = _solve(problem, p, theta_obs=th, r_obs=r_obs).x
    return out


# --------------------------------------------------------------------------- reporting
def _group_of(name):
    return name[4:-1]


def summary(res):
    """The JSON summary: estimates (None where not identifiable), intervals, identifiability."""
    pr = res.problem
    est = {}
    iv = {}
    ident = {}
    reasons = {}
    for j, name in enumerate(pr.names):
        val = float(math.exp(res.p[j]))
        interval = [float(res.lower[j]), float(res.upper[j])]
        ok = bool(res.identifiable[j])
        if not ok:
            if res.at_bound[j]:
                side = "lower" if res.p[j] - pr.lower[j] < pr.upper[j] - res.p[j] else "upper"
                reasons[name] = f"estimate on the {side} bound: the data give only a one-sided limit"
            else:
                reasons[name] = (f"95 % interval wider than a factor 10 "
                                 f"([{interval[0]:.3g}, {interval[1]:.3g}] SI)")
        est[name], iv[name], ident[name] = (val if ok else None), (interval if ok else None), ok
    def conv(name, factor):
        return (None if est[name] is None else est[name] * factor,
                None if iv[name] is None else [v * factor for v in iv[name]])

    r_i, r_i_iv = conv("r_i", 1e6)
    Gamma, Gamma_iv = conv("Gamma", 1.0)
    eta, eta_iv, eta_ok = {}, {}, {}
    for gr in pr.data.groups:
        if gr in pr.fixed_eta:
            eta[gr] = pr.fixed_eta[gr]
            eta_iv[gr] = None
            eta_ok[gr] = "fixed"
        else:
            name = f"eta[{gr}]"
            eta[gr], eta_iv[gr] = conv(name, 1.0)
            eta_ok[gr] = ident[name]
    combos = res.combinations()
    notes = [f"{k}: {v}" for k, v in reasons.items()]
    notes += _regime_notes(res)
    identifiable = {"r_i_um": ident["r_i"], "Gamma_N_per_m": ident["Gamma"],
                    "eta_Pa_s_per_m": eta_ok,
                    "constrained_combinations": combos["constrained"] if not all(
                        res.identifiable) else [],
                    "unconstrained_combinations": combos["unconstrained"],
                    "notes": notes}
    resid_deg = np.degrees(res.theta_fit - pr.data.theta)
    out = {
        "r_i_um": r_i, "Gamma_N_per_m": Gamma, "eta_Pa_s_per_m": eta,
        "intervals": {"r_i_um": r_i_iv, "Gamma_N_per_m": Gamma_iv, "eta_Pa_s_per_m": eta_iv,
                      "level": LEVEL, "method": res.interval_method},
        "residual_deg": float(np.sqrt(np.mean(resid_deg**2))),
        "identifiable": identifiable,
        "noise_scale": math.sqrt(res.scale2),
        "sigma_deg_estimated": math.degrees(pr.sigma_theta) * math.sqrt(res.scale2),
        "n_biofilms": pr.data.n, "n_radii": int(pr.has_r.sum()), "dof": res.dof,
        "groups": pr.data.groups, "g_per_s": pr.g, "seconds": res.seconds,
        "regimes": {k: int(np.sum(res.info["regime"] == k)) for k in regimes.REGIMES},
    }
    return out


def _regime_notes(res):
    notes = []
    pr = res.problem
    reg = res.info["regime"]
    if not np.any(reg == regimes.CAVITATION) and not res.identifiable[0]:
        notes.append("no biofilm is pinned (cavitation): r_i enters eq. (14) only through the "
                     "pinned start r_b = r_i, so it is not constrained")
    for gr in pr.data.groups:
        sel = pr.data.group == gr
        if gr not in pr.fixed_eta and np.all(reg[sel] == regimes.CAVITATION):
            notes.append(f"group {gr}: every biofilm is pinned (cavitation), where friction does "
                         "not act: its eta is not constrained")
        if gr not in pr.fixed_eta and np.all(reg[sel] == regimes.FRICTION_LIMITED):
            notes.append(f"group {gr}: every biofilm is friction-limited, where eq. (16) holds: "
                         "only H/M = pi eta g r_i / (6 mu) enters, and with V / r_i^3 and r_b / r_i "
                         "r_i cancels, so only eta (given g) is constrained, not Gamma or r_i")
    return notes


def fitted_rows(res):
    """Column name -> list, the fitted-vs-measured table (one row per biofilm)."""
    d = res.problem.data
    return {
        "row": d.row.tolist(), "group": d.group.tolist(),
        "agarose_percent": d.agarose_percent.tolist(), "mu_Pa": d.mu.tolist(),
        "volume_um3": (d.volume / UM3).tolist(),
        "theta_measured_deg": np.degrees(d.theta).tolist(),
        "theta_fitted_deg": np.degrees(res.theta_fit).tolist(),
        "residual_deg": np.degrees(res.theta_fit - d.theta).tolist(),
        "r_b_measured_um": (d.r_b / UM).tolist(), "r_b_fitted_um": (res.r_b_fit / UM).tolist(),
        "H": res.info["H"].tolist(), "M": res.info["M"].tolist(),
        "regime": res.info["regime"].tolist(),
    }


def curve_band(res, x_values, volume, group, *, draws=100, seed=0, level=LEVEL, by="agarose",
               agarose_law=(parameters.AGAROSE_SLOPE, parameters.AGAROSE_INTERCEPT)):
    """Fitted contact angle (deg) along concentration (or mu) at one volume, with a band.

    The band is the pointwise ``level`` range of the curve over parameter draws: the bootstrap
    refits when there are any, otherwise normal draws of the log-parameters with the covariance
    restricted to the constrained directions (unconstrained ones do not move the data).
    """
    pr = res.problem
    x_values = np.asarray(x_values, dtype=float)
    mu = agarose_to_modulus(x_values, *agarose_law) if by == "agarose" else x_values

    def curve(p):
        r_i, Gamma = math.exp(p[0]), math.exp(p[1])
        eta = pr.fixed_eta[group] if group in pr.fixed_eta else math.exp(
            p[2 + pr.group_index[group]])
        return np.degrees(predict_rows(mu, volume, eta, r_i, Gamma, pr.g, pr.ef)[0])

    centre = curve(res.p)
    if res.bootstrap_samples is not None:
        samples = res.bootstrap_samples[:draws]
    else:
        rng = np.random.default_rng(seed)
        cov = res.covariance(constrained_only=True)
        samples = rng.multivariate_normal(res.p, cov, size=draws, method="eigh")
    samples = np.clip(samples, pr.lower, pr.upper)
    curves = np.array([curve(s) for s in samples])
    alpha = 100 * (1 - level) / 2
    lo, hi = np.percentile(curves, [alpha, 100 - alpha], axis=0)
    return centre, lo, hi


def plot(res, path, *, agarose_law=(parameters.AGAROSE_SLOPE, parameters.AGAROSE_INTERCEPT),
         n_curve=40, draws=100, seed=0):
    """Measured angles against concentration with the fitted curve and band per group (atomic)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = res.problem.data
    by = "agarose" if np.all(np.isfinite(d.agarose_percent)) else "mu"
    xdata = d.agarose_percent if by == "agarose" else d.mu
    fig, ax = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
    grid = np.geomspace(xdata.min() / 1.1, xdata.max() * 1.1, n_curve)
    for i, gr in enumerate(d.groups):
        colour = f"C{i}"
        sel = d.group == gr
        ax.plot(xdata[sel], np.degrees(d.theta[sel]), "o", ms=4, color=colour, alpha=0.8,
                label=f"{gr}: measured")
        ax.plot(xdata[sel], np.degrees(res.theta_fit[sel]), "x", ms=4, color=colour, alpha=0.6)
        volumes = np.unique(d.volume[sel])
        if volumes.size > 3:  # many sizes: one curve at the median volume
            volumes, how = [float(np.median(d.volume[sel]))], "median "
        else:
            how = ""
        for k, V in enumerate(volumes):
            centre, lo, hi = curve_band(res, grid, V, gr, draws=draws, seed=seed, by=by,
                                        agarose_law=agarose_law)
            ax.plot(grid, centre, ("-", "--", ":")[k], color=colour,
                    label=f"{gr}: fit at {how}V = {V / UM3:.3g} µm³")
            ax.fill_between(grid, lo, hi, color=colour, alpha=0.25, lw=0)
    ax.set_xscale("log")
    ax.set_xlabel("agarose concentration (%)" if by == "agarose" else "gel shear modulus μ (Pa)")
    ax.set_ylabel("contact angle θ (deg)")
    s = summary(res)
    fmt = (lambda v: "n.i." if v is None else f"{v:.3g}")
    ax.set_title(f"r_i = {fmt(s['r_i_um'])} µm, Γ = {fmt(s['Gamma_N_per_m'])} N/m; "
                 f"band: {int(LEVEL * 100)} %", fontsize=9)
    ax.plot([], [], "kx", ms=4, label="fit at each biofilm's own V")
    ax.legend(fontsize=7)
    save_figure(fig, path)
    plt.close(fig)


def write_outputs(res, out_dir, summary_dict=None, plot_figure=True, **plot_kwargs):
    """fit.json, fit.csv (fitted vs measured) and fit.png in ``out_dir``: all of them or none
    (one :func:`biofilm.files.transaction`; a failing figure leaves no CSV behind)."""
    files = {"json": os.path.join(out_dir, "fit.json"), "csv": os.path.join(out_dir, "fit.csv")}
    with transaction():
        make_folder(out_dir)
        cols = fitted_rows(res)
        write_csv_atomic(files["csv"], [f"# biofilm fit of {res.problem.data.source}: "
                                        "angles deg, lengths um, volume um^3, mu Pa"],
                         list(cols), zip(*cols.values()))
        if plot_figure:
            files["png"] = os.path.join(out_dir, "fit.png")
            plot(res, files["png"], **plot_kwargs)
        s = dict(summary(res) if summary_dict is None else summary_dict)
        s["files"] = files
        write_json_atomic(files["json"], s)
    return files


# --------------------------------------------------------------------------- synthetic data
def synthetic(agarose_percent, cells, *, r_i=parameters.R_I_SEED, Gamma=parameters.GAMMA_SEED,
              eta=None, g=parameters.G_SEED, sigma_deg=0.0, seed=0, ef=None, radius=False,
              sigma_radius_rel=0.0):
    """Synthetic measurements from the package's own forward model.

    Parameters
    ----------
    agarose_percent, cells : array_like
        Design: every concentration is combined with every biofilm size (cells x CELL_VOLUME).
    eta : dict
        Group -> friction (Pa s / m); default wild type 2e12 and mutant 0.
    sigma_deg : float
        Gaussian angle noise (degrees), seeded; angles are clipped into (0.1, 179.9) degrees.
    radius : bool
        Also produce basal radii (with relative noise ``sigma_radius_rel``).

    Returns
    -------
    Dataset
    """
    eta = {"wt": parameters.ETA_WILD_TYPE, "mutant": 0.0} if eta is None else eta
    pct, n = np.meshgrid(np.asarray(agarose_percent, float), np.asarray(cells, float))
    pct, n = pct.ravel(), n.ravel()
    groups = np.repeat(list(eta), pct.size)
    pct = np.tile(pct, len(eta))
    vol = np.tile(n, len(eta)) * parameters.CELL_VOLUME
    eta_rows = np.array([eta[gr] for gr in groups])
    mu = agarose_to_modulus(pct)
    theta, r_b = predict_rows(mu, vol, eta_rows, r_i, Gamma, g, ef)
    rng = np.random.default_rng(seed)
    theta_deg = np.degrees(theta) + sigma_deg * rng.standard_normal(theta.size)
    theta_deg = np.clip(theta_deg, 0.1, 179.9)
    rb = None
    if radius:
        rb = r_b * np.exp(sigma_radius_rel * rng.standard_normal(theta.size))
    return make_dataset(theta_deg, vol, agarose_percent=pct, r_b=rb, group=groups)
