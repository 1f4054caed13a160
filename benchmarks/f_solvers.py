"""Direct solvers for the bordered Newton of the blister: wall time of one 71-point path.

P2+bubble / P1disc, 12 cells a quarter, square cells (R_out = cosh 2 pi), x = 1e-4 ... 1e3 (the shipped
table's grid); MUMPS LU (the default of continuum.fem.solvers), MUMPS LU with METIS ordering, MUMPS LDL^T
(``Blister(factorization="ldlt")``, what the table uses) with AMD and METIS ordering, UMFPACK and
SuperLU. The symbolic factorisation is reused across Newton steps in every case (same nonzero
pattern). Prints seconds and f at x = 1 and 1000 (all agree to the Newton tolerance).

    python -m benchmarks.f_solvers        (from the repository root)
"""

import os
import subprocess
import sys

CODE = r"""
import sys, time, numpy as np
from continuum.fem.blister import Blister
from meshes.blister import square_R_out
mode, n = sys.argv[1], int(sys.argv[2])
pb = Blister(level=0, cells_per_quarter=n, R_out=square_R_out(4), xi_cells=4 * n, pressure="dg1",
             bubble=True, factorization="ldlt" if mode.startswith("ldlt") else "lu")
F = pb.ksp.getPC().getFactorMatrix() if mode in ("metis", "ldlt-metis") else None
if F is not None:
    F.setMumpsIcntl(7, 5)
if mode in ("superlu", "umfpack"):
    pb.ksp.getPC().setFactorSolverType(mode)
t0 = time.perf_counter()
f = {}
for x in np.logspace(-4, 3, 71):
    state, _ = pb.solve_to(float(x))
    f[round(float(np.log10(x)), 6)] = state.f
print(f"| {mode} | {time.perf_counter() - t0:.1f} | {f[0.0]:.12g} | {f[3.0]:.12g} |")
"""


def main():
    print(f"load {os.getloadavg()}")
    print("| solver | seconds | f(1) | f(1000) |")
    print("|---|---:|---:|---:|")
    for mode in ("lu", "metis", "ldlt", "ldlt-metis", "umfpack", "superlu"):
        out = subprocess.run([sys.executable, "-c", CODE, mode, "12"], capture_output=True, text=True)
        line = [ln for ln in out.stdout.splitlines() if ln.startswith("|")]
        print(line[-1] if line else f"| {mode} | failed: {out.stderr.strip()[-200:]} | | |", flush=True)
    print(f"load {os.getloadavg()}")


if __name__ == "__main__":
    main()
