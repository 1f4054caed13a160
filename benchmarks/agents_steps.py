"""Cost of a stretch of a real run: resume a checkpoint and take a fixed number of steps.

    /usr/bin/python3 benchmarks/agents_steps.py OUT_DIR [--steps 400] [--threads serial|parallel]
        [--skin UM] [--no-patch] [--profile FILE]

OUT_DIR holds a ``checkpoint.npz`` of a run (``benchmarks/agents_runs.py --out OUT_DIR``); nothing
is written there. Prints one JSON line: cells, wall and CPU seconds, force evaluations, list
builds, simulated hours, evaluations per simulated hour (the cost measure that does not depend on
the machine's load) and a SHA-256 of the final state, so that two variants (serial against
threaded kernel, before against after a change) can be compared bit for bit. Threads: run with
``NUMBA_NUM_THREADS=2`` for ``--threads parallel``.
"""

import argparse
import hashlib
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from agents.simulation import Simulation  # noqa: E402


def state_digest(sim):
    """SHA-256 of positions, orientations, lengths and gel positions."""
    h = hashlib.sha256()
    for a in (sim.cells.pos, sim.cells.ori, sim.cells.length):
        h.update(a.tobytes())
    if sim.gel is not None:
        h.update(sim.gel.pos.tobytes())
    return h.hexdigest()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--threads", choices=("serial", "parallel", "auto"), default="serial")
    ap.add_argument("--skin", type=float, default=None, help="Verlet skin in um (default: the run's)")
    ap.add_argument("--no-patch", action="store_true",
                    help="rebuild the neighbour lists after every division instead of carrying them over")
    ap.add_argument("--profile", default=None, help="write a cProfile of the timed steps here")
    args = ap.parse_args(argv)
    sim = Simulation.resume(args.out)
    sim.out = None  # measure only: no checkpoints, snapshots or series
    sim.dynamics.parallel = {"serial": False, "parallel": True, "auto": None}[args.threads]
    sim.generations = 16  # do not stop at the run's target
    sim.finished = False  # a finished run's checkpoint is measured as well: go on from its end state
    if args.skin is not None:
        sim.dynamics.skin = args.skin
    sim.dynamics.patch_divisions = not args.no_patch
    steps0, t0, evals0 = sim.clock.steps, sim.clock.t, sim.dynamics.evaluations
    builds0, cells0 = sim.dynamics.list_builds, sim.cells.n
    sim.step()  # compile outside the timing
    profiler = None
    if args.profile:
        import cProfile

        profiler = cProfile.Profile()
        profiler.enable()
    wall, cpu = time.perf_counter(), time.process_time()
    sim.run(max_steps=steps0 + 1 + args.steps)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    if profiler is not None:
        profiler.disable()
        profiler.dump_stats(args.profile)
    hours = sim.clock.t - t0
    evals = sim.dynamics.evaluations - evals0
    row = {"cells_start": cells0, "cells_end": sim.cells.n, "steps": args.steps,
           "threads": args.threads, "numba_threads": int(os.environ.get("NUMBA_NUM_THREADS", 0)),
           "wall_s": wall, "cpu_s": cpu, "force_evaluations": evals,
           "list_builds": sim.dynamics.list_builds - builds0,
           "patched_divisions": sim.dynamics.patched_divisions, "skin_um": sim.dynamics.skin,
           "simulated_h": hours,
           "evaluations_per_h": evals / hours if hours > 0 else None,
           "ms_per_evaluation_wall": 1e3 * wall / max(evals, 1),
           "state_sha256": state_digest(sim), "load_average": os.getloadavg()}
    print(json.dumps(row), flush=True)
    return row


if __name__ == "__main__":
    main()
