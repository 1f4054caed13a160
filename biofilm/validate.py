"""Input checks shared by the API and the CLI.

Every check raises ``ValueError`` with a one-line message; the CLI prints it as ``error: <message>``
and exits with status 2, so the API and the command line report bad input identically.
"""

import math

__all__ = ["finite", "positive", "non_negative", "in_range", "integer", "choice"]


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


def integer(name, value, minimum=None):
    """Return ``value`` as int, optionally requiring value >= minimum."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an integer, got {value!r}") from None
    if v != value and not (isinstance(value, str) and str(v) == value.strip()):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return v


def choice(name, value, options):
    """Return ``value`` if it is one of ``options``."""
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(str, options))}; got {value!r}")
    return value
