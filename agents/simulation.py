"""The run loop: adaptive steps, growth, division, gel freezing and debonding, output, checkpoints.

Order of operations in one accepted step of length dt (docs/agents.md, "Time stepping and step
control"): mechanics (a step of the stepper that ``AgentParams.integrator`` picks,
:mod:`agents.integrate`: Runge-Kutta-Chebyshev by default, which retries its rejected attempts
itself, or Heun-Euler, whose rejected attempts this loop retries) -> growth over dt -> divisions
(the neighbour lists carried over, :meth:`agents.dynamics.Dynamics.divided`) -> gel-glass
debonding -> (every ``freeze_every`` steps) release of frozen gel particles near cells ->
observables when ``t`` passes the next output time -> checkpoint every ``checkpoint_every`` steps
or ``checkpoint_seconds`` of wall time, whichever comes first.

End of a run with an output directory: a checkpoint of the end state, then the last row of the
observables and the final files (CSV, snapshots, figure), then a checkpoint marked ``finished``. A
run killed between the two checkpoints resumes at the end state and writes the last row once; a
finished run resumed changes nothing (it only writes a final file that is missing), unless it is
extended to more generations.
"""

import math
import os
import sys
import time
import warnings

import numba
import numpy as np
from numpy.random import PCG64, Generator

from agents import io
from agents.dynamics import Dynamics
from agents.gel import GelLattice, build_gel, expected_colony_radius, near_cells
from agents.growth import divide, draw_rate, grow, grown_lengths, ready_to_divide
from agents.integrate import ChebyshevStepper, HeunStepper
from agents.observables import measure
from agents.params import AgentParams
from agents.state import Cells, Clock, Gel
from biofilm import kernel_cache
from biofilm.validate import RangeWarning

__all__ = ["Simulation"]

_LATTICE_ARRAYS = ("reference", "fixed", "bottom", "anchor", "pairs", "stiffness", "rest")
_LATTICE_SCALARS = ("k", "spacing", "half_width", "height")


class Simulation:
    """A colony growing from one cell on the glass under (optionally) a particle gel.

    Parameters
    ----------
    params : AgentParams
    generations : int
        Stop when the colony has ``2**generations`` cells (1 <= generations <= 16).
    seed : int
        Seed of the PCG64 generator that draws every random number of the run.
    out : str or None
        Output directory (checkpoints, CSV, VTU snapshots, figure); None writes nothing.
    checkpoint_every : int
        Accepted steps between checkpoints (1 to 10**9).
    checkpoint_seconds : float
        Wall-clock seconds after which a checkpoint is written even if ``checkpoint_every`` steps
        have not passed (0 < s <= 86400): a killed run loses at most this much work.
    output_interval : float
        Simulated hours between rows of the observables time series.
    freeze_every : int
        Accepted steps between checks that release frozen gel particles near cells.
    progress : bool
        Show a tqdm progress bar (cells) on stderr.
    """

    def __init__(self, params=None, generations=10, seed=0, out=None, checkpoint_every=2000,
                 output_interval=0.25, freeze_every=10, progress=False, snapshots=True,
                 checkpoint_seconds=60.0):
        from biofilm import validate

        self.params = (params or AgentParams()).validate()
        self.generations = check_generations(generations)
        self.seed = validate.integer("seed", seed, minimum=0)
        self.checkpoint_every = check_checkpoint_every(checkpoint_every)
        self.checkpoint_seconds = check_checkpoint_seconds(checkpoint_seconds)
        self.finished = False
        self.output_interval = validate.positive("output_interval", output_interval)
        self.freeze_every = validate.integer("freeze_every", freeze_every, minimum=1)
        self.out = out
        self.progress = progress
        self.snapshots = snapshots
        self.rng = Generator(PCG64(self.seed))
        self.cells = Cells.founder(self.params, float(draw_rate(self.rng, self.params, 1)[0]))
        self.clock = Clock(dt=self.params.dt_initial)
        self.lattice = None
        self.gel = None
        if self.params.gel:
            self.lattice = build_gel(self.params, 2 ** self.generations, self.cells.pos,
                                     self.cells.ori, self.cells.length)
            m = self.lattice.n
            active = np.zeros(m, dtype=bool) if self.params.gel_freeze_distance > 0 else ~self.lattice.fixed
            self.gel = Gel(pos=self.lattice.reference.copy(), active=active,
                           bonded=self.lattice.bonded.copy())
            self._release_near_cells()
        self.dynamics = Dynamics(self.params, self.lattice)
        self.stepper = ChebyshevStepper(self.dynamics)
        self.heun = HeunStepper(self.dynamics)
        self._structure_changed = True
        self.seconds = 0.0
        self._snap_generation = 0

    # ----------------------------------------------------------------- gel bookkeeping
    def _mobile(self):
        if self.gel is None:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(self.gel.active & ~self.lattice.fixed).astype(np.int64)

    def _gel_arrays(self):
        if self.gel is None:
            return np.zeros((0, 3)), np.zeros(0, dtype=np.bool_)
        return self.gel.pos, self.gel.bonded

    def _release_near_cells(self):
        """Unfreeze (for good) the gel particles within gel_freeze_distance of a cell."""
        if self.gel is None or self.params.gel_freeze_distance <= 0:
            return
        candidates = np.flatnonzero(~self.gel.active & ~self.lattice.fixed).astype(np.int64)
        if len(candidates) == 0:
            return
        hit = near_cells(self.gel.pos, candidates, self.cells.pos, self.cells.ori,
                         self.cells.length, self.params.gel_freeze_distance)
        if hit.any():
            self.gel.active[candidates[hit]] = True
            self._structure_changed = True

    def _debond(self, mobile):
        """Break gel-glass bonds that have stored Gamma times the particle's area: the opening
        |u| beyond u_c, where the spring's energy k_b u^2 / 2 passes Gamma a^2 and the cubic bond's
        force has fallen to zero (agents.substrate)."""
        if self.gel is None or len(mobile) == 0:
            return
        p = self.params
        u = self.gel.pos[mobile] - self.lattice.anchor[mobile]
        opening_squared = np.einsum("ij,ij->i", u, u)
        broken = self.gel.bonded[mobile] & (opening_squared > p.gel_bond_opening ** 2)
        self.gel.bonded[mobile[broken]] = False

    # ----------------------------------------------------------------- main loop
    @property
    def target_cells(self):
        return 2 ** self.generations

    def done(self):
        return self.cells.n >= self.target_cells

    def step(self):
        """Advance by one accepted step (retrying rejected ones); return the dt taken."""
        p = self.params
        mobile = self._mobile()
        gpos, bonded = self._gel_arrays()
        if p.integrator == "rkc":
            pos, ori, gnew, dt, dt_next, rejected = self.stepper.step(
                self.cells, gpos, mobile, bonded, self.clock.dt, self._structure_changed,
                lengths_after=lambda h: grown_lengths(self.cells, p.R, h, p.septum_time))
            self.clock.rejected += rejected
            self._structure_changed = False
        else:
            k1 = None
            dt = self.clock.dt
            while True:
                ok, pos, ori, gnew, dt_next, k1 = self.heun.step(self.cells, gpos, mobile, bonded,
                                                                  dt, k1)
                if ok:
                    break
                self.clock.rejected += 1
                dt = dt_next
        self.cells.pos, self.cells.ori = pos, ori
        if self.gel is not None:
            self.gel.pos = gnew
        grow(self.cells, p.R, dt, p.septum_time)
        which = ready_to_divide(self.cells, p.R)
        if len(which):
            before = self.cells
            self.cells = divide(self.cells, which, self.rng, p)
            self.dynamics.divided(before, which, self.cells)
            self._structure_changed = True
        self._debond(mobile)
        self.clock.t += dt
        self.clock.dt = dt_next
        self.clock.steps += 1
        if self.clock.steps % self.freeze_every == 0:
            self._release_near_cells()
        return dt

    def observe(self):
        """Observables of the current scene plus time and step counters."""
        row = {"t_h": self.clock.t, "steps": self.clock.steps, "dt_h": self.clock.dt}
        row.update(measure(self.cells, self.params, self.gel, self.lattice))
        row["gel_active"] = int(self._mobile().shape[0])
        return row

    def run(self, max_seconds=None, max_steps=None):
        """Run until the target number of cells; return the summary dict.

        ``max_seconds`` / ``max_steps`` stop early *without* the final checkpoint and outputs, exactly
        as if the process had been killed there (used to test ``resume``); the summary is returned.
        A finished run (resumed from its last checkpoint) only writes the final files that are
        missing and returns its summary.
        """
        from tqdm import tqdm

        if self.finished:
            if self.out:
                self._write_final_files(missing_only=True)
            return self.summary(self.clock.series[-1])
        if self.out:
            os.makedirs(self.out, exist_ok=True)
        bar = tqdm(total=self.target_cells, initial=self.cells.n, file=sys.stderr, unit="cells",
                   disable=not self.progress, dynamic_ncols=True)
        start = time.perf_counter()
        last_checkpoint = start
        base_seconds = self.seconds
        try:
            while not self.done():
                if self.clock.t >= self.clock.next_output:
                    self.clock.series.append(self.observe())
                    self.clock.next_output += self.output_interval
                n_before = self.cells.n
                self.step()
                if self.cells.n != n_before:
                    bar.update(min(self.cells.n, self.target_cells) - bar.n)
                    self._maybe_snapshot()
                if self.out and (self.clock.steps % self.checkpoint_every == 0 or
                                 time.perf_counter() - last_checkpoint >= self.checkpoint_seconds):
                    self.seconds = base_seconds + time.perf_counter() - start
                    self.checkpoint()
                    last_checkpoint = time.perf_counter()
                if ((max_seconds is not None and time.perf_counter() - start > max_seconds)
                        or (max_steps is not None and self.clock.steps >= max_steps)):
                    bar.close()
                    self.seconds = base_seconds + time.perf_counter() - start
                    return self.summary()
        finally:
            bar.close()
        self.seconds = base_seconds + time.perf_counter() - start
        if self.out:
            self.checkpoint()  # the end state without its last row: a kill from here resumes here
        final = self.observe()
        self.clock.series.append(final)
        self.finished = True
        if self.out:
            self._write_final_files()
            self.checkpoint()  # marked finished: resuming it changes nothing
        return self.summary(final)

    def _write_final_files(self, missing_only=False):
        """observables.csv, the final snapshots and colony.png (with ``missing_only``: those absent)."""
        def wanted(path):
            return not (missing_only and os.path.exists(path))

        path = os.path.join(self.out, io.SERIES)
        if wanted(path):
            io.write_series(path, self.clock.series)
        folder = os.path.join(self.out, io.SNAPSHOTS)
        names = ["cells_final.vtu"] + (["gel_final.vtu"] if self.gel is not None else [])
        if self.snapshots and any(wanted(os.path.join(folder, n)) for n in names):
            self._snapshot("final")
        path = os.path.join(self.out, io.FIGURE)
        if wanted(path):
            try:
                from agents.plotting import colony_figure

                colony_figure(self.cells, self.params, path, gel=self.gel, lattice=self.lattice)
            except ImportError:
                pass

    def extend_to(self, generations):
        """Raise the target to ``generations`` (a resumed run grown further); ValueError if smaller,
        or if the gel box built for the old target is smaller than a new run's would be."""
        generations = check_generations(generations)
        if generations < self.generations:
            raise ValueError(f"--generations {generations} is below the {self.generations} of the "
                             f"run in {self.out}: a resumed run can only be extended")
        if generations == self.generations:
            return
        if self.lattice is not None:
            p = self.params
            r_est = max(expected_colony_radius(2 ** generations, p), p.r_i)
            needed = max(4, int(math.ceil(p.gel_box_factor * r_est / p.gel_spacing))) * p.gel_spacing
            if needed > self.lattice.half_width + 1e-9 * p.gel_spacing:
                limit = self.generations
                while limit < 16:
                    r_next = max(expected_colony_radius(2 ** (limit + 1), p), p.r_i)
                    n_next = max(4, int(math.ceil(p.gel_box_factor * r_next / p.gel_spacing)))
                    if n_next * p.gel_spacing > self.lattice.half_width + 1e-9 * p.gel_spacing:
                        break
                    limit += 1
                raise ValueError(f"--generations {generations}: the gel of the run in {self.out} "
                                 f"was built for {self.generations} generations and holds at most "
                                 f"{limit}; start a new run")
        self.generations = generations
        if self.finished:  # the last row was taken at the old end, off the output grid
            self.clock.series.pop()
            self.finished = False

    def summary(self, final=None):
        final = final or self.observe()
        return {"cells": self.cells.n,
                "gel_particles": 0 if self.gel is None else self.gel.n,
                "gel_particles_active": final["gel_active"],
                "generations": math.log2(self.cells.n),
                "r_b_um": final["r_b_um"], "height_um": final["height_um"],
                "theta_deg": final["theta_deg"], "steps": self.clock.steps,
                "rejected_steps": self.clock.rejected, "seconds": self.seconds,
                "t_h": self.clock.t, "max_overlap_over_R": final["max_overlap_over_R"],
                "nematic_order": final["nematic_order"],
                "threads": numba.get_num_threads(),
                "vertical_fraction": final["vertical_fraction"],
                "debonded_radius_um": final["debonded_radius_um"],
                "volume_um3": final["volume_um3"], "seed": self.seed, "out": self.out,
                "kernel_sources": kernel_sources()}

    # ----------------------------------------------------------------- files
    def _maybe_snapshot(self):
        g = int(math.floor(math.log2(self.cells.n)))
        if self.out and self.snapshots and g > self._snap_generation:
            self._snap_generation = g
            self._snapshot(f"g{g:02d}")

    def _snapshot(self, tag):
        if not self.snapshots:
            return
        folder = os.path.join(self.out, "snapshots")
        os.makedirs(folder, exist_ok=True)
        io.write_cells_vtu(os.path.join(folder, f"cells_{tag}.vtu"), self.cells, self.params.R)
        if self.gel is not None:
            io.write_gel_vtu(os.path.join(folder, f"gel_{tag}.vtu"), self.gel, self.lattice)

    def state_arrays(self):
        """All arrays that define the state (for checkpoints and determinism checks)."""
        c = self.cells
        arrays = {"cell_pos": c.pos, "cell_ori": c.ori, "cell_length": c.length,
                  "cell_birth_length": c.birth_length, "cell_rate": c.rate,
                  "cell_generation": c.generation, "cell_reserve": c.reserve}
        if self.gel is not None:
            arrays.update({"gel_pos": self.gel.pos, "gel_active": self.gel.active,
                           "gel_bonded": self.gel.bonded})
            for name in _LATTICE_ARRAYS:
                arrays["lattice_" + name] = getattr(self.lattice, name)
        return arrays

    def checkpoint(self):
        """Write ``out/checkpoint.npz`` atomically."""
        meta = {"params": self.params.to_dict(), "generations": self.generations, "seed": self.seed,
                "checkpoint_every": self.checkpoint_every, "output_interval": self.output_interval,
                "freeze_every": self.freeze_every, "checkpoint_seconds": self.checkpoint_seconds,
                "finished": self.finished, "rng": self.rng.bit_generator.state,
                "clock": {"t": self.clock.t, "dt": self.clock.dt, "steps": self.clock.steps,
                          "rejected": self.clock.rejected, "next_output": self.clock.next_output,
                          "series": self.clock.series},
                "seconds": self.seconds, "snap_generation": self._snap_generation,
                "kernel_sources": kernel_sources(),
                "rkc": {"rho": self.stepper.rho, "since_rho": self.stepper.since_rho,
                        "structure_changed": self._structure_changed}}
        if self.lattice is not None:
            meta["lattice"] = {k: float(getattr(self.lattice, k)) for k in _LATTICE_SCALARS}
        io.save_checkpoint(os.path.join(self.out, io.CHECKPOINT), self.state_arrays(), meta)

    @classmethod
    def resume(cls, out, progress=False, generations=None, checkpoint_every=None,
               checkpoint_seconds=None):
        """Continue the run whose last checkpoint is in ``out``.

        ``generations`` may extend the run (:meth:`extend_to`); ``checkpoint_every`` and
        ``checkpoint_seconds`` replace the checkpoint's (they change no result). A missing
        checkpoint, or a damaged one, raises ``ValueError`` naming it. A checkpoint written by other
        agent sources (:func:`kernel_sources` differs) warns (RangeWarning): the run would go on with
        another version's physics.
        """
        path = os.path.join(out, io.CHECKPOINT)
        if not os.path.exists(path):
            raise ValueError(f"no checkpoint to resume in {out}")
        arrays, meta = io.load_checkpoint(path)
        written_by = meta.get("kernel_sources")
        if written_by != kernel_sources():
            warnings.warn(f"{path} was written by other agent sources (key {written_by or 'not recorded'}, "
                          f"these are {kernel_sources()}): the resumed run continues another version's "
                          "physics", RangeWarning, stacklevel=2)
        try:
            sim = cls._from_checkpoint(arrays, meta, out, progress)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ValueError(f"{path}: damaged checkpoint ({type(exc).__name__}: {exc})") from None
        if checkpoint_every is not None:
            sim.checkpoint_every = check_checkpoint_every(checkpoint_every)
        if checkpoint_seconds is not None:
            sim.checkpoint_seconds = check_checkpoint_seconds(checkpoint_seconds)
        if generations is not None:
            sim.extend_to(generations)
        return sim

    @classmethod
    def _from_checkpoint(cls, arrays, meta, out, progress):
        sim = cls.__new__(cls)
        sim.params = AgentParams.from_dict(meta["params"]).validate()
        sim.generations = check_generations(meta["generations"])
        sim.seed = meta["seed"]
        sim.checkpoint_every = meta["checkpoint_every"]
        sim.checkpoint_seconds = meta.get("checkpoint_seconds", 60.0)
        sim.finished = bool(meta.get("finished", False))
        sim.output_interval = meta["output_interval"]
        sim.freeze_every = meta["freeze_every"]
        sim.out = out
        sim.progress = progress
        sim.snapshots = True
        sim.rng = Generator(PCG64())
        sim.rng.bit_generator.state = meta["rng"]
        sim.cells = Cells(arrays["cell_pos"], arrays["cell_ori"], arrays["cell_length"],
                          arrays["cell_birth_length"], arrays["cell_rate"],
                          arrays["cell_generation"],
                          arrays["cell_reserve"] if "cell_reserve" in arrays else None)
        clock = meta["clock"]
        sim.clock = Clock(t=clock["t"], dt=clock["dt"], steps=clock["steps"],
                          rejected=clock["rejected"], next_output=clock["next_output"],
                          series=clock["series"])
        if "finished" not in meta:
            # a checkpoint written before runs were marked finished: its last one holds the final
            # row, taken at the very step of the checkpoint (a grid row is taken before its step)
            last = sim.clock.series[-1] if sim.clock.series else {}
            sim.finished = (sim.cells.n >= 2 ** sim.generations
                            and last.get("steps") == sim.clock.steps and last.get("t_h") == sim.clock.t)
        sim.lattice = None
        sim.gel = None
        if "gel_pos" in arrays:
            lat = {name: arrays["lattice_" + name] for name in _LATTICE_ARRAYS}
            lat.update(meta["lattice"])
            sim.lattice = GelLattice(bonded=arrays["gel_bonded"].copy(), **lat)
            sim.gel = Gel(pos=arrays["gel_pos"], active=arrays["gel_active"],
                          bonded=arrays["gel_bonded"])
        sim.dynamics = Dynamics(sim.params, sim.lattice)
        sim.stepper = ChebyshevStepper(sim.dynamics)
        sim.heun = HeunStepper(sim.dynamics)
        sim.stepper.rho = meta["rkc"]["rho"]
        sim.stepper.since_rho = meta["rkc"]["since_rho"]
        sim._structure_changed = meta["rkc"]["structure_changed"]
        sim.seconds = meta["seconds"]
        sim._snap_generation = meta["snap_generation"]
        return sim


# taken once, at import: the sources of the code this process runs, even if the files change later
_KERNEL_SOURCES = kernel_cache.source_key([os.path.dirname(os.path.abspath(__file__))])


def kernel_sources():
    """Hash of the agent model's sources (:func:`biofilm.kernel_cache.source_key` of ``agents/``) as
    they were when this process imported them.

    Recorded in each checkpoint and run summary, so a run can be traced to the code that made it and
    a resume by other code is noticed.
    """
    return _KERNEL_SOURCES


def check_generations(generations):
    """The number of generations as an int in 0..16 (ValueError otherwise)."""
    from biofilm import validate

    value = validate.integer("generations", generations, minimum=0)
    if value > 16:
        raise ValueError(f"generations must be <= 16, got {generations}")
    return value


def check_checkpoint_every(steps):
    """Accepted steps between checkpoints as an int in 1..10**9 (ValueError otherwise)."""
    from biofilm import validate

    value = validate.integer("checkpoint-every", steps, minimum=1)
    if value > 10 ** 9:
        raise ValueError(f"checkpoint-every must be <= 1e9, got {steps}")
    return value


def check_checkpoint_seconds(seconds):
    """Wall-clock seconds between checkpoints as a float in (0, 86400] (ValueError otherwise)."""
    from biofilm import validate

    return float(validate.in_range("checkpoint-seconds", seconds, 0.0, 86400.0, lo_open=True))
