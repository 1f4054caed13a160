"""Cost of one adaptive step (two force evaluations) against the number of cells, with gel.

Synthetic dome-shaped colonies of N = 100 ... 10^4 cells (cells on a slightly jittered lattice inside
a hemisphere, contacts everywhere) under the particle gel sized for N cells, every gel particle
within ``gel_freeze_distance`` of a cell mobile, as in a run. Prints a table and the fitted log-log
slope of seconds per step against N, serial and threaded kernels (``--threads``).

    /usr/bin/python3 benchmarks/agents_scaling.py [--sizes 100,300,1000,3000,10000] [--json out.json]
"""

import argparse
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from agents.dynamics import Dynamics  # noqa: E402
from agents.gel import build_gel, near_cells  # noqa: E402
from agents.integrate import HeunStepper  # noqa: E402
from agents.params import AgentParams  # noqa: E402
from agents.state import Cells  # noqa: E402


def dome(n_cells, params, seed=0):
    """About n_cells cells lying along x on a lattice inside a hemisphere on the glass."""
    rng = np.random.default_rng(seed)
    R = params.R
    length = 1.5 * params.birth_length
    dx, dy, dz = length + 2 * R - 0.05, 2 * R - 0.05, 2 * R - 0.05
    radius = (n_cells * dx * dy * dz * 3 / (2 * math.pi)) ** (1 / 3)
    for _ in range(60):
        xs = np.arange(-radius, radius + dx, dx)
        ys = np.arange(-radius, radius + dy, dy)
        zs = R - 0.005 + np.arange(0, radius + dz, dz)
        X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
        pts = pts[np.linalg.norm(pts, axis=1) <= radius]
        if len(pts) >= n_cells:
            break
        radius *= 1.02
    pts = pts[np.argsort(np.linalg.norm(pts, axis=1), kind="stable")[:n_cells]]
    ori = np.tile([1.0, 0.0, 0.0], (len(pts), 1)) + 0.05 * rng.normal(size=(len(pts), 3))
    ori[:, 2] *= 0.2
    ori /= np.linalg.norm(ori, axis=1)[:, None]
    n = len(pts)
    return Cells(pos=pts, ori=ori, length=np.full(n, length), birth_length=np.full(n, 1.0),
                 rate=np.full(n, params.growth_rate), generation=np.zeros(n, dtype=np.int64))


def scene(n_cells, params):
    cells = dome(n_cells, params)
    lattice = build_gel(params, n_cells, cells.pos, cells.ori, cells.length)
    candidates = np.flatnonzero(~lattice.fixed).astype(np.int64)
    near = near_cells(lattice.reference, candidates, cells.pos, cells.ori, cells.length,
                      params.gel_freeze_distance)
    mobile = candidates[near]
    return cells, lattice, mobile


def time_step(cells, lattice, mobile, params, parallel, repeats):
    dyn = Dynamics(params, lattice)
    dyn.parallel = parallel
    gpos = lattice.reference.copy()
    bonded = lattice.bonded.copy()
    heun = HeunStepper(dyn)
    heun.step(cells, gpos, mobile, bonded, 1e-9)  # compile / warm up
    best = math.inf
    for _ in range(3):
        t = time.perf_counter()
        for _ in range(repeats):
            heun.step(cells, gpos, mobile, bonded, 1e-9)
        best = min(best, (time.perf_counter() - t) / repeats)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100,300,1000,3000,10000")
    ap.add_argument("--threads", choices=["serial", "parallel", "both"], default="both")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    params = AgentParams()
    sizes = [int(s) for s in args.sizes.split(",")]
    modes = {"serial": [False], "parallel": [True], "both": [False, True]}[args.threads]
    rows = []
    for n in sizes:
        cells, lattice, mobile = scene(n, params)
        row = {"cells": cells.n, "gel_particles": lattice.n, "gel_mobile": int(len(mobile))}
        for par in modes:
            repeats = max(3, int(2e5 / (cells.n + len(mobile))))
            row["parallel" if par else "serial"] = time_step(cells, lattice, mobile, params, par,
                                                             repeats)
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"rows": rows}
    for key in ("serial", "parallel"):
        if key in rows[0]:
            x = np.log([r["cells"] for r in rows])
            y = np.log([r[key] for r in rows])
            out[f"slope_{key}"] = float(np.polyfit(x, y, 1)[0])
            print(f"log-log slope ({key}): {out[f'slope_{key}']:.3f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
