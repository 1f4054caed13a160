"""Cost of one force evaluation and of one neighbour-list build at the state of a checkpoint.

    /usr/bin/python3 benchmarks/agents_kernel.py OUT_DIR [--repeats 300]

OUT_DIR holds a ``checkpoint.npz`` of a run (``benchmarks/agents_runs.py --out OUT_DIR``). Prints
the scene size, the number of listed pairs, and the CPU time (``time.process_time``: less
sensitive than wall time to other jobs on the shared machine) per packed-rate evaluation (what
every RKC stage calls) and per list build; the evaluation again with every gel particle held, whose
cost per cell and whose difference per mobile gel particle split the evaluation between the two
(times the force evaluations per step of ``benchmarks/agents_steps.py``: microseconds per cell-step
and per gel-particle-step).
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from agents.neighbours import build_lists  # noqa: E402
from agents.simulation import Simulation  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--repeats", type=int, default=300)
    args = ap.parse_args(argv)
    sim = Simulation.resume(args.out)
    mobile = sim._mobile()
    gpos, bonded = sim._gel_arrays()
    cells = sim.cells
    y = sim.stepper._pack(cells, gpos, mobile)
    dyn = sim.dynamics
    work = gpos.copy()
    dyn.packed_rate(y, cells.length, work, mobile, bonded)  # compile and build the lists
    lists = dyn.lists
    t = time.process_time()
    for _ in range(args.repeats):
        dyn.packed_rate(y, cells.length, work, mobile, bonded)
    rate = (time.process_time() - t) / args.repeats
    # the same scene with every gel particle held: the cell-cell and cell-gel contacts stay (the
    # cell-gel lists hold frozen particles too), the springs and bonds of the mobile gel drop out,
    # so the difference is the mobile gel's share
    held = mobile[:0]
    y_held = sim.stepper._pack(cells, gpos, held)
    dyn.packed_rate(y_held, cells.length, work, held, bonded)
    t = time.process_time()
    for _ in range(args.repeats):
        dyn.packed_rate(y_held, cells.length, work, held, bonded)
    rate_held = (time.process_time() - t) / args.repeats
    dyn.packed_rate(y, cells.length, work, mobile, bonded)  # the run's lists again
    builds = max(3, args.repeats // 15)
    t = time.process_time()
    for _ in range(builds):
        build_lists(cells.pos, cells.ori, cells.length, gpos, mobile, dyn.kp[0], dyn.kp[4], dyn.skin,
                    True)
    build = (time.process_time() - t) / builds
    row = {"cells": cells.n, "gel_particles": int(gpos.shape[0]), "gel_mobile": int(len(mobile)),
           "cell_pairs": int(lists.cc_nbr.shape[0] // 2), "cell_gel_pairs": int(lists.cg_nbr.shape[0]),
           "rate_ms_cpu": 1e3 * rate, "list_build_ms_cpu": 1e3 * build,
           "rate_gel_held_ms_cpu": 1e3 * rate_held,
           "us_per_cell_evaluation": 1e6 * rate_held / cells.n,
           "us_per_mobile_particle_evaluation": (1e6 * (rate - rate_held) / len(mobile)
                                                 if len(mobile) else None),
           "load_average": os.getloadavg()}
    print(json.dumps(row))
    return row


if __name__ == "__main__":
    main()
