"""Contact angle against agarose concentration for the wild type and the adhesin-less mutant.

The physical prediction of the main job (``biofilm run``) and of ``studies.contact_angle_vs_agarose``:
for each strain (its friction eta) and biofilm size, :func:`continuum.model.parameters.agarose_sweep`
maps the agarose concentration onto (M, H) and integrates eq. (14) on the shipped f table.
"""

import math

from biofilm.files import save_figure, write_csv_atomic
from continuum.model import parameters

__all__ = ["STRAINS", "AGAROSE_RANGE", "CELL_COUNTS", "contact_angle_sweep", "plot_contact_angle",
           "write_sweep_csv"]

STRAINS = (("wild type", "wild_type", 2e12), ("adhesin-less mutant", "mutant", 0.0))
AGAROSE_RANGE = parameters.AGAROSE_CALIBRATED
CELL_COUNTS = (1e3, 1e4)


def contact_angle_sweep(percents, cells=CELL_COUNTS, ef=None):
    """Contact angle etc. for each strain and biofilm size: {(strain key, cells): columns}."""
    out = {}
    for _, key, eta in STRAINS:
        for n in cells:
            out[(key, n)] = parameters.agarose_sweep(percents, eta, cells=n, ef=ef)
    return out


def plot_contact_angle(sweep, path):
    """Figure: contact angle (deg) against agarose (%), one line per strain and biofilm size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = {key: label for label, key, _ in STRAINS}
    colours = {"wild_type": "tab:blue", "mutant": "tab:red"}
    sizes = sorted({n for _, n in sweep})
    styles = dict(zip(sizes, ["--", "-", ":", "-."]))
    fig, ax = plt.subplots(figsize=(6.0, 4.2), constrained_layout=True)
    for (key, n), cols in sweep.items():
        ax.plot(cols["agarose_percent"], cols["theta_deg"], styles[n], color=colours[key],
                label=f"{names[key]}, {n:g} cells")
    ax.set_xscale("log")
    ax.set_xlabel("agarose concentration (%)")
    ax.set_ylabel("contact angle θ (deg)")
    ax.set_ylim(0, 180)
    ax.set_title("contact angle of the spherical cap, eq. (14) + FEM apex height")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path)
    plt.close(fig)


def write_sweep_csv(sweep, path):
    names = ["strain", "cells", "agarose_percent", "mu_Pa", "M", "H", "regime", "theta_deg",
             "r_b_um", "V_star_um3", "volume_um3", "x"]
    rows = []
    for (key, n), cols in sweep.items():
        for i in range(len(cols["M"])):
            rows.append([key, n] + [cols[c][i] if cols[c][i] is not None else math.nan
                                    for c in names[2:]])
    write_csv_atomic(path, ["# biofilm run: contact angle vs agarose (SI-derived units in names)"],
                     names, rows)
