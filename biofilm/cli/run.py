"""``biofilm run`` (``make run``): the main job of the growth model, written under ``out/``.

From the shipped FEM energy table:

1. the regime map of eq. (14) over the seed's parameter range (M from 1e-3 to 1e2 covers agarose
   0.1 %-3 %, H from 1e-3 to 1e2 covers the wild type's H ~ 0.1) at the volume of a mature
   biofilm, with the wild type's path through it overlaid (``regime_map.csv``/``.png``);
2. the contact angle against agarose concentration (0.1 %-3 %) for the wild type
   (eta = 2e12 Pa s / m) and the adhesin-less mutant (eta = 0) at 1e3 and 1e4 cells
   (``contact_angle_vs_agarose.csv``/``.png``);
3. a short summary table on stdout (suppressed by ``--json``, which prints the summary dict).

The four files appear together or not at all (:func:`biofilm.files.transaction`); the folder and
its files are checked for writability before anything is computed.
"""

import os
import sys
import time

import numpy as np

from biofilm import validate
from biofilm.files import check_folder, check_target, make_folder, transaction

TABLE_PERCENTS = (0.1, 0.2, 0.5, 1.0, 2.0, 3.0)

def configure(parser):
    """Options of ``biofilm run``."""
    parser.add_argument("--out-dir", default="out", help="output folder (default out/)")
    parser.add_argument("--n", type=int, default=100, help="regime-map points per axis")
    parser.add_argument("--n-agarose", type=int, default=40,
                        help="agarose concentrations in the contact-angle sweep")


def _summary_table(sweep_table):
    lines = [f"{'agarose %':>9} {'M':>8} {'H (WT)':>7}  {'WT regime':<17}{'WT θ':>6}   "
             f"{'mutant regime':<17}{'mut θ':>6}"]
    wt, mu = sweep_table[("wild_type", 1e4)], sweep_table[("mutant", 1e4)]
    for i, c in enumerate(wt["agarose_percent"]):
        lines.append(f"{c:9.2f} {wt['M'][i]:8.3g} {wt['H'][i]:7.3g}  {wt['regime'][i]:<17}"
                     f"{wt['theta_deg'][i]:6.1f}   {mu['regime'][i]:<17}{mu['theta_deg'][i]:6.1f}")
    return "\n".join(lines)


def run(args):
    """Run the main job; returns a summary dict (file names, counts, timings)."""
    from continuum.model import regimes
    from continuum.model.energy_function import load_default

    n = validate.integer("--n", args.n, minimum=2, maximum=regimes.MAX_N)
    n_c = validate.integer("--n-agarose", args.n_agarose, minimum=2, maximum=1000)
    check_folder(args.out_dir, "--out-dir")
    names = ("regime_map.csv", "regime_map.png", "contact_angle_vs_agarose.csv",
             "contact_angle_vs_agarose.png")
    for name in names:
        check_target(os.path.join(args.out_dir, name), "--out-dir")
    t0 = time.perf_counter()
    ef = load_default()
    with transaction():  # the four files together, or none of them
        make_folder(args.out_dir)
        return _main_job(args, ef, n, n_c, t0)


def _main_job(args, ef, n, n_c, t0):
    from continuum.model import parameters, regimes
    from continuum.model.agarose import AGAROSE_RANGE, contact_angle_sweep, plot_contact_angle, write_sweep_csv

    V_f = parameters.cells_to_volume(parameters.MATURE_CELLS) / parameters.R_I_SEED**3

    # 1. regime map at the seed's range, the wild type's path overlaid
    M_axis = np.geomspace(1e-3, 1e2, n)
    H_axis = np.geomspace(1e-3, 1e2, n)
    rmap = regimes.regime_map(M_axis, H_axis, V_f, ef, progress=True)
    percents_path = np.geomspace(*AGAROSE_RANGE, 12)
    wt = parameters.PhysicalParameters
    M_path = [wt.from_agarose(c).M for c in percents_path]
    H_path = [wt.from_agarose(c).H for c in percents_path]
    map_csv = os.path.join(args.out_dir, "regime_map.csv")
    map_png = os.path.join(args.out_dir, "regime_map.png")
    rmap.to_csv(map_csv, comments=[f"# seed range, V_f = 1e4 cells = {V_f:.4g} r_i^3"])
    marks = [(f"{c:g} %", wt.from_agarose(c).M, wt.from_agarose(c).H) for c in (0.1, 0.5, 1, 3)]
    rmap.plot(map_png, points=[("wild type, agarose 0.1-3 %", M_path, H_path)], annotations=marks,
              title=f"regime at a mature biofilm (1e4 cells, V = {V_f:.0f} r_i³); "
                    "mutant: H = 0")

    # 2. contact angle against agarose
    percents = np.geomspace(*AGAROSE_RANGE, n_c)
    sweep = contact_angle_sweep(percents, ef=ef)
    ca_csv = os.path.join(args.out_dir, "contact_angle_vs_agarose.csv")
    ca_png = os.path.join(args.out_dir, "contact_angle_vs_agarose.png")
    write_sweep_csv(sweep, ca_csv)
    plot_contact_angle(sweep, ca_png)

    # 3. summary
    table = contact_angle_sweep(TABLE_PERCENTS, cells=(1e4,), ef=ef)
    if not getattr(args, "json", False):
        sys.stdout.write("contact angle of a mature biofilm (1e4 cells) from the FEM table "
                         f"{os.path.basename(ef.source)}\n{_summary_table(table)}\n")
    wt_row, mu_row = table[("wild_type", 1e4)], table[("mutant", 1e4)]
    return {
        "table": ef.source, "regime_counts": rmap.counts(), "map_seconds": rmap.seconds,
        "V_f": V_f, "files": [map_csv, map_png, ca_csv, ca_png],
        "theta_deg_wild_type": dict(zip(map(str, TABLE_PERCENTS), wt_row["theta_deg"])),
        "theta_deg_mutant": dict(zip(map(str, TABLE_PERCENTS), mu_row["theta_deg"])),
        "seconds": time.perf_counter() - t0,
    }
