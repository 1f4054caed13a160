"""Explicit adaptive time stepping of the overdamped dynamics (Heun-Euler embedded pair).

One step from state y with step dt (velocities k = f(y) from :mod:`agents.forces` and
:mod:`agents.mobility`):

    k1 = f(y),  y_E = y + dt k1,  k2 = f(y_E),  y_H = y + dt (k1 + k2) / 2,

with the local error estimate ``err = |y_H - y_E| = dt |k2 - k1| / 2`` measured as the largest
displacement difference of any cell end or gel particle (um). The step is accepted when
``err <= tolerance`` *and* the largest displacement ``dt max|k|`` is at most ``max_step_fraction * R``;
the next step is ``dt * min(2, max(0.3, 0.9 sqrt(tolerance / err)))`` (capped by the displacement rule
and ``dt_max``). Rejected steps retry with the reduced dt, so no step moves anything by more than a
fixed fraction of a cell radius and a run cannot blow up.
"""

import math

import numba as nb
import numpy as np

from agents.forces import assemble, pack
from agents.mobility import cell_velocities


@nb.njit(cache=True)
def advance(cpos, cori, clen, gpos, mobile, vc, wc, vg, dt, out_cpos, out_cori, out_gpos):
    """Explicit update: positions by ``dt v``, orientations rotated by ``dt w`` and renormalised."""
    for i in nb.prange(cpos.shape[0]):
        nx, ny, nz = cori[i, 0], cori[i, 1], cori[i, 2]
        wx, wy, wz = wc[i, 0], wc[i, 1], wc[i, 2]
        ax = nx + dt * (wy * nz - wz * ny)
        ay = ny + dt * (wz * nx - wx * nz)
        az = nz + dt * (wx * ny - wy * nx)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        out_cori[i, 0] = ax / norm
        out_cori[i, 1] = ay / norm
        out_cori[i, 2] = az / norm
        for d in range(3):
            out_cpos[i, d] = cpos[i, d] + dt * vc[i, d]
    out_gpos[:, :] = gpos
    for p in nb.prange(mobile.shape[0]):
        g = mobile[p]
        for d in range(3):
            out_gpos[g, d] = gpos[g, d] + dt * vg[p, d]


@nb.njit(cache=True)
def largest_motion(clen, R, vc, wc, vg):
    """Largest speed of any cell end (translation plus rotation) or gel particle (um/h)."""
    top = 0.0
    for i in range(vc.shape[0]):
        v = math.sqrt(vc[i, 0] ** 2 + vc[i, 1] ** 2 + vc[i, 2] ** 2)
        w = math.sqrt(wc[i, 0] ** 2 + wc[i, 1] ** 2 + wc[i, 2] ** 2)
        top = max(top, v + (0.5 * clen[i] + R) * w)
    for p in range(vg.shape[0]):
        top = max(top, math.sqrt(vg[p, 0] ** 2 + vg[p, 1] ** 2 + vg[p, 2] ** 2))
    return top


class Dynamics:
    """Velocities of a scene and its adaptive step.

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
        self.parallel = None  # None: by scene size (agents.forces.PARALLEL_ABOVE)
        self.energies = np.zeros(5)
        self.evaluations = 0

    def forces(self, cells, gpos, mobile, bonded):
        """Forces, moments, gel forces (rows of all particles), contact areas; energies in self."""
        n = cells.n
        fc = np.zeros((n, 3))
        mc = np.zeros((n, 3))
        fg = np.zeros_like(gpos)
        area = np.zeros(n)
        start, nbr, k, rest = self.csr
        assemble(cells.pos, cells.ori, cells.length, gpos, mobile, bonded, self.anchor, start, nbr,
                 k, rest, self.kp, self.use_lists, fc, mc, fg, area, self.energies,
                 parallel=self.parallel)
        self.evaluations += 1
        return fc, mc, fg, area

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

    def step(self, cells, gpos, mobile, bonded, dt, k1=None):
        """Attempt one Heun-Euler step.

        Returns
        -------
        accepted : bool
        new_pos, new_ori, new_gpos : arrays (the proposal, valid if accepted)
        dt_next : float, the step to use next (or to retry with)
        k1 : the velocities at the start state (reusable after a rejection)
        """
        p = self.params
        if k1 is None:
            k1 = self.velocities(cells, gpos, mobile, bonded)
        vc1, wc1, vg1 = k1
        limit = p.max_step_fraction * p.R
        speed = largest_motion(cells.length, p.R, vc1, wc1, vg1)
        if speed * dt > limit:
            return False, None, None, None, max(p.dt_min, 0.9 * limit / speed), k1
        pos_e = np.empty_like(cells.pos)
        ori_e = np.empty_like(cells.ori)
        gpos_e = np.empty_like(gpos)
        advance(cells.pos, cells.ori, cells.length, gpos, mobile, vc1, wc1, vg1, dt, pos_e, ori_e,
                gpos_e)
        trial = type(cells)(pos_e, ori_e, cells.length, cells.birth_length, cells.rate,
                            cells.generation)
        vc2, wc2, vg2 = self.velocities(trial, gpos_e, mobile, bonded)
        err = 0.5 * dt * largest_motion(cells.length, p.R, vc2 - vc1, wc2 - wc1, vg2 - vg1)
        speed2 = largest_motion(cells.length, p.R, vc2, wc2, vg2)
        grow = 2.0 if err == 0.0 else min(2.0, max(0.3, 0.9 * math.sqrt(p.tolerance / err)))
        dt_next = min(p.dt_max, dt * grow)
        if speed2 > 0.0:
            dt_next = min(dt_next, 0.9 * limit / speed2)
        dt_next = max(dt_next, p.dt_min)
        if err > p.tolerance and dt > p.dt_min:
            return False, None, None, None, min(dt_next, 0.5 * dt), k1
        pos_h = np.empty_like(cells.pos)
        ori_h = np.empty_like(cells.ori)
        gpos_h = np.empty_like(gpos)
        advance(cells.pos, cells.ori, cells.length, gpos, mobile, 0.5 * (vc1 + vc2),
                0.5 * (wc1 + wc2), 0.5 * (vg1 + vg2), dt, pos_h, ori_h, gpos_h)
        return True, pos_h, ori_h, gpos_h, dt_next, None
