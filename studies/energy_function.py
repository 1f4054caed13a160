"""Figure of the energy function f(x) from the shipped FEM table, with its error bars and limits.

Panels: f / x^2 against the small-x limit 3/4; p / mu against the spherical-cavity plateau 5/2;
F = x f' - f with the slopes 2 and 1/2; h / r_b against 3x / (2 pi). Writes out/energy_function.png.

    python -m studies.energy_function        (from the repository root)
"""

import os

import numpy as np

from continuum.model.energy_function import load_default


def main(out="out/energy_function.png"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = load_default()
    x = np.logspace(np.log10(table.x_min), np.log10(table.x_max), 300)
    fig, axes = plt.subplots(2, 2, figsize=(9, 7))
    ax = axes[0, 0]
    ax.semilogx(x, table.f(x) / x**2, label="FEM (level 1)")
    ax.fill_between(x, (table.f(x) - table.err_f(x)) / x**2, (table.f(x) + table.err_f(x)) / x**2,
                    alpha=0.3, label="error bar (Richardson)")
    ax.axhline(0.75, ls="--", c="k", lw=0.8, label="3/4 (Sneddon)")
    ax.set(xlabel="x = V / r_b^3", ylabel="f(x) / x^2", title="stored energy")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    ax.semilogx(x, table.p(x), label="p / mu = f'(x)")
    ax.axhline(2.5, ls="--", c="k", lw=0.8, label="5/2 (cavity in infinite solid)")
    ax.set(xlabel="x = V / r_b^3", ylabel="p / mu", title="pressure")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    ax.loglog(x, table.F(x), label="F = x f' - f")
    ax.loglog(x, 0.75 * x**2, ls="--", c="k", lw=0.8, label="3/4 x^2")
    ax.loglog(x[x > 1], 2.2 * np.sqrt(x[x > 1]), ls=":", c="k", lw=0.8, label="2.2 x^(1/2)")
    ax.set(xlabel="x = V / r_b^3", ylabel="F(x)", title="driving force of eq. (14)")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.loglog(x, table.h(x), label="apex height h / r_b")
    ax.loglog(x, 3 * x / (2 * np.pi), ls="--", c="k", lw=0.8, label="3x / (2 pi)")
    ax.set(xlabel="x = V / r_b^3", ylabel="h / r_b", title="apex height")
    ax.legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()
