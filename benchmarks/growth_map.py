"""Benchmark: the 100 x 100 regime map (``python benchmarks/growth_map.py``).

Prints (1) the in-process time of :func:`continuum.model.regimes.regime_map` after the Numba kernel is
compiled/loaded from cache, (2) the wall time of ``biofilm regime-map`` end to end (process start,
imports, cached kernel, CSV and PNG), serial and under ``mpirun -n 2``.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time

from continuum.model import regimes
from continuum.model.energy_function import load_default


def wall(cmd, env):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main():
    ef = load_default()
    M = regimes.grid_axis("M", *regimes.DEFAULT_M_RANGE, 100)
    H = regimes.grid_axis("H", *regimes.DEFAULT_H_RANGE, 100)
    t0 = time.perf_counter()
    regimes.regime_map(M[:2], H[:2], 1e3, ef)
    print(f"kernel compile or cache load: {time.perf_counter() - t0:.2f} s")
    best = min(regimes.regime_map(M, H, 1e3, ef).seconds for _ in range(3))
    rmap = regimes.regime_map(M, H, 1e3, ef)
    print(f"100 x 100 map in process: {best:.3f} s (best of 3), {rmap.steps / M.size / H.size:.0f} "
          f"Rosenbrock steps per point, {rmap.counts()}")
    biofilm = shutil.which("biofilm", path=os.path.dirname(sys.executable)) or "biofilm"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    with tempfile.TemporaryDirectory() as tmp:
        args = ["regime-map", "--out", os.path.join(tmp, "m.csv"), "--plot",
                os.path.join(tmp, "m.png"), "--no-progress", "--json"]
        serial = min(wall([biofilm, *args], env) for _ in range(3))
        print(f"biofilm regime-map 100 x 100 (CSV + PNG), 1 process: {serial:.2f} s wall")
        if shutil.which("mpirun"):
            par = min(wall(["mpirun", "-n", "2", biofilm, *args], env) for _ in range(3))
            print(f"mpirun -n 2 biofilm regime-map 100 x 100 (CSV + PNG): {par:.2f} s wall")


if __name__ == "__main__":
    main()
