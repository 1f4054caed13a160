"""Convergence of the integrators of eq. (14) (``python -m studies.ode_convergence``).

Euler (forward, in V, geometric steps) against the adaptive solve_ivp integrator: error of r_b at
V = 1e3 against a Radau reference at rtol 1e-12, the observed order of Euler, and runtime against
error (``ode_convergence.png``, ``ode_convergence.csv``).

    python -m studies.ode_convergence [--out-dir DIR] [--quick]

``--quick`` measures the first case only, with 125 ... 1000 Euler steps a decade, rtol 1e-3 ... 1e-6
and one timing each. ``main`` returns the observed orders of Euler per case.
"""

import math
import os
import time

import numpy as np

from continuum.model import growth
from continuum.model.energy_function import load_default
from biofilm.files import save_figure, write_csv_atomic
from studies import option_parser

#: (H, M) of the measured cases: moderate friction, stiff small friction, friction-dominated.
CASES = [(0.1, 1.0), (1e-2, 100.0), (10.0, 10.0)]
EULER_STEPS = (125, 250, 500, 1000, 2000, 4000, 8000, 16000)
ADAPTIVE_RTOL = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
V_MAX = 1e3


def _timed(fn, repeat):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def measure(ef, cases=CASES, repeat=3, euler_steps=EULER_STEPS, adaptive_rtol=ADAPTIVE_RTOL):
    """Rows (H, M, method, setting, error, seconds, rhs evaluations); error relative on r_b."""
    rows = []
    for H, M in cases:
        ref = growth.integrate(H, M, V_MAX, ef=ef, rtol=1e-12, atol=1e-14,
                               ivp_method="Radau").r_b[-1]
        for n in euler_steps:
            traj, sec = _timed(lambda: growth.integrate(H, M, V_MAX, method="euler", ef=ef,
                                                        steps_per_decade=n), repeat)
            rows.append((H, M, "euler", n, abs(traj.r_b[-1] / ref - 1), sec,
                         traj.rhs_evaluations))
        for rtol in adaptive_rtol:
            traj, sec = _timed(lambda: growth.integrate(H, M, V_MAX, ef=ef, rtol=rtol,
                                                        atol=rtol * 1e-2), repeat)
            rows.append((H, M, "adaptive", rtol, abs(traj.r_b[-1] / ref - 1), sec,
                         traj.rhs_evaluations))
    return rows


def observed_orders(rows, H, M):
    """log2(e_n / e_2n) for successive Euler step counts of one case."""
    e = [r[4] for r in rows if r[0] == H and r[1] == M and r[2] == "euler"]
    return [math.log2(a / b) for a, b in zip(e[:-1], e[1:])]


def main(argv=None):
    parser = option_parser(__doc__, quick_help="first case, 4 Euler and 4 adaptive runs, one "
                                               "timing each")
    args = parser.parse_args(argv)
    ef = load_default()
    growth.integrate(0.1, 1.0, V_MAX, ef=ef)  # warm-up
    cases = CASES[:1] if args.quick else CASES
    if args.quick:
        rows = measure(ef, cases, repeat=1, euler_steps=EULER_STEPS[:4],
                       adaptive_rtol=ADAPTIVE_RTOL[:4])
    else:
        rows = measure(ef, cases)
    write_csv_atomic(os.path.join(args.out_dir, "ode_convergence.csv"),
                     ["# python -m studies.ode_convergence; rel_error of r_b at V = 1e3"],
                     ["H", "M", "method", "setting", "rel_error", "seconds", "rhs_evaluations"],
                     rows)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.2), constrained_layout=True)
    for (H, M), colour in zip(cases, ["tab:blue", "tab:orange", "tab:green"]):
        eu = [r for r in rows if r[:2] == (H, M) and r[2] == "euler"]
        ad = [r for r in rows if r[:2] == (H, M) and r[2] == "adaptive"]
        ax.loglog([r[3] for r in eu], [r[4] for r in eu], "o-", color=colour,
                  label=f"Euler, H={H:g}, M={M:g}")
        bx.loglog([r[5] * 1e3 for r in eu], [r[4] for r in eu], "o-", color=colour,
                  label=f"Euler, H={H:g}, M={M:g}")
        bx.loglog([r[5] * 1e3 for r in ad], [r[4] for r in ad], "s--", color=colour,
                  label=f"adaptive (LSODA), H={H:g}, M={M:g}")
    n = np.array(sorted({r[3] for r in rows if r[2] == "euler"}), dtype=float)
    ax.loglog(n, 0.5 * rows[0][4] * n[0] / n, "k:", label="slope -1 (first order)")
    ax.set_xlabel("Euler steps per decade of V")
    ax.set_ylabel("relative error of r_b at V = 1e3")
    ax.set_title("forward Euler in V converges at first order")
    bx.set_xlabel("run time per trajectory (ms)")
    bx.set_ylabel("relative error of r_b at V = 1e3")
    bx.set_title("error against run time")
    for a in (ax, bx):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    save_figure(fig, os.path.join(args.out_dir, "ode_convergence.png"))
    plt.close(fig)
    result = {"cases": {}}
    for H, M in cases:
        orders = observed_orders(rows, H, M)
        result["cases"][f"H={H:g},M={M:g}"] = {"H": H, "M": M, "euler_orders": orders}
        print(f"H={H:g} M={M:g}: Euler observed orders {', '.join(f'{o:.3f}' for o in orders)}")
    print(f"{'H':>6} {'M':>6} {'method':>9} {'setting':>9} {'rel.error':>10} {'ms':>8} {'rhs':>7}")
    for r in rows:
        print(f"{r[0]:6g} {r[1]:6g} {r[2]:>9} {r[3]:9g} {r[4]:10.2e} {r[5] * 1e3:8.3f} {r[6]:7d}")
    return result


if __name__ == "__main__":
    main()
