"""Frozen far gel against the full gel: the shortcut must not change the observables.

Grows the same colonies with ``gel_freeze_distance`` (default 12 um: gel particles farther than
that from every cell stay frozen until a cell comes near) and with 0 (every gel particle moves),
and prints both runs' r_b, height, theta, debonded radius and wall time, per seed. The difference
is to be compared with the seed-to-seed spread and with the tolerance study.

    /usr/bin/python3 benchmarks/agents_freeze.py [--generations 7] [--seeds 1,2] [--json f]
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
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = []
    for seed in [int(s) for s in args.seeds.split(",")]:
        for freeze in (AgentParams().gel_freeze_distance, 0.0):
            sim = Simulation(AgentParams(gel_freeze_distance=freeze), generations=args.generations,
                             seed=seed)
            start = time.perf_counter()
            s = sim.run()
            row = {"seed": seed, "freeze_distance_um": freeze,
                   "seconds": time.perf_counter() - start, "steps": s["steps"],
                   "gel_mobile": s["gel_particles_active"], "gel_particles": s["gel_particles"],
                   "r_b_um": s["r_b_um"], "height_um": s["height_um"], "theta_deg": s["theta_deg"],
                   "debonded_radius_um": s["debonded_radius_um"]}
            rows.append(row)
            print(json.dumps(row), flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return rows


if __name__ == "__main__":
    main()
