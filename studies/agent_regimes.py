"""The three regimes from the agents: cavitation, delamination and friction-limited colonies against
their matched continuum references, several seeds each.

    python -m studies.agent_regimes [--out-dir DIR] [--quick] [--points P ...] [--seeds 1,2,3]
                                    [--generations 12]
    mpirun -n 3 python -m mpi4py.futures -m studies.agent_regimes ...

Three points that the continuum map places inside one regime each, as agent parameters: 0.2 %
agarose with the wild-type friction (``cavitation``), 2 % without friction (``delamination``) and
2 % with ten times the wild-type friction (``friction``); mu from the agarose law of the seed,
E = 2 (1 + 1/4) mu for the particle gel, all else the agents' defaults. Each point is grown from one
cell to ``2**G`` cells for every seed (the colonies are the points of a
:func:`biofilm.sweep.run_sweep` sweep, records under ``colonies/``). The references are built from
exactly the agents' parameters by :func:`agents.continuum_map.continuum_of`: eq. (14) on the f table
of the gel's nu = 1/4, and the cohesive finite-element model with the agents' interface law
(strength 2 Gamma / u_c, nu = 1/4, H; :func:`studies.agents_vs_continuum.fe_reference_task`, a
second sweep under ``fe_references/``). Where eq. (14) keeps the point on the cavitation branch over
the whole window, nothing breaks on the FE interface either, and its base cells are the level-0 size
``H_LEVEL0`` instead of the l_c / 2.5 that resolves the cohesive length of the strong interface
(1.3e-3 r_i at the 0.2 % gel's 308 mu).

Compared over the last decade of V the slowest seed reached (21 volumes evenly spaced in ln V; each
seed interpolated in ln V): the seed mean and spread (max - min) of r_b / r_i and theta, against
both references; the local slope d ln r_b / d ln V (least squares over the window) of the seed
mean and of the references; and the acceptance checks: cavitation -- every seed's r_b within 10 % of
r_i and theta above 120 deg; delamination and friction -- the agents' slope within 0.08 of the FE
reference's; every point -- the seed mean within 20 % in r_b and 15 deg in theta of the FE
reference; and the friction-limited slope below the delamination one.

Outputs in ``--out-dir`` (default ``out/studies/agent_regimes``): ``agent_regimes.json`` (mapping,
window, per point the statistics, references, slopes and checks), ``agent_regimes.csv`` (the window's
volumes with the seed means, spreads and both references) and ``agent_regimes.png``. ``--quick``
grows 3 generations, one seed (seconds, what the tests run). ``main`` returns the JSON's dict.
"""

import os

import numpy as np

from agents.continuum_map import continuum_of
from agents.params import AgentParams
from agents.threads import set_threads
from biofilm.files import save_figure, write_csv_atomic, write_json_atomic
from biofilm.sweep import study_results, threads_per_task
from continuum.model.energy_function import load_default
from continuum.model.parameters import agarose_modulus
from studies import option_parser
from studies.agents_vs_continuum import (continuum_at, fe_at, fe_reference_task,
                                         gel_youngs_modulus, run_agents)

#: The regime points: agarose percent and cell-glass friction as a multiple of the agents' default
#: (wild type) eta.
POINTS = {"cavitation": (0.2, 1.0), "delamination": (2.0, 0.0), "friction": (2.0, 10.0)}
QUICK_GENERATIONS = 3
WINDOW_DECADES = 1.0
WINDOW_VOLUMES = 21
FE_PER_DECADE = 8
# The acceptance bounds of the comparison, reported as checks in the JSON.
CAVITATION_RADIUS_TOLERANCE = 0.10
CAVITATION_MIN_THETA_DEG = 120.0
SLOPE_TOLERANCE = 0.08
RADIUS_TOLERANCE = 0.20
THETA_TOLERANCE_DEG = 15.0


def agarose_params(percent, friction_factor):
    """The :class:`agents.params.AgentParams` of a gel of ``percent`` agarose (E = 2 (1 + 1/4) mu of
    the agarose law) with ``friction_factor`` times the default eta, all else the defaults."""
    return AgentParams(gel_E=gel_youngs_modulus(agarose_modulus(percent)),
                       eta=AgentParams().eta * friction_factor).validate()


def point_params(name):
    """The :class:`agents.params.AgentParams` of a regime point (``POINTS``)."""
    return agarose_params(*POINTS[name])


def colony_task(point):
    """One colony (a sweep point): its time series as lists, the run's summary."""
    set_threads(threads_per_task())
    cols, summary = run_agents(point_params(point["point"]), point["generations"], point["seed"],
                               out=point["out"])
    return {"cols": {k: v.tolist() for k, v in cols.items()}, "summary": summary}


def window_of(V_final):
    """The comparison volumes: WINDOW_VOLUMES evenly in ln V over the last WINDOW_DECADES decades
    below ``V_final``."""
    return np.geomspace(V_final / 10.0**WINDOW_DECADES, V_final, WINDOW_VOLUMES)


def log_slope(V, r_b):
    """Least-squares slope of ln r_b against ln V."""
    return float(np.polyfit(np.log(V), np.log(r_b), 1)[0])


def seed_statistics(runs, r_i, grid):
    """Seed mean and spread (max - min) of r_b / r_i and theta on ``grid``, and every seed's
    r_b / r_i and theta there (interpolated in ln V)."""
    rb, th = [], []
    for cols in runs:
        lv = np.log(np.asarray(cols["volume_um3"]) / r_i**3)
        rb.append(np.interp(np.log(grid), lv, np.asarray(cols["r_b_um"]) / r_i))
        th.append(np.interp(np.log(grid), lv, np.asarray(cols["theta_deg"])))
    rb, th = np.array(rb), np.array(th)
    return {"rb_mean": rb.mean(0), "rb_spread": rb.max(0) - rb.min(0), "th_mean": th.mean(0),
            "th_spread": th.max(0) - th.min(0), "rb_seeds": rb, "th_seeds": th}


def _checks(name, stats, fe_rb, fe_th, slopes):
    checks = {
        "r_b_within_20_percent_of_fe": bool(np.all(np.abs(stats["rb_mean"] / fe_rb - 1.0)
                                                   <= RADIUS_TOLERANCE)),
        "theta_within_15_deg_of_fe": bool(np.all(np.abs(stats["th_mean"] - fe_th)
                                                 <= THETA_TOLERANCE_DEG)),
    }
    if name == "cavitation":
        checks["r_b_within_10_percent_of_r_i"] = bool(
            np.all(np.abs(stats["rb_seeds"] - 1.0) <= CAVITATION_RADIUS_TOLERANCE))
        checks["theta_above_120_deg"] = bool(np.all(stats["th_seeds"] > CAVITATION_MIN_THETA_DEG))
    else:
        checks["slope_within_0.08_of_fe"] = bool(abs(slopes["agents"] - slopes["cohesive_fe"])
                                                 <= SLOPE_TOLERANCE)
    return checks


def compare(names, seeds, generations, out):
    """Grow every (point, seed), build both references per point, compare; write JSON, CSV, figure."""
    colony_points = [{"point": name, "seed": seed, "generations": generations,
                      "out": os.path.join(out, "agents", f"{name}_seed{seed}")}
                     for name in names for seed in seeds]
    runs, _ = study_results(colony_points, colony_task, os.path.join(out, "colonies"),
                            "agent_regimes", what="colony run")
    by_point = {name: [r for p, r in zip(colony_points, runs) if p["point"] == name] for name in names}
    result = {"generations": generations, "seeds": list(seeds), "window_decades": WINDOW_DECADES,
              "points": {}}
    series, fe_points = {}, []
    for name in names:
        params = point_params(name)
        groups = continuum_of(params)
        r_i = params.r_i
        V_final = min(r["cols"]["volume_um3"][-1] for r in by_point[name]) / r_i**3
        grid = window_of(V_final)
        ef = load_default(nu=groups.nu)
        rb14, th14, summary14, _ = continuum_at(groups.H, groups.M, grid, ef)
        series[name] = {"grid": grid, "rb14": rb14, "th14": th14,
                        **seed_statistics([r["cols"] for r in by_point[name]], r_i, grid)}
        fe_point = {"point": name, "M": groups.M, "H": groups.H,
                    "sigma_max_over_mu": groups.sigma_max_over_mu, "nu": groups.nu,
                    "V_start": float(grid[0]), "V_max": float(grid[-1]), "per_decade": FE_PER_DECADE}
        if summary14["regime"] == "cavitation":
            from continuum.fem.cohesive import H_LEVEL0

            fe_point["h_min"] = H_LEVEL0
        fe_points.append(fe_point)
        result["points"][name] = {
            "agarose_percent": POINTS[name][0], "eta_pN_h_per_um3": params.eta,
            "gel_E_Pa": params.gel_E, **groups.to_dict(),
            "cells": [r["summary"]["cells"] for r in by_point[name]],
            "agent_seconds": [r["summary"]["seconds"] for r in by_point[name]],
            "window_over_ri3": [float(grid[0]), float(grid[-1])],
            "eq14_regime": summary14["regime"]}
    fe_results, _ = study_results(fe_points, fe_reference_task, os.path.join(out, "fe_references"),
                                  "agent_regimes FE", what="finite-element reference")
    for point, ref in zip(fe_points, fe_results):
        name = point["point"]
        s = series[name]
        s["rb_fe"], s["th_fe"] = fe_at(ref, s["grid"])
        slopes = {"agents": log_slope(s["grid"], s["rb_mean"]),
                  "eq14": log_slope(s["grid"], s["rb14"]),
                  "cohesive_fe": (log_slope(s["grid"], s["rb_fe"])
                                  if np.all(np.isfinite(s["rb_fe"])) else None)}
        entry = result["points"][name]
        entry.update({
            "agents": {"r_b_over_ri_mean": s["rb_mean"].tolist(),
                       "r_b_over_ri_spread": s["rb_spread"].tolist(),
                       "theta_deg_mean": s["th_mean"].tolist(),
                       "theta_deg_spread": s["th_spread"].tolist()},
            "eq14": {"r_b_over_ri": s["rb14"].tolist(), "theta_deg": s["th14"].tolist()},
            "cohesive_fe": {"r_b_over_ri": s["rb_fe"].tolist(), "theta_deg": s["th_fe"].tolist(),
                            "failed": ref["failed"], "error": ref["error"],
                            "settings": ref["settings"], "defaults": ref["defaults"],
                            "h_min": point.get("h_min"), "seconds": ref["seconds"],
                            "newton_failures": ref["newton_failures"]},
            "slopes": slopes,
            "largest_differences_to_fe": {
                "r_b_relative": float(np.max(np.abs(s["rb_mean"] / s["rb_fe"] - 1.0))),
                "theta_deg": float(np.max(np.abs(s["th_mean"] - s["th_fe"])))},
            "largest_differences_to_eq14": {
                "r_b_relative": float(np.max(np.abs(s["rb_mean"] / s["rb14"] - 1.0))),
                "theta_deg": float(np.max(np.abs(s["th_mean"] - s["th14"])))},
        })
        entry["checks"] = (_checks(name, s, s["rb_fe"], s["th_fe"], slopes)
                           if slopes["cohesive_fe"] is not None else {"fe_reference_complete": False})
    if {"delamination", "friction"} <= set(names):
        result["friction_slope_below_delamination_slope"] = bool(
            result["points"]["friction"]["slopes"]["agents"]
            < result["points"]["delamination"]["slopes"]["agents"])
    os.makedirs(out, exist_ok=True)
    _write_csv(os.path.join(out, "agent_regimes.csv"), series)
    write_json_atomic(os.path.join(out, "agent_regimes.json"), result, indent=1)
    _figure(os.path.join(out, "agent_regimes.png"), series, result)
    return result


def _write_csv(path, series):
    names = ["point", "V_over_ri3", "r_b_agents_mean", "r_b_agents_spread", "theta_agents_mean_deg",
             "theta_agents_spread_deg", "r_b_cohesive_fe", "theta_cohesive_fe_deg", "r_b_eq14",
             "theta_eq14_deg"]
    keys = ("grid", "rb_mean", "rb_spread", "th_mean", "th_spread", "rb_fe", "th_fe", "rb14", "th14")
    rows = [[name] + [float(s[k][i]) for k in keys]
            for name, s in series.items() for i in range(len(s["grid"]))]
    write_csv_atomic(path, ["# units: volumes r_i^3, radii r_i, angles deg"], names, rows)


def _figure(path, series, result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(series), figsize=(4 * len(series), 6.5), squeeze=False)
    for column, (name, s) in enumerate(series.items()):
        p = result["points"][name]
        ax_r, ax_t = axes[0][column], axes[1][column]
        for rb, th in zip(s["rb_seeds"], s["th_seeds"]):
            ax_r.plot(s["grid"], rb, "-", color="0.7", lw=0.8)
            ax_t.plot(s["grid"], th, "-", color="0.7", lw=0.8)
        ax_r.errorbar(s["grid"], s["rb_mean"], yerr=s["rb_spread"] / 2, fmt="o", ms=3,
                      label=f"agents ({len(s['rb_seeds'])} seeds, spread)")
        ax_t.errorbar(s["grid"], s["th_mean"], yerr=s["th_spread"] / 2, fmt="o", ms=3, label="agents")
        for key_r, key_t, style, label in (("rb_fe", "th_fe", "--", "cohesive FE"),
                                           ("rb14", "th14", "-", "eq. (14), nu = 1/4")):
            ax_r.plot(s["grid"], s[key_r], style, color="k", label=label)
            ax_t.plot(s["grid"], s[key_t], style, color="k", label=label)
        ax_r.set_title(f"{name}: M = {p['M']:.3g}, H = {p['H']:.3g}", fontsize=9)
        for ax in (ax_r, ax_t):
            ax.set_xscale("log")
            ax.set_xlabel("V / r_i^3")
        ax_r.set_ylabel("r_b / r_i")
        ax_t.set_ylabel("theta (deg)")
        ax_r.legend(fontsize=6)
    fig.suptitle(f"agents ({result['generations']} generations) against matched\ncontinuum "
                 "references, last decade of V", fontsize=9)
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=130)
    finally:
        plt.close(fig)


def _seeds(text):
    seeds = [int(s) for s in text.split(",") if s.strip()]
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(f"--seeds must list integers >= 0, got {text!r}")
    return seeds


def main(argv=None):
    ap = option_parser(__doc__, "agent_regimes",
                       quick_help=f"{QUICK_GENERATIONS} generations, one seed (for tests)")
    ap.add_argument("--points", nargs="+", choices=sorted(POINTS), default=list(POINTS))
    ap.add_argument("--seeds", default="1,2,3", help="comma-separated seeds (default 1,2,3)")
    ap.add_argument("--generations", type=int, default=12,
                    help="grow to 2**G cells (1-16; default 12: 4096 cells)")
    args = ap.parse_args(argv)
    try:
        seeds = [1] if args.quick else _seeds(args.seeds)
        if not 1 <= args.generations <= 16:
            raise ValueError(f"--generations must lie in [1, 16], got {args.generations}")
    except ValueError as exc:
        ap.error(str(exc))
    generations = QUICK_GENERATIONS if args.quick else args.generations
    result = compare(args.points, seeds, generations, args.out_dir)
    for name, p in result["points"].items():
        d = p["largest_differences_to_fe"]
        print(f"{name} (M = {p['M']:.3g}, H = {p['H']:.3g}, eq. (14): {p['eq14_regime']}): slope agents "
              f"{p['slopes']['agents']:.3f}, FE {p['slopes']['cohesive_fe']}, eq. (14) "
              f"{p['slopes']['eq14']:.3f}; largest |r_b / FE - 1| {d['r_b_relative']:.3f}, "
              f"|theta - FE| {d['theta_deg']:.1f} deg; checks {p['checks']}")
    return result


if __name__ == "__main__":
    main()
