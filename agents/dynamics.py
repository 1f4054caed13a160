"""The overdamped dynamics of a scene: how fast every cell and gel particle moves under the forces.

No inertia: every body moves at its mobility times the force on it (:mod:`agents.mobility`: a cell
translates and rotates against the ambient drag plus the friction ``eta A`` of its glass contact;
a mobile gel particle moves at ``F / gel_drag``; frozen and boundary particles do not move). The
forces and moments come from :mod:`agents.forces`, over the neighbour lists of
:mod:`agents.neighbours`.

The steppers (:mod:`agents.integrate`) advance the packed state

    y = [centres (3N), orientations (3N), positions of the mobile gel particles (3M)],

whose rate is ``f(y) = dy/dt = [v, omega x n, v_gel]`` (:meth:`Dynamics.packed_rate`). The cell
lengths are not part of y: growth is applied between mechanical steps (:mod:`agents.simulation`).

:class:`Dynamics` evaluates f and keeps what lasts between evaluations: the packed parameters and
the gel's spring network, the neighbour list (rebuilt only when the rebuild rule requires it and
carried over divisions, neither of which changes a bit of the forces), the kernels' work buffers,
and counters of force evaluations, list builds and carried-over divisions.
"""

import numba as nb
import numpy as np

from agents.forces import K_R, K_RGEL, PairBuffers, assemble, assemble_with_lists, pack
from agents.mobility import cell_velocities
from agents.neighbours import NeighbourList
from agents.threads import use_threads

__all__ = ["Dynamics", "pack_rate", "unpack_gel"]


@nb.njit(cache=True)
def unpack_gel(y, mobile, gwork, n):
    """Copy the mobile gel positions of the packed state ``y = [pos, ori, mobile gel positions]``
    (n cells) into ``gwork``, which holds every gel particle."""
    for p in range(mobile.shape[0]):
        g = mobile[p]
        for d in range(3):
            gwork[g, d] = y[6 * n + 3 * p + d]


@nb.njit(cache=True)
def pack_rate(fc, mc, fg, area, clen, ori, mobile, mp, f, vc, wc, vg):
    """Rate ``f = dy/dt = [v, omega x n, v_gel]`` of the packed state from the forces.

    ``mp`` = [R, eta_ambient, eta, normal_drag_ratio, gel_drag]; ``vc``, ``wc``, ``vg`` receive the
    velocities (:func:`agents.mobility.cell_velocities`; a gel particle moves at F / gel_drag).
    """
    n = clen.shape[0]
    cell_velocities(fc, mc, area, clen, mp[0], mp[1], mp[2], mp[3], vc, wc)
    for i in range(n):
        for d in range(3):
            f[3 * i + d] = vc[i, d]
        ox, oy, oz = ori[i, 0], ori[i, 1], ori[i, 2]
        f[3 * n + 3 * i] = wc[i, 1] * oz - wc[i, 2] * oy
        f[3 * n + 3 * i + 1] = wc[i, 2] * ox - wc[i, 0] * oz
        f[3 * n + 3 * i + 2] = wc[i, 0] * oy - wc[i, 1] * ox
    for p in range(mobile.shape[0]):
        g = mobile[p]
        for d in range(3):
            vg[p, d] = fg[g, d] / mp[4]
            f[6 * n + 3 * p + d] = vg[p, d]


class _Scene:
    """The geometric part of :class:`agents.state.Cells` (what the force kernels read)."""

    def __init__(self, pos, ori, length):
        self.pos, self.ori, self.length = pos, ori, length
        self.n = pos.shape[0]


class Dynamics:
    """The right-hand side of the overdamped dynamics: forces, velocities and the packed rate f(y).

    Parameters
    ----------
    params : AgentParams
    lattice : agents.gel.GelLattice or None
    """

    def __init__(self, params, lattice=None):
        self.params = params
        self.lattice = lattice
        if lattice is not None:
            from agents.gel import springs_to_csr

            self.csr = springs_to_csr(lattice.n, lattice.pairs, lattice.stiffness, lattice.rest)
            self.kp = pack(params, lattice.k)
            self.anchor = lattice.anchor
        else:
            self.csr = (np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0),
                        np.zeros(0))
            self.kp = pack(params, 0.0)
            self.anchor = np.zeros((0, 3))
        self.use_lists = True
        self.parallel = None  # None: by scene size and thread count (agents.threads.use_threads)
        self.energies = np.zeros(5)
        # energies in packed_rate only on request: the steps never use them (forces are the same bits)
        self.track_energies = False
        self._no_energies = np.zeros(0)
        self.evaluations = 0
        # Verlet lists (agents.neighbours): rebuilt when something moved or grew by more than the
        # skin allows; the forces do not depend on when they were built
        self.skin = 0.6
        self.lists = None  # NeighbourList of the last build or carry-over
        self.list_builds = 0
        # lists carried over divisions (Dynamics.divided) rather than rebuilt
        self.patch_divisions = True
        self.patched_divisions = 0
        p = params
        self._mp = np.array([p.R, p.eta_ambient, p.eta, p.normal_drag_ratio, p.gel_drag])
        # kept between evaluations: the kernels overwrite them (agents.forces.PairBuffers)
        self.buffers = PairBuffers()
        self._fg = np.empty((0, 3))

    def forces(self, cells, gpos, mobile, bonded):
        """Forces, moments, gel forces (rows of all particles), contact areas; energies in self."""
        n = cells.n
        fc = np.zeros((n, 3))
        mc = np.zeros((n, 3))
        fg = np.zeros_like(gpos)
        area = np.zeros(n)
        start, nbr, k, rest = self.csr
        if not self.use_lists:
            assemble(cells.pos, cells.ori, cells.length, gpos, mobile, bonded, self.anchor, start,
                     nbr, k, rest, self.kp, False, fc, mc, fg, area, self.energies,
                     parallel=self.parallel)
            self.evaluations += 1
            return fc, mc, fg, area
        self._ensure_lists(cells.pos, cells.ori, cells.length, gpos, mobile)
        assemble_with_lists(cells.pos, cells.ori, cells.length, gpos, mobile, bonded, self.anchor,
                            start, nbr, k, rest, self.kp, *self.lists.arrays, fc, mc, fg, area,
                            self.energies, parallel=self.parallel, buffers=self.buffers)
        self.evaluations += 1
        return fc, mc, fg, area

    def _ensure_lists(self, pos, ori, clen, gpos, mobile):
        """Rebuild the neighbour lists unless they still hold every pair in contact."""
        if self.lists is None or not self.lists.still_valid(pos, ori, clen, gpos, mobile):
            self.lists = NeighbourList.build(pos, ori, clen, gpos, mobile, self.kp[K_R],
                                             self.kp[K_RGEL], self.skin)
            self.list_builds += 1

    def divided(self, before, which, after):
        """Carry the neighbour lists over a division of the cells ``which`` of ``before`` (the
        state just before, grown) into ``after`` (:func:`agents.growth.divide`) instead of
        rebuilding them at the next evaluation (:meth:`agents.neighbours.NeighbourList.after_division`:
        the same forces, bit for bit). At 4226 cells a list build costs 26-38 ms, and a division
        happens every ten steps or so; with ``patch_divisions = False`` the next evaluation
        rebuilds."""
        if not self.patch_divisions or self.lists is None or self.lists.n_cells != before.n:
            return
        m = self.lattice.n if self.lattice is not None else 0
        self.lists = self.lists.after_division(m, which, before, after)
        self.patched_divisions += 1

    def packed_rate(self, y, clen, gwork, mobile, bonded):
        """(f, (vc, wc, vg)) of the packed state ``y = [pos, ori, mobile gel positions]`` (see
        :func:`pack_rate`); ``gwork`` holds all gel particles and has its mobile rows overwritten
        from y. Neighbour lists are reused while :meth:`NeighbourList.still_valid` holds.
        Falls back to :meth:`velocities` for the all-pairs kernel."""
        n = clen.shape[0]
        nmob = mobile.shape[0]
        parallel = self.parallel
        if parallel is None:
            parallel = use_threads(n + nmob)
        if not self.use_lists:
            pos = y[:3 * n].reshape(n, 3)
            ori = y[3 * n:6 * n].reshape(n, 3)
            if nmob:
                gwork[mobile] = y[6 * n:].reshape(-1, 3)
            trial = _Scene(pos, ori, clen)
            vc, wc, vg = self.velocities(trial, gwork, mobile, bonded)
            return (np.concatenate([vc.ravel(), np.cross(wc, ori).ravel(), vg.ravel()]),
                    (vc, wc, vg))
        f = np.empty_like(y)
        vc = np.empty((n, 3))
        wc = np.empty((n, 3))
        vg = np.empty((nmob, 3))
        pos = y[:3 * n].reshape(n, 3)
        ori = y[3 * n:6 * n].reshape(n, 3)
        start, nbr, k, rest = self.csr
        # separate calls rather than one fused kernel: a cached Numba function that calls a
        # threaded one crashes when it is loaded from the cache (numba 0.56)
        unpack_gel(y, mobile, gwork, n)
        self._ensure_lists(pos, ori, clen, gwork, mobile)
        fc = np.empty((n, 3))
        mc = np.empty((n, 3))
        if self._fg.shape != gwork.shape:
            self._fg = np.empty_like(gwork)
        fg = self._fg  # only the mobile rows are written and read, each time
        area = np.empty(n)
        energies = self.energies if self.track_energies else self._no_energies
        assemble_with_lists(pos, ori, clen, gwork, mobile, bonded, self.anchor, start, nbr, k, rest,
                            self.kp, *self.lists.arrays, fc, mc, fg, area, energies, parallel=parallel,
                            buffers=self.buffers)
        pack_rate(fc, mc, fg, area, clen, ori, mobile, self._mp, f, vc, wc, vg)
        self.evaluations += 1
        return f, (vc, wc, vg)

    def velocities(self, cells, gpos, mobile, bonded):
        """(vc, wc, vg) with vg the velocities of the mobile gel particles only."""
        p = self.params
        fc, mc, fg, area = self.forces(cells, gpos, mobile, bonded)
        vc = np.empty_like(fc)
        wc = np.empty_like(mc)
        cell_velocities(fc, mc, area, cells.length, p.R, p.eta_ambient, p.eta, p.normal_drag_ratio,
                        vc, wc)
        vg = fg[mobile] / p.gel_drag
        return vc, wc, vg
