"""Figure of the energy function f(x) from the shipped table, with its error bars and limits.

    python -m studies.energy_function [--out-dir DIR] [--quick]

The table (``continuum/data/f_table.csv``, docs/energy-function.md) holds 71 finite-element points,
x = 1e-4 ... 1e3: P2 + cubic bubble / discontinuous P1 meshes of 8 ... 28 square cells a quarter,
extrapolated to zero cell size and corrected for the truncation of the gel; err_f combines the
spread of the extrapolation models, the truncation remainder and the incompressibility defect. Beyond
x = 1e3 its rows are the fitted large-x asymptote f = p_inf x - 2 c x^(1/2) + d, whose constants the
table's header records.

Panels: f / x^2 against the small-x (Sneddon) limit 3/4; p / mu against the fitted plateau p_inf
(and the 5/2 of a spherical cavity in an infinite solid); F = x f' - f against 3/4 x^2 and the fitted
c x^(1/2); h / r_b against 3x / (2 pi). The finite-element range is unshaded, the asymptote rows
shaded grey. Writes ``energy_function.png`` under ``--out-dir``; ``--quick`` draws 40 points a
curve instead of 300 (same table, same numbers).
"""

import csv
import os

import numpy as np

from biofilm.files import save_figure
from continuum.model.energy_function import load_default
from studies import option_parser


def fem_range(table):
    """(x_min, x_max) of the rows computed by finite elements (``source=fem``) of ``table``'s CSV."""
    with open(table.source, newline="") as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    x = [float(r["x"]) for r in rows if r.get("source", "fem").strip() == "fem"]
    return min(x), max(x)


def headline(table):
    """The numbers the figure shows: small-x limit, largest relative error bar, large-x constants."""
    x_lo, x_hi = fem_range(table)
    x_fem = np.geomspace(x_lo, x_hi, 200)
    a = table.asymptote or {}
    return {"x_fem_min": x_lo, "x_fem_max": x_hi,
            "f_over_x2_at_x_min": float(table.f(x_lo) / x_lo**2),
            "max_rel_err_f_fem": float(np.max(table.err_f(x_fem) / table.f(x_fem))),
            "p_inf": a.get("p_inf"), "c": a.get("c"), "d": a.get("d"),
            "F_over_sqrt_x_at_fem_max": float(table.F(x_hi) / np.sqrt(x_hi))}


def figure(table, numbers, path, points=300):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.geomspace(table.x_min, table.x_max, points)
    x_hi = numbers["x_fem_max"]
    f, err = table.f(x), table.err_f(x)
    fig, axes = plt.subplots(2, 2, figsize=(9, 7))
    ax = axes[0, 0]
    ax.semilogx(x, f / x**2, label="table (extrapolated FEM)")
    ax.fill_between(x, (f - err) / x**2, (f + err) / x**2, alpha=0.3, label="± err_f")
    ax.axhline(0.75, ls="--", c="k", lw=0.8, label="3/4 (Sneddon)")
    ax.set(xlabel="x = V / r_b^3", ylabel="f(x) / x^2", title="stored energy")
    ax = axes[0, 1]
    ax.semilogx(x, table.p(x), label="p / mu = f'(x)")
    if numbers["p_inf"] is not None:
        ax.axhline(numbers["p_inf"], ls="-.", c="k", lw=0.8,
                   label=f"p_inf = {numbers['p_inf']:.4g} (fitted plateau)")
    ax.axhline(2.5, ls="--", c="0.5", lw=0.8, label="5/2 (cavity in infinite solid)")
    ax.set(xlabel="x = V / r_b^3", ylabel="p / mu", title="pressure")
    ax = axes[1, 0]
    ax.loglog(x, table.F(x), label="F = x f' - f")
    ax.loglog(x, 0.75 * x**2, ls="--", c="k", lw=0.8, label="3/4 x^2")
    if numbers["c"] is not None:
        big = x[x > 1]
        ax.loglog(big, numbers["c"] * np.sqrt(big), ls=":", c="k", lw=0.8,
                  label=f"{numbers['c']:.4g} x^(1/2) (fitted c)")
    ax.set(xlabel="x = V / r_b^3", ylabel="F(x)", title="driving force of eq. (14)")
    ax = axes[1, 1]
    ax.loglog(x, table.h(x), label="apex height h / r_b")
    ax.loglog(x, 3 * x / (2 * np.pi), ls="--", c="k", lw=0.8, label="3x / (2 pi)")
    ax.set(xlabel="x = V / r_b^3", ylabel="h / r_b", title="apex height")
    for a in axes.flat:
        if table.x_max > x_hi:
            a.axvspan(x_hi, table.x_max, color="0.92", zorder=0)
        a.legend(fontsize=7)
    fig.suptitle(f"shipped f(x) table: extrapolated FEM for x <= {x_hi:g}, fitted large-x "
                 "asymptote beyond (grey)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main(argv=None):
    """Draw the figure; return :func:`headline`'s numbers (and the figure's path)."""
    parser = option_parser(__doc__, quick_help="40 points a curve (same numbers)")
    args = parser.parse_args(argv)
    table = load_default()
    numbers = headline(table)
    path = os.path.join(args.out_dir, "energy_function.png")
    figure(table, numbers, path, points=40 if args.quick else 300)
    print(f"f/x^2 at x = {numbers['x_fem_min']:g}: {numbers['f_over_x2_at_x_min']:.7f} (3/4); "
          f"largest err_f/f over the FEM rows {numbers['max_rel_err_f_fem']:.2e}; "
          f"p_inf = {numbers['p_inf']}, c = {numbers['c']}; F/x^(1/2) at x = "
          f"{numbers['x_fem_max']:g}: {numbers['F_over_sqrt_x_at_fem_max']:.4f}; {path}")
    return dict(numbers, figure=path)


if __name__ == "__main__":
    main()
