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

The regime map over (M, H) lives in ``continuum.regime_map``-style functions below; the compiled
kernel that integrates a whole grid is in :mod:`continuum.growth`.
"""

import numpy as np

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
