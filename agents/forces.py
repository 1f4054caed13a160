"""Assembly of all forces and moments of a scene in loops over flat arrays.

Every cell-cell pair (eqs. 1-2) and every cell-gel pair (eqs. 3-6) is evaluated once, into a pair
buffer; then one loop per cell gathers its pairs in ascending order and adds the glass, and one loop
per mobile gel particle gathers its cell-gel pairs and adds the springs and the glass. Every
iteration writes only its own slots: no atomics, and the summation order (hence every bit of the
result) is independent of the thread count.
"""

import math
import types

import numba as nb
import numpy as np

from agents.contacts import cell_cell_pair, cell_gel_contact, moment_about_centre
from agents.geometry import point_segment, segment_segment
from agents.neighbours import bin_coords, build_cell_list
from agents.substrate import cell_glass_contact, gel_glass_bond, gel_glass_repulsion

# Layout of the packed parameter vector passed to the kernels.
K_R, K_DCORE, K_E0, K_EC, K_RGEL, K_GAMMA, K_SIGMA0, K_KBOND, K_KWALL, K_ZWALL, K_SIZE = range(11)


def bond_stiffness(params):
    """Stiffness of a gel-glass bond: k_b u_c^2 / 2 = Gamma a^2 (it breaks at the opening u_c)."""
    return 2.0 * params.Gamma * params.gel_spacing ** 2 / params.gel_bond_opening ** 2


def pack(params, k_spring):
    """Kernel parameter vector from :class:`~agents.params.AgentParams` and the gel spring k."""
    kp = np.zeros(K_SIZE)
    kp[K_R] = params.R
    kp[K_DCORE] = params.R - params.R_c
    kp[K_E0] = params.E0
    kp[K_EC] = params.Ec
    kp[K_RGEL] = params.R_gel
    kp[K_GAMMA] = params.gamma_cell_gel
    kp[K_SIGMA0] = params.sigma0
    kp[K_KBOND] = bond_stiffness(params)
    kp[K_KWALL] = k_spring
    kp[K_ZWALL] = params.gel_bottom_height
    return kp


def _named(func, name):
    # A distinct qualified name gives each compiled variant its own entry in numba's on-disk cache
    # (the cache is keyed by the Python function's name, not by the compilation flags).
    code = func.__code__.replace(co_name=name)
    if hasattr(code, "co_qualname"):
        code = code.replace(co_qualname=name)
    twin = types.FunctionType(code, func.__globals__, name, func.__defaults__, func.__closure__)
    twin.__qualname__ = name
    twin.__doc__ = func.__doc__
    return twin


# Threads pay off on an idle machine from a few hundred bodies on (benchmarks/agents_scaling.py,
# 2026-12-15, 2 cores: 1000 cells 2.81 -> 1.97 ms per step, 10^4 cells 23.1 -> 18.7 ms; a resumed
# 13-generation run at 4226 cells, 400 steps: 17.3-20.0 s -> 13.1-13.3 s, the same bits), but
# stall when another job holds a core (53 ms against 4.4 ms at 4458 cells, 2026-12-12): use one
# thread (`biofilm agents --threads 1`, numba.set_num_threads(1)) on a shared machine.
PARALLEL_ABOVE = 1000


def use_threads(n_bodies):
    """Whether a scene of ``n_bodies`` cells plus mobile gel particles gets the threaded kernel:
    above ``PARALLEL_ABOVE`` and with more than one Numba thread."""
    return n_bodies > PARALLEL_ABOVE and nb.get_num_threads() > 1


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




_candidates_serial = nb.njit(cache=True)(_named(_candidates, "candidates_serial"))
_candidates_threaded = nb.njit(cache=True, parallel=True)(_named(_candidates, "candidates_threaded"))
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


@nb.njit(cache=True)
def _total(a):
    """Sum in index order (an ``a.sum()`` inside a threaded kernel becomes a parallel reduction
    whose order, hence last bits, depends on the thread count)."""
    t = 0.0
    for i in range(a.shape[0]):
        t += a[i]
    return t


@nb.njit(cache=True, inline="always")
def _gel_particle_rest(g, fx, fy, fz, gpos, bonded, anchor, gstart, gnbr, gk, grest, k_bond, k_wall,
                       z_wall):
    """Add the springs, the glass bond and the glass repulsion to the force (fx, fy, fz) that the
    cells exert on gel particle g; returns the total and the spring and glass energies."""
    x, y, z = gpos[g, 0], gpos[g, 1], gpos[g, 2]
    es = 0.0
    for s in range(gstart[g], gstart[g + 1]):
        j = gnbr[s]
        dx = gpos[j, 0] - x
        dy = gpos[j, 1] - y
        dz = gpos[j, 2] - z
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        stretch = dist - grest[s]
        scale = gk[s] * stretch / dist
        fx += scale * dx
        fy += scale * dy
        fz += scale * dz
        es += 0.25 * gk[s] * stretch * stretch
    ew = 0.0
    if bonded[g]:
        bx, by, bz, eb = gel_glass_bond(x, y, z, anchor[g, 0], anchor[g, 1], anchor[g, 2], k_bond)
        fx += bx
        fy += by
        fz += bz
        ew += eb
    up, eu = gel_glass_repulsion(z, z_wall, k_wall)
    return fx, fy, fz + up, es, ew + eu


def _assemble_lists(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest, kp,
                    cc_start, cc_nbr, cc_mirror, cg_start, cg_nbr, gc_start, gc_nbr, gc_src, fc, mc, fg,
                    area, energies, pair, cg_force):
    """Forces ``fc`` and moments ``mc`` on cells, forces ``fg`` on mobile gel particles, glass contact
    areas ``area`` of cells, and the energies [cell-cell, cell-gel, cell-glass, springs, gel-glass].

    Parameters
    ----------
    cpos, cori : (N, 3) centres and unit orientations; ``clen`` (N,) cylinder lengths.
    gpos : (M, 3) gel particle positions; ``mobile`` int array of the particles that move.
    bonded : (M,) bool, particle bonded to the glass at ``anchor`` (M, 3).
    gstart, gnbr, gk, grest : the spring network in CSR form (see :func:`agents.gel.springs_to_csr`).
    kp : packed parameters (:func:`pack`).
    cc_*, cg_*, gc_* : neighbour lists from :func:`build_lists` (supersets of the pairs in range).
    fc, mc, fg, area, energies : outputs, overwritten (rows of ``fg`` of non-mobile particles are
    not touched). An ``energies`` of length 0 skips the contact energies (time stepping needs none).
    pair, cg_force : work buffers of at least (len(cc_nbr), 10) and (len(cg_nbr), 3), overwritten
    (:class:`PairBuffers`).
    """
    with_energy = energies.shape[0] > 0
    n = cpos.shape[0]
    R = kp[K_R]
    d_core = kp[K_DCORE]
    E0 = kp[K_E0]
    Ec = kp[K_EC]
    R_gel = kp[K_RGEL]
    gamma = kp[K_GAMMA]
    # empty, not zeros: every row is written, and a zeros() in a threaded kernel is one more
    # parallel region
    e_cc = np.empty(n)
    e_cg = np.empty(n)
    e_glass = np.empty(n)
    # each cell-cell pair once (i < j, in i's row): force on i, moments on i and j, energy; a pair
    # out of range stores zeros. Then every row gathers its pairs in ascending j, so each iteration
    # of either loop writes only its own slots (bits independent of the thread count).
    # rows i and n-1-i in one iteration: row i holds the pairs j > i, so the work per row falls
    # with i, and a plain prange would give the first thread ~3/4 of it (two threads)
    for r in nb.prange((n + 1) // 2):
        for side in range(2):
            i = np.int64(r) if side == 0 else n - 1 - np.int64(r)  # (a parfor index is unsigned)
            if side == 1 and i == np.int64(r):
                continue
            ci = cpos[i]
            ni = cori[i]
            li = clen[i]
            for q in range(cc_start[i], cc_start[i + 1]):
                j = cc_nbr[q]
                if j < i:
                    continue
                reach = 0.5 * (li + clen[j]) + 2.0 * R
                dx = ci[0] - cpos[j, 0]
                dy = ci[1] - cpos[j, 1]
                dz = ci[2] - cpos[j, 2]
                if dx * dx + dy * dy + dz * dz >= reach * reach:
                    for a in range(10):
                        pair[q, a] = 0.0
                    continue
                nj = cori[j]
                fx, fy, fz, s, t, energy, delta = cell_cell_pair(ci, ni, li, cpos[j], nj, clen[j], R,
                                                                 E0, Ec, d_core, with_energy)
                mx, my, mz = moment_about_centre(s, ni[0], ni[1], ni[2], fx, fy, fz)
                ux, uy, uz = moment_about_centre(t, nj[0], nj[1], nj[2], -fx, -fy, -fz)
                pair[q, 0] = fx
                pair[q, 1] = fy
                pair[q, 2] = fz
                pair[q, 3] = mx
                pair[q, 4] = my
                pair[q, 5] = mz
                pair[q, 6] = ux
                pair[q, 7] = uy
                pair[q, 8] = uz
                pair[q, 9] = energy
    # each cell-gel pair once, from the cell; the particles gather their slots (gc_src) below
    for i in nb.prange(n):
        ci = cpos[i]
        ni = cori[i]
        li = clen[i]
        fx = 0.0
        fy = 0.0
        fz = 0.0
        mx = 0.0
        my = 0.0
        mz = 0.0
        ecc = 0.0
        ecg = 0.0
        for q in range(cc_start[i], cc_start[i + 1]):
            if cc_nbr[q] > i:
                fx += pair[q, 0]
                fy += pair[q, 1]
                fz += pair[q, 2]
                mx += pair[q, 3]
                my += pair[q, 4]
                mz += pair[q, 5]
                ecc += 0.5 * pair[q, 9]
            else:
                r = cc_mirror[q]
                fx -= pair[r, 0]
                fy -= pair[r, 1]
                fz -= pair[r, 2]
                mx += pair[r, 6]
                my += pair[r, 7]
                mz += pair[r, 8]
                ecc += 0.5 * pair[r, 9]
        for q in range(cg_start[i], cg_start[i + 1]):
            g = cg_nbr[q]
            reach = 0.5 * li + R + R_gel
            dx = ci[0] - gpos[g, 0]
            dy = ci[1] - gpos[g, 1]
            dz = ci[2] - gpos[g, 2]
            if dx * dx + dy * dy + dz * dz >= reach * reach:
                cg_force[q, 0] = 0.0
                cg_force[q, 1] = 0.0
                cg_force[q, 2] = 0.0
                continue
            r = cell_gel_contact(ci, ni, li, gpos[g], R, R_gel, E0, Ec, d_core, gamma, with_energy)
            cg_force[q, 0] = r[0]
            cg_force[q, 1] = r[1]
            cg_force[q, 2] = r[2]
            fx += r[0]
            fy += r[1]
            fz += r[2]
            mx += r[3]
            my += r[4]
            mz += r[5]
            ecg += r[6]
        w = cell_glass_contact(ci, ni, li, R, E0, Ec, d_core, kp[K_SIGMA0])
        fc[i, 0] = fx
        fc[i, 1] = fy
        fc[i, 2] = fz + w[0]
        mc[i, 0] = mx + w[1]
        mc[i, 1] = my + w[2]
        mc[i, 2] = mz + w[3]
        area[i] = w[5]
        e_cc[i] = ecc
        e_cg[i] = ecg
        e_glass[i] = w[4]
    nmob = mobile.shape[0]
    e_spring = np.empty(nmob)
    e_wall = np.empty(nmob)
    k_bond = kp[K_KBOND]
    k_wall = kp[K_KWALL]
    for p in nb.prange(nmob):
        g = mobile[p]
        fx = 0.0
        fy = 0.0
        fz = 0.0
        for q in range(gc_start[p], gc_start[p + 1]):
            r = gc_src[q]
            fx -= cg_force[r, 0]
            fy -= cg_force[r, 1]
            fz -= cg_force[r, 2]
        fx, fy, fz, es, ew = _gel_particle_rest(g, fx, fy, fz, gpos, bonded, anchor, gstart, gnbr,
                                                gk, grest, k_bond, k_wall, kp[K_ZWALL])
        fg[g, 0] = fx
        fg[g, 1] = fy
        fg[g, 2] = fz
        e_spring[p] = es
        e_wall[p] = ew
    if with_energy:
        energies[0] = _total(e_cc)
        energies[1] = _total(e_cg)
        energies[2] = _total(e_glass)
        energies[3] = _total(e_spring)
        energies[4] = _total(e_wall)


@nb.njit(cache=True)
def assemble_lists_serial(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest,
                          kp, cc_start, cc_nbr, cc_mirror, cg_start, cg_nbr, gc_start, gc_nbr, gc_src,
                          fc, mc, fg, area, energies, pair, cg_force):
    """The serial kernel: :func:`_assemble_lists` (same arguments, the very same bits) with every
    pair added straight to both bodies instead of through the pair buffers (``pair`` and
    ``cg_force`` are not used).

    Why the same bits: the cells are visited in ascending order, so cell j receives its pairs with
    i < j first, in ascending i, and then those of its own row: in ascending order of the neighbour
    index, which is the order in which the threaded kernel gathers them. Pairs out of range add the
    same zeros. The buffers' writes and gathers cost 4 of the 9 ms of one evaluation at the
    4226-cell state of a 13-generation run (2026-12-15 VM; ``benchmarks/agents_kernel.py``).
    The cell-gel and glass part repeats the threaded kernel's on purpose: sharing it through an
    inline helper slowed the threaded kernel from 3.2-3.3 to 4.1-4.3 ms at that state (same bits).
    """
    with_energy = energies.shape[0] > 0
    n = cpos.shape[0]
    R = kp[K_R]
    d_core = kp[K_DCORE]
    E0 = kp[K_E0]
    Ec = kp[K_EC]
    R_gel = kp[K_RGEL]
    gamma = kp[K_GAMMA]
    nmob = mobile.shape[0]
    e_cc = np.zeros(n)
    e_cg = np.zeros(n)
    e_glass = np.zeros(n)
    fc[:, :] = 0.0
    mc[:, :] = 0.0
    # the mobile particle (row of gc) of every cell-gel slot, -1 for particles that do not move
    owner = -np.ones(cg_nbr.shape[0], dtype=np.int64)
    for p in range(nmob):
        for q in range(gc_start[p], gc_start[p + 1]):
            owner[gc_src[q]] = p
    from_cells = np.zeros((nmob, 3))
    for i in range(n):
        ci = cpos[i]
        ni = cori[i]
        li = clen[i]
        for q in range(cc_start[i], cc_start[i + 1]):
            j = cc_nbr[q]
            if j < i:
                continue
            reach = 0.5 * (li + clen[j]) + 2.0 * R
            dx = ci[0] - cpos[j, 0]
            dy = ci[1] - cpos[j, 1]
            dz = ci[2] - cpos[j, 2]
            if dx * dx + dy * dy + dz * dz >= reach * reach:
                fx = fy = fz = mx = my = mz = ux = uy = uz = energy = 0.0
            else:
                nj = cori[j]
                fx, fy, fz, s, t, energy, delta = cell_cell_pair(ci, ni, li, cpos[j], nj, clen[j], R,
                                                                 E0, Ec, d_core, with_energy)
                mx, my, mz = moment_about_centre(s, ni[0], ni[1], ni[2], fx, fy, fz)
                ux, uy, uz = moment_about_centre(t, nj[0], nj[1], nj[2], -fx, -fy, -fz)
            fc[i, 0] += fx
            fc[i, 1] += fy
            fc[i, 2] += fz
            mc[i, 0] += mx
            mc[i, 1] += my
            mc[i, 2] += mz
            e_cc[i] += 0.5 * energy
            fc[j, 0] -= fx
            fc[j, 1] -= fy
            fc[j, 2] -= fz
            mc[j, 0] += ux
            mc[j, 1] += uy
            mc[j, 2] += uz
            e_cc[j] += 0.5 * energy
        fx = fc[i, 0]
        fy = fc[i, 1]
        fz = fc[i, 2]
        mx = mc[i, 0]
        my = mc[i, 1]
        mz = mc[i, 2]
        ecg = 0.0
        for q in range(cg_start[i], cg_start[i + 1]):
            g = cg_nbr[q]
            p = owner[q]
            reach = 0.5 * li + R + R_gel
            dx = ci[0] - gpos[g, 0]
            dy = ci[1] - gpos[g, 1]
            dz = ci[2] - gpos[g, 2]
            if dx * dx + dy * dy + dz * dz >= reach * reach:
                if p >= 0:
                    from_cells[p, 0] -= 0.0
                    from_cells[p, 1] -= 0.0
                    from_cells[p, 2] -= 0.0
                continue
            r = cell_gel_contact(ci, ni, li, gpos[g], R, R_gel, E0, Ec, d_core, gamma, with_energy)
            if p >= 0:
                from_cells[p, 0] -= r[0]
                from_cells[p, 1] -= r[1]
                from_cells[p, 2] -= r[2]
            fx += r[0]
            fy += r[1]
            fz += r[2]
            mx += r[3]
            my += r[4]
            mz += r[5]
            ecg += r[6]
        w = cell_glass_contact(ci, ni, li, R, E0, Ec, d_core, kp[K_SIGMA0])
        fc[i, 0] = fx
        fc[i, 1] = fy
        fc[i, 2] = fz + w[0]
        mc[i, 0] = mx + w[1]
        mc[i, 1] = my + w[2]
        mc[i, 2] = mz + w[3]
        area[i] = w[5]
        e_cg[i] = ecg
        e_glass[i] = w[4]
    e_spring = np.zeros(nmob)
    e_wall = np.zeros(nmob)
    for p in range(nmob):
        g = mobile[p]
        fx, fy, fz, es, ew = _gel_particle_rest(g, from_cells[p, 0], from_cells[p, 1],
                                                from_cells[p, 2], gpos, bonded, anchor, gstart, gnbr,
                                                gk, grest, kp[K_KBOND], kp[K_KWALL], kp[K_ZWALL])
        fg[g, 0] = fx
        fg[g, 1] = fy
        fg[g, 2] = fz
        e_spring[p] = es
        e_wall[p] = ew
    if with_energy:
        energies[0] = _total(e_cc)
        energies[1] = _total(e_cg)
        energies[2] = _total(e_glass)
        energies[3] = _total(e_spring)
        energies[4] = _total(e_wall)


# the gather loops, threaded (tests/test_agents_contacts.py holds them to the serial kernel's bits)
assemble_lists_parallel = nb.njit(cache=True, parallel=True)(
    _named(_assemble_lists, "assemble_lists_parallel"))
_NO_PAIRS = np.empty((0, 10))  # the serial kernel takes no pair buffers
_NO_CG = np.empty((0, 3))


class PairBuffers:
    """Work buffers of the threaded kernel (one row per cell-cell and per cell-gel list slot),
    kept between evaluations and grown when the lists grow.

    Allocating them afresh in every call cost 0.6-0.8 ms of a 4.6-5.3 ms evaluation (medians of
    30 x 30 calls, 2 threads) at the 4226-cell state of a 13-generation run (2026-12-15 VM): the
    5 MB pair buffer is mapped and faulted in anew each time.
    """

    def __init__(self):
        self.pair = np.empty((0, 10))
        self.cg_force = np.empty((0, 3))

    def get(self, n_cc, n_cg):
        """Buffers with at least ``n_cc`` and ``n_cg`` rows (room for 25 % growth on a resize)."""
        if self.pair.shape[0] < n_cc:
            self.pair = np.empty((n_cc + n_cc // 4, 10))
        if self.cg_force.shape[0] < n_cg:
            self.cg_force = np.empty((n_cg + n_cg // 4, 3))
        return self.pair, self.cg_force


def assemble_with_lists(*args, parallel=None, buffers=None):
    """:func:`_assemble_lists` (its arguments up to ``energies``) dispatched to the serial or
    threaded kernel (``parallel=None``: by :func:`use_threads` of the cells plus mobile gel
    particles); ``buffers`` (:class:`PairBuffers`) are reused if given."""
    if parallel is None:
        parallel = use_threads(args[0].shape[0] + args[4].shape[0])
    if not parallel:
        return assemble_lists_serial(*args, _NO_PAIRS, _NO_CG)
    pair, cg_force = (buffers or PairBuffers()).get(args[13].shape[0], args[16].shape[0])
    return assemble_lists_parallel(*args, pair, cg_force)


def _assemble_fresh(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest, kp,
                    use_lists, fc, mc, fg, area, energies, parallel=False):
    lists = build_lists(cpos, cori, clen, gpos, mobile, kp[K_R], kp[K_RGEL], 0.0, use_lists)
    assemble_with_lists(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest,
                        kp, *lists, fc, mc, fg, area, energies, parallel=parallel)


def assemble_serial(*args):
    """All forces of a scene with freshly built lists, serial kernel (arguments as :func:`assemble`)."""
    _assemble_fresh(*args, parallel=False)


def assemble_parallel(*args):
    """As :func:`assemble_serial` with the threaded kernel."""
    _assemble_fresh(*args, parallel=True)


def assemble(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest, kp, use_lists,
             fc, mc, fg, area, energies, parallel=None):
    """Forces ``fc``, moments ``mc``, gel forces ``fg`` (rows of the mobile particles), contact areas
    and energies of a scene, with neighbour lists built for this call (``use_lists=False``: all
    pairs). Time stepping reuses lists across evaluations instead
    (:class:`agents.integrate.Dynamics`)."""
    if parallel is None:
        parallel = use_threads(cpos.shape[0] + mobile.shape[0])
    _assemble_fresh(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest, kp,
                    use_lists, fc, mc, fg, area, energies, parallel=parallel)
