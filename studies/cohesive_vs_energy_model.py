"""Cohesive-zone trajectories against the energy model (``python -m studies.cohesive_vs_energy_model``).

    python -m studies.cohesive_vs_energy_model [--out-dir DIR] [--quick] [--sigmas S ...]
                                               [--V-max V] [--per-decade N] [--regimes]
    mpirun -n 3 python -m mpi4py.futures -m studies.cohesive_vs_energy_model ...
                                                     (paths spread over 2 workers, docs/sweeps.md)

For H = 0 the energy model grows the biofilm quasi-statically along the Griffith balance eq. (15),
M F(V / r_b^3) r_b = 1 with the shipped f table. The cohesive-zone model has no such balance: r_b is
wherever the interface broke. As sigma_max grows at fixed Gamma (fixed M) the cohesive length
l_c = 4 Gamma / sigma_max^2 shrinks and the cohesive r_b(V) must approach the energy model's.

Strong form. Units r_i, mu. An axisymmetric incompressible neo-Hookean gel fills z > 0 (truncated
at R_out = 50 r_fine, traction-free there): Div P(u, q) = 0 with J = det F = 1 and q the pressure.
On the glass z = 0: inside the defect r < r_i the biofilm pushes on the deformed face with a
follower pressure P; outside it the face carries the traction of a cubic, irreversible
traction-separation law of the opening (lift-off u_z, slip u_r), t = (27/4) sigma_max s (1 - s)^2
with s = kappa / delta_c and kappa the largest opening reached (contact in compression), plus the
pressure wherever the interface has opened. The axis has u_r = 0. The biofilm volume V(u) between
face and glass equals the prescribed V; P is the unknown that enforces it.

Weak form. Stationarity of the Lagrangian L(u, q, P) = int_gel psi(F, q) 2 pi R dA
+ int_interface psi_c(lambda(u); kappa) 2 pi R dR - P (V(u) - V), V(u) = int 2 pi (R + u_r) u_z
(1 + du_r/dR) dR over the defect plus the opened interface (weighted by a continuous opened
indicator chi(kappa)); psi_c is phi(kappa) on loading and a secant spring below it, so damage never
heals. Its first variation is the residual, its second the exact tangent.

Code. :func:`continuum.fem.cohesive.delaminate` builds that Lagrangian in UFL on a base-refined
mesh (P2 displacement and a P1 or P0 pressure), solves each volume step with the bordered Newton
method of :class:`continuum.fem.blister.Blister` (one MUMPS factorisation, two solves) and updates
kappa after every converged step; :func:`continuum.model.growth.quasi_static_radius` gives the
energy model's r_b at the same V. Cases (the points of a :func:`biofilm.sweep.run_sweep` sweep, a
record each under ``--out-dir``/cases/, reused by a rerun; one trajectory per worker of
``python -m mpi4py.futures`` at a time, on its own communicator, all in-process when run serially):

* M = 10 (delamination) for several sigma_max / mu up to V = V_max, level 0, plus the middle
  sigma_max at level 1 (mesh convergence);
* optionally (``--regimes``) M = 10 to V = 1e3 (exponent of r_b ~ V^a at large V, expected 2/5) and
  M = 0.01, sigma_max = 300 mu to V = 1e3 (cavitation: r_b stays r_i).

``--quick``: sigma_max = 0.7 and 1.4 mu to V = 1.5, 4 volumes a decade, no mesh check (about 10 s).
Writes ``summary.json``, ``trajectories.csv`` and ``cohesive_vs_energy_model.png`` under
``--out-dir``; ``main`` returns the summary (per case r_b, the energy model's r_b, the largest
relative difference once r_b >= 2, V* / V*(model), the largest energy-balance error) on rank 0.
"""

import os
import time

import numpy as np
from mpi4py import MPI

from continuum.fem.cohesive import delaminate
from biofilm.files import save_figure, write_csv_atomic, write_json_atomic
from biofilm.sweep import study_results
from continuum.model.growth import quasi_static_radius
from studies import option_parser

SIGMAS = (0.5, 1.0, 2.0)
M_DELAMINATION = 10.0
M_CAVITATION = 0.01


def cases(sigmas, V_max, regimes, mesh_check=True):
    """(name, M, sigma_max, V_max, level) of every trajectory of the study."""
    out = [(f"M10_s{s:g}_l0", M_DELAMINATION, s, V_max, 0) for s in sigmas]
    if mesh_check:
        mid = sigmas[len(sigmas) // 2]
        out.append((f"M10_s{mid:g}_l1", M_DELAMINATION, mid, V_max, 1))
    if regimes:
        out.append(("M10_s1_l0_V1e3", M_DELAMINATION, 1.0, 1e3, 0))
        # Cavitation: a strong, stiff interface on which nothing breaks, so the process zone
        # (l_c = 2e-3 r_i) is not resolved: base cells of 0.04 r_i (h_min below), P2/P0 (the
        # Taylor-Hood tip fold stops Newton near V = 55 on this mesh, P2/P0 reaches 1e3).
        out.append(("M0.01_s300_V1e3", M_CAVITATION, 300.0, 1e3, 0))
    return out


H_MIN = {"M0.01_s300_V1e3": 0.04}
PRESSURE = {"M0.01_s300_V1e3": "dg0"}


def run_case(name, M, sigma, V_max, level, per_decade):
    """One trajectory on this rank; a dict of its samples and summary."""
    result = delaminate(M, V_max, sigma_max=sigma, level=level, per_decade=per_decade,
                        h_min=H_MIN.get(name), pressure=PRESSURE.get(name, "continuous"),
                        comm=MPI.COMM_SELF)
    rows = [dict(s.as_dict(), r_b_model=quasi_static_radius(s.V, M)) for s in result.samples]
    return {"name": name, "summary": result.summary(), "samples": rows}


def case_task(point):
    """One case of the study (a sweep point): :func:`run_case` on its parameters."""
    return run_case(point["name"], point["M"], point["sigma"], point["V_max"], point["level"],
                    point["per_decade"])


def compare(record, r_min=2.0):
    """Largest relative r_b difference to the energy model once r_b(model) >= r_min, and V* ratio."""
    rows = [r for r in record["samples"] if r["r_b_model"] >= r_min]
    diff = max((abs(r["r_b"] / r["r_b_model"] - 1.0) for r in rows), default=None)
    s = record["summary"]
    v_star = s["V_star"] / s["V_star_energy_model"] if s["V_star"] else None
    return {"max_rel_diff_r_b": diff, "V_star_ratio": v_star}


def exponent(record, V_min=100.0):
    """Fitted d ln r_b / d ln V over V >= V_min."""
    rows = [r for r in record["samples"] if r["V"] >= V_min]
    if len(rows) < 2:
        return None
    V = np.log([r["V"] for r in rows])
    r = np.log([r["r_b"] for r in rows])
    return float(np.polyfit(V, r, 1)[0])


def figure(records, path):
    """r_b(V) of every trajectory with the energy model, and the relative difference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
    models = {}
    for rec in records:
        V = np.array([r["V"] for r in rec["samples"]])
        rb = np.array([r["r_b"] for r in rec["samples"]])
        model = np.array([r["r_b_model"] for r in rec["samples"]])
        s = rec["summary"]
        label = f"M={s['M']:g}, $\\sigma_{{max}}$={s['sigma_max']:g}$\\mu$, level {s['level']}"
        ax.loglog(V, rb, "-o", ms=3, label=label)
        models.setdefault(s["M"], (V, model))
        keep = model >= 1.0
        bx.semilogx(V[keep], rb[keep] / model[keep] - 1.0, "-o", ms=3, label=label)
    for M, (V, model) in models.items():
        ax.loglog(V, model, "k--", lw=1, label=f"energy model, M={M:g}")
    ax.set_xlabel("V / r_i^3")
    ax.set_ylabel("r_b / r_i")
    ax.legend(fontsize=7)
    bx.axhline(0.0, color="k", lw=0.5)
    bx.axhspan(-0.05, 0.05, color="0.9")
    bx.set_xlabel("V / r_i^3")
    bx.set_ylabel("r_b (cohesive) / r_b (energy model) - 1")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main(argv=None):
    parser = option_parser(__doc__, "cohesive_vs_energy_model",
                           quick_help="two sigmas to V = 1.5, no mesh check (for tests)")
    parser.add_argument("--sigmas", type=float, nargs="+", default=list(SIGMAS))
    parser.add_argument("--V-max", type=float, default=30.0)
    parser.add_argument("--per-decade", type=int, default=8)
    parser.add_argument("--regimes", action="store_true",
                        help="also M = 10 and M = 0.01 to V = 1e3 (slow)")
    args = parser.parse_args(argv)
    if args.quick:
        args.sigmas, args.V_max, args.per_decade = [0.7, 1.4], 1.5, 4
    todo = cases(sorted(args.sigmas), args.V_max, args.regimes, mesh_check=not args.quick)
    t0 = time.perf_counter()
    points = [{"name": name, "M": M, "sigma": sigma, "V_max": V_max, "level": level,
               "per_decade": args.per_decade} for name, M, sigma, V_max, level in todo]
    cases_dir = os.path.join(args.out_dir, "cases")
    results, swept = study_results(points, case_task, cases_dir, "cohesive_vs_energy_model",
                                   what="case")
    records = sorted(results, key=lambda r: r["name"])
    summary = {"seconds": time.perf_counter() - t0, "mpi_ranks": swept["workers"], "cases": {}}
    for rec in records:
        entry = dict(rec["summary"], **compare(rec))
        if rec["summary"]["V"] >= 1e3:
            entry["exponent_V_ge_100"] = exponent(rec)
        summary["cases"][rec["name"]] = entry
    os.makedirs(args.out_dir, exist_ok=True)
    names = ["case", "V", "r_b", "r_b_model", "process_zone", "p", "U_e", "dissipated", "work",
             "h", "theta_deg", "energy_balance_error"]
    rows = [[rec["name"]] + [r[k] for k in names[1:]] for rec in records for r in rec["samples"]]
    write_csv_atomic(os.path.join(args.out_dir, "trajectories.csv"),
                     ["# python -m studies.cohesive_vs_energy_model; units r_i, mu"], names, rows)
    figure(records, os.path.join(args.out_dir, "cohesive_vs_energy_model.png"))
    write_json_atomic(os.path.join(args.out_dir, "summary.json"), summary, indent=1)
    for name, entry in summary["cases"].items():
        print(f"{name}: r_b={entry['r_b']:.4g} (model {entry['r_b_energy_model']:.4g}), "
              f"max |diff| at r_b>=2: {entry['max_rel_diff_r_b']}, V*/V*_model: "
              f"{entry['V_star_ratio']}, energy balance max {entry['max_energy_balance_error']:.2e}, "
              f"{entry['seconds']:.0f} s")
    return summary


if __name__ == "__main__":
    main()
