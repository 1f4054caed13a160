"""Neighbour lists: which cell-cell and cell-gel pairs the force kernels look at.

Cell lists. Points are binned into a uniform 3D grid by a counting sort (:func:`build_cell_list`,
O(N) to build and to query): a grid is its origin, bin size ``h`` and shape, and ``start``/``order``
list the points of bin ``b`` as ``order[start[b]:start[b + 1]]``. Two objects closer than ``h`` are
in the same or adjacent bins, so a query visits the 27 bins around a point; points outside the grid
are not binned (they are farther than ``h`` from everything that is). :func:`grid_for` sizes the
grid by the contact range of the cells.

Verlet lists. :func:`build_lists` searches the bins once for every pair closer than its range plus
a *skin* (the buffer; 0.6 um in :class:`agents.dynamics.Dynamics`) and stores the pairs in CSR form
with sorted rows: ``cc`` (cell -> cells, symmetric, with ``cc_mirror`` the slot of the reverse
pair), ``cg`` (cell -> gel particles) and ``gc`` (mobile gel particle -> cells, with ``gc_src`` the
slot of the same pair in ``cg``). The force kernels apply the exact contact test to every listed
pair, so a list only has to be a superset of the pairs in contact; since the rows are sorted, the
summation order - hence every bit of the forces - does not depend on when, or with which skin, the
lists were built.

Rebuild rule. The lists remember the state they were built for (the reference). They stay valid
while no body can have crossed the skin since: every point of a cell's centre line has moved by at
most ``h_i = |dc| + (l/2) |dn| + |n| |dl| / 2`` and a gel particle by ``|dg|``, and the lists hold
while ``2 max h < skin`` and ``max h + max |dg| < skin`` (:func:`lists_still_valid`); the set of
mobile gel particles must also be the one they were built for. Otherwise they are rebuilt.

Carry-over across divisions. A division keeps daughter 1 in the mother's row and appends daughter
2, both inside the mother's envelope, so :func:`lists_after_division` derives the new lists from
the old ones without a search; each daughter starts with a *slack*, the part of the skin her
mother had already used plus the distance of her centre line from her mother's, and validity
becomes :func:`lists_still_valid_with_slack` (the same bound with ``slack_i + h_i``).

The search runs threaded above :data:`agents.threads.PARALLEL_ABOVE` cells; any thread count
gives the same lists.
"""

import math

import numba as nb
import numpy as np

from agents.geometry import point_segment, segment_segment
from agents.threads import named_twin, use_threads

__all__ = ["LIST_CAPACITY", "NeighbourList", "bin_coords", "bin_of", "build_cell_list", "build_lists",
           "grid_for", "lists_after_division", "lists_still_valid", "lists_still_valid_with_slack"]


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


@nb.njit(cache=True)
def grid_for(cpos, clen, R, R_gel, has_gel):
    """Origin, bin size and shape of a grid over the cells whose bins exceed the contact range:
    cell-cell (``l_max + 2R``) without gel, cell-gel (``l_max/2 + R + R_gel``) with it."""
    lmax = 0.0
    for i in range(clen.shape[0]):
        lmax = max(lmax, clen[i])
    h = lmax + 2.0 * R
    if has_gel:
        h = 0.5 * lmax + R + R_gel
    origin = np.empty(3)
    shape = np.empty(3, dtype=np.int64)
    for d in range(3):
        lo = cpos[0, d]
        hi = cpos[0, d]
        for i in range(cpos.shape[0]):
            lo = min(lo, cpos[i, d])
            hi = max(hi, cpos[i, d])
        origin[d] = lo - h
        shape[d] = int(math.ceil((hi - lo + 2.0 * h) / h)) + 1
    return origin, h, shape


@nb.njit(cache=True)
def _sort_rows(start, nbr):
    """Sort every CSR row ascending (insertion sort: rows are short)."""
    for i in range(start.shape[0] - 1):
        lo = start[i]
        hi = start[i + 1]
        for a in range(lo + 1, hi):
            v = nbr[a]
            b = a - 1
            while b >= lo and nbr[b] > v:
                nbr[b + 1] = nbr[b]
                b -= 1
            nbr[b + 1] = v


@nb.njit(cache=True)
def _unit(cori, i):
    """Unit direction and norm of row i (orientations inside an RKC stage are not renormalised)."""
    x, y, z = cori[i, 0], cori[i, 1], cori[i, 2]
    norm = math.sqrt(x * x + y * y + z * z)
    return x / norm, y / norm, z / norm, norm


@nb.njit(cache=True)
def _segment_gap2(cpos, cori, clen, i, j):
    """Squared distance between the centre lines ``c + s n``, ``|s| <= l/2``, of cells i and j (the
    geometric segments, exact also when n is not of unit length)."""
    ax, ay, az, na = _unit(cori, i)
    bx, by, bz, nb_ = _unit(cori, j)
    s, t = segment_segment(cpos[i, 0], cpos[i, 1], cpos[i, 2], ax, ay, az, 0.5 * clen[i] * na,
                           cpos[j, 0], cpos[j, 1], cpos[j, 2], bx, by, bz, 0.5 * clen[j] * nb_)
    dx = cpos[i, 0] + s * ax - cpos[j, 0] - t * bx
    dy = cpos[i, 1] + s * ay - cpos[j, 1] - t * by
    dz = cpos[i, 2] + s * az - cpos[j, 2] - t * bz
    return dx * dx + dy * dy + dz * dz


@nb.njit(cache=True)
def _point_gap2(px, py, pz, cpos, cori, clen, i):
    """Squared distance from a point to the centre line of cell i (as :func:`_segment_gap2`)."""
    ax, ay, az, na = _unit(cori, i)
    s = point_segment(px, py, pz, cpos[i, 0], cpos[i, 1], cpos[i, 2], ax, ay, az,
                      0.5 * clen[i] * na)
    dx = cpos[i, 0] + s * ax - px
    dy = cpos[i, 1] + s * ay - py
    dz = cpos[i, 2] + s * az - pz
    return dx * dx + dy * dy + dz * dz


@nb.njit(cache=True)
def _neighbour_bin_span(bi, bj, bk, a, shape, start):
    """(first, end) into the binned order of neighbour bin ``a`` (0..26) of bin (bi, bj, bk);
    an empty span for a bin outside the grid."""
    ii = bi + a % 3 - 1
    jj = bj + (a // 3) % 3 - 1
    kk = bk + a // 9 - 1
    if ii < 0 or jj < 0 or kk < 0 or ii >= shape[0] or jj >= shape[1] or kk >= shape[2]:
        return 0, 0
    b = ii + shape[0] * (jj + shape[1] * kk)
    return start[b], start[b + 1]


@nb.njit(cache=True)
def _with_skin(origin, h, shape, skin):
    """The grid (origin, h, shape) of :func:`grid_for` with bins of ``h + skin`` and grown by
    ``skin`` on every side, so that it holds every body within range plus skin of a cell (with
    the margin h alone, particles in the skin band below the lowest cells were not binned, hence
    not listed). Finer bins, each cell visiting only those within its own range, made the search
    slower (16.3 against 14.9 ms at 4226 cells, two threads): its cost is the range tests of the
    pairs found, not the bins' scan."""
    low = np.empty(3)
    grown = np.empty(3, dtype=np.int64)
    for d in range(3):
        low[d] = origin[d] - skin
        grown[d] = int(math.ceil((shape[d] * h + 2.0 * skin) / (h + skin)))
    return low, h + skin, grown


def _candidates(cpos, cori, clen, gpos, R, R_gel, skin, use_lists, cap_cc, cap_cg):
    """For every cell i, the cells j > i and the gel particles within range (see
    :func:`build_lists`), into fixed-capacity rows: ``cc_count[i]`` cells in ``cc_buf[i, :]``,
    ``cg_count[i]`` particles in ``cg_buf[i, :]``. A count above the capacity means the row was cut
    (the caller retries with a larger one). Rows are independent: compiled threaded as well."""
    n = cpos.shape[0]
    m = gpos.shape[0]
    origin, h, shape = grid_for(cpos, clen, R, R_gel, False)
    origin, h, shape = _with_skin(origin, h, shape, skin)
    cstart, corder = build_cell_list(cpos, origin, h, shape)
    g_origin, g_h, g_shape = grid_for(cpos, clen, R, R_gel, True)
    g_origin, g_h, g_shape = _with_skin(g_origin, g_h, g_shape, skin)
    gstart_bins, gorder = build_cell_list(gpos, g_origin, g_h, g_shape)
    cc_count = np.zeros(n, dtype=np.int64)
    cc_buf = np.empty((n, cap_cc), dtype=np.int64)
    cg_count = np.zeros(n, dtype=np.int64)
    cg_buf = np.empty((n, cap_cg), dtype=np.int64)
    # rows i and n-1-i together: only j > i gets the segment test (see _assemble_lists)
    for r in nb.prange((n + 1) // 2):
        for side in range(2):
            i = np.int64(r) if side == 0 else n - 1 - np.int64(r)  # (a parfor index is unsigned)
            if side == 1 and i == np.int64(r):
                continue
            li = clen[i]
            c = 0
            bi, bj, bk = bin_coords(cpos[i, 0], cpos[i, 1], cpos[i, 2], origin, h)
            for a in range(27 if use_lists else 1):
                if use_lists:
                    c_lo, c_hi = _neighbour_bin_span(bi, bj, bk, a, shape, cstart)
                else:
                    c_lo, c_hi = 0, n
                for q in range(c_lo, c_hi):
                    j = corder[q] if use_lists else q
                    if j <= i:
                        continue
                    if use_lists:
                        reach = 0.5 * (li + clen[j]) + 2.0 * R + skin
                        dx = cpos[i, 0] - cpos[j, 0]
                        dy = cpos[i, 1] - cpos[j, 1]
                        dz = cpos[i, 2] - cpos[j, 2]
                        if dx * dx + dy * dy + dz * dz >= reach * reach:
                            continue
                        if _segment_gap2(cpos, cori, clen, i, j) >= (2.0 * R + skin) ** 2:
                            continue
                    if c < cap_cc:
                        cc_buf[i, c] = j
                    c += 1
            cc_count[i] = c
            c = 0
            bi, bj, bk = bin_coords(cpos[i, 0], cpos[i, 1], cpos[i, 2], g_origin, g_h)
            for a in range((27 if use_lists else 1) if m > 0 else 0):
                if use_lists:
                    g_lo, g_hi = _neighbour_bin_span(bi, bj, bk, a, g_shape, gstart_bins)
                else:
                    g_lo, g_hi = 0, m
                for q in range(g_lo, g_hi):
                    g = gorder[q] if use_lists else q
                    if use_lists:
                        reach = 0.5 * li + R + R_gel + skin
                        dx = cpos[i, 0] - gpos[g, 0]
                        dy = cpos[i, 1] - gpos[g, 1]
                        dz = cpos[i, 2] - gpos[g, 2]
                        if dx * dx + dy * dy + dz * dz >= reach * reach:
                            continue
                        if (_point_gap2(gpos[g, 0], gpos[g, 1], gpos[g, 2], cpos, cori, clen, i)
                                >= (R + R_gel + skin) ** 2):
                            continue
                    if c < cap_cg:
                        cg_buf[i, c] = g
                    c += 1
            cg_count[i] = c
    return cc_count, cc_buf, cg_count, cg_buf


@nb.njit(cache=True)
def _lists_from_candidates(m, mobile, cc_count, cc_buf, cg_count, cg_buf):
    """The CSR lists of :func:`build_lists` from the rows of :func:`_candidates`."""
    n = cc_count.shape[0]
    nmob = mobile.shape[0]
    cc_start = np.zeros(n + 1, dtype=np.int64)
    cg_start = np.zeros(n + 1, dtype=np.int64)
    n_up = 0
    for i in range(n):
        n_up += cc_count[i]
        cg_start[i + 1] = cg_start[i] + cg_count[i]
    up_i = np.empty(n_up, dtype=np.int64)
    up_j = np.empty(n_up, dtype=np.int64)
    cg_nbr = np.empty(cg_start[n], dtype=np.int64)
    k = 0
    for i in range(n):
        for c in range(cc_count[i]):
            up_i[k] = i
            up_j[k] = cc_buf[i, c]
            k += 1
        for c in range(cg_count[i]):
            cg_nbr[cg_start[i] + c] = cg_buf[i, c]
    # the symmetric cell-cell list from the pairs i < j
    for p in range(n_up):
        cc_start[up_i[p] + 1] += 1
        cc_start[up_j[p] + 1] += 1
    for i in range(n):
        cc_start[i + 1] += cc_start[i]
    fill_cc = cc_start[:-1].copy()
    cc_nbr = np.empty(cc_start[n], dtype=np.int64)
    for p in range(n_up):
        i = up_i[p]
        j = up_j[p]
        cc_nbr[fill_cc[i]] = j
        fill_cc[i] += 1
        cc_nbr[fill_cc[j]] = i
        fill_cc[j] += 1
    _sort_rows(cc_start, cc_nbr)
    _sort_rows(cg_start, cg_nbr)
    # cc is symmetric (the range test is): mirror[q] is the slot of (j, i) in row j for (i, j) at q
    cc_mirror = np.empty(cc_nbr.shape[0], dtype=np.int64)
    for i in range(n):
        for q in range(cc_start[i], cc_start[i + 1]):
            j = cc_nbr[q]
            lo = cc_start[j]
            hi = cc_start[j + 1]
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if cc_nbr[mid] <= i:
                    lo = mid
                else:
                    hi = mid
            cc_mirror[q] = lo
    # transpose cg onto the mobile particles; cells are visited in ascending order, so rows come
    # out sorted
    slot = -np.ones(m, dtype=np.int64)
    for p in range(nmob):
        slot[mobile[p]] = p
    gc_start = np.zeros(nmob + 1, dtype=np.int64)
    for q in range(cg_nbr.shape[0]):
        p = slot[cg_nbr[q]]
        if p >= 0:
            gc_start[p + 1] += 1
    for p in range(nmob):
        gc_start[p + 1] += gc_start[p]
    fill = gc_start[:-1].copy()
    gc_nbr = np.empty(gc_start[nmob], dtype=np.int64)
    gc_src = np.empty(gc_start[nmob], dtype=np.int64)  # the slot of the same pair in cg
    for i in range(n):
        for q in range(cg_start[i], cg_start[i + 1]):
            p = slot[cg_nbr[q]]
            if p >= 0:
                gc_nbr[fill[p]] = i
                gc_src[fill[p]] = q
                fill[p] += 1
    return cc_start, cc_nbr, cc_mirror, cg_start, cg_nbr, gc_start, gc_nbr, gc_src




_candidates_serial = nb.njit(cache=True)(named_twin(_candidates, "candidates_serial"))
_candidates_threaded = nb.njit(cache=True, parallel=True)(named_twin(_candidates, "candidates_threaded"))
# row capacities of the first attempt (a dense colony lists ~7 cells j > i and ~2.4 particles per
# cell; a cut row is retried with the largest count)
LIST_CAPACITY = (32, 64)


def build_lists(cpos, cori, clen, gpos, mobile, R, R_gel, skin, use_lists, parallel=None):
    """Neighbour (Verlet) lists in CSR form, each row sorted ascending.

    ``cc``: for each cell the cells j != i (``cc_mirror``: the slot of the reverse pair) whose
    centre lines are closer than ``2R + skin``; ``cg``: for each cell the gel particles (all of
    them, mobile or not) closer than ``R + R_gel + skin`` to its centre line; ``gc``: for each
    mobile particle (index into ``mobile``) the cells that list it in ``cg``. ``use_lists=False``
    lists all pairs (the O(N^2) reference). The kernel still applies the exact contact test, so the
    lists only have to be a superset of the pairs in contact, and because the rows are sorted the
    summation order - hence every bit of the forces - does not depend on when (or with which skin)
    the lists were built.

    Why segment distances rather than centre distances (``(l_i + l_j)/2 + 2R + skin``, the bins'
    test): in a dense colony only 40 % of the pairs within the centre-distance range have centre
    lines closer than ``2R + skin`` (6662 of 16913 pairs at 1024 cells), and every listed pair costs
    a closest-point computation at every force evaluation; the segment test costs one per build.
    """
    n = cpos.shape[0]
    if use_lists:
        cap_cc, cap_cg = LIST_CAPACITY
    else:
        cap_cc, cap_cg = max(n, 1), max(gpos.shape[0], 1)
    if parallel is None:
        parallel = use_threads(n)
    search = _candidates_threaded if parallel else _candidates_serial
    if n == 0:
        empty = np.zeros(0, dtype=np.int64)
        return _lists_from_candidates(gpos.shape[0], mobile, empty, np.empty((0, 1), dtype=np.int64),
                                      empty, np.empty((0, 1), dtype=np.int64))
    while True:
        rows = search(cpos, cori, clen, gpos, R, R_gel, skin, use_lists, cap_cc, cap_cg)
        top_cc = int(rows[0].max()) if n else 0
        top_cg = int(rows[2].max()) if n else 0
        if top_cc <= cap_cc and top_cg <= cap_cg:
            return _lists_from_candidates(gpos.shape[0], mobile, *rows)
        cap_cc, cap_cg = max(cap_cc, top_cc), max(cap_cg, top_cg)


@nb.njit(cache=True, inline="always")
def _moved_bound(i, cpos, cori, clen, ref_cpos, ref_cori, ref_clen):
    """Bound ``|dc| + (l/2) |dn| + |n| |dl| / 2`` on how far any point of the centre line of cell i
    is from its centre line at the reference state (see :func:`lists_still_valid`)."""
    dx = cpos[i, 0] - ref_cpos[i, 0]
    dy = cpos[i, 1] - ref_cpos[i, 1]
    dz = cpos[i, 2] - ref_cpos[i, 2]
    ex = cori[i, 0] - ref_cori[i, 0]
    ey = cori[i, 1] - ref_cori[i, 1]
    ez = cori[i, 2] - ref_cori[i, 2]
    dl = clen[i] - ref_clen[i]
    # |n| (not renormalised inside a stage) scales the length term of the bound
    stretch = max(1.0, math.sqrt(cori[i, 0] ** 2 + cori[i, 1] ** 2 + cori[i, 2] ** 2),
                  math.sqrt(ref_cori[i, 0] ** 2 + ref_cori[i, 1] ** 2 + ref_cori[i, 2] ** 2))
    return (math.sqrt(dx * dx + dy * dy + dz * dz)
            + 0.5 * max(clen[i], ref_clen[i]) * math.sqrt(ex * ex + ey * ey + ez * ez)
            + 0.5 * abs(dl) * stretch)


@nb.njit(cache=True)
def lists_still_valid_with_slack(cpos, cori, clen, gpos, mobile, ref_cpos, ref_cori, ref_clen,
                                 ref_gmob, ref_slack, skin):
    """:func:`lists_still_valid` for lists whose cell i was already ``ref_slack[i]`` away from the
    state they were built for when its reference state was taken (a daughter: see
    :func:`lists_after_division`); the bound of cell i is ``ref_slack[i] + h_i``."""
    n = cpos.shape[0]
    if (ref_cpos.shape[0] != n or ref_slack.shape[0] != n
            or ref_gmob.shape[0] != mobile.shape[0]):
        return False
    hmax = 0.0
    for i in range(n):
        hmax = max(hmax, ref_slack[i] + _moved_bound(i, cpos, cori, clen, ref_cpos, ref_cori,
                                                     ref_clen))
    dg = 0.0
    for p in range(mobile.shape[0]):
        g = mobile[p]
        dx = gpos[g, 0] - ref_gmob[p, 0]
        dy = gpos[g, 1] - ref_gmob[p, 1]
        dz = gpos[g, 2] - ref_gmob[p, 2]
        dg = max(dg, math.sqrt(dx * dx + dy * dy + dz * dz))
    return 2.0 * hmax < skin and hmax + dg < skin


@nb.njit(cache=True)
def lists_still_valid(cpos, cori, clen, gpos, mobile, ref_cpos, ref_cori, ref_clen, ref_gmob, skin):
    """True if lists built at (ref_cpos, ref_cori, ref_clen, ref_gmob = gpos[mobile]) with ``skin``
    still contain every pair in contact.

    Every point of a cell's centre line is now within ``h_i = |dc| + (l/2) |dn| + |n| dl/2`` of a
    point of its centre line at the build (dc, dn, dl: change of centre, orientation and length),
    and a particle within ``|dg|``. A pair absent from the lists was at least ``range + skin``
    apart, so it is still out of contact while ``2 max h < skin`` (cell pairs) and
    ``max h + max |dg| < skin`` (cell-gel).
    """
    return lists_still_valid_with_slack(cpos, cori, clen, gpos, mobile, ref_cpos, ref_cori,
                                        ref_clen, ref_gmob, np.zeros(cpos.shape[0]), skin)


@nb.njit(cache=True)
def lists_after_division(m, mobile, cc_start, cc_nbr, cg_start, cg_nbr, which, old_pos, old_ori,
                         old_len, new_pos, new_ori, new_len, ref_cpos, ref_cori, ref_clen,
                         ref_slack):
    """Neighbour lists and reference state after the cells ``which`` divided, from the lists
    before, without a spatial search.

    A division (:func:`agents.growth.divide`) keeps daughter 1 in the mother's row and appends
    daughter 2. Both lie (up to their orientation kick) inside the mother's envelope, so the
    mother's rows hold every body near them: a daughter's rows are the mother's (with each mother
    in them replaced by both daughters) plus her sister. Her reference state is her own state now,
    with the slack ``ref_slack = h_mother + e``: h_mother (slack included) bounds how far the
    mother's centre line is from the one the lists were built for, and e, the larger distance of
    the daughter's two ends from the mother's centre line, how far the daughter's is from the
    mother's (distance to a segment is convex, so the ends bound it). Validity is then
    :func:`lists_still_valid_with_slack` (each daughter has used ``slack`` of the skin already).

    Returns the eight list arrays of :func:`build_lists` and (ref_cpos, ref_cori, ref_clen,
    ref_slack) for the new cells.
    """
    n_old = old_pos.shape[0]
    n_new = new_pos.shape[0]
    origin = np.arange(n_new)
    twin = -np.ones(n_old, dtype=np.int64)
    for k in range(which.shape[0]):
        origin[n_old + k] = which[k]
        twin[which[k]] = n_old + k
    cc_count = np.zeros(n_new, dtype=np.int64)
    cap = 1
    for a in range(n_new):
        o = origin[a]
        c = 0
        for q in range(cc_start[o], cc_start[o + 1]):
            j = cc_nbr[q]
            if j > a:
                c += 1
            if twin[j] > a:
                c += 1
        if a < n_old and twin[a] >= 0:
            c += 1  # the sister, appended after every old cell
        cc_count[a] = c
        cap = max(cap, c)
    cc_buf = np.empty((n_new, cap), dtype=np.int64)
    cg_count = np.zeros(n_new, dtype=np.int64)
    cap_g = 1
    for a in range(n_new):
        o = origin[a]
        cg_count[a] = cg_start[o + 1] - cg_start[o]
        cap_g = max(cap_g, cg_count[a])
    cg_buf = np.empty((n_new, cap_g), dtype=np.int64)
    for a in range(n_new):
        o = origin[a]
        c = 0
        for q in range(cc_start[o], cc_start[o + 1]):
            j = cc_nbr[q]
            if j > a:
                cc_buf[a, c] = j
                c += 1
            if twin[j] > a:
                cc_buf[a, c] = twin[j]
                c += 1
        if a < n_old and twin[a] >= 0:
            cc_buf[a, c] = twin[a]
        for c in range(cg_count[a]):
            cg_buf[a, c] = cg_nbr[cg_start[o] + c]
    lists = _lists_from_candidates(m, mobile, cc_count, cc_buf, cg_count, cg_buf)
    # reference state: unchanged for the cells that did not divide, the daughters' own for them
    r_pos = np.empty((n_new, 3))
    r_ori = np.empty((n_new, 3))
    r_len = np.empty(n_new)
    r_slack = np.empty(n_new)
    for a in range(n_old):
        for d in range(3):
            r_pos[a, d] = ref_cpos[a, d]
            r_ori[a, d] = ref_cori[a, d]
        r_len[a] = ref_clen[a]
        r_slack[a] = ref_slack[a]
    for k in range(which.shape[0]):
        mother = which[k]
        h = ref_slack[mother] + _moved_bound(mother, old_pos, old_ori, old_len, ref_cpos, ref_cori,
                                             ref_clen)
        for a in (mother, n_old + k):
            e = 0.0
            for sign in (-1.0, 1.0):
                px = new_pos[a, 0] + sign * 0.5 * new_len[a] * new_ori[a, 0]
                py = new_pos[a, 1] + sign * 0.5 * new_len[a] * new_ori[a, 1]
                pz = new_pos[a, 2] + sign * 0.5 * new_len[a] * new_ori[a, 2]
                e = max(e, math.sqrt(_point_gap2(px, py, pz, old_pos, old_ori, old_len, mother)))
            for d in range(3):
                r_pos[a, d] = new_pos[a, d]
                r_ori[a, d] = new_ori[a, d]
            r_len[a] = new_len[a]
            # the end points carry rounding errors of order 1e-16 um
            r_slack[a] = h + e + 1e-9
    return lists, r_pos, r_ori, r_len, r_slack



class NeighbourList:
    """The lists of one scene and the reference state they were built for.

    Attributes
    ----------
    cc_start, cc_nbr, cc_mirror, cg_start, cg_nbr, gc_start, gc_nbr, gc_src : int arrays
        The CSR lists of :func:`build_lists` (:attr:`arrays` gives them in the kernels' order).
    ref_pos, ref_ori, ref_len : the cells' centres, orientations and lengths at the reference.
    ref_gel : (len(mobile), 3) the mobile gel particles' positions at the build.
    mobile : the mobile gel particles the lists were built for.
    slack : (N,) how much of the skin each cell had used when its reference was taken (zero after
        a build, positive for daughters: :meth:`after_division`).
    skin : the buffer the lists were built with.
    """

    def __init__(self, arrays, ref_pos, ref_ori, ref_len, ref_gel, mobile, slack, skin):
        (self.cc_start, self.cc_nbr, self.cc_mirror, self.cg_start, self.cg_nbr, self.gc_start,
         self.gc_nbr, self.gc_src) = arrays
        self.ref_pos, self.ref_ori, self.ref_len = ref_pos, ref_ori, ref_len
        self.ref_gel = ref_gel
        self.mobile = mobile
        self.slack = slack
        self.skin = skin

    @classmethod
    def build(cls, cpos, cori, clen, gpos, mobile, R, R_gel, skin, parallel=None):
        """Lists of the scene with ``skin`` (:func:`build_lists`), the scene copied as reference."""
        arrays = build_lists(cpos, cori, clen, gpos, mobile, R, R_gel, skin, True, parallel=parallel)
        return cls(arrays, cpos.copy(), cori.copy(), clen.copy(), gpos[mobile], mobile.copy(),
                   np.zeros(cpos.shape[0]), skin)

    @property
    def arrays(self):
        """The eight list arrays in the order the force kernels take them."""
        return (self.cc_start, self.cc_nbr, self.cc_mirror, self.cg_start, self.cg_nbr,
                self.gc_start, self.gc_nbr, self.gc_src)

    @property
    def n_cells(self):
        """Number of cells the lists are for."""
        return self.ref_pos.shape[0]

    def still_valid(self, cpos, cori, clen, gpos, mobile):
        """True if the lists still hold every pair in contact of the scene (the rebuild rule:
        the same mobile particles, and :func:`lists_still_valid_with_slack`)."""
        return (self.mobile.shape == mobile.shape and np.array_equal(self.mobile, mobile)
                and lists_still_valid_with_slack(cpos, cori, clen, gpos, mobile, self.ref_pos,
                                                 self.ref_ori, self.ref_len, self.ref_gel,
                                                 self.slack, self.skin))

    def after_division(self, n_gel, which, before, after):
        """The lists carried over the division of the cells ``which`` of ``before`` into ``after``
        (each with ``pos``, ``ori``, ``length``; :func:`lists_after_division`) among ``n_gel`` gel
        particles. The gel reference and the mobile set are kept."""
        arrays, r_pos, r_ori, r_len, r_slack = lists_after_division(
            n_gel, self.mobile, self.cc_start, self.cc_nbr, self.cg_start, self.cg_nbr,
            np.asarray(which, dtype=np.int64), before.pos, before.ori, before.length, after.pos,
            after.ori, after.length, self.ref_pos, self.ref_ori, self.ref_len, self.slack)
        return NeighbourList(arrays, r_pos, r_ori, r_len, self.ref_gel, self.mobile, r_slack,
                             self.skin)
