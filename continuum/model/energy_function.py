"""The gel's elastic energy function f(x), x = V / r_b^3, as a smooth monotone interpolant.

Supplementary Notes 2, eq. (7): U_e = mu r_b^3 f(V / r_b^3). The growth model eq. (14) needs

* ``f(x)``  -- dimensionless elastic energy,
* ``p(x)``  -- pressure over shear modulus, p / mu = f'(x),
* ``F(x)``  -- the driving function F = x f'(x) - f(x) of eqs. (12)-(16),
* ``h(x)``  -- apex height over basal radius (for the contact angle),
* ``dF(x)`` -- F'(x), the Jacobian the implicit integrators use.

The values come from a finite-element table (``continuum/data/f_table.csv``, columns
``x,f,p,F,h,err_f,source``, ``#`` comment lines on top). Two tables are shipped, one per Poisson ratio
of the gel (:data:`SHIPPED_TABLES`, ``load_default(nu=...)``): the incompressible gel (nu = 1/2, the
default) and the particle gel of the agents (nu = 1/4, ``continuum/data/f_table_nu0.25.csv``). Between table points each quantity q is
interpolated with scipy's ``PchipInterpolator`` on (ln x, ln q): monotone data stay monotone and
power laws are reproduced exactly.

Outside the table:

* ``x < x_min``: the linear-elastic limit q -> A_q x^n_q (n = 2 for f and F, 1 for p and h),
  multiplied by (1 + c_q x). For the incompressible gel (a table whose header says nu = 0.5, or
  says no nu) A_q is exact, f -> 3/4 x^2, p -> 3/2 x, F -> 3/4 x^2, h -> 3 x / (2 pi), and c_q makes
  q continuous at x_min. Source: an incompressible gel bonded to a rigid substrate has Dundurs
  parameter beta = 0, so it deforms like one half of a pressurised penny-shaped crack (Sneddon,
  Proc. R. Soc. A 187, 229 (1946)): u_z = (p r_b / (pi mu)) (1 - r^2/r_b^2)^(1/2),
  V = 2 p r_b^3 / (3 mu), U_e = p V / 2. For a compressible gel (nu < 1/2: beta != 0, no closed
  form) A_q and c_q are the line q / x^n = A_q (1 + c_q x) through the table's first two rows, so q
  is continuous at x_min there too; the correction vanishes as x -> 0 in both cases.
* ``x > x_max``: if the table's header carries the fitted large-x asymptote
  (``# asymptote f = p_inf x - 2 c x^(1/2) + d: p_inf=... c=... d=...``, written by ``biofilm
  f-table``), f = p_inf x - 2 c x^(1/2) + d + k x + e, p = p_inf - c x^(-1/2) + k,
  F = c x^(1/2) - (d + e), with the two constants k, e (far below the fit's uncertainty) making f
  and F continuous at x_max; F = x f' - f holds exactly. Without it: F = a x^b and h = a_h x^(b_h),
  with the exponents b, b_h fitted (least squares in log-log) to the last ``TAIL_POINTS`` table
  points and the prefactors set so that F and h are continuous at x_max; f follows from F by
  integrating (f / x)' = F / x^2 from x_max and p = (f + F) / x. h always uses the power law.

One evaluator of F: :func:`F_dF_kernel` (Numba-compiled) evaluates F and F' from the PCHIP
polynomials of ln F, the small-x form and the large-x form above. :meth:`EnergyFunction.F_dF_scalar`
(the adaptive integrator of eq. (14)) and the compiled regime-map integrator both call it, and the
vectorised :meth:`EnergyFunction.F` uses the same polynomials and formulas (equal to round-off).
"""

import csv
import functools
import math
import os
import re
import warnings
from pathlib import Path

import numba
import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from biofilm.validate import RangeWarning

__all__ = ["small_x_asymptote", "EnergyFunction", "F_dF_kernel", "parse_asymptote", "parse_nu",
           "SHIPPED_TABLES", "load_default"]

#: The shipped FEM table (written by the f-table command, never by this module).
DEFAULT_TABLE = Path(__file__).resolve().parent.parent / "data" / "f_table.csv"
#: The shipped tables by the gel's Poisson ratio (each made by ``biofilm f-table``, the command in its
#: header): 1/2 the incompressible gel, 1/4 the agents' particle gel (docs/energy-function.md).
SHIPPED_TABLES = {0.5: DEFAULT_TABLE, 0.25: DEFAULT_TABLE.with_name("f_table_nu0.25.csv")}

#: Environment variable naming another table to use instead of the shipped one.
TABLE_ENV = "BIOFILM_F_TABLE"

REQUIRED_COLUMNS = ("x", "f", "p", "F", "h")

#: Number of trailing table points used to fit the large-x power laws.
TAIL_POINTS = 5

# Leading small-x coefficients (linear elasticity, Sneddon 1946, module docstring): q -> A_q x^n_q.
_SMALL_X = {"f": (0.75, 2), "p": (1.5, 1), "F": (0.75, 2), "h": (1.5 / math.pi, 1)}


def small_x_asymptote(name, x):
    """Exact linear-elastic limit of ``name`` in {'f', 'p', 'F', 'h'} at small x (Sneddon, 1946).

    Parameters
    ----------
    name : str
        Which quantity.
    x : array_like
        Dimensionless volume V / r_b^3.

    Returns
    -------
    ndarray
        3/4 x^2 for f and F, 3/2 x for p, 3 x / (2 pi) for h.
    """
    coef, power = _SMALL_X[name]
    return coef * np.asarray(x, dtype=float) ** power


def _fit_power_law(x, q):
    """Least-squares exponent b of q ~ x^b through the given points (log-log)."""
    b, _ = np.polyfit(np.log(x), np.log(q), 1)
    return float(b)


#: ``tail[0]`` of :meth:`EnergyFunction.kernel_data`: which large-x form F takes beyond x_max.
TAIL_ASYMPTOTE = 1.0
TAIL_POWER_LAW = 0.0


@numba.njit(cache=True)
def F_dF_kernel(x, breaks, coef, c_small, tail):
    """(F(x), F'(x)) of an :class:`EnergyFunction`: the one evaluator of F used by every integrator.

    Compiled with Numba (the regime-map kernel calls it inline); :meth:`EnergyFunction.F_dF_scalar`
    calls the same compiled function, so the adaptive integrator of eq. (14) and the map integrator
    see bit-identical values of F and F' at every x.

    Parameters
    ----------
    x : float
        x = V / r_b^3 > 0.
    breaks, coef : ndarray
        PCHIP breakpoints in ln x and coefficients (4, n-1) of ln F(ln x) (scipy's PPoly layout).
    c_small : ndarray, shape (2,)
        Small-x form [A, c]: F = A x^2 (1 + c x) below the table (A = 3/4 for the incompressible
        gel).
    tail : ndarray, shape (3,)
        Beyond the table: ``[TAIL_ASYMPTOTE, c, d + e]`` for F = c x^(1/2) - (d + e), or
        ``[TAIL_POWER_LAW, a, b]`` for F = a x^b (see the module docstring).
    """
    lx = math.log(x)
    if lx < breaks[0]:
        A, c = c_small[0], c_small[1]
        # 2 A and 3 A are 1.5 and 2.25 exactly for A = 3/4: the incompressible values bit for bit
        return A * x * x * (1.0 + c * x), (2.0 * A) * x + (3.0 * A) * c * x * x
    if lx > breaks[-1]:
        if tail[0] == TAIL_ASYMPTOTE:
            s = math.sqrt(x)
            return tail[1] * s - tail[2], 0.5 * tail[1] / s
        F = tail[1] * x ** tail[2]
        return F, tail[2] * F / x
    i = np.searchsorted(breaks, lx, side="right") - 1
    if i < 0:
        i = 0
    if i > coef.shape[1] - 1:
        i = coef.shape[1] - 1
    t = lx - breaks[i]
    lnF = ((coef[0, i] * t + coef[1, i]) * t + coef[2, i]) * t + coef[3, i]
    dlnF = (3.0 * coef[0, i] * t + 2.0 * coef[1, i]) * t + coef[2, i]
    F = math.exp(lnF)
    return F, F / x * dlnF


class EnergyFunction:
    """Interpolant of the FEM energy function and its derived quantities.

    Build it with :meth:`from_csv`, :meth:`from_arrays` or :func:`load_default`; all methods accept
    scalars or arrays of x > 0 and return arrays of the same shape (floats for scalar input).

    Attributes
    ----------
    x_min, x_max : float
        Range of the table; outside it the asymptotes described in the module docstring apply.
    source : str
        Where the data came from (a path or ``"arrays"``).
    comments : list of str
        The ``#`` header lines of the table (the command that made it).
    b_tail : float
        Fitted large-x exponent of F (the seed predicts 1/2).
    nu : float
        The gel's Poisson ratio (0.5 unless given or named in the header, :func:`parse_nu`).
    small_x : dict
        {q: (A_q, n_q, c_q)}: q = A_q x^n_q (1 + c_q x) below x_min (module docstring).
    """

    def __init__(self, x, f, p, F, h, err_f=None, *, source="arrays", comments=(), asymptote=None,
                 nu=0.5):
        # Contiguous copies: numpy's log on a strided column (a CSV's data.T row) took the SIMD or
        # the scalar loop depending on where its buffer landed, so two processes reading the same
        # table got interpolants 1 ulp apart (seen as serial vs mpirun regime maps differing).
        x = np.ascontiguousarray(x, dtype=float)
        cols = {"f": f, "p": p, "F": F, "h": h}
        cols = {k: np.ascontiguousarray(v, dtype=float) for k, v in cols.items()}
        err = np.zeros_like(x) if err_f is None else np.asarray(err_f, dtype=float)
        _validate(x, cols, err)
        self.source = str(source)
        self.comments = list(comments)
        self.x_table = x
        self.table = cols
        self.err_table = err
        self.x_min = float(x[0])
        self.x_max = float(x[-1])
        lx = np.log(x)
        self._lx_min, self._lx_max = float(lx[0]), float(lx[-1])
        # ln q(ln x) for each quantity, monotone piecewise cubic (scipy PCHIP).
        self._ln = {k: PchipInterpolator(lx, np.log(v), extrapolate=False) for k, v in cols.items()}
        self._dlnF = self._ln["F"].derivative()
        self.nu = float(nu)
        if not 0.0 < self.nu <= 0.5:
            raise ValueError(f"energy table nu must lie in (0, 0.5], got {nu!r}")
        # Small-x form q = A x^n (1 + c_q x), continuous at x_min: A exact (Sneddon) for nu = 1/2,
        # else the line q / x^n through the first two rows.
        self.small_x = {}
        for k, v in cols.items():
            A, n = _SMALL_X[k]
            y0 = float(v[0]) / self.x_min**n
            if self.nu != 0.5:
                y1 = float(v[1]) / float(x[1])**n
                A = y0 - (y1 - y0) / (float(x[1]) - self.x_min) * self.x_min
            self.small_x[k] = (A, n, (float(v[0]) / (A * self.x_min**n) - 1.0) / self.x_min)
        # Large-x power laws, continuous at x_max.
        n = min(TAIL_POINTS, x.size)
        self.b_tail = _fit_power_law(x[-n:], cols["F"][-n:])
        self.a_tail = float(cols["F"][-1]) / self.x_max ** self.b_tail
        self.b_tail_h = _fit_power_law(x[-n:], cols["h"][-n:])
        self.a_tail_h = float(cols["h"][-1]) / self.x_max ** self.b_tail_h
        self._f_over_x_max = float(cols["f"][-1]) / self.x_max
        self._lerr = np.log(np.maximum(err, 0.0) / cols["f"] + 1e-300)
        self.asymptote = None
        if asymptote is not None:
            a = {k: float(asymptote[k]) for k in ("p_inf", "c", "d")}
            xm = self.x_max
            f_a = a["p_inf"] * xm - 2 * a["c"] * math.sqrt(xm) + a["d"]
            F_a = a["c"] * math.sqrt(xm) - a["d"]
            a["e"] = F_a - float(cols["F"][-1])
            a["k"] = (float(cols["f"][-1]) - f_a - a["e"]) / xm
            # F = c x^(1/2) - (d + e) beyond x_max, one constant so every evaluator rounds alike
            a["d_plus_e"] = a["d"] + a["e"]
            self.asymptote = a
            # the local exponent of F at x_max and the power law tangent to F there (reported
            # by repr; F itself follows the asymptote)
            F_m = float(cols["F"][-1])
            self.b_tail = 0.5 * a["c"] * math.sqrt(xm) / F_m
            self.a_tail = F_m / xm ** self.b_tail
            tail = (TAIL_ASYMPTOTE, a["c"], a["d_plus_e"])
        else:
            tail = (TAIL_POWER_LAW, self.a_tail, self.b_tail)
        pp = self._ln["F"]
        self._kernel = (np.ascontiguousarray(pp.x, dtype=float),
                        np.ascontiguousarray(pp.c, dtype=float),
                        np.array([self.small_x["F"][0], self.small_x["F"][2]], dtype=float),
                        np.array(tail, dtype=float))

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_arrays(cls, x, f, p, h, err_f=None, *, F=None, source="arrays"):
        """Build from arrays; F defaults to x p - f (its definition, eq. (12)).

        Parameters
        ----------
        x, f, p, h : array_like
            Table columns: x increasing, all values positive; p = f'(x) = pressure / mu.
        err_f : array_like, optional
            Absolute error estimate of f (zeros if omitted).
        F : array_like, optional
            Driving function; computed from x p - f when omitted.
        """
        x = np.asarray(x, dtype=float)
        f = np.asarray(f, dtype=float)
        p = np.asarray(p, dtype=float)
        F = x * p - f if F is None else np.asarray(F, dtype=float)
        return cls(x, f, p, F, h, err_f, source=source)

    @classmethod
    def from_csv(cls, path):
        """Read and validate a table with columns ``x,f,p,F,h[,err_f,source]``.

        Raises
        ------
        ValueError
            One line naming the problem: missing file, missing column, unparsable or non-finite
            value, non-increasing x, non-positive value.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"energy table not found: {path}")
        comments, rows = [], []
        with open(path, newline="") as fh:
            lines = []
            for line in fh:
                if line.lstrip().startswith("#"):
                    comments.append(line.rstrip("\n"))
                elif line.strip():
                    lines.append(line)
        reader = csv.DictReader(lines)
        header = [h.strip() for h in (reader.fieldnames or [])]
        missing = [c for c in REQUIRED_COLUMNS if c not in header]
        if missing:
            raise ValueError(f"{path.name}: missing column(s) {', '.join(missing)}")
        reader.fieldnames = header
        wanted = list(REQUIRED_COLUMNS) + (["err_f"] if "err_f" in header else [])
        for lineno, row in enumerate(reader, start=2 + len(comments)):
            try:
                rows.append([float(row[c]) for c in wanted])
            except (TypeError, ValueError):
                raise ValueError(f"{path.name}: unparsable number on data line {lineno}") from None
        if not rows:
            raise ValueError(f"{path.name}: no data rows")
        data = np.array(rows)
        cols = dict(zip(wanted, data.T))
        nu = parse_nu(comments)
        return cls(cols["x"], cols["f"], cols["p"], cols["F"], cols["h"], cols.get("err_f"),
                   source=str(path), comments=comments, asymptote=parse_asymptote(comments),
                   nu=0.5 if nu is None else nu)

    # ----------------------------------------------------------------- evaluation
    def _eval(self, name, x):
        x, scalar = _as_positive(x)
        out = np.empty_like(x)
        lo = x < self.x_min
        hi = x > self.x_max
        mid = ~(lo | hi)
        if mid.any():
            out[mid] = np.exp(self._ln[name](np.log(x[mid])))
        if lo.any():
            A, n, c = self.small_x[name]
            out[lo] = A * x[lo] ** n * (1.0 + c * x[lo])
        if hi.any():
            out[hi] = self._tail(name, x[hi])
        return out.item() if scalar else out

    def _tail(self, name, x):
        if name == "h":
            return self.a_tail_h * x ** self.b_tail_h
        a = self.asymptote
        if a is not None:
            s = np.sqrt(x)
            if name == "F":
                return a["c"] * s - a["d_plus_e"]
            if name == "p":
                return a["p_inf"] - a["c"] / s + a["k"]
            return (a["p_inf"] + a["k"]) * x - 2 * a["c"] * s + a["d"] + a["e"]
        F = self.a_tail * x ** self.b_tail
        if name == "F":
            return F
        if name == "h":
            return self.a_tail_h * x ** self.b_tail_h
        b = self.b_tail
        # (f/x)' = F/x^2  =>  f/x = f(x_max)/x_max + a (x^(b-1) - x_max^(b-1)) / (b - 1)
        f = x * (self._f_over_x_max
                 + self.a_tail * (x ** (b - 1.0) - self.x_max ** (b - 1.0)) / (b - 1.0))
        return f if name == "f" else (f + F) / x

    def f(self, x):
        """Dimensionless elastic energy f(x), U_e = mu r_b^3 f (eq. (7))."""
        return self._eval("f", x)

    def p(self, x):
        """Pressure over shear modulus, p / mu = f'(x)."""
        return self._eval("p", x)

    def F(self, x):
        """Driving function F(x) = x f'(x) - f(x) of eqs. (12)-(16)."""
        return self._eval("F", x)

    def h(self, x):
        """Apex height of the cavity over its basal radius r_b."""
        return self._eval("h", x)

    def dF(self, x):
        """F'(x): derivative of the interpolant (C^1, PCHIP), used as the integrators' Jacobian."""
        x, scalar = _as_positive(x)
        out = np.empty_like(x)
        lo = x < self.x_min
        hi = x > self.x_max
        mid = ~(lo | hi)
        if mid.any():
            lx = np.log(x[mid])
            out[mid] = np.exp(self._ln["F"](lx)) / x[mid] * self._dlnF(lx)
        if lo.any():
            A, _, c = self.small_x["F"]
            out[lo] = (2.0 * A) * x[lo] + (3.0 * A) * c * x[lo] ** 2
        if hi.any():
            if self.asymptote is not None:
                out[hi] = 0.5 * self.asymptote["c"] / np.sqrt(x[hi])
            else:
                out[hi] = self.b_tail * self.a_tail * x[hi] ** (self.b_tail - 1.0)
        return out.item() if scalar else out

    def err_f(self, x):
        """Error estimate of f at x: the table's relative error interpolated in ln x, times f."""
        x, scalar = _as_positive(x)
        lx = np.clip(np.log(x), self._lx_min, self._lx_max)
        rel = np.exp(np.interp(lx, np.log(self.x_table), self._lerr))
        out = np.where(rel < 1e-200, 0.0, rel) * self._eval("f", x)
        return out.item() if scalar else out

    def inverse_F(self, value):
        """The x > 0 with F(x) = value (F is increasing). Used for the onset M F(V*) = 1.

        Parameters
        ----------
        value : float or array_like
            Positive target values of F.
        """
        v = np.atleast_1d(np.asarray(value, dtype=float))
        if not np.all(np.isfinite(v) & (v > 0)):
            raise ValueError("inverse_F needs finite values > 0")
        out = np.empty_like(v)
        Fmax = float(self.table["F"][-1])
        for i, target in enumerate(v):
            if target >= Fmax:
                a = self.asymptote
                if a is not None:  # c sqrt(x) - (d + e) = target
                    out[i] = ((target + a["d_plus_e"]) / a["c"]) ** 2
                else:
                    out[i] = (target / self.a_tail) ** (1.0 / self.b_tail)
                continue
            lt = math.log(target)

            def g(lx):
                return math.log(self.F_dF_scalar(math.exp(lx))[0]) - lt

            # bracket below x_max: F = A x^2 (1 + c x) decreases to 0 as x -> 0
            lo = self._lx_min
            while g(lo) > 0.0:
                lo -= 2.0 * (self._lx_max - self._lx_min) + 1.0
            out[i] = math.exp(brentq(g, lo, self._lx_max, xtol=1e-14, rtol=1e-15))
        return float(out[0]) if np.ndim(value) == 0 else out.reshape(np.shape(value))

    def F_dF_scalar(self, x):
        """(F(x), F'(x)) for one float x > 0 (the ODE right-hand side), from :func:`F_dF_kernel`.

        The same compiled evaluator the regime-map integrator inlines, so both integrators of
        eq. (14) use one definition of F, including its large-x asymptote.
        """
        return F_dF_kernel(x, *self._kernel)

    def kernel_data(self):
        """The arguments after x of :func:`F_dF_kernel` describing this F.

        Returns
        -------
        tuple
            (breaks, coef, c_small, tail): PCHIP breakpoints in ln x, the coefficients (4, n-1) of
            ln F(ln x) in scipy's PPoly layout, the small-x form [A_F, c_F] and the large-x form
            (``[TAIL_ASYMPTOTE, c, d + e]`` or ``[TAIL_POWER_LAW, a, b]``).
        """
        return self._kernel

    def warn_beyond_table(self, x, where):
        """Warn (:class:`biofilm.validate.RangeWarning`) if any ``x`` exceeds the table's x_max.

        Beyond x_max F and h come from the large-x form (module docstring), not from the table;
        ``where`` names what reached it (e.g. ``"the trajectory at H=0.1, M=10"``). Returns the
        largest x.
        """
        x = np.asarray(x, dtype=float)
        top = float(np.nanmax(x)) if x.size else math.nan
        if top > self.x_max:
            warnings.warn(f"{where} reaches x = V / r_b^3 = {top:.4g}, beyond the f table's "
                          f"x_max = {self.x_max:g}: F and h there come from the large-x asymptote",
                          RangeWarning, stacklevel=2)
        return top

    def __repr__(self):
        return (f"EnergyFunction(source={self.source!r}, n={self.x_table.size}, "
                f"x in [{self.x_min:g}, {self.x_max:g}], F ~ x^{self.b_tail:.3f} beyond)")


_ASYMPTOTE = re.compile(r"^#\s*asymptote\b.*?p_inf=(\S+)\s+c=(\S+)\s+d=(\S+)")


def parse_asymptote(comments):
    """The large-x asymptote {p_inf, c, d} from a table's ``# asymptote ...`` line, or None."""
    for line in comments:
        m = _ASYMPTOTE.match(line)
        if m:
            try:
                return dict(zip(("p_inf", "c", "d"), map(float, m.groups())))
            except ValueError:
                raise ValueError(f"unparsable asymptote line: {line!r}") from None
    return None


def parse_nu(comments):
    """The Poisson ratio named on a table's first header line (``... nu = 0.25``), or None."""
    for line in comments[:1]:
        m = re.search(r"\bnu = ([0-9.eE+-]+)", line)
        if m:
            try:
                return float(m.group(1).rstrip("."))
            except ValueError:
                raise ValueError(f"unparsable nu on the header line: {line!r}") from None
    return None


def _as_positive(x):
    arr = np.asarray(x, dtype=float)
    scalar = arr.ndim == 0
    arr = np.atleast_1d(arr)
    if not np.all(arr > 0) or not np.all(np.isfinite(arr)):
        raise ValueError("x = V / r_b^3 must be finite and > 0")
    return arr, scalar


def _validate(x, cols, err):
    if x.ndim != 1 or x.size < 4:
        raise ValueError("energy table needs at least 4 rows")
    for name, v in [("x", x)] + list(cols.items()) + [("err_f", err)]:
        if v.shape != x.shape:
            raise ValueError(f"energy table column {name} has {v.size} values, x has {x.size}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"energy table column {name} has non-finite values")
    if not np.all(np.diff(x) > 0):
        i = int(np.argmin(np.diff(x) > 0))
        raise ValueError(f"energy table x is not strictly increasing at row {i + 1}")
    for name, v in [("x", x)] + list(cols.items()):
        if not np.all(v > 0):
            i = int(np.argmin(v > 0))
            raise ValueError(f"energy table column {name} is not positive at row {i} (x={x[i]:g})")
    if np.any(err < 0):
        raise ValueError("energy table column err_f has negative values")


@functools.lru_cache(maxsize=None)
def _load_cached(path, mtime):
    return EnergyFunction.from_csv(path)


def load_default(path=None, nu=None):
    """A shipped FEM table as an :class:`EnergyFunction`: by default the incompressible gel's
    ``continuum/data/f_table.csv``; ``nu=0.25`` the particle gel's ``f_table_nu0.25.csv``
    (:data:`SHIPPED_TABLES`).

    The environment variable ``BIOFILM_F_TABLE`` (a path) overrides the incompressible table, e.g. to
    compare a refined FEM table without replacing the shipped one; ``path`` overrides either. Cached
    per (path, modification time), so a table rewritten during a session is re-read.

    Parameters
    ----------
    path : str or Path, optional
        A table to read instead of a shipped one; with ``nu`` its header must name the same nu.
    nu : float, optional
        The gel's Poisson ratio: one of the keys of :data:`SHIPPED_TABLES` (default 0.5).

    Raises
    ------
    ValueError
        If no table is shipped for ``nu``, the table's header names another nu, or the table is
        missing or malformed (one line naming the problem).
    """
    if nu is not None:
        if isinstance(nu, bool) or not isinstance(nu, (int, float, np.floating)) or not math.isfinite(nu):
            raise ValueError(f"nu must be a finite number, got {nu!r}")
        if path is None and float(nu) not in SHIPPED_TABLES:
            shipped = ", ".join(f"{v:g}" for v in SHIPPED_TABLES)
            raise ValueError(f"no f(x) table is shipped for nu = {nu!r} (shipped: {shipped}; "
                             f"`biofilm f-table --nu NU --out FILE` makes one, read with path=FILE)")
    want = 0.5 if nu is None else float(nu)
    if path is None:
        path = (os.environ.get(TABLE_ENV) or DEFAULT_TABLE) if want == 0.5 else SHIPPED_TABLES[want]
    path = Path(path).resolve()
    if not path.is_file():
        raise ValueError(f"energy table not found: {path} (it is made by `biofilm f-table`)")
    ef = _load_cached(str(path), path.stat().st_mtime_ns)
    if nu is not None and ef.nu != want:
        raise ValueError(f"energy table {path.name} is for nu = {ef.nu:g}, asked for nu = {nu!r}")
    return ef
