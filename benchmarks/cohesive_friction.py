"""Cohesive paths with basal friction against eq. (14) (``python -m benchmarks.cohesive_friction``).

    python -m benchmarks.cohesive_friction [--out-dir DIR] [--strength S] [--V-max V] [--only NAME ...]
    mpirun --oversubscribe -n 3 python -m mpi4py.futures -m benchmarks.cohesive_friction ...

The checks of docs/cohesive.md ("Friction"), each a path of :func:`continuum.fem.cohesive.delaminate`
to V = 1e3 with the defaults (sigma_max = sqrt(10 / M) mu times ``--strength``) and eq. (14) at the
same (H, M) on the shipped table (:func:`continuum.model.growth.integrate`):

* ``eq14``: (H, M) = (1, 10), (100, 10), (1000, 100): the largest |r_b / r_b(eq. 14) - 1| over
  V in [V*, V_max] (V* of eq. (14)), and over the last decade;
* ``exponent``: the local slope d ln r_b / d ln V over the last half-decade at (1000, 100) and at
  (0, 10), against eq. (14)'s on the same window;
* ``crossover``: M = 10, H in {0, 0.1, 1, 10, 100}: the volume at which the friction fraction reaches
  1/2 (friction takes over), against eq. (14)'s;
* the largest energy-balance error (friction dissipation included) of every path.

Each path is a point of a :func:`biofilm.sweep.run_sweep` sweep (records under ``--out-dir``/paths,
reused by a rerun); the summary is ``--out-dir``/summary.json.
"""

import argparse
import math
import os
import time

import numpy as np
from mpi4py import MPI

from biofilm.files import write_json_atomic
from biofilm.sweep import study_results
from continuum.fem.cohesive import crossing_volume, default_settings, delaminate
from continuum.model import growth
from continuum.model.regimes import PHI_FRICTION

PATHS = {"H1_M10": (1.0, 10.0), "H100_M10": (100.0, 10.0), "H1000_M100": (1000.0, 100.0),
         "H0_M10": (0.0, 10.0), "H0.1_M10": (0.1, 10.0), "H10_M10": (10.0, 10.0)}
EQ14 = ("H1_M10", "H100_M10", "H1000_M100")
CROSSOVER = ("H0_M10", "H0.1_M10", "H1_M10", "H10_M10", "H100_M10")


def path_task(point):
    """One cohesive path and its eq. (14) reference on the same volumes."""
    H, M = point["H"], point["M"]
    sigma = default_settings(M)["sigma_max"] * point["strength"]
    result = delaminate(M, point["V_max"], H=H, sigma_max=sigma, comm=MPI.COMM_SELF)
    V = np.array([s.V for s in result.samples])
    r_b = np.array([s.r_b for s in result.samples])
    ode = growth.integrate(H, M, point["V_max"])
    r_ode = np.exp(np.interp(np.log(V), np.log(ode.V), np.log(ode.r_b)))
    V_star = ode.V_star if ode.V_star is not None else math.inf
    after = V >= V_star
    last_decade = V >= point["V_max"] / 10.0
    window = 0.5
    lo = point["V_max"] / 10.0**window
    return {
        "name": point["name"], "H": H, "M": M, "sigma_max": sigma,
        "summary": result.summary(),
        "V": V.tolist(), "r_b": r_b.tolist(), "r_b_eq14": r_ode.tolist(),
        "max_rel_diff_after_onset": float(np.max(np.abs(r_b[after] / r_ode[after] - 1.0)))
        if after.any() else None,
        "max_rel_diff_last_decade": float(np.max(np.abs(r_b[last_decade] / r_ode[last_decade] - 1.0))),
        "exponent": result.slope(window), "exponent_eq14": ode.slope(window),
        "exponent_window": [lo, point["V_max"]],
        "V_friction": result.friction_onset(),
        "V_friction_eq14": crossing_volume(ode.V, ode.friction_fraction, PHI_FRICTION),
        "V_star_eq14": ode.V_star,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default=os.path.join("out", "benchmarks", "cohesive_friction"))
    parser.add_argument("--strength", type=float, default=1.0,
                        help="interface strength as a multiple of the default sqrt(10/M) mu")
    parser.add_argument("--V-max", type=float, default=1e3)
    parser.add_argument("--only", nargs="+", choices=sorted(PATHS), default=sorted(PATHS))
    args = parser.parse_args(argv)
    points = [{"name": name, "H": PATHS[name][0], "M": PATHS[name][1], "V_max": args.V_max,
               "strength": args.strength} for name in args.only]
    t0 = time.perf_counter()
    results, swept = study_results(points, path_task, os.path.join(args.out_dir, "paths"),
                                   "cohesive_friction", what="path")
    summary = {"seconds": time.perf_counter() - t0, "workers": swept["workers"],
               "strength": args.strength, "paths": {}}
    for rec in results:
        s = rec["summary"]
        entry = {k: rec[k] for k in ("H", "M", "sigma_max", "max_rel_diff_after_onset",
                                     "max_rel_diff_last_decade", "exponent", "exponent_eq14",
                                     "exponent_window", "V_friction", "V_friction_eq14",
                                     "V_star_eq14")}
        entry.update({k: s[k] for k in ("r_b", "V_star", "regime", "friction_fraction",
                                         "max_energy_balance_error", "process_zone",
                                         "cohesive_length", "newton_failures", "newton_iterations",
                                         "seconds", "dofs")})
        entry["r_b_eq14"] = rec["r_b_eq14"][-1]
        if rec["V_friction"] and rec["V_friction_eq14"]:
            entry["V_friction_ratio"] = rec["V_friction"] / rec["V_friction_eq14"]
        summary["paths"][rec["name"]] = entry
        print(f"{rec['name']}: r_b {entry['r_b']:.4f} (eq. 14 {entry['r_b_eq14']:.4f}), max diff "
              f"after V* {entry['max_rel_diff_after_onset']}, last decade "
              f"{entry['max_rel_diff_last_decade']:.4f}; slope {entry['exponent']:.4f} "
              f"(eq. 14 {entry['exponent_eq14']:.4f}); V_friction {entry['V_friction']} "
              f"(eq. 14 {entry['V_friction_eq14']}); energy balance "
              f"{entry['max_energy_balance_error']:.2e}; {entry['seconds']:.0f} s")
    write_json_atomic(os.path.join(args.out_dir, "summary.json"), summary, indent=1)
    return summary


if __name__ == "__main__":
    main()
