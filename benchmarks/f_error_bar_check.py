"""Independent check of the shipped table's error bars with a second element family.

P2 / discontinuous-P1 pressure on 16 and 32 cells a quarter converges from above at order ~1.8; its
Richardson extrapolation is a reference independent of the Taylor-Hood table. Prints, at a few x,
the table's f, its err_f, the reference and the actual deviation. Takes about 4 minutes on 2 cores.

    python -m benchmarks.f_error_bar_check        (from the repository root)
"""

import numpy as np

from continuum.blister import Blister
from continuum.energy_function import load_default

XS = (1e-4, 1.0, 10.0, 100.0, 1000.0)
ORDER = 1.8  # measured order of the P2 / P1disc family at x = 1e-4 (16 -> 32 cells)


def path(cells):
    problem = Blister(level=0, cells_per_quarter=cells, pressure="dg1")
    values = {}
    for x in np.logspace(-4, 3, 29):
        state, _ = problem.solve_to(float(x))
        for target in XS:
            if np.isclose(x, target):
                values[target] = state.f
    problem.destroy()
    return values


def main():
    table = load_default()
    coarse, fine = path(16), path(32)
    print("| x | table f/x^2 | table err_f / f | P2/P1disc 16 | 32 | extrapolated | table - reference |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for x in XS:
        reference = fine[x] - (coarse[x] - fine[x]) / (2**ORDER - 1)
        f = float(table.f(x))
        print(f"| {x:g} | {f / x**2:.7f} | {float(table.err_f(x)) / f:.2e} | {coarse[x] / x**2:.7f} | "
              f"{fine[x] / x**2:.7f} | {reference / x**2:.7f} | {(f - reference) / f:+.1e} |")


if __name__ == "__main__":
    main()
