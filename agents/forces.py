"""Assembly of all forces and moments of a scene in loops over flat arrays.

Every cell-cell pair (eqs. 1-2) and every cell-gel pair (eqs. 3-6) is evaluated once, into a pair
buffer; then one loop per cell gathers its pairs in ascending order and adds the glass, and one loop
per mobile gel particle gathers its cell-gel pairs and adds the springs and the glass. Every
iteration writes only its own slots: no atomics, and the summation order (hence every bit of the
result) is independent of the thread count.
"""

import math

import numba as nb
import numpy as np

from agents.contacts import cell_cell_pair, cell_gel_contact, moment_about_centre
from agents.neighbours import build_lists
from agents.substrate import (cell_glass_contact, gel_glass_bond, gel_glass_cubic_bond,
                              gel_glass_repulsion)
from agents.threads import named_twin, use_threads

__all__ = ["K_BFORCE", "K_BOPENING", "K_DCORE", "K_E0", "K_EC", "K_GAMMA", "K_KBOND", "K_KWALL", "K_R",
           "K_RGEL", "K_SIGMA0", "K_SIZE", "K_ZWALL", "PairBuffers", "assemble", "assemble_lists_parallel",
           "assemble_lists_serial", "assemble_parallel", "assemble_serial", "assemble_with_lists",
           "bond_stiffness", "bond_peak_force", "pack", "use_threads"]

# Layout of the packed parameter vector passed to the kernels.
(K_R, K_DCORE, K_E0, K_EC, K_RGEL, K_GAMMA, K_SIGMA0, K_KBOND, K_KWALL, K_ZWALL, K_BFORCE, K_BOPENING,
 K_SIZE) = range(13)


def bond_stiffness(params):
    """Stiffness of a gel-glass bond: k_b u_c^2 / 2 = Gamma a^2 (it breaks at the opening u_c)."""
    return 2.0 * params.Gamma * params.gel_spacing ** 2 / params.gel_bond_opening ** 2


def bond_peak_force(params):
    """Peak force of a cubic gel-glass bond (``gel_bond_law`` "cubic"): (9/16) F_max u_c = Gamma a^2
    (:func:`agents.substrate.gel_glass_cubic_bond`), so F_max = 16 Gamma a^2 / (9 u_c)."""
    return 16.0 * params.Gamma * params.gel_spacing ** 2 / (9.0 * params.gel_bond_opening)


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
    # a cubic bond is flagged by its peak force (0: the linear spring of stiffness K_KBOND)
    kp[K_BFORCE] = bond_peak_force(params) if params.gel_bond_law == "cubic" else 0.0
    kp[K_BOPENING] = params.gel_bond_opening
    return kp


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
                       z_wall, bond_force, bond_opening):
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
        if bond_force > 0.0:
            bx, by, bz, eb = gel_glass_cubic_bond(x, y, z, anchor[g, 0], anchor[g, 1], anchor[g, 2],
                                                  bond_force, bond_opening)
        else:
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
                                                gk, grest, k_bond, k_wall, kp[K_ZWALL],
                                                kp[K_BFORCE], kp[K_BOPENING])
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
                                                gk, grest, kp[K_KBOND], kp[K_KWALL], kp[K_ZWALL],
                                                kp[K_BFORCE], kp[K_BOPENING])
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
    named_twin(_assemble_lists, "assemble_lists_parallel"))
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
    (:class:`agents.dynamics.Dynamics`)."""
    if parallel is None:
        parallel = use_threads(cpos.shape[0] + mobile.shape[0])
    _assemble_fresh(cpos, cori, clen, gpos, mobile, bonded, anchor, gstart, gnbr, gk, grest, kp,
                    use_lists, fc, mc, fg, area, energies, parallel=parallel)
