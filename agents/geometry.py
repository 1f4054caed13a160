"""Closest points between centre-line segments and between a point and a segment.

A cell's centre line is the segment ``c + s n``, ``s`` in ``[-l/2, l/2]``. The returned parameters are
the signed arclength positions ``s_r`` of the contact point from the cell centre used by the moments
of eqs. (2), (5) and (6).
"""

import numba as nb
import numpy as np

__all__ = ["segment_segment", "point_segment", "segment_distance"]

# Below this value of 1 - (n1.n2)^2 the two axes are treated as parallel: the closest pair is then not
# unique and we take the middle of the overlap, so that equal neighbours exert no spurious torque.
PARALLEL_EPS = 1.0e-12


@nb.njit(cache=True, inline="always")
def _clamp(x, lo, hi):
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@nb.njit(cache=True)
def segment_segment(c1x, c1y, c1z, n1x, n1y, n1z, h1, c2x, c2y, c2z, n2x, n2y, n2z, h2,
                    as_parallel=False):
    """Closest points of two segments ``c1 + s n1`` (|s| <= h1) and ``c2 + t n2`` (|t| <= h2).

    Parameters
    ----------
    c1x, ..., h2 : float
        Centres, unit directions and half-lengths of the two segments.
    as_parallel : bool
        Treat the segments as parallel (middle of the overlap of the projections onto axis 1);
        used by :func:`agents.contacts.cell_cell_contact` for nearly parallel cells.

    Returns
    -------
    s, t : float
        Arclength parameters of the closest points; for parallel overlapping segments the middle of
        the overlap (any point of it is a minimiser).
    """
    rx = c1x - c2x
    ry = c1y - c2y
    rz = c1z - c2z
    b = n1x * n2x + n1y * n2y + n1z * n2z
    c = n1x * rx + n1y * ry + n1z * rz
    f = n2x * rx + n2y * ry + n2z * rz
    denom = 1.0 - b * b
    if denom > PARALLEL_EPS and not as_parallel:
        s = _clamp((b * f - c) / denom, -h1, h1)
    else:
        # Projections of segment 2's ends onto axis 1 are b*(+-h2) - c.
        lo = min(-b * h2 - c, b * h2 - c)
        hi = max(-b * h2 - c, b * h2 - c)
        if hi < -h1:
            s = -h1
        elif lo > h1:
            s = h1
        else:
            s = 0.5 * (max(lo, -h1) + min(hi, h1))
    t = b * s + f
    if t < -h2:
        t = -h2
        s = _clamp(b * t - c, -h1, h1)
    elif t > h2:
        t = h2
        s = _clamp(b * t - c, -h1, h1)
    return s, t


@nb.njit(cache=True)
def point_segment(px, py, pz, cx, cy, cz, nx, ny, nz, h):
    """Arclength parameter ``s`` (|s| <= h) of the point of segment ``c + s n`` closest to ``p``."""
    return _clamp(nx * (px - cx) + ny * (py - cy) + nz * (pz - cz), -h, h)


def segment_distance(c1, n1, l1, c2, n2, l2):
    """Python convenience: shortest distance vector ``d`` (from segment 2 to 1) and ``s, t``."""
    s, t = segment_segment(c1[0], c1[1], c1[2], n1[0], n1[1], n1[2], 0.5 * l1,
                           c2[0], c2[1], c2[2], n2[0], n2[1], n2[2], 0.5 * l2)
    d = (np.asarray(c1) + s * np.asarray(n1)) - (np.asarray(c2) + t * np.asarray(n2))
    return d, s, t
