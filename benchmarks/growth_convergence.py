"""Benchmark: Euler vs adaptive, runtime against error (``python benchmarks/growth_convergence.py``).

Error of r_b at V = 1e3 relative to a Radau reference at rtol 1e-12; times are the best of 3 runs
per setting. Same measurement as ``python -m studies.ode_convergence`` (which also draws it).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from continuum.model import growth  # noqa: E402
from continuum.model.energy_function import load_default  # noqa: E402
from studies.ode_convergence import CASES, measure, observed_orders  # noqa: E402


def main():
    ef = load_default()
    growth.integrate(0.1, 1.0, 1e3, ef=ef)
    rows = measure(ef)
    print(f"table: {ef.source}")
    for H, M in CASES:
        print(f"H={H:g} M={M:g}: Euler observed orders "
              + ", ".join(f"{o:.3f}" for o in observed_orders(rows, H, M)))
    print("| H | M | method | steps/decade or rtol | rel. error r_b(1e3) | ms | rhs evals |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]:g} | {r[1]:g} | {r[2]} | {r[3]:g} | {r[4]:.2e} | {r[5] * 1e3:.2f} | "
              f"{r[6]} |")


if __name__ == "__main__":
    main()
