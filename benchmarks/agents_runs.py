"""Full agent runs with gel: wall time to 2**G cells (10 and 13 generations; 15 as a stretch).

    /usr/bin/python3 benchmarks/agents_runs.py --generations 10 [--seed 1] [--out DIR] [--json f]
        [--tolerance TOL] [--max-step-fraction F] [--threads N]

Each run is the CLI's ``Simulation`` with default parameters; the JSON line printed is the run's
summary (cells, gel particles, steps, seconds, r_b, theta, max overlap ...). Runs checkpoint to
``--out`` so a long one can be continued with ``biofilm agents --resume --out DIR``.
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from agents.threads import set_threads  # noqa: E402
from agents.params import AgentParams  # noqa: E402
from agents.simulation import Simulation  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-gel", action="store_true")
    ap.add_argument("--tolerance", type=float, default=AgentParams.tolerance)
    ap.add_argument("--max-step-fraction", type=float, default=AgentParams.max_step_fraction)
    ap.add_argument("--threads", type=int, default=None,
                    help="Numba threads (default NUMBA_NUM_THREADS; 1: serial kernel)")
    args = ap.parse_args(argv)
    if args.threads is not None:
        set_threads(args.threads)
    out = args.out or os.path.join("out", f"agents_g{args.generations}")
    params = AgentParams(gel=not args.no_gel, tolerance=args.tolerance,
                         max_step_fraction=args.max_step_fraction)
    sim = Simulation(params, generations=args.generations, seed=args.seed, out=out, progress=True)
    cpu = time.process_time()
    summary = sim.run()
    # CPU time of this process: less sensitive than wall time to other jobs on the shared machine
    summary["cpu_seconds"] = time.process_time() - cpu
    summary["force_evaluations"] = sim.dynamics.evaluations
    summary["rho_evaluations"] = sim.stepper.rho_evaluations
    summary["rho_estimates"] = sim.stepper.rho_estimates
    summary["list_builds"] = sim.dynamics.list_builds
    summary["rejections"] = sim.stepper.rejections  # rejected attempts by cause (this process)
    summary["load_average_end"] = os.getloadavg()
    print(json.dumps(summary), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summary, fh, indent=1)
    return summary


if __name__ == "__main__":
    main()
