"""Cell lists: points binned into a uniform 3D grid by a counting sort, O(N) to build and to query.

A grid is described by its origin, bin size ``h`` and shape; ``start``/``order`` list the points of bin
``b`` as ``order[start[b]:start[b + 1]]``. Two objects closer than ``h`` are in the same or adjacent
bins, so a query visits the 27 bins around a point. Points outside the grid are not binned (they are
farther than ``h`` from everything that is).
"""

import math

import numba as nb
import numpy as np


class Grid:
    """Geometry of a uniform grid covering a set of points with a margin of one bin.

    Parameters
    ----------
    points : array (N, 3)
        The points that must lie inside.
    h : float
        Bin size (>= the largest interaction range between binned objects).
    """

    def __init__(self, points, h):
        lo = points.min(axis=0) - h
        hi = points.max(axis=0) + h
        self.h = float(h)
        self.origin = lo.astype(np.float64)
        self.shape = np.maximum(np.ceil((hi - lo) / h).astype(np.int64) + 1, 1)

    def params(self):
        """(origin, h, shape) as kernel arguments."""
        return self.origin, self.h, self.shape


@nb.njit(cache=True)
def bin_of(x, y, z, origin, h, shape):
    """Flat bin index of a point, or -1 outside the grid."""
    i = int(math.floor((x - origin[0]) / h))
    j = int(math.floor((y - origin[1]) / h))
    k = int(math.floor((z - origin[2]) / h))
    if i < 0 or j < 0 or k < 0 or i >= shape[0] or j >= shape[1] or k >= shape[2]:
        return -1
    return i + shape[0] * (j + shape[1] * k)


@nb.njit(cache=True)
def build_cell_list(points, origin, h, shape):
    """Counting sort of points into bins.

    Returns
    -------
    start : int array (nbins + 1,)
    order : int array (N,) point indices sorted by bin (points outside the grid at the end)
    """
    n = points.shape[0]
    nbins = shape[0] * shape[1] * shape[2]
    bins = np.empty(n, dtype=np.int64)
    counts = np.zeros(nbins + 1, dtype=np.int64)
    for p in range(n):
        b = bin_of(points[p, 0], points[p, 1], points[p, 2], origin, h, shape)
        if b < 0:
            b = nbins
        bins[p] = b
        counts[b] += 1
    start = np.zeros(nbins + 2, dtype=np.int64)
    for b in range(nbins + 1):
        start[b + 1] = start[b] + counts[b]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for p in range(n):
        b = bins[p]
        order[fill[b]] = p
        fill[b] += 1
    return start[:-1], order


@nb.njit(cache=True)
def bin_coords(x, y, z, origin, h):
    """Integer bin coordinates of a point (may lie outside the grid)."""
    return (int(math.floor((x - origin[0]) / h)), int(math.floor((y - origin[1]) / h)),
            int(math.floor((z - origin[2]) / h)))
