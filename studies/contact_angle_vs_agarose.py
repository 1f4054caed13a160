"""Contact angle against agarose concentration (``python -m studies.contact_angle_vs_agarose``).

    python -m studies.contact_angle_vs_agarose [--out-dir DIR] [--quick] [--n N]

Wild type (eta = 2e12 Pa s / m) and adhesin-less mutant (eta = 0) at 1e3, 1e4 and 3e4 cells over
0.1 %-3 % agarose, from eq. (14) with the shipped energy-function table and the seed's agarose law
(:mod:`continuum.model.parameters`); writes ``contact_angle_vs_agarose.png`` and ``.csv`` and prints
where each curve crosses 90 degrees. ``--quick`` takes 8 concentrations instead of 60. ``main``
returns, per strain and size, theta at every concentration and at 2 % (``theta_compare_deg``).
"""

import os

import numpy as np

from biofilm.files import write_csv_atomic
from continuum.model import agarose
from continuum.model.energy_function import load_default
from studies import option_parser

CELLS = (1e3, 1e4, 3e4)
QUICK_N = 8
#: The concentration at which the strains are compared (a stiff gel, where they differ most).
COMPARE_PERCENT = 2.0


def main(argv=None):
    parser = option_parser(__doc__, quick_help=f"{QUICK_N} concentrations")
    parser.add_argument("--n", type=int, default=60, help="agarose concentrations")
    args = parser.parse_args(argv)
    n = QUICK_N if args.quick else args.n
    ef = load_default()
    # 2 % is one of the points, so the strains are compared on computed values, not interpolated
    percents = np.unique(np.append(np.geomspace(*agarose.AGAROSE_RANGE, n), COMPARE_PERCENT))
    sweep = agarose.contact_angle_sweep(percents, cells=CELLS, ef=ef)
    agarose.plot_contact_angle(sweep, os.path.join(args.out_dir, "contact_angle_vs_agarose.png"))
    rows = [[key, cells, cols["agarose_percent"][i], cols["M"][i], cols["H"][i], cols["regime"][i],
             cols["theta_deg"][i]] for (key, cells), cols in sweep.items() for i in range(len(percents))]
    write_csv_atomic(os.path.join(args.out_dir, "contact_angle_vs_agarose.csv"),
                     ["# python -m studies.contact_angle_vs_agarose"],
                     ["strain", "cells", "agarose_percent", "M", "H", "regime", "theta_deg"], rows)
    i2 = int(np.argmin(abs(percents - COMPARE_PERCENT)))
    result = {"agarose_percent": percents.tolist(), "compare_percent": float(percents[i2]),
              "curves": {}}
    for (key, cells), cols in sweep.items():
        theta = np.array(cols["theta_deg"], dtype=float)
        below = np.nonzero(theta < 90.0)[0]
        where = f"{percents[below[0]]:.3g} %" if below.size else "never"
        result["curves"][f"{key}_{cells:g}"] = {
            "strain": key, "cells": cells, "theta_deg": theta.tolist(),
            "theta_first_deg": float(theta[0]), "theta_last_deg": float(theta[-1]),
            "theta_compare_deg": float(theta[i2])}
        print(f"{key:10s} {cells:7g} cells: theta {theta[0]:6.1f} -> {theta[-1]:5.1f} deg, "
              f"below 90 deg from {where}")
    return result


if __name__ == "__main__":
    main()
