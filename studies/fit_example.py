"""Synthetic inverse problem (``python -m studies.fit_example``).

Makes a data set in the paper's range with the package's own forward model: ``--n`` biofilms
(default 50), half wild type (eta = 2e12 Pa s / m) and half the friction-less mutant (eta = 0),
agarose log-uniform in 0.1 %-3 %, sizes log-uniform in 1e3-3e4 cells, r_i = 5 um,
Gamma = 0.02 N/m, 2-degree angle noise (seeded). Writes ``data.csv`` and the outputs of
``biofilm fit`` (fit.json, fit.csv, fit.png) under ``--out-dir``, and prints the estimates
against the truth and the wall time of the fit itself (the benchmark of docs/benchmarks.md,
"Inverse problem").

    python -m studies.fit_example [--out-dir DIR] [--quick] [--n N] [--sigma-deg S] [--seed K]
                                  [--bootstrap B] [--repeat R]

``--quick`` fits 20 biofilms once, without bootstrap. ``main`` returns the truth, the fit's summary
(estimates and 95 % intervals) and the fit's wall time.
"""

import json
import math
import os
import time

import numpy as np

from continuum.model import fit, parameters
from biofilm.files import write_csv_atomic
from studies import option_parser

QUICK_N = 20
TRUTH = {"r_i": parameters.R_I_SEED, "Gamma": parameters.GAMMA_SEED,
         "eta": {"wt": parameters.ETA_WILD_TYPE, "mutant": 0.0}}


def make_data(n=50, sigma_deg=2.0, seed=0, ef=None):
    """``n`` synthetic biofilms (half per group) as a :class:`continuum.model.fit.Dataset`."""
    rng = np.random.default_rng(seed)
    groups = np.array(["wt", "mutant"])[np.arange(n) % 2]
    pct = np.exp(rng.uniform(math.log(0.1), math.log(3.0), n))
    cells = np.exp(rng.uniform(math.log(1e3), math.log(3e4), n))
    volume = cells * parameters.CELL_VOLUME
    eta = np.array([TRUTH["eta"][g] for g in groups])
    mu = fit.agarose_to_modulus(pct)
    theta, _ = fit.predict_rows(mu, volume, eta, TRUTH["r_i"], TRUTH["Gamma"], ef=ef)
    theta_deg = np.clip(np.degrees(theta) + sigma_deg * rng.standard_normal(n), 0.1, 179.9)
    return fit.make_dataset(theta_deg, volume, agarose_percent=pct, group=groups)


def write_data_csv(data, path):
    """The data set in the documented input format of ``biofilm fit``."""
    rows = zip(data.agarose_percent, data.volume / fit.UM3, np.degrees(data.theta), data.group)
    write_csv_atomic(path, ["# synthetic biofilms (studies/fit_example.py)"],
                     ["agarose_percent", "volume_um3", "theta_deg", "group"], rows)


def main(argv=None):
    parser = option_parser(__doc__, "fit_example",
                           quick_help=f"{QUICK_N} biofilms, one fit, no bootstrap")
    parser.add_argument("--n", type=int, default=50, help="number of biofilms")
    parser.add_argument("--sigma-deg", type=float, default=2.0, help="angle noise (degrees)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bootstrap", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=1, help="time the fit this many times")
    args = parser.parse_args(argv)
    if args.quick:
        args.n, args.bootstrap, args.repeat = QUICK_N, 0, 1
    from continuum.model.energy_function import load_default

    ef = load_default()
    data = make_data(args.n, args.sigma_deg, args.seed, ef)
    fit.predict_rows(data.mu[:2], data.volume[:2], [1e12, 1e12], 5e-6, 0.02, ef=ef)  # warm-up
    write_data_csv(data, os.path.join(args.out_dir, "data.csv"))
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = fit.fit(data, fixed_eta={"mutant": 0.0}, bootstrap=args.bootstrap, seed=args.seed,
                      ef=ef)
        times.append(time.perf_counter() - t0)
    t_plot = time.perf_counter()
    files = fit.write_outputs(res, args.out_dir)
    t_plot = time.perf_counter() - t_plot
    s = fit.summary(res)
    print(f"{data.n} biofilms, sigma {args.sigma_deg:g} deg, seed {args.seed}: fit "
          f"{min(times):.2f} s (best of {len(times)}; all {', '.join(f'{t:.2f}' for t in times)})"
          f", outputs + figure {t_plot:.2f} s")
    for key, true, fmt in (("r_i_um", TRUTH["r_i"] * 1e6, "{:.4g}"),
                           ("Gamma_N_per_m", TRUTH["Gamma"], "{:.4g}")):
        print(f"  {key:15s} true {fmt.format(true):>10s}  fit {s[key]!s:>22s}  "
              f"95 % {s['intervals'][key]}")
    print(f"  eta wt          true {TRUTH['eta']['wt']:.4g}  fit {s['eta_Pa_s_per_m']['wt']}  "
          f"95 % {s['intervals']['eta_Pa_s_per_m']['wt']}")
    print(f"  residual {s['residual_deg']:.3f} deg; regimes {s['regimes']}; "
          f"identifiable {json.dumps({k: v for k, v in s['identifiable'].items() if k != 'notes'})}")
    print(f"  files: {files}")
    return {"truth": TRUTH, "n": data.n, "summary": s, "fit_seconds": min(times), "files": files}


if __name__ == "__main__":
    main()
