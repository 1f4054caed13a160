"""Contact angle against agarose concentration (``python -m studies.contact_angle_vs_agarose``).

Wild type (eta = 2e12 Pa s / m) and adhesin-less mutant (eta = 0) at 1e3, 1e4 and 3e4 cells over
0.1 %-3 % agarose; writes ``contact_angle_vs_agarose.png`` and ``.csv`` and prints where each
curve crosses 90 degrees.
"""

import argparse
import csv
import os

import numpy as np

from continuum.model import agarose
from continuum.model.energy_function import load_default


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default=os.path.join("out", "studies"))
    parser.add_argument("--n", type=int, default=60, help="agarose concentrations")
    args = parser.parse_args(argv)
    ef = load_default()
    percents = np.geomspace(*agarose.AGAROSE_RANGE, args.n)
    sweep = agarose.contact_angle_sweep(percents, cells=(1e3, 1e4, 3e4), ef=ef)
    os.makedirs(args.out_dir, exist_ok=True)
    agarose.plot_contact_angle(sweep, os.path.join(args.out_dir, "contact_angle_vs_agarose.png"))
    with open(os.path.join(args.out_dir, "contact_angle_vs_agarose.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["strain", "cells", "agarose_percent", "M", "H", "regime", "theta_deg"])
        for (key, n), cols in sweep.items():
            for i in range(len(percents)):
                w.writerow([key, n, cols["agarose_percent"][i], cols["M"][i], cols["H"][i],
                            cols["regime"][i], cols["theta_deg"][i]])
    for (key, n), cols in sweep.items():
        theta = np.array(cols["theta_deg"])
        below = np.nonzero(theta < 90.0)[0]
        where = f"{percents[below[0]]:.3g} %" if below.size else "never"
        print(f"{key:10s} {n:7g} cells: theta {theta[0]:6.1f} -> {theta[-1]:5.1f} deg, "
              f"below 90 deg from {where}")


if __name__ == "__main__":
    main()
