"""Work = energy along one mesh path: f(x) - f(x0) against the integral of p dx, x0 = 1e-2.

The bordered Newton makes p the exact derivative of the discrete energy with respect to the volume, so
the two agree up to the Newton tolerance and the quadrature of the integral. The integral is the cubic
Hermite rule in x with p and dp/dx = 1 / (g . K^-1 g) at every point (State.dp). The residual falls
with the point density as the quadrature error does, which shows that it is quadrature, not
inconsistency. Prints the largest relative residual over x in [1e-2, 1e3] for 10, 20, 40 points a
decade, on P2+/P1disc with 8 cells a quarter (the coarsest mesh of the shipped table).

    python -m benchmarks.f_work_energy        (from the repository root)
"""

import os
import time

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from continuum.fem.table import ELEMENTS, fem_path
from meshes.blister import square_R_out


def main():
    print(f"load {os.getloadavg()}")
    print("| points a decade | max abs(f - f0 - int p dx) / f, x in [1e-2, 1e3] | at x | seconds |")
    print("|---:|---:|---:|---:|")
    for per_decade in (10, 20, 40):
        xs = np.logspace(-2, 3, 5 * per_decade + 1)
        t0 = time.perf_counter()
        rows, failure = fem_path(xs, 0, R_out=square_R_out(4), cells_per_quarter=8, xi_cells=32,
                                 **ELEMENTS["p2+p1disc"])
        assert failure is None, failure
        x, f, p, dp = (np.array([r[k] for r in rows]) for k in ("x", "f", "p", "dp"))
        w = CubicHermiteSpline(x, p, dp)
        res = np.array([abs(f[0] + w.integrate(x[0], b) - fb) / fb for b, fb in zip(x[1:], f[1:])])
        k = int(res.argmax())
        print(f"| {per_decade} | {res[k]:.2e} | {x[k + 1]:.3g} | {time.perf_counter() - t0:.1f} |",
              flush=True)


if __name__ == "__main__":
    main()
