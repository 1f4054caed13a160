"""Input checks shared by the API and the CLI.

Every check raises ``ValueError`` with a one-line message; the CLI prints it as ``error: <message>``
and exits with status 2, so the API and the command line report bad input identically.

An input that is valid but lies outside the range where the model is calibrated or tabulated (agarose
outside the rheology's 0.1-3 %, x beyond the f table) is not an error: :func:`warn_outside` issues a
:class:`RangeWarning` through :mod:`warnings`; the CLI prints each as one line ``warning: ...`` on
stderr and lists them under ``"warnings"`` in its JSON.
"""

import math
import warnings

__all__ = ["finite", "positive", "non_negative", "in_range", "at_most", "integer", "choice",
           "RangeWarning", "warn_outside"]


class RangeWarning(UserWarning):
    """A valid input outside the calibrated or tabulated range: the result is an extrapolation."""


def warn_outside(name, value, lo, hi, what):
    """Warn (:class:`RangeWarning`) when ``value`` lies outside [lo, hi]; return True if it does.

    ``what`` says what the range is, e.g. ``"the agarose rheology's calibrated range"``.
    """
    v = float(value)
    if lo <= v <= hi:
        return False
    warnings.warn(f"{name} = {value!r} lies outside {what} [{lo:g}, {hi:g}]: extrapolated",
                  RangeWarning, stacklevel=2)
    return True


def finite(name, value):
    """Return ``float(value)`` or raise ValueError if it is not a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive(name, value):
    """Return ``value`` as float, requiring value > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name, value):
    """Return ``value`` as float, requiring value >= 0."""
    v = finite(name, value)
    if v < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v


def in_range(name, value, lo, hi, *, lo_open=False, hi_open=False):
    """Return ``value`` as float, requiring it to lie in the interval [lo, hi] (ends open on request)."""
    v = finite(name, value)
    below = v <= lo if lo_open else v < lo
    above = v >= hi if hi_open else v > hi
    if below or above:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ValueError(f"{name} must lie in {left}{lo}, {hi}{right}, got {value!r}")
    return v


def at_most(name, value, maximum):
    """Return ``value`` as float, requiring a finite value <= maximum."""
    v = finite(name, value)
    if v > maximum:
        raise ValueError(f"{name} must be <= {maximum:g}, got {value!r}")
    return v


def integer(name, value, minimum=None, maximum=None):
    """Return ``value`` as int, optionally requiring value >= minimum."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    try:
        v = int(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: int(inf)
        raise ValueError(f"{name} must be an integer, got {value!r}") from None
    if v != value and not (isinstance(value, str) and str(v) == value.strip()):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    if maximum is not None and v > maximum:
        raise ValueError(f"{name} must be <= {maximum}, got {value!r}")
    return v


def choice(name, value, options):
    """Return ``value`` if it is one of ``options``."""
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(str, options))}; got {value!r}")
    return value
