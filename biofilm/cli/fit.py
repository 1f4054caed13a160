"""``biofilm fit DATA.csv``: infer r_i, Gamma and eta per group from measured biofilm shapes.

Reads the CSV (columns and units in docs/fit.md), validates every row and every option before
anything is written, fits (:func:`continuum.model.fit.fit`) and writes ``fit.json``, ``fit.csv``
(fitted vs measured) and ``fit.png`` (angles vs concentration, fitted curve and band) into
``--out`` (default ``out/fit``): all three or none (:func:`biofilm.files.transaction`). The output
folder is checked before the fit.
"""

import os

from biofilm import validate
from biofilm.files import check_folder, check_target
from continuum.model import fit, parameters


#: Upper bounds of the counts (each refit or start costs about 0.1-1 s on a 50-biofilm data set).
MAX_STARTS = 1000
MAX_BOOTSTRAP = 10000


def parse_groups(text):
    """``NAME[:ETA],...`` -> {name: fixed eta or None (free)}; ETA ``0``/``frictionless`` -> 0.

    Examples: ``wt,dA:0`` (wt free, dA friction-less), ``wt:2e12`` (wt fixed at 2e12 Pa s/m).
    """
    out = {}
    if text is None:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        name, _, value = item.partition(":")
        name = name.strip()
        if not name:
            raise ValueError(f"--groups: empty group name in {item!r}")
        if name in out:
            raise ValueError(f"--groups: group {name!r} given twice")
        value = value.strip()
        if value == "" or value.lower() == "free":
            out[name] = None
        elif value.lower() in fit.FRICTIONLESS:
            out[name] = 0.0
        else:
            out[name] = validate.non_negative(f"--groups eta of {name}", value)
    return out


def configure(parser):
    """Options of ``biofilm fit`` (SI units unless the name says otherwise)."""
    parser.add_argument("data", metavar="DATA.csv",
                        help="one row per biofilm: agarose_percent or mu_Pa, volume_um3 or cells, "
                             "theta_deg, optional r_b_um and group (docs/fit.md)")
    parser.add_argument("--groups", metavar="NAME[:ETA],...",
                        help="per-group friction: NAME (free eta, the default for every group), "
                             "NAME:0 or NAME:frictionless (eta = 0, H = 0), NAME:ETA (fixed, "
                             "Pa s/m); e.g. 'wt,dA:0'")
    parser.add_argument("--bootstrap", type=int, default=0, metavar="N",
                        help="percentile intervals from N residual-bootstrap refits (default 0: "
                             "Wald intervals from the Jacobian)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the starts and bootstrap")
    parser.add_argument("--starts", type=int, default=fit.DEFAULT_STARTS,
                        help=f"local solves (seed values + best Latin-hypercube points; "
                             f"default {fit.DEFAULT_STARTS})")
    parser.add_argument("--sigma-deg", type=float, default=fit.SIGMA_DEG,
                        help=f"angle noise sd in degrees (default {fit.SIGMA_DEG:g})")
    parser.add_argument("--sigma-radius-rel", type=float, default=fit.SIGMA_RADIUS_REL,
                        help=f"relative noise sd of the basal radius (default "
                             f"{fit.SIGMA_RADIUS_REL:g})")
    parser.add_argument("--absolute-sigma", action="store_true",
                        help="take the sigmas as known instead of estimating their scale")
    parser.add_argument("--g", type=float, default=parameters.G_SEED,
                        help="growth rate in 1/s (default 0.6 / h)")
    parser.add_argument("--agarose-slope", type=float, default=parameters.AGAROSE_SLOPE,
                        help="agarose law log10 mu = SLOPE log10 c + INTERCEPT (default 2.7)")
    parser.add_argument("--agarose-intercept", type=float, default=parameters.AGAROSE_INTERCEPT,
                        help="(default 9.4)")
    parser.add_argument("--cell-volume-um3", type=float,
                        default=parameters.CELL_VOLUME * 1e18,
                        help="volume per cell for a 'cells' column without cell_volume_um3 "
                             f"(default {parameters.CELL_VOLUME * 1e18:.2f})")
    parser.add_argument("--out", default=os.path.join("out", "fit"), metavar="DIR",
                        help="output folder for fit.json, fit.csv, fit.png (default out/fit)")
    parser.add_argument("--no-plot", action="store_true", help="skip the figure")


#: Growth rates (1/s) the fit accepts: doubling times ln 2 / g from 69 s to 80 days, around the seed
#: 0.6 / h. The fitted H = eta g r_i^2 / (4 Gamma) is proportional to g; beyond this range no start
#: of the fit lies on the regime map's H axis (--g 1e10 returned no estimate at all).
G_RANGE = (1e-7, 1e-2)
#: Volume of one cell-matrix composite (um^3): the seed's is 4.93 (continuum.model.parameters).
CELL_VOLUME_UM3_RANGE = (1e-2, 1e3)
#: Shear moduli (Pa) an agarose law may give over its calibrated concentrations (0.1-3 %): the
#: seed's law gives 20 Pa to 194 kPa; outside [1e-2 Pa, 1e9 Pa] no hydrogel is meant.
AGAROSE_MODULUS_RANGE = (1e-2, 1e9)


def check_agarose_law(slope, intercept):
    """The law log10 mu = slope log10 c + intercept must give moduli in AGAROSE_MODULUS_RANGE over
    the calibrated concentrations (ValueError naming both options otherwise)."""
    import math

    lo, hi = AGAROSE_MODULUS_RANGE
    for percent in parameters.AGAROSE_CALIBRATED:
        log_mu = slope * math.log10(percent / 100.0) + intercept
        if not math.log10(lo) <= log_mu <= math.log10(hi):
            raise ValueError(f"--agarose-slope {slope!r} and --agarose-intercept {intercept!r} give "
                             f"mu = 10^{log_mu:.3g} Pa at {percent:g} % agarose, outside "
                             f"[{lo:g}, {hi:g}] Pa")


def run(args):
    """Validate, fit, write the three files; return the summary of :func:`continuum.model.fit.summary`."""
    groups = parse_groups(args.groups)
    validate.integer("--bootstrap", args.bootstrap, minimum=0, maximum=MAX_BOOTSTRAP)
    validate.integer("--starts", args.starts, minimum=1, maximum=MAX_STARTS)
    validate.positive("--sigma-deg", args.sigma_deg)
    validate.positive("--sigma-radius-rel", args.sigma_radius_rel)
    validate.in_range("--g", args.g, *G_RANGE)
    validate.finite("--agarose-slope", args.agarose_slope)
    validate.finite("--agarose-intercept", args.agarose_intercept)
    check_agarose_law(args.agarose_slope, args.agarose_intercept)
    cell_volume = validate.in_range("--cell-volume-um3", args.cell_volume_um3,
                                    *CELL_VOLUME_UM3_RANGE) * fit.UM3
    check_folder(args.out, "--out")
    for name in ("fit.json", "fit.csv") + (() if args.no_plot else ("fit.png",)):
        check_target(os.path.join(args.out, name), "--out")
    law = (args.agarose_slope, args.agarose_intercept)
    data = fit.read_csv(args.data, agarose_law=law, cell_volume=cell_volume)
    missing = sorted(set(groups) - set(data.groups))
    if missing:
        raise ValueError(f"--groups: not in the data: {', '.join(missing)} "
                         f"(data has {', '.join(data.groups)})")
    fixed = {k: v for k, v in groups.items() if v is not None}
    res = fit.fit(data, g=args.g, fixed_eta=fixed, sigma_deg=args.sigma_deg,
                  sigma_radius_rel=args.sigma_radius_rel, absolute_sigma=args.absolute_sigma,
                  n_starts=args.starts, bootstrap=args.bootstrap, seed=args.seed)
    summary = fit.summary(res)
    summary["files"] = fit.write_outputs(res, args.out, summary, plot_figure=not args.no_plot,
                                         agarose_law=law, seed=args.seed)
    return fit.jsonable(summary)
