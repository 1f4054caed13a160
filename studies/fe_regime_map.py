"""The finite-element regime diagram (``python -m studies.fe_regime_map``): every point a cohesive path.

    python -m studies.fe_regime_map [--out-dir DIR] [--quick] [--n-M N] [--n-H N] [--V-max V]
                                    [--nu-check]
    mpirun --oversubscribe -n 3 python -m mpi4py.futures -m studies.fe_regime_map ...
                                                     (paths spread over 2 workers, docs/sweeps.md)

The regime map of eq. (14) (``studies.regime_map``) rests on the reduced ODE and its f table. Here
each point of a log grid over M in [1e-2, 1e2] and H in [1e-3, 1e2] is a path of the cohesive-zone
finite-element model with basal friction, grown to the main job's final volume (1e4 cells, V = 394.6
r_i^3), and classified by the rule of :mod:`continuum.model.regimes` at its last state; the local
exponent d ln r_b / d ln V over the last half-decade is reported with it.

Strong form. Units r_i, mu, time 1 / g. The incompressible neo-Hookean gel z > 0 on the glass,
inflated at prescribed biofilm volume V(t) = V_0 e^t with the cavity pressure as multiplier; outside
the defect the gel is held by the cubic irreversible traction–separation law (Gamma = 3 / (2 pi M),
strength sigma_max); the basal layer of the biofilm slides over the glass with the Rayleigh
dissipation D = eta (dA/dt)^2 / (16 pi) of its debonded area A (Supplementary Note 2, eq. (11);
H = eta g r_i^2 / (4 Gamma)).

Weak form. Each volume step V_n -> V minimises over the displacement (the interface history fixed at
its last converged value, so damage never heals) the incremental potential
int psi 2 pi R dA + int psi_c 2 pi R dR + (k/2) (A(u) - A_n)^2 - P (V(u) - V), with
k = Gamma H / (2 pi ln(V / V_n)) (:mod:`continuum.fem.friction_law`); its stationarity in the limit
of a sharp front is eq. (12) discretised in time.

Code. :func:`continuum.fem.cohesive.delaminate` with ``H`` and the defaults chosen from M
(:func:`continuum.fem.cohesive.default_settings`: sigma_max = sqrt(10 / M) mu, a process zone
l_c = 0.19 r_i, except 0.4 of that strength, l_c = 1.19 r_i, at the M ~ 0.066-2 that leave a
bulb); :func:`continuum.model.growth.integrate` gives eq. (14) at the same (H, M) on the shipped
table. The points are those of a :func:`biofilm.sweep.run_sweep` sweep (a record each under
``--out-dir``/points/, reused by a rerun). ``--nu-check`` adds nu = 0.45 and 0.49 at three
of the points (the stability sweep of the defaults).

``--quick``: (M, H) = (0.01, 1e-3) and (10, 10) to V = 3 (tests). Writes ``summary.json``, ``points.csv`` and
``fe_regime_map.png`` (the finite-element regimes as squares on the ODE's map) under ``--out-dir``;
``main`` returns the summary: per point the two regimes and exponents, r_b of both, the process
zone and cohesive length, Newton failures and cutbacks, and the count of agreeing points.
"""

import os
import sys
import time

import numpy as np
from mpi4py import MPI

from biofilm.files import write_csv_atomic, write_json_atomic
from biofilm.errors import SolverError
from biofilm.sweep import read_records, run_sweep
from continuum.fem.cohesive import delaminate
from continuum.model import growth
from continuum.model.energy_function import load_default
from continuum.model.regime_map import grid_axis, regime_map
from studies import option_parser

M_RANGE = (1e-2, 1e2)
H_RANGE = (1e-3, 1e2)
#: The main job's final volume: 1e4 cells (continuum.model.parameters.MATURE_CELLS) at r_i of the seed.
V_MAX = 394.55766243513926
#: (M, H) of the stability check of the defaults at nu = 0.45 and 0.49 (one point a regime).
NU_POINTS = ((0.01, 1.0), (10.0, 1e-3), (10.0, 100.0))
NU_VALUES = (0.45, 0.49)
#: --quick: one cavitating and one friction-limited point (eq. (14): friction takes over at V = 0.59
#: for M = 10, H = 10), to V = 3.
QUICK_POINTS = ((0.01, 1e-3), (10.0, 10.0))
QUICK_V_MAX = 3.0


def point_task(point):
    """One cohesive path with friction and its ODE reference (a sweep point)."""
    result = delaminate(point["M"], point["V_max"], H=point["H"], nu=point["nu"],
                        per_decade=point["per_decade"], comm=MPI.COMM_SELF)
    summary = result.summary()
    ode = growth.integrate(point["H"], point["M"], point["V_max"])
    samples = [dict(s.as_dict()) for s in result.samples]
    return {"point": point, "summary": summary, "samples": samples,
            "ode": {"regime": str(ode.regime[-1]), "exponent": ode.slope(),
                    "r_b": float(ode.r_b[-1]), "V_star": ode.V_star}}


def points(n_M, n_H, V_max, nu_check, per_decade):
    """The sweep's points: the (M, H) grid at nu = 1/2, then the nu check."""
    M_axis = grid_axis("M", *M_RANGE, n_M)
    H_axis = grid_axis("H", *H_RANGE, n_H)
    out = [{"M": float(M), "H": float(H), "nu": 0.5, "V_max": V_max, "per_decade": per_decade}
           for H in H_axis for M in M_axis]
    if nu_check:
        out += [{"M": M, "H": H, "nu": nu, "V_max": V_max, "per_decade": per_decade}
                for M, H in NU_POINTS for nu in NU_VALUES]
    return out, M_axis, H_axis


def figure(records, V_max, path):
    """The ODE's regime map with the finite-element regimes as squares."""
    grid = [r for r in records if r["point"]["nu"] == 0.5]
    M_axis = np.geomspace(*M_RANGE, 60)
    H_axis = np.geomspace(*H_RANGE, 60)
    rmap = regime_map(M_axis, H_axis, V_max, load_default(), progress=False)
    markers = [("finite element (cohesive zone + friction)",
                np.array([r["point"]["M"] for r in grid]), np.array([r["point"]["H"] for r in grid]),
                [r["summary"]["regime"] for r in grid])]
    rmap.plot(path, markers=markers,
              title=f"V = {V_max:.4g} r_i³: eq. (14) (colours), FE model (squares)")


def main(argv=None):
    parser = option_parser(__doc__, "fe_regime_map",
                           quick_help="two points, (M, H) = (0.01, 1e-3) and (10, 10), to V = 3 (tests)")
    parser.add_argument("--n-M", type=int, default=5, help="points along M (default 5)")
    parser.add_argument("--n-H", type=int, default=5, help="points along H (default 5)")
    parser.add_argument("--V-max", type=float, default=V_MAX,
                        help="final volume / r_i^3 (default: the main job's, 1e4 cells)")
    parser.add_argument("--per-decade", type=int, default=8, help="output volumes per decade")
    parser.add_argument("--nu-check", action="store_true",
                        help=f"also nu = {NU_VALUES} at (M, H) = {NU_POINTS}")
    args = parser.parse_args(argv)
    if args.quick:
        args.V_max, args.per_decade = QUICK_V_MAX, 4
        todo = [{"M": M, "H": H, "nu": 0.5, "V_max": args.V_max, "per_decade": args.per_decade}
                for M, H in QUICK_POINTS]
    else:
        todo, _, _ = points(args.n_M, args.n_H, args.V_max, args.nu_check, args.per_decade)
    t0 = time.perf_counter()
    sweep_dir = os.path.join(args.out_dir, "points")
    swept = run_sweep(todo, point_task, sweep_dir, retry_failed=True,
                      progress=sys.stderr.isatty(), label="fe_regime_map")
    found = read_records(sweep_dir, todo)
    results = [found[i]["result"] if found[i]["status"] == "ok" else failed_record(todo[i], found[i])
               for i in range(len(todo))]
    rows, table = [], []
    for rec in results:
        p, s, ode = rec["point"], rec["summary"], rec["ode"]
        entry = {"M": p["M"], "H": p["H"], "nu": p["nu"], "regime": s["regime"],
                 "regime_ode": ode["regime"], "agree": s["regime"] == ode["regime"],
                 "exponent": s["exponent"], "exponent_ode": ode["exponent"],
                 "r_b": s["r_b"], "r_b_ode": ode["r_b"], "theta_deg": s["theta_deg"],
                 "friction_fraction": s["friction_fraction"], "sigma_max": s["sigma_max"],
                 "cohesive_length": s["cohesive_length"], "process_zone": s["process_zone"],
                 "max_energy_balance_error": s["max_energy_balance_error"],
                 "newton_failures": s["newton_failures"], "newton_iterations": s["newton_iterations"],
                 "snaps_crossed": len(s["snaps_crossed"]), "seconds": s["seconds"]}
        rows.append(entry)
        table.append([entry[k] for k in CSV_COLUMNS])
    grid = [e for e in rows if e["nu"] == 0.5]
    summary = {"V_max": args.V_max, "seconds": time.perf_counter() - t0,
               "mpi_ranks": swept["workers"], "agree": sum(e["agree"] for e in grid),
               "points": len(grid), "rows": rows}
    os.makedirs(args.out_dir, exist_ok=True)
    write_csv_atomic(os.path.join(args.out_dir, "points.csv"),
                     ["# python -m studies.fe_regime_map; units r_i, mu, r_i^3"], CSV_COLUMNS, table)
    figure(results, args.V_max, os.path.join(args.out_dir, "fe_regime_map.png"))
    write_json_atomic(os.path.join(args.out_dir, "summary.json"), summary, indent=1)
    for e in rows:
        print(f"M={e['M']:<8.3g} H={e['H']:<8.3g} nu={e['nu']:<5g} FE {e['regime']:<17s} "
              f"({e['exponent']:.3f})  ODE {e['regime_ode']:<17s} ({e['exponent_ode']:.3f})  "
              f"r_b {e['r_b']:.4g} / {e['r_b_ode']:.4g}  {e['seconds']:.0f} s")
    print(f"agree at {summary['agree']} of {summary['points']} points; {summary['seconds']:.0f} s")
    if swept["failed"]:
        # the figure and tables show the failed points (crosses, NaN rows); the run is no success
        raise SolverError(f"{swept['failed']} path(s) failed (records under {sweep_dir}): "
                          + "; ".join(f["error"] for f in swept["failed_points"]))
    return summary


def failed_record(point, record):
    """A row for a path that failed: its point, the ODE's regime, NaN for every FE number."""
    ode = growth.integrate(point["H"], point["M"], point["V_max"])
    nan = float("nan")
    summary = {k: nan for k in ("exponent", "r_b", "theta_deg", "friction_fraction", "sigma_max",
                                "cohesive_length", "process_zone", "max_energy_balance_error",
                                "newton_failures", "newton_iterations", "seconds")}
    summary.update(regime="failed", snaps_crossed=[], error=record.get("error"))
    return {"point": point, "summary": summary,
            "ode": {"regime": str(ode.regime[-1]), "exponent": ode.slope(),
                    "r_b": float(ode.r_b[-1]), "V_star": ode.V_star}}


CSV_COLUMNS = ["M", "H", "nu", "regime", "regime_ode", "agree", "exponent", "exponent_ode", "r_b",
               "r_b_ode", "theta_deg", "friction_fraction", "sigma_max", "cohesive_length",
               "process_zone", "max_energy_balance_error", "newton_failures", "newton_iterations",
               "snaps_crossed", "seconds"]


if __name__ == "__main__":
    main()
