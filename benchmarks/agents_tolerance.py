"""Runtime against accuracy: final r_b and theta against the step-control tolerance.

The same colony (seed, G generations, gel) is grown with several tolerances of the local error
estimate (um); the smallest tolerance is the reference. Because a colony is a chaotic many-body
system, trajectories with different steps separate after a few divisions, so the comparison is of
the observables, and several seeds give the seed-to-seed spread they must be compared with.

    /usr/bin/python3 benchmarks/agents_tolerance.py [--generations 7] [--tolerances 0.2,0.1,0.05,0.02,0.01]
                                                    [--seeds 1,2] [--step-fractions 0.05,0.1] [--json f]
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from agents.params import AgentParams  # noqa: E402
from agents.simulation import Simulation  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=7)
    ap.add_argument("--tolerances", default="0.2,0.1,0.05,0.02,0.01")
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--freeze", type=float, default=None,
                    help="override gel_freeze_distance (0: every gel particle mobile)")
    ap.add_argument("--step-fractions", default=None,
                    help="comma list of max_step_fraction values (displacement rule, units of R) "
                         "to run at every tolerance; default: the parameter's default only")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = []
    for seed in [int(s) for s in args.seeds.split(",")]:
        fractions = ([None] if args.step_fractions is None
                     else [float(f) for f in args.step_fractions.split(",")])
        for tol, frac in [(float(t), f) for t in args.tolerances.split(",") for f in fractions]:
            kw = {"tolerance": tol}
            if frac is not None:
                kw["max_step_fraction"] = frac
            if args.freeze is not None:
                kw["gel_freeze_distance"] = args.freeze
            sim = Simulation(AgentParams(**kw), generations=args.generations, seed=seed)
            start = time.perf_counter()
            s = sim.run()
            row = {"seed": seed, "tolerance_um": tol,
                   "max_step_fraction": sim.params.max_step_fraction,
                   "seconds": time.perf_counter() - start,
                   "steps": s["steps"], "force_evaluations": sim.dynamics.evaluations,
                   "r_b_um": s["r_b_um"], "height_um": s["height_um"], "theta_deg": s["theta_deg"],
                   "max_overlap_over_R": s["max_overlap_over_R"],
                   "nematic_order": s["nematic_order"], "vertical_fraction": s["vertical_fraction"],
                   "cells": s["cells"]}
            rows.append(row)
            print(json.dumps(row), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return rows


if __name__ == "__main__":
    main()
