"""Runtime against error of the energy function f(x) for mesh families and refinement levels.

For each setting: the wall time of one volume path through x in [1e-4, 1e3] (43 points) and the error
of f at x = 1e-4 against the exact small-x limit 3/4 x^2, plus the reach (largest x solved).
Prints a Markdown table and writes out/f_runtime_vs_error.png.

    python -m benchmarks.f_runtime_vs_error        (from the repository root)
"""

import os
import time

import numpy as np

from continuum.blister import Blister, ConvergenceError

SETTINGS = [  # (label, cells along the quarter, geometry order, pressure space)
    ("Taylor-Hood, isoparametric, 4 cells/quarter (level 0)", 4, 2, "continuous"),
    ("Taylor-Hood, isoparametric, 6 cells/quarter", 6, 2, "continuous"),
    ("Taylor-Hood, isoparametric, 8 cells/quarter (level 1, default)", 8, 2, "continuous"),
    ("Taylor-Hood, isoparametric, 16 cells/quarter (level 2)", 16, 2, "continuous"),
    ("Taylor-Hood, straight cells, 8 cells/quarter", 8, 1, "continuous"),
    ("Taylor-Hood, straight cells, 16 cells/quarter", 16, 1, "continuous"),
    ("P2/P1disc, isoparametric, 16 cells/quarter", 16, 2, "dg1"),
    ("P2/P1disc, isoparametric, 32 cells/quarter", 32, 2, "dg1"),
    ("P2/P0, isoparametric, 16 cells/quarter", 16, 2, "dg0"),
]


def measure(n, order, pressure, xs):
    """Time one path; return (seconds, error at 1e-4, largest x reached, dofs)."""
    t0 = time.perf_counter()
    problem = Blister(level=0, cells_per_quarter=n, geometry_order=order, pressure=pressure)
    reached, error = 0.0, np.nan
    try:
        for x in xs:
            state, _ = problem.solve_to(float(x))
            reached = x
            if x == xs[0]:
                error = abs(state.f / (0.75 * x**2) - 1)
    except ConvergenceError:
        pass
    dofs = problem.dofs
    problem.destroy()
    return time.perf_counter() - t0, error, reached, dofs


def main():
    xs = np.logspace(-4, 3, 43)
    rows = []
    print("| setting | dofs | seconds | rel. error of f at x = 1e-4 | reached x |")
    print("|---|---:|---:|---:|---:|")
    for label, n, order, pressure in SETTINGS:
        seconds, error, reached, dofs = measure(n, order, pressure, xs)
        rows.append((label, seconds, error, reached))
        print(f"| {label} | {dofs} | {seconds:.2f} | {error:.2e} | {reached:g} |", flush=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for label, seconds, error, reached in rows:
        ax.loglog(seconds, error, "o", label=f"{label} (x <= {reached:g})")
    ax.set_xlabel("wall time of the path to x = 1e3 [s]")
    ax.set_ylabel("relative error of f at x = 1e-4")
    ax.legend(fontsize=6)
    os.makedirs("out", exist_ok=True)
    fig.tight_layout()
    fig.savefig("out/f_runtime_vs_error.png", dpi=120)


if __name__ == "__main__":
    main()
