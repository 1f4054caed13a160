"""Benchmark: one trajectory of eq. (14) to V = 1e3 (``python benchmarks/growth_trajectory.py``).

Prints the median and best wall time over many runs after a warm-up, per integrator, for a few
(H, M), using the shipped FEM table (or $BIOFILM_F_TABLE).
"""

import statistics
import time

from continuum.model import growth
from continuum.model.energy_function import load_default

CASES = [(0.1, 0.18), (0.1, 1.0), (0.1, 8.0), (1e-3, 1e3), (10.0, 10.0), (0.0, 10.0)]


def bench(H, M, method, repeat):
    ef = load_default()
    growth.integrate(H, M, 1e3, method=method, ef=ef)  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        traj = growth.integrate(H, M, 1e3, method=method, ef=ef)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), traj


def main():
    print(f"table: {load_default().source}")
    print(f"{'H':>7} {'M':>7} {'method':>12} {'median ms':>10} {'best ms':>8} {'rhs':>7} "
          f"{'regime':>17} {'r_b':>9}")
    for H, M in CASES:
        for method, repeat in (("adaptive", 200), ("euler", 20)):
            med, best, traj = bench(H, M, method, repeat)
            print(f"{H:7g} {M:7g} {traj.method:>12} {med * 1e3:10.3f} {best * 1e3:8.3f} "
                  f"{traj.rhs_evaluations:7d} {traj.regime[-1]:>17} {traj.r_b[-1]:9.5f}")
            if H == 0.0:
                break


if __name__ == "__main__":
    main()
