"""The agents' regime diagram: a 3 x 3 grid over (M, H), each point a colony classified by the rule of
continuum.model.regimes and drawn on eq. (14)'s regime map.

    python -m studies.agent_regime_map [--out-dir DIR] [--quick] [--generations 11] [--seed 1]
    mpirun -n 3 python -m mpi4py.futures -m studies.agent_regime_map ...

Grid: the gel of 0.2, 0.5 and 2 % agarose (M = 0.0155, 0.184, 7.76 with the agents' Gamma and r_i;
E = 2 (1 + 1/4) mu of the agarose law) times the cell-glass friction eta at 0.1, 1 and 10 times the
agents' default (H = 0.0135, 0.135, 1.35); everything else the agents' defaults. At V = 95 r_i^3
(2048 cells) eq. (14) on the nu = 1/4 table puts the 0.2 % row in cavitation, 0.5 % at 0.1 and 1 x
in delamination and at 10 x friction-limited, 2 % at 0.1 x in delamination and at 1 and 10 x
friction-limited: all three regimes.

The rule (continuum.model.regimes), measured on the colony
    cavitation while no gel-glass bond beyond the defect has broken (the debonded radius at most
    r_i); otherwise the friction fraction phi = X / (1 + X) decides, friction-limited at phi >= 1/2.
    X = H r_b dr_b/d ln V (r_b in r_i) is eq. (14)'s friction term over its adhesion term: eq. (14)
    times V r_b reads H r_b dr_b/d ln V = M F r_b - 1, so phi = 1 - 1 / (M F r_b) on the ODE's
    path, the definition of :func:`continuum.model.regimes.friction_fraction`, but from the path's
    kinematics alone, which the agents have. r_b and d ln r_b / d ln V come from a least-squares
    line of ln r_b against ln V over the last half-decade the colony reached (the exponent window
    of the finite-element diagram).

Each colony is a point of :func:`biofilm.sweep.study_results` (records under ``colonies/``); its
checkpoints are under ``agents/``, and a colony whose run was stopped resumes from its last
checkpoint when the study is run again. Outputs in ``--out-dir`` (default
``out/studies/agent_regime_map``): ``agent_regime_map.json`` (per point the agent and continuum
parameters, cells, final V, r_b, slope, phi, both regimes and whether they agree; the count),
``agent_regime_map.csv`` and ``agent_regime_map.png`` (eq. (14)'s map at the smallest final V of the
colonies, the colonies as squares in the colour of their own regime). ``--quick``: the 0.2 and 2 %
gels at 1 x, 3 generations (seconds, what the tests run). ``main`` returns the JSON's dict.
"""

import os

import numpy as np

from agents.continuum_map import continuum_of
from agents.threads import set_threads
from biofilm.files import write_csv_atomic, write_json_atomic
from biofilm.sweep import study_results, threads_per_task
from continuum.model import growth
from continuum.model.energy_function import load_default
from continuum.model.regimes import CAVITATION, DELAMINATION, FRICTION_LIMITED, PHI_FRICTION
from studies import option_parser
from studies.agent_regimes import agarose_params as point_params

AGAROSE_PERCENT = (0.2, 0.5, 2.0)
FRICTION_FACTORS = (0.1, 1.0, 10.0)
QUICK_POINTS = ((0.2, 1.0), (2.0, 1.0))
QUICK_GENERATIONS = 3
DEFAULT_GENERATIONS = 11
#: Decades of V over which r_b and its slope are fitted (the FE diagram's exponent window).
FIT_DECADES = 0.5
CSV_COLUMNS = ["agarose_percent", "friction_factor", "M", "H", "cells", "V_final", "r_b", "slope",
               "friction_fraction", "regime", "regime_eq14", "friction_fraction_eq14", "agree",
               "seconds"]


def classify_path(H, V, r_b, debonded_radius, decades=FIT_DECADES):
    """(regime, phi, r_b, slope) of a path by the rule of continuum.model.regimes from its kinematics
    (module docstring): ``V``, ``r_b`` and ``debonded_radius`` in units of r_i^3 and r_i, in time
    order. Cavitation when the final debonded radius is at most 1; else phi = X / (1 + X) with
    X = H r_b^2 s, r_b and s = d ln r_b / d ln V from the least-squares line over the last
    ``decades`` decades of V."""
    V, r_b = np.asarray(V, dtype=float), np.asarray(r_b, dtype=float)
    window = V >= V[-1] / 10.0**decades
    if window.sum() < 2:
        raise ValueError(f"the last {decades} decades of V hold fewer than two samples")
    slope, intercept = np.polyfit(np.log(V[window]), np.log(r_b[window]), 1)
    radius = float(np.exp(intercept + slope * np.log(V[-1])))
    if debonded_radius <= 1.0:
        return CAVITATION, 0.0, radius, float(slope)
    X = H * radius**2 * max(float(slope), 0.0)
    phi = X / (1.0 + X)
    return (FRICTION_LIMITED if phi >= PHI_FRICTION else DELAMINATION), phi, radius, float(slope)


def colony_task(point):
    """One colony (a sweep point), resumed from its checkpoint if a stopped run left one; its
    series (V, r_b, debonded radius in um) and summary."""
    import time

    from agents import io
    from agents.simulation import Simulation

    set_threads(threads_per_task())
    out = point["out"]
    cpu = time.process_time()
    if os.path.exists(os.path.join(out, io.CHECKPOINT)):
        sim = Simulation.resume(out)
    else:
        sim = Simulation(point_params(point["agarose_percent"], point["friction_factor"]),
                         generations=point["generations"], seed=point["seed"], out=out,
                         output_interval=0.1)
    summary = sim.run()
    summary["cpu_seconds"] = time.process_time() - cpu
    rows = sim.clock.series
    return {"cols": {k: [float(r[k]) for r in rows]
                     for k in ("volume_um3", "r_b_um", "debonded_radius_um", "theta_deg", "N")},
            "summary": summary}


def compare(grid, generations, seed, out):
    """Grow every grid point, classify it and eq. (14)'s path; write JSON, CSV, figure."""
    points = [{"agarose_percent": pc, "friction_factor": ff, "generations": generations,
               "seed": seed,
               "out": os.path.join(out, "agents", f"agarose{pc:g}_friction{ff:g}_g{generations}_seed{seed}")}
              for pc, ff in grid]
    runs, swept = study_results(points, colony_task, os.path.join(out, "colonies"),
                                "agent_regime_map", what="colony run")
    ef = load_default(nu=0.25)
    rows = []
    for point, run in zip(points, runs):
        params = point_params(point["agarose_percent"], point["friction_factor"])
        groups = continuum_of(params)
        r_i, cols = params.r_i, run["cols"]
        V = np.asarray(cols["volume_um3"]) / r_i**3
        regime, phi, r_b, slope = classify_path(groups.H, V, np.asarray(cols["r_b_um"]) / r_i,
                                                cols["debonded_radius_um"][-1] / r_i)
        ode = growth.integrate(groups.H, groups.M, float(V[-1]), ef=ef)
        rows.append({"agarose_percent": point["agarose_percent"],
                     "friction_factor": point["friction_factor"], "M": groups.M, "H": groups.H,
                     "cells": int(cols["N"][-1]), "V_final": float(V[-1]), "r_b": r_b,
                     "slope": slope, "friction_fraction": phi, "regime": regime,
                     "debonded_radius": cols["debonded_radius_um"][-1] / r_i,
                     "theta_deg": cols["theta_deg"][-1],
                     "regime_eq14": str(ode.regime[-1]),
                     "friction_fraction_eq14": float(ode.friction_fraction[-1]),
                     "r_b_eq14": float(ode.r_b[-1]), "slope_eq14": ode.slope(FIT_DECADES),
                     "agree": regime == str(ode.regime[-1]),
                     "seconds": run["summary"]["seconds"], "continuum": groups.to_dict()})
    result = {"generations": generations, "seed": seed, "fit_decades": FIT_DECADES,
              "agree": sum(r["agree"] for r in rows), "points": len(rows),
              "workers": swept["workers"], "rows": rows}
    os.makedirs(out, exist_ok=True)
    write_csv_atomic(os.path.join(out, "agent_regime_map.csv"),
                     ["# python -m studies.agent_regime_map; units r_i, r_i^3, s"], CSV_COLUMNS,
                     [[r[k] for k in CSV_COLUMNS] for r in rows])
    _figure(os.path.join(out, "agent_regime_map.png"), rows, ef)
    write_json_atomic(os.path.join(out, "agent_regime_map.json"), result, indent=1)
    return result


def _figure(path, rows, ef):
    from continuum.model.regime_map import regime_map

    V = min(r["V_final"] for r in rows)
    M = np.array([r["M"] for r in rows])
    H = np.array([r["H"] for r in rows])
    rmap = regime_map(np.geomspace(M.min() / 3, M.max() * 3, 50),
                      np.geomspace(H.min() / 3, H.max() * 3, 50), V, ef, progress=False)
    rmap.plot(path, markers=[("agents", M, H, [r["regime"] for r in rows])],
              title=f"V = {V:.3g} r_i³: eq. (14), nu = 1/4 (colours), agents (squares)")


def main(argv=None):
    ap = option_parser(__doc__, "agent_regime_map",
                       quick_help=f"the 0.2 and 2 %% gels at the default friction, {QUICK_GENERATIONS} "
                                  "generations (for tests)")
    ap.add_argument("--generations", type=int, default=DEFAULT_GENERATIONS,
                    help=f"grow to 2**G cells (1-16; default {DEFAULT_GENERATIONS}: 2048 cells)")
    ap.add_argument("--seed", type=int, default=1, help="random seed of every colony (default 1)")
    args = ap.parse_args(argv)
    if not 1 <= args.generations <= 16:
        ap.error(f"--generations must lie in [1, 16], got {args.generations}")
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    if args.quick:
        grid, generations = QUICK_POINTS, QUICK_GENERATIONS
    else:
        grid = [(pc, ff) for pc in AGAROSE_PERCENT for ff in FRICTION_FACTORS]
        generations = args.generations
    result = compare(grid, generations, args.seed, args.out_dir)
    for r in result["rows"]:
        print(f"{r['agarose_percent']:g} % x {r['friction_factor']:g} (M = {r['M']:.3g}, H = "
              f"{r['H']:.3g}): agents {r['regime']} (phi {r['friction_fraction']:.2f}, slope "
              f"{r['slope']:.3f}, {r['cells']} cells, V = {r['V_final']:.3g}), eq. (14) "
              f"{r['regime_eq14']} (phi {r['friction_fraction_eq14']:.2f})")
    print(f"agree at {result['agree']} of {result['points']} points")
    return result


if __name__ == "__main__":
    main()
