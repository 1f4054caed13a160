"""Agent-based colonies against the continuum energy model, for a soft and a stiff gel.

    python -m studies.agents_vs_continuum [--out-dir DIR] [--quick] [--generations G] [--seed S]

For each gel the agent model (:mod:`agents`) grows a colony from one cell to ``2**G`` cells under the
particle gel; its time series gives the basal radius r_b, the contact angle theta and the biofilm
volume V (sum of the cell volumes). The agent parameters are mapped onto the continuum model's by
the package's one mapping, :func:`agents.continuum_map.continuum_of`: mu = E / (2 (1 + nu)) with the
particle gel's nu = 1/4, ``M = 3 mu r_i / (2 pi Gamma)`` and ``H = eta g r_i^2 / (4 Gamma)`` of
eq. (14). The continuum reference is eq. (14) integrated to the agents' final volume (in units of
r_i^3) on the energy-function table of the gel's own Poisson ratio,
``continuum.model.energy_function.load_default(nu=1/4)`` (``continuum/data/f_table_nu0.25.csv``);
the same trajectory on the incompressible table is in the JSON as ``continuum_incompressible``, for
how much the gel's nu moves the reference. The second reference is the cohesive finite-element
model, :func:`continuum.fem.cohesive.delaminate` with the agents' interface law as mapped
(``M``, hence Gamma / (mu r_i) = 3 / (2 pi M); the strength ``sigma_max_over_mu``, 2 Gamma / (u_c mu)
for the agents' default spring bond and 16 Gamma / (9 u_c mu) for the cubic bond, whose law the
cohesive model shares; nu = 1/4; ``H``), from the first compared agent volume to the last,
``FE_PER_DECADE`` output volumes per decade, its other settings left to ``delaminate`` (recorded under ``defaults``), on one MPI rank;
its r_b and theta are interpolated in ln V onto the agents' volumes. A path that stops with a
:class:`biofilm.errors.ConvergenceError` is kept up to the last volume reached, marked ``failed``
with the error's text. The soft gel is 0.5 % agarose and the stiff one 2 % (mu from the agarose
law), with E = 2 (1 + 1/4) mu = 2.5 mu.

Outputs in ``--out-dir`` (default ``out/studies/agents_vs_continuum``): ``agents_vs_continuum.png``
(r_b(V) and theta(V), both gels: agents as markers, eq. (14) solid, cohesive FE dashed),
``agents_vs_continuum.csv`` (every compared point, both references) and
``agents_vs_continuum.json`` (mapping, final values of the agents and of both references, the FE
run's settings, seconds and Newton failures, the differences and whether the stiff gel is flatter in
the agents and in eq. (14)); the two colonies are the points of a :func:`biofilm.sweep.run_sweep`
sweep, a record each under ``colonies/``, and the two FE references, which need the colonies'
volumes, a second sweep after it under ``fe_references/`` (a rerun reuses both; two at once under
``mpirun -n 3 python -m mpi4py.futures -m studies.agents_vs_continuum``, each colony with its share
of the cores as threads). ``--quick`` grows only 3 generations (seconds; used by the tests). ``main`` returns the JSON's dict. Only
public APIs are used.
"""

import math
import os
import time

import numpy as np

from agents.continuum_map import LATTICE_POISSON_RATIO, continuum_of
from agents.params import AgentParams
from agents.simulation import Simulation
from agents.threads import set_threads
from biofilm.errors import SolverError
from biofilm.files import save_figure, write_csv_atomic, write_json_atomic
from biofilm.sweep import study_results, threads_per_task
from continuum.model import growth
from continuum.model.energy_function import load_default
from continuum.model.parameters import agarose_modulus
from studies import option_parser

#: The two gels compared (agarose percent); mu from the agarose law of the seed.
GELS = {"soft": 0.5, "stiff": 2.0}
QUICK_GENERATIONS = 3
#: Output volumes per decade of the cohesive finite-element reference (its samples, between which
#: r_b and theta are interpolated in ln V onto the agents' volumes).
FE_PER_DECADE = 8


def gel_youngs_modulus(mu):
    """Young's modulus (Pa) of the particle gel with shear modulus ``mu``: E = 2 (1 + nu) mu at the
    lattice's nu (:data:`agents.continuum_map.LATTICE_POISSON_RATIO`)."""
    return 2.0 * (1.0 + LATTICE_POISSON_RATIO) * mu


def run_agents(params, generations, seed, out=None):
    """Grow one colony; return its time series as arrays (V, r_b, theta, ...) and the summary."""
    sim = Simulation(params, generations=generations, seed=seed, out=out, output_interval=0.1)
    cpu = time.process_time()
    summary = sim.run()
    summary["cpu_seconds"] = time.process_time() - cpu
    rows = sim.clock.series
    cols = {k: np.array([r[k] for r in rows], dtype=float)
            for k in ("t_h", "N", "volume_um3", "r_b_um", "height_um", "theta_deg",
                      "debonded_radius_um", "max_overlap_over_R")}
    return cols, summary


def continuum_at(H, M, V_tilde, ef):
    """r_b / r_i and theta (deg) of eq. (14) at the dimensionless volumes ``V_tilde``; the
    trajectory's summary (regime, onset V*)."""
    V_tilde = np.asarray(V_tilde, dtype=float)
    traj = growth.integrate(H, M, float(V_tilde.max()) * 1.0001, ef=ef)
    lv = np.log(traj.V)
    r_b = np.exp(np.interp(np.log(V_tilde), lv, np.log(traj.r_b)))
    theta = np.degrees(np.interp(np.log(V_tilde), lv, traj.theta))
    return r_b, theta, traj.summary(), traj


def fe_reference_task(point):
    """The cohesive finite-element reference of one gel (a sweep point): ``continuum.fem.cohesive.
    delaminate`` with the agents' interface law mapped by :func:`agents.continuum_map.continuum_of`
    (M, hence Gamma, and the strength sigma_max / mu; the gel's nu; the friction number H), from the
    first compared agent volume ``V_start`` to the last ``V_max`` (units r_i^3), ``per_decade``
    output volumes per decade, on one rank; an optional ``h_min`` sets the base cell size (for a
    path on which nothing breaks, ``biofilm delaminate --h-min``).

    Returns its samples (V, r_b / r_i, theta in deg) as lists, the settings, the ones delaminate
    chose (``defaults``), wall seconds and Newton counts. A :class:`biofilm.errors.SolverError`
    (ConvergenceError) does not propagate: the result has ``failed`` True, the error's text and the
    samples reached before it, so the study goes on with the reference cut where it stopped.
    """
    from mpi4py import MPI

    from continuum.fem.cohesive import delaminate

    samples = []
    settings = {k: point[k] for k in ("M", "H", "sigma_max_over_mu", "nu", "V_start", "V_max",
                                      "per_decade")}
    settings["h_min"] = point.get("h_min")
    out = {"settings": settings, "failed": False, "error": None, "defaults": {},
           "newton_failures": None, "newton_iterations": None, "dofs": None}
    t0 = time.perf_counter()
    try:
        d = delaminate(point["M"], point["V_max"], sigma_max=point["sigma_max_over_mu"],
                       nu=point["nu"], H=point["H"], V_start=point["V_start"],
                       per_decade=point["per_decade"], h_min=point.get("h_min"),
                       comm=MPI.COMM_SELF, progress=samples.append)
        samples = d.samples
        out.update(defaults=d.defaults, newton_failures=d.newton_failures,
                   newton_iterations=d.newton_iterations, dofs=d.dofs)
    except SolverError as exc:
        out.update(failed=True, error=f"{exc.__class__.__name__}: {exc}")
    out["seconds"] = time.perf_counter() - t0
    out["V"] = [float(x.V) for x in samples]
    out["r_b"] = [float(x.r_b) for x in samples]
    out["theta_deg"] = [float(x.theta_deg) for x in samples]
    out["V_reached"] = out["V"][-1] if samples else None
    return out


def fe_at(ref, V_tilde):
    """r_b / r_i and theta (deg) of a :func:`fe_reference_task` result at the volumes ``V_tilde``,
    interpolated in ln V between its samples; NaN outside the volumes it reached."""
    V_tilde = np.asarray(V_tilde, dtype=float)
    nan = np.full(V_tilde.shape, math.nan)
    if not ref["V"]:
        return nan, nan.copy()
    lv, x = np.log(ref["V"]), np.log(V_tilde)
    # a relative 1e-9 of slack: the first and last agent volumes are the path's own ends
    inside = (x >= lv[0] - 1e-9) & (x <= lv[-1] + 1e-9)
    r_b = np.where(inside, np.exp(np.interp(x, lv, np.log(ref["r_b"]))), math.nan)
    theta = np.where(inside, np.interp(x, lv, ref["theta_deg"]), math.nan)
    return r_b, theta


def _finite_or_none(x):
    x = float(x)
    return x if math.isfinite(x) else None


def colony_task(point):
    """One gel's colony (a sweep point): its time series as lists, the run's summary, wall seconds.
    The thread count is the task's share of the cores (:func:`biofilm.sweep.threads_per_task`)."""
    set_threads(threads_per_task())
    params = AgentParams(gel_E=gel_youngs_modulus(agarose_modulus(point["agarose_percent"]))).validate()
    t0 = time.perf_counter()
    cols, summary = run_agents(params, point["generations"], point["seed"], out=point["out"])
    return {"cols": {k: v.tolist() for k, v in cols.items()}, "summary": summary,
            "wall": time.perf_counter() - t0}


def _array(values):
    return np.array([math.nan if v is None else v for v in values], dtype=float)


def compare(generations, seed, out, progress=print, fe_per_decade=FE_PER_DECADE):
    """Run both gels through the agents and both continuum references (eq. (14) and the cohesive
    finite-element model); write the figure, CSV and JSON; return the result dict."""
    result = {"generations": generations, "seed": seed, "gels": {}}
    series = {}
    fe_points = []
    # the two colonies are the points of a sweep (a record each under OUT/colonies/, reused by a
    # rerun; in parallel under python -m mpi4py.futures), the continuum side runs here
    points = [{"gel": name, "agarose_percent": percent, "generations": generations, "seed": seed,
               "out": os.path.join(out, f"agents_{name}")} for name, percent in GELS.items()]
    colonies = os.path.join(out, "colonies")
    results, _ = study_results(points, colony_task, colonies, "agents_vs_continuum", what="colony run")
    for i, (name, percent) in enumerate(GELS.items()):
        mu = agarose_modulus(percent)
        params = AgentParams(gel_E=gel_youngs_modulus(mu)).validate()
        groups = continuum_of(params)
        ef = load_default(nu=groups.nu)  # the table of the gel's own Poisson ratio
        run = results[i]
        cols = {k: _array(v) for k, v in run["cols"].items()}
        summary, wall = run["summary"], run["wall"]
        r_i = params.r_i
        # compare where the colony has a contact line: from 4 cells on (a single cell has no dome)
        keep = (cols["N"] >= 4) & (cols["r_b_um"] > 0) & (cols["volume_um3"] > 0)
        V_tilde = cols["volume_um3"][keep] / r_i ** 3
        rb_agent = cols["r_b_um"][keep] / r_i
        th_agent = cols["theta_deg"][keep]
        rb_cont, th_cont, csum, _ = continuum_at(groups.H, groups.M, V_tilde, ef)
        rb_inc, th_inc, csum_inc, _ = continuum_at(groups.H, groups.M, V_tilde, load_default(nu=0.5))
        series[name] = {"V": V_tilde, "rb_agent": rb_agent, "th_agent": th_agent,
                        "rb_cont": rb_cont, "th_cont": th_cont, "N": cols["N"][keep],
                        "debonded": cols["debonded_radius_um"][keep] / r_i}
        # a continuum curve on a fine grid for the figure
        V_fine = np.geomspace(V_tilde.min(), V_tilde.max(), 200)
        rbf, thf, _, _ = continuum_at(groups.H, groups.M, V_fine, ef)
        series[name].update({"V_fine": V_fine, "rb_fine": rbf, "th_fine": thf})
        result["gels"][name] = {
            "agarose_percent": percent, "gel_E_Pa": params.gel_E, **groups.to_dict(),
            "f_table": os.path.basename(ef.source),
            "cells": summary["cells"], "V_final_over_ri3": float(V_tilde[-1]),
            "agents": {"r_b_over_ri": float(rb_agent[-1]), "theta_deg": float(th_agent[-1]),
                       "debonded_radius_over_ri": float(series[name]["debonded"][-1]),
                       "max_overlap_over_R": summary["max_overlap_over_R"],
                       "steps": summary["steps"], "seconds": wall,
                       "cpu_seconds": summary["cpu_seconds"]},
            "continuum": {"r_b_over_ri": float(rb_cont[-1]), "theta_deg": float(th_cont[-1]),
                          "regime": csum["regime"],
                          "V_star_over_ri3": (None if math.isnan(csum["V_star"])
                                              else float(csum["V_star"]))},
            "continuum_incompressible": {"r_b_over_ri": float(rb_inc[-1]), "theta_deg": float(th_inc[-1]),
                                         "regime": csum_inc["regime"],
                                         "V_star_over_ri3": (None if math.isnan(csum_inc["V_star"])
                                                             else float(csum_inc["V_star"]))},
            "difference_agents_minus_continuum": {
                "r_b_over_ri_final": float(rb_agent[-1] - rb_cont[-1]),
                "theta_deg_final": float(th_agent[-1] - th_cont[-1]),
                "theta_deg_rms": float(np.sqrt(np.mean((th_agent - th_cont) ** 2))),
                "r_b_relative_rms": float(np.sqrt(np.mean((rb_agent / rb_cont - 1.0) ** 2)))},
        }
        # the cohesive finite-element reference: the agents' interface law, over the compared volumes
        fe_points.append({"gel": name, "M": groups.M, "H": groups.H,
                          "sigma_max_over_mu": groups.sigma_max_over_mu, "nu": groups.nu,
                          "V_start": float(V_tilde.min()), "V_max": float(V_tilde.max()),
                          "per_decade": int(fe_per_decade)})
        progress(f"{name}: E = {params.gel_E:.4g} Pa, H = {groups.H:.3g}, M = {groups.M:.3g}; "
                 f"{summary['cells']} cells, V = {V_tilde[-1]:.3g} r_i^3: agents r_b = "
                 f"{rb_agent[-1]:.3g} r_i, theta = {th_agent[-1]:.1f} deg; continuum r_b = "
                 f"{rb_cont[-1]:.3g} r_i, theta = {th_cont[-1]:.1f} deg ({csum['regime']}, nu = "
                 f"{groups.nu:g} table; incompressible table: r_b = {rb_inc[-1]:.3g} r_i, theta = "
                 f"{th_inc[-1]:.1f} deg); "
                 f"{wall:.0f} s")
    # the finite-element references after the colonies (they need the agents' volumes): a sweep of
    # their own, a record each under OUT/fe_references/ (a failed path is a result, not a failure)
    fe_results, _ = study_results(fe_points, fe_reference_task, os.path.join(out, "fe_references"),
                                  "agents_vs_continuum FE", what="finite-element reference")
    for point, ref in zip(fe_points, fe_results):
        name = point["gel"]
        s = series[name]
        s["rb_fe"], s["th_fe"] = fe_at(ref, s["V"])
        s["V_fe"], s["rb_fe_samples"], s["th_fe_samples"] = (np.array(ref[k], dtype=float) for k in
                                                              ("V", "r_b", "theta_deg"))
        gel = result["gels"][name]
        gel["cohesive_fe"] = {
            "r_b_over_ri": _finite_or_none(s["rb_fe"][-1]),
            "theta_deg": _finite_or_none(s["th_fe"][-1]),
            "failed": ref["failed"], "error": ref["error"], "V_reached_over_ri3": ref["V_reached"],
            "settings": ref["settings"], "defaults": ref["defaults"], "seconds": ref["seconds"],
            "newton_failures": ref["newton_failures"],
            "newton_iterations": ref["newton_iterations"], "dofs": ref["dofs"]}
        gel["difference_agents_minus_cohesive_fe"] = {
            "r_b_over_ri_final": _finite_or_none(s["rb_agent"][-1] - s["rb_fe"][-1]),
            "theta_deg_final": _finite_or_none(s["th_agent"][-1] - s["th_fe"][-1])}
        fe = gel["cohesive_fe"]
        progress(f"{name}: cohesive FE (sigma_max = {point['sigma_max_over_mu']:.3g} mu, nu = "
                 f"{point['nu']:g}, H = {point['H']:.3g}): "
                 + (f"failed at V = {fe['V_reached_over_ri3']} r_i^3: {fe['error']}; " if fe["failed"]
                    else "")
                 + f"r_b = {s['rb_fe'][-1]:.3g} r_i, theta = {s['th_fe'][-1]:.1f} deg at V = "
                 f"{s['V'][-1]:.3g} r_i^3; {fe['seconds']:.0f} s, {fe['newton_failures']} Newton failures")
    # flatter = smaller contact angle, at the largest volume both colonies reached
    V_common = min(series[k]["V"].max() for k in series)
    flatter = {}
    for model, key in (("agents", "th_agent"), ("continuum", "th_cont")):
        th = {k: float(np.interp(math.log(V_common), np.log(series[k]["V"]), series[k][key]))
              for k in series}
        flatter[model] = {"V_over_ri3": V_common, "theta_soft_deg": th["soft"],
                          "theta_stiff_deg": th["stiff"],
                          "stiff_flatter": bool(th["stiff"] < th["soft"])}
    result["stiff_flatter_than_soft"] = flatter
    os.makedirs(out, exist_ok=True)
    _write_csv(os.path.join(out, "agents_vs_continuum.csv"), series)
    _write_json(os.path.join(out, "agents_vs_continuum.json"), result)
    _figure(os.path.join(out, "agents_vs_continuum.png"), series, result)
    return result


def _write_csv(path, series):
    names = ["gel", "cells", "V_over_ri3", "r_b_agents_over_ri", "r_b_continuum_over_ri",
             "theta_agents_deg", "theta_continuum_deg", "debonded_radius_agents_over_ri",
             "r_b_cohesive_fe_over_ri", "theta_cohesive_fe_deg"]
    rows = [[name, int(s["N"][i])] + [float(s[k][i]) for k in
            ("V", "rb_agent", "rb_cont", "th_agent", "th_cont", "debonded", "rb_fe", "th_fe")]
            for name, s in series.items() for i in range(len(s["V"]))]
    write_csv_atomic(path, [], names, rows)


def _write_json(path, result):
    write_json_atomic(path, result, indent=1)


def _figure(path, series, result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    colours = {"soft": "tab:blue", "stiff": "tab:red"}
    for name, s in series.items():
        g = result["gels"][name]
        label = f"{name} ({g['agarose_percent']} %, M = {g['M']:.2g}, H = {g['H']:.2g})"
        c = colours[name]
        ax1.plot(s["V"], s["rb_agent"], "o", ms=3, color=c, alpha=0.6, label=f"agents, {label}")
        ax1.plot(s["V_fine"], s["rb_fine"], "-", color=c, label=f"continuum, {name}")
        ax2.plot(s["V"], s["th_agent"], "o", ms=3, color=c, alpha=0.6, label=f"agents, {name}")
        ax2.plot(s["V_fine"], s["th_fine"], "-", color=c, label=f"continuum, {name}")
        if len(s["V_fe"]):
            ax1.plot(s["V_fe"], s["rb_fe_samples"], "--", color=c, label=f"cohesive FE, {name}")
            ax2.plot(s["V_fe"], s["th_fe_samples"], "--", color=c, label=f"cohesive FE, {name}")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel("biofilm volume V / r_i^3")
    ax1.set_yscale("log")
    ax1.set_ylabel("basal radius r_b / r_i")
    ax2.set_ylabel("contact angle theta (deg)")
    ax2.axhline(90.0, color="0.7", lw=0.8)
    ax1.legend(fontsize=6)
    ax2.legend(fontsize=6)
    fig.suptitle(f"agents ({result['generations']} generations, seed {result['seed']}) "
                 "against eq. (14) on the f(x) table at the gel's nu = 1/4 (solid) and the cohesive "
                 "FE model with the agents' interface law (dashed)", fontsize=8)
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=130)
    finally:
        plt.close(fig)


def main(argv=None):
    ap = option_parser(__doc__, "agents_vs_continuum",
                       quick_help=f"{QUICK_GENERATIONS} generations only (for tests)")
    ap.add_argument("--generations", type=int, default=9)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    generations = QUICK_GENERATIONS if args.quick else args.generations
    result = compare(generations, args.seed, args.out_dir)
    for model, f in result["stiff_flatter_than_soft"].items():
        print(f"{model}: theta soft {f['theta_soft_deg']:.1f} deg, stiff {f['theta_stiff_deg']:.1f} deg "
              f"at V = {f['V_over_ri3']:.3g} r_i^3: stiff flatter = {f['stiff_flatter']}")
    return result


if __name__ == "__main__":
    main()
