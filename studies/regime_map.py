"""Regime map of eq. (14) and representative trajectories r_b(V) (``python -m studies.regime_map``).

    python -m studies.regime_map [--out-dir DIR] [--quick] [--n N] [--V-f V]

Figures: ``regime_map.png`` (regime at V_f = 1e3 r_i^3 over M in [1e-2, 1e3], H in [1e-3, 1e3],
theta contours, H/M = 1 marked) and ``trajectories.png`` (r_b(V) and the local exponent for the
cavitation, 2/5, 2/7 and 1/5 branches), with ``regime_map.csv``. ``--quick`` computes a 12 x 12 map
(the trajectories are the same). ``main`` returns the regime counts and, per branch, the secant
slope of ln r_b over the last decade of V with the exponent it should approach.
"""

import os

from continuum.model import growth, regimes
from continuum.model.energy_function import load_default
from biofilm.files import save_figure
from studies import option_parser

#: (label, H, M, V_max, expected exponent) of the representative runs.
CASES = [
    ("cavitation: H = 1, M = 1e-3", 1.0, 1e-3, 1e5, 0.0),
    ("delamination (toughness): H = 0, M = 1e3", 0.0, 1e3, 1e5, 2 / 5),
    ("friction, x << 1: H = 100, M = 1e8", 1e2, 1e8, 1e5, 2 / 7),
    ("friction, x >> 1: H = 1e3, M = 100", 1e3, 1e2, 1e6, 1 / 5),
]


def plot_trajectories(ef, path):
    """r_b(V) and d ln r_b / d ln V for :data:`CASES`, with the predicted exponents dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.2), constrained_layout=True)
    for (label, H, M, V_max, b), colour in zip(CASES, plt.rcParams["axes.prop_cycle"].by_key()
                                                ["color"]):
        traj = growth.integrate(H, M, V_max, ef=ef)
        ax.loglog(traj.V, traj.r_b, color=colour, label=label)
        bx.semilogx(traj.V, traj.exponent, color=colour, label=label)
        bx.axhline(b, color=colour, ls="--", lw=0.8)
    ax.set_xlabel("biofilm volume V / r_i³")
    ax.set_ylabel("basal radius r_b / r_i")
    ax.set_title("trajectories of eq. (14)")
    ax.legend(fontsize=7)
    bx.set_xlabel("biofilm volume V / r_i³")
    bx.set_ylabel("local exponent d ln r_b / d ln V")
    bx.set_ylim(-0.02, 0.7)
    bx.set_title("exponents (dashed: 0, 2/5, 2/7, 1/5)")
    for a in (ax, bx):
        a.grid(True, which="both", alpha=0.3)
    save_figure(fig, path)
    plt.close(fig)


QUICK_N = 12


def main(argv=None):
    parser = option_parser(__doc__, quick_help=f"a {QUICK_N} x {QUICK_N} map")
    parser.add_argument("--n", type=int, default=100, help="points per axis")
    parser.add_argument("--V-f", type=float, default=regimes.DEFAULT_V_F)
    args = parser.parse_args(argv)
    if args.quick:
        args.n = QUICK_N
    ef = load_default()
    M = regimes.grid_axis("M", *regimes.DEFAULT_M_RANGE, args.n)
    H = regimes.grid_axis("H", *regimes.DEFAULT_H_RANGE, args.n)
    rmap = regimes.regime_map(M, H, args.V_f, ef, progress=not args.quick)
    rmap.to_csv(os.path.join(args.out_dir, "regime_map.csv"))
    rmap.plot(os.path.join(args.out_dir, "regime_map.png"))
    plot_trajectories(ef, os.path.join(args.out_dir, "trajectories.png"))
    print(f"regime map {args.n} x {args.n} at V_f = {args.V_f:g}: {rmap.counts()} "
          f"({rmap.seconds:.2f} s); figures in {args.out_dir}/")
    slopes = {}
    for label, Hc, Mc, V_max, b in CASES:
        traj = growth.integrate(Hc, Mc, V_max, ef=ef)
        slopes[label] = {"slope_last_decade": traj.slope(1.0), "theory": b}
        print(f"  {label:45s} slope of the last decade {traj.slope(1.0):.4f} (theory {b:.4f})")
    return {"n": args.n, "V_f": args.V_f, "counts": rmap.counts(), "seconds": rmap.seconds,
            "slopes": slopes}


if __name__ == "__main__":
    main()
