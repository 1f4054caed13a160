"""Is there a dome–lens bifurcation in the cohesive-zone model? (``python -m studies.delamination_bifurcation``)

    python -m studies.delamination_bifurcation [--out-dir DIR] [--quick] [--M M ...] [--A A]
        [--ell L] [--sigma-max S] [--V-max V] [--realisations N] [--random-M M] [--spread S]
        [--random-ell L] [--per-decade N] [--path-budget SECONDS]
    mpirun -n 3 python -m mpi4py.futures -m studies.delamination_bifurcation ...
                                                     (paths spread over 2 workers, docs/sweeps.md)

The energy model predicts a smooth passage from dome (cavitation) to lens (delamination) as M or V
grows. Its authors name two possible causes of a bifurcation that the model lacks; both are tested
here with continuum.fem.cohesive, and reported whichever way they come out:

1. **Hysteretic initiation.** A defect edge that is harder to open than the rest of the interface
   (toughness raised by a factor A within a distance ell of r = r_i) must be overcome at a larger
   volume; past it the front meets the ordinary interface with too much energy at hand, and under
   volume control it can only jump (a snap-through). Newton meets one either as a step that fails
   at any size (:meth:`continuum.fem.cohesive.CohesiveBlister.relax_to` crosses it) or as a step that
   converges past the jump, which shows as work the gel and the interface do not hold (recorded as
   a stepped-over jump with its released energy). The study sweeps M and records every jump of r_b
   and of the contact angle.
2. **Random adhesion.** Gamma(r) = Gamma_0 exp(s g(r) - s^2/2) with g a seeded, unit-variance
   Gaussian field of correlation length ell along r (a sum of random Fourier modes); the final
   contact angles of many realisations are tested for bimodality (Sarle's bimodality coefficient
   b = (skew^2 + 1) / (kurtosis + 3 (n-1)^2 / ((n-2)(n-3))); b > 5/9 suggests two modes).

Strong form. Units r_i, mu. The gel is the axisymmetric incompressible neo-Hookean half-space of
:mod:`continuum.fem.cohesive` (Div P(u, q) = 0, det F = 1; traction-free far boundary, u_r = 0 on
the axis). On the glass the defect r < r_i carries the biofilm's follower pressure P; outside it the
face is held by the cubic irreversible traction-separation law with a toughness that varies along
the glass, Gamma(r) = Gamma_0 m(r) (m the tough-edge or the random multiplier above; sigma_max
fixed, so delta_c = 16 Gamma(r) / (9 sigma_max) varies with it). The volume V(u) under the face is
prescribed and P is its multiplier.

Weak form. Stationarity of L(u, q, P) = int_gel psi(F, q) 2 pi R dA + int_interface
psi_c(lambda(u); kappa, Gamma(R)) 2 pi R dR - P (V(u) - V), kappa = max(kappa_hist, lambda(u))
with kappa_hist frozen at its last converged value inside a load step, so every step is a
stationary point of one C1 energy and the tangent its exact Hessian. An unstable advance under volume control has no
neighbouring equilibrium: Newton either fails at every step size (crossed by damped pseudo-time
steps, a snap-through) or converges past it, leaving work that neither the gel nor the interface
holds (a stepped-over jump, recorded with the energy it released).

Code. :class:`continuum.fem.cohesive.CohesiveBlister` with ``toughness=`` builds that Lagrangian;
:func:`continuum.fem.cohesive.trajectory` walks the volume path with snap-through crossing
(``snaps=``), and :func:`run` here stops a path past its wall-time budget. The energy balance
|W - released - U_e - interface| / W of every output volume is reported per path. Realisations and
sweep points are the points of a :func:`biofilm.sweep.run_sweep` sweep: one record per path under
``--out-dir``/paths/ (a rerun reuses the finished paths and reruns the failed ones), spread over the
workers of ``python -m mpi4py.futures`` as they free up, each on its own communicator, or run
in-process one after another. ``--quick``: M = 10 only, two realisations, to V = 3 with 4 volumes a decade (about
20 s serially). Writes ``summary.json``, ``initiation.csv``, ``random.csv`` and
``delamination_bifurcation.png`` under ``--out-dir``; ``main`` returns the summary on rank 0.
"""

import math
import os
import sys
import time

import numpy as np
from mpi4py import MPI

from biofilm.errors import ConvergenceError
from biofilm.sweep import study_results
from continuum.fem.cohesive import CohesiveBlister, default_fine_radius, trajectory, volume_path
from biofilm.files import save_figure, write_csv_atomic, write_json_atomic
from continuum.model.growth import quasi_static_radius
from studies import option_parser


def tough_edge(A, ell):
    """Toughness multiplier 1 + (A - 1) exp(-(r - 1) / ell) for r >= 1 (initiation barrier)."""
    def multiplier(r):
        return 1.0 + (A - 1.0) * np.exp(-np.maximum(r - 1.0, 0.0) / ell)
    return multiplier


def random_toughness(seed, spread, ell, modes=64, r_max=50.0):
    """A seeded lognormal toughness multiplier exp(s g(r) - s^2 / 2), <multiplier> = 1.

    g is a stationary Gaussian field of unit variance and correlation ~ exp(-(dr / ell)^2 / 2),
    built from ``modes`` random cosines (wavenumbers from the matching spectral density).
    """
    rng = np.random.default_rng(seed)
    k = rng.normal(0.0, 1.0 / ell, size=modes)
    phase = rng.uniform(0.0, 2.0 * math.pi, size=modes)

    def multiplier(r):
        r = np.asarray(r, dtype=float)
        g = math.sqrt(2.0 / modes) * np.cos(np.multiply.outer(r, k) + phase).sum(axis=-1)
        return np.exp(spread * g - 0.5 * spread**2)
    return multiplier


class _OverBudget(Exception):
    """A path ran past its wall-time budget (it is stopped and reported, not hidden)."""


def run(M, sigma, V_max, level, toughness, per_decade, r_fine=None, budget=None):
    """A trajectory with snap-through crossing; (samples, snaps, stepped-over jumps, seconds).

    ``budget`` (seconds) stops a path at the first output volume past it, so one path that keeps
    cutting back cannot hold up the whole study; the stop is recorded like a failed crossing.
    """
    t0 = time.perf_counter()
    r_fine = r_fine or default_fine_radius(M, V_max, sigma)
    # opened = damage at every M: the indicator the study's numbers were measured with
    # (docs/cohesive.md); the default from M would take "energy" at M = 1.
    problem = CohesiveBlister(M, sigma, r_fine=r_fine, level=level, toughness=toughness,
                              opened="damage", comm=MPI.COMM_SELF)
    snaps, samples = [], []

    def progress(sample):
        samples.append(sample)
        if budget is not None and time.perf_counter() - t0 > budget:
            raise _OverBudget

    try:
        trajectory(problem, volume_path(V_max, 1e-2, per_decade), snaps=snaps, progress=progress)
    except ConvergenceError as exc:  # reported with the record, not hidden: the path stops here
        snaps.append({"stopped": str(exc), "V": problem.V})
    except _OverBudget:
        snaps.append({"stopped": f"wall-time budget of {budget:g} s", "V": problem.V})
    return samples, snaps, problem.jumps, time.perf_counter() - t0


def snap_throughs(snaps, threshold=0.01):
    """The crossings in which r_b jumped by more than ``threshold`` relative (the others crossed a
    step Newton could not take without the front moving: no snap-through)."""
    return [s for s in snaps if "r_b_after" in s and s["r_b_after"] > (1 + threshold) * s["r_b_before"]]


def jumps(samples, threshold=0.05):
    """Output steps where r_b grew by more than ``threshold`` relative per 1 % of volume."""
    out = []
    for a, b in zip(samples, samples[1:]):
        rate = (b.r_b / a.r_b - 1.0) / max(math.log(b.V / a.V) / math.log(1.01), 1e-300)
        if rate > threshold:
            out.append({"V_from": a.V, "V_to": b.V, "r_b_from": a.r_b, "r_b_to": b.r_b,
                        "theta_from": a.theta_deg, "theta_to": b.theta_deg})
    return out


def bimodality_coefficient(values):
    """Sarle's b (finite-sample form); > 5/9 ~ 0.556 suggests bimodality."""
    x = np.asarray(values, dtype=float)
    n = x.size
    if n < 4 or np.std(x) == 0.0:
        return None
    z = (x - x.mean()) / x.std()
    skew = float(np.mean(z**3)) * math.sqrt(n * (n - 1)) / (n - 2)
    kurt = ((n + 1) * float(np.mean(z**4)) - 3 * (n - 1)) * (n - 1) / ((n - 2) * (n - 3))
    return (skew**2 + 1.0) / (kurt + 3.0 * (n - 1) ** 2 / ((n - 2) * (n - 3)))


def path_task(point):
    """One path of the study (a sweep point): the record the summary is made of."""
    kind, M, extra = point["kind"], point["M"], point["extra"]
    if kind == "initiation":
        toughness = tough_edge(extra, point["ell"]) if extra != 1.0 else None
    else:
        toughness = random_toughness(int(extra), point["spread"], point["random_ell"])
    samples, snaps, stepped, seconds = run(M, point["sigma_max"], point["V_max"], 0, toughness,
                                           point["per_decade"], budget=point["path_budget"])
    rec = {"kind": kind, "M": M, "samples": [s.as_dict() for s in samples], "snaps": snaps,
           "snap_throughs": snap_throughs(snaps), "stepped_jumps": stepped,
           "max_energy_balance_error": max(s.energy_balance_error for s in samples),
           "seconds": seconds, "jumps": jumps(samples),
           "theta_final": samples[-1].theta_deg, "r_b_final": samples[-1].r_b,
           "V_final": samples[-1].V}
    rec["A" if kind == "initiation" else "seed"] = extra
    print(f"[rank {MPI.COMM_WORLD.rank}] {kind} M={M:g} {extra}: r_b={rec['r_b_final']:.4g} "
          f"theta={rec['theta_final']:.3g} deg at V={rec['V_final']:.4g}, "
          f"{len(snaps)} crossing(s), {len(rec['snap_throughs'])} snap-through(s), "
          f"{len(stepped)} jump(s) stepped over, {seconds:.0f} s", file=sys.stderr, flush=True)
    return rec


def figure(initiation, random_runs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    ax, bx, cx = axes
    for rec in initiation:
        V = [s["V"] for s in rec["samples"]]
        ax.semilogx(V, [s["r_b"] for s in rec["samples"]], "-o", ms=2,
                    label=f"M={rec['M']:g}, A={rec['A']:g}")
        bx.semilogx(V, [s["theta_deg"] for s in rec["samples"]], "-o", ms=2)
        for snap in (s for s in rec["snaps"] if "r_b_after" in s):
            ax.annotate("", xy=(snap["V"], snap["r_b_after"]), xytext=(snap["V"], snap["r_b_before"]),
                        arrowprops={"arrowstyle": "->", "color": "r"})
    ax.set_xlabel("V / r_i^3")
    ax.set_ylabel("r_b / r_i")
    ax.legend(fontsize=7)
    bx.set_xlabel("V / r_i^3")
    bx.set_ylabel("contact angle (deg)")
    thetas = [rec["theta_final"] for rec in random_runs]
    if thetas:
        cx.hist(thetas, bins=max(5, len(thetas) // 2), color="0.5")
    cx.set_xlabel("final contact angle (deg), random Gamma")
    cx.set_ylabel("realisations")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main(argv=None):
    parser = option_parser(__doc__, "delamination_bifurcation",
                           quick_help="one M, two realisations, V = 3")
    parser.add_argument("--M", type=float, nargs="+", default=[1.0, 3.0, 10.0],
                        help="moduli of the initiation sweep")
    parser.add_argument("--A", type=float, default=4.0, help="toughness factor at the edge")
    parser.add_argument("--ell", type=float, default=0.1, help="width of the tough edge / r_i")
    parser.add_argument("--sigma-max", type=float, default=1.0)
    parser.add_argument("--V-max", type=float, default=30.0)
    parser.add_argument("--realisations", type=int, default=12)
    parser.add_argument("--random-M", type=float, default=1.0)
    parser.add_argument("--spread", type=float, default=0.5, help="s.d. of ln Gamma")
    parser.add_argument("--random-ell", type=float, default=0.3, help="correlation length / r_i")
    parser.add_argument("--per-decade", type=int, default=8)
    parser.add_argument("--path-budget", type=float, default=1200.0,
                        help="wall seconds after which a path is stopped and reported (default 1200)")
    args = parser.parse_args(argv)
    if args.quick:
        args.M, args.V_max, args.realisations, args.per_decade = [10.0], 3.0, 2, 4
    t0 = time.perf_counter()
    tasks = [("initiation", M, args.A) for M in args.M] + [("initiation", M, 1.0) for M in args.M]
    tasks += [("random", args.random_M, seed) for seed in range(args.realisations)]
    shared = {"sigma_max": args.sigma_max, "V_max": args.V_max, "per_decade": args.per_decade,
              "path_budget": args.path_budget, "ell": args.ell, "spread": args.spread,
              "random_ell": args.random_ell}
    points = [{"kind": kind, "M": M, "extra": extra, **shared} for kind, M, extra in tasks]
    paths_dir = os.path.join(args.out_dir, "paths")
    records, swept = study_results(points, path_task, paths_dir, "delamination_bifurcation",
                                   what="path")
    initiation = sorted((r for r in records if r["kind"] == "initiation"), key=lambda r: (r["A"], r["M"]))
    random_runs = sorted((r for r in records if r["kind"] == "random"), key=lambda r: r["seed"])
    thetas = [r["theta_final"] for r in random_runs]
    summary = {
        "seconds": time.perf_counter() - t0, "mpi_ranks": swept["workers"], "sigma_max": args.sigma_max,
        "V_max": args.V_max,
        "initiation": [{"M": r["M"], "A": r["A"], "snaps": r["snaps"], "jumps": r["jumps"],
                        "snap_throughs": r["snap_throughs"], "stepped_jumps": r["stepped_jumps"],
                        "max_energy_balance_error": r["max_energy_balance_error"],
                        "r_b_final": r["r_b_final"], "theta_final": r["theta_final"],
                        "V_final": r["V_final"],
                        "r_b_energy_model": quasi_static_radius(args.V_max, r["M"]),
                        "seconds": r["seconds"]} for r in initiation],
        "random": {"M": args.random_M, "spread": args.spread, "ell": args.random_ell,
                   "theta_final": thetas, "r_b_final": [r["r_b_final"] for r in random_runs],
                   "V_final": [r["V_final"] for r in random_runs],
                   "snaps": sum(len(r["snaps"]) for r in random_runs),
                   "snap_throughs": sum(len(r["snap_throughs"]) for r in random_runs),
                   "stepped_jumps": [r["stepped_jumps"] for r in random_runs],
                   "released_fraction": [r["samples"][-1]["released"] / r["samples"][-1]["work"]
                                         for r in random_runs],
                   "stopped_early": [r["seed"] for r in random_runs
                                     if any("stopped" in s for s in r["snaps"])],
                   "max_energy_balance_error": [r["max_energy_balance_error"] for r in random_runs],
                   "bimodality_coefficient": bimodality_coefficient(thetas),
                   "bimodal": (bimodality_coefficient(thetas) or 0.0) > 5.0 / 9.0},
    }
    os.makedirs(args.out_dir, exist_ok=True)
    names = ["M", "A", "V", "r_b", "theta_deg", "p", "energy_balance_error"]
    write_csv_atomic(os.path.join(args.out_dir, "initiation.csv"),
                     ["# python -m studies.delamination_bifurcation; units r_i, mu"], names,
                     [[r["M"], r["A"]] + [s[k] for k in names[2:]] for r in initiation
                      for s in r["samples"]])
    write_csv_atomic(os.path.join(args.out_dir, "random.csv"),
                     ["# python -m studies.delamination_bifurcation; units r_i, mu"],
                     ["seed", "theta_final_deg", "r_b_final", "snaps"],
                     [[r["seed"], r["theta_final"], r["r_b_final"], len(r["snaps"])]
                      for r in random_runs])
    figure(initiation, random_runs, os.path.join(args.out_dir, "delamination_bifurcation.png"))
    write_json_atomic(os.path.join(args.out_dir, "summary.json"), summary, indent=1)
    for r in summary["initiation"]:
        print(f"M={r['M']:g} A={r['A']:g}: crossings {len(r['snaps'])}, snap-throughs "
              f"{len(r['snap_throughs'])}, jumps {len(r['jumps'])}, stepped over "
              f"{len(r['stepped_jumps'])}, "
              f"r_b={r['r_b_final']:.3f} (model {r['r_b_energy_model']:.3f}), "
              f"theta={r['theta_final']:.2f} deg")
    rnd = summary["random"]
    stopped = [r for r in records if any("stopped" in s for s in r["snaps"])]
    for r in stopped:
        print(f"stopped early: {r['kind']} M={r['M']:g}: {[s for s in r['snaps'] if 'stopped' in s]}")
    print(f"random Gamma: theta = {np.round(thetas, 2).tolist()}, bimodality coefficient "
          f"{rnd['bimodality_coefficient']}, bimodal: {rnd['bimodal']}")
    return summary


if __name__ == "__main__":
    main()
