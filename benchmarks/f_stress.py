"""Stress test of the f(x) solver: x in [1e-4, 1e3], nu in {0.25, 0.3, 0.45, 0.49, 0.5}, levels 0 and 1.

With ``--shipped``: instead, the meshes of the shipped table's element (P2+bubble / P1disc, square cells,
R_out = cosh 2 pi) from 8 to 24 cells a quarter, nu = 0.5, on the table's 71 points.

Records, for every (nu, level): points reached, Newton failures that survived cutback (with the step and
reason), cutbacks and the largest Newton iteration count of any point. Prints a Markdown table.

    python -m benchmarks.f_stress        (from the repository root)
    python -m benchmarks.f_stress --nu 0.25,0.3    (only these Poisson ratios)
"""

import numpy as np

from continuum.fem.table import fem_path


def shipped():
    from continuum.fem.table import ELEMENTS, default_x
    from meshes.blister import square_R_out

    xs = default_x(1e-4, 1e3, 71)
    print("| cells a quarter | points reached | x reached | cutbacks | max Newton its at a point | failure |")
    print("|---:|---:|---:|---:|---:|---|")
    for n in (8, 10, 12, 14, 16, 20, 24):
        rows, failure = fem_path(xs, 0, R_out=square_R_out(4), cells_per_quarter=n, xi_cells=4 * n,
                                 **ELEMENTS["p2+p1disc"])
        cutbacks = sum(r["cutbacks"] for r in rows)
        its = max(r["newton_iterations"] for r in rows) if rows else 0
        reached = rows[-1]["x"] if rows else 0.0
        reason = "none" if failure is None else f"x={failure['x']:.3g}: {failure['reason'][:80]}"
        print(f"| {n} | {len(rows)}/{len(xs)} | {reached:g} | {cutbacks} | {its} | {reason} |", flush=True)


def main():
    import sys

    if "--shipped" in sys.argv:
        return shipped()
    xs = np.logspace(-4, 3, 43)
    nus = (0.25, 0.3, 0.45, 0.49, 0.5)
    if "--nu" in sys.argv:
        nus = tuple(float(v) for v in sys.argv[sys.argv.index("--nu") + 1].split(","))
    print("| nu | level | points reached | x reached | cutbacks | max Newton its at a point | failure |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for nu in nus:
        for level in (0, 1):
            rows, failure = fem_path(xs, level, nu=nu)
            cutbacks = sum(r["cutbacks"] for r in rows)
            its = max(r["newton_iterations"] for r in rows) if rows else 0
            reached = rows[-1]["x"] if rows else 0.0
            reason = "none" if failure is None else f"x={failure['x']:.3g}: {failure['reason'][:80]}"
            print(f"| {nu} | {level} | {len(rows)}/{len(xs)} | {reached:g} | {cutbacks} | {its} | {reason} |",
                  flush=True)


if __name__ == "__main__":
    main()
