"""Regimes of the growth model, defined by which terms of eq. (14) balance.

Eq. (14) in units of the initial defect r_i reads

    H dr/dV  =  M F(V / r^3) / V  -  1 / (V r)
    friction    elastic drive        adhesion (toughness)

with the constraint dr/dV >= 0 (r >= 1, the interface never heals). Whenever the interface moves,
the elastic drive is shared between the two resisting terms, so the *friction fraction*

    phi = (H dr/dV) / (M F / V) = 1 - 1 / (M F r)                        (0 <= phi < 1)

measures which of them dominates. The three regimes of Supplementary Notes 2 are

``cavitation``
    the constraint is active: r = 1 and M F r <= 1, so dr/dV = 0 (the gel does not delaminate;
    local exponent 0);
``delamination``
    0 <= phi < 1/2: adhesion takes most of the drive, the quasi-static Griffith balance (15)
    holds to leading order (r ~ V^(2/5) while x << 1);
``friction-limited``
    phi >= 1/2: friction takes most of the drive, balance (16) (r ~ V^(1/5) while x >> 1,
    r ~ V^(2/7) while x << 1).

The threshold 1/2 is where the friction and adhesion terms are equal. The exponents are a
consequence, not the definition: a run can be friction-limited while its exponent is still in
transit between 2/7 and 1/5.

This module only defines the regimes (it imports nothing from the rest of the model); the regime
map over (M, H) is :mod:`continuum.model.regime_map`. ``RegimeMap``, ``regime_map``, ``grid_axis``,
``final_states`` and the ``DEFAULT_*`` grid constants are re-exported here from it on first access.
"""

import numpy as np

__all__ = ["CAVITATION", "DELAMINATION", "FRICTION_LIMITED", "REGIMES", "PHI_FRICTION",
           "friction_fraction", "classify", "regime_code"]

CAVITATION = "cavitation"
DELAMINATION = "delamination"
FRICTION_LIMITED = "friction-limited"
REGIMES = (CAVITATION, DELAMINATION, FRICTION_LIMITED)

#: Friction fraction at and above which a point is friction-limited (friction term = adhesion term).
PHI_FRICTION = 0.5


def friction_fraction(M, F, r):
    """Share of the elastic drive of eq. (14) taken by the friction term, phi = 1 - 1/(M F r).

    Parameters
    ----------
    M : float or array_like
        Dimensionless modulus.
    F : float or array_like
        Driving function F(V / r^3).
    r : float or array_like
        Basal radius in units of r_i.

    Returns
    -------
    ndarray
        phi clipped to [0, 1]; 0 when the interface is pinned (M F r <= 1).
    """
    drive = np.asarray(M, dtype=float) * np.asarray(F, dtype=float) * np.asarray(r, dtype=float)
    with np.errstate(divide="ignore"):
        return np.clip(1.0 - 1.0 / drive, 0.0, 1.0)


def classify(M, F, r):
    """Regime label(s) from the balance of the terms of eq. (14).

    Parameters
    ----------
    M, F, r : float or array_like
        As in :func:`friction_fraction`. A point is pinned (cavitation) when r == 1 exactly and
        M F r <= 1; the integrators keep r exactly 1 on the constrained branch.

    Returns
    -------
    ndarray of str
        ``cavitation``, ``delamination`` or ``friction-limited`` per point.
    """
    M, F, r = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (M, F, r)))
    pinned = (r <= 1.0) & (M * F * r <= 1.0)
    phi = friction_fraction(M, F, r)
    out = np.where(phi >= PHI_FRICTION, FRICTION_LIMITED, DELAMINATION).astype(object)
    out[pinned] = CAVITATION
    return out.astype(str)


def regime_code(labels):
    """Integer codes 0, 1, 2 for cavitation, delamination, friction-limited (for plots)."""
    labels = np.asarray(labels)
    out = np.full(labels.shape, -1, dtype=int)
    for i, name in enumerate(REGIMES):
        out[labels == name] = i
    return out


# The map's names are also reachable as regimes.<name> (the CLI, studies and benchmarks ask for them
# there). Resolved lazily so that importing this module imports nothing of growth or regime_map:
# growth imports regimes, regime_map imports growth, one direction.
_MAP_NAMES = ("RegimeMap", "regime_map", "grid_axis", "final_states", "DEFAULT_M_RANGE",
              "DEFAULT_H_RANGE", "DEFAULT_V_F", "DEFAULT_N", "MAP_RTOL", "MAP_ATOL", "MAX_N",
              "check_map_inputs")


def __getattr__(name):
    if name in _MAP_NAMES:
        from continuum.model import regime_map as _map

        return getattr(_map, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
