"""``biofilm f-table``: tabulate f(x) with error bars into a CSV (atomic, with a progress bar)."""

import platform
import shlex
import sys

from mpi4py import MPI

from biofilm import __version__, validate
from biofilm.files import check_target
from continuum.fem.blister import check_nu
from continuum.fem import table as tb


def configure(parser):
    """Options of ``biofilm f-table``."""
    parser.add_argument("--out", required=True, help="CSV file to write")
    parser.add_argument("--x-min", type=float, default=1e-4, help="smallest x (default 1e-4)")
    parser.add_argument("--x-max", type=float, default=1e3, help="largest FEM x (default 1e3)")
    parser.add_argument("--n", type=int, default=71,
                        help="number of log-spaced FEM points (default 71: 10 a decade)")
    parser.add_argument("--nu", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    parser.add_argument("--method", choices=("extrapolated", "richardson"), default="extrapolated",
                        help="extrapolated (default): several meshes of one similar family, "
                             "extrapolated to zero cell size; richardson: two levels (--level)")
    parser.add_argument("--element", choices=tuple(tb.ELEMENTS), default=tb.ELEMENT,
                        help=f"element pair of the extrapolated table (default {tb.ELEMENT})")
    parser.add_argument("--cells", default=",".join(map(str, tb.CELLS)),
                        help="cells a quarter of the extrapolated meshes (default "
                             f"{','.join(map(str, tb.CELLS))})")
    parser.add_argument("--near-cells", default=None,
                        help="meshes of the crack-tip transition x <= --near-x-max (default "
                             f"{','.join(map(str, tb.NEAR_CELLS))} with the default --cells, none "
                             "with others; 'none' to use --cells there too)")
    parser.add_argument("--near-x-max", type=float, default=tb.NEAR_X_MAX,
                        help=f"end of the transition range (default {tb.NEAR_X_MAX:g})")
    parser.add_argument("--quarters", type=int, default=tb.QUARTERS,
                        help=f"R_out = cosh(quarters pi/2) (default {tb.QUARTERS}: 267.7 r_b)")
    parser.add_argument("--asymptote-to", type=float, default=1e5,
                        help="rows of the fitted large-x asymptote beyond --x-max up to this x "
                             "(source=asymptote; default 1e5; 0 for none)")
    parser.add_argument("--level", type=int, default=1,
                        help="richardson only: finest refinement level (default 1)")
    parser.add_argument("--R-out", type=float, default=50.0,
                        help="richardson only: gel truncation radius / r_b")


def _cells(text, name="--cells"):
    if name == "--near-cells" and text.strip().lower() == "none":
        return ()
    try:
        cells = tuple(int(c) for c in text.split(","))
    except ValueError:
        raise ValueError(f"{name} must be comma-separated integers, got {text!r}") from None
    if len(cells) < 4 or min(cells) < 2 or len(set(cells)) != len(cells):
        raise ValueError(f"{name} needs at least four distinct integers >= 2, got {text!r}")
    return tuple(sorted(cells))


def run(args):
    """Validate everything first, then compute and write."""
    xs = tb.default_x(args.x_min, args.x_max, args.n)
    nu = check_nu(args.nu)
    if not args.out.endswith(".csv"):
        raise ValueError(f"--out must name a .csv file, got {args.out!r}")
    check_target(args.out, "--out")
    command = "biofilm f-table " + " ".join(shlex.quote(a) for a in sys.argv[2:] if a != "--json")
    if args.method == "richardson":
        level = validate.integer("level", args.level, minimum=1)
        validate.positive("R-out", args.R_out)
        table, summary = tb.build_table(xs, levels=(level - 1, level), nu=nu, R_out=args.R_out)
        if MPI.COMM_WORLD.rank != 0:
            return None
        header = [f"f(x) = U_e / (mu r_b^3) of the volume-controlled neo-Hookean blister (eq. 7), "
                  f"nu = {nu}",
                  "p = f'(x) (pressure / mu), F = x f' - f, h = apex height / r_b; err_* = Richardson "
                  "estimate |fine - coarse| / 3 of the fine level",
                  f"levels {level - 1},{level}; R_out = {args.R_out} r_b; source=fit rows come from "
                  "the large-x asymptote",
                  f"made by: {command}", _provenance(summary)]
        tb.write_csv(args.out, table, header)
        summary["max_rel_err_f_fem"] = max(r["err_f"] / r["f"] for r in table if r["source"] == "fem")
    else:
        cells = _cells(args.cells)
        near_cells = None if args.near_cells is None else _cells(args.near_cells, "--near-cells")
        near_x_max = validate.positive("near-x-max", args.near_x_max)
        quarters = validate.integer("quarters", args.quarters, minimum=2)
        validate.finite("asymptote-to", args.asymptote_to)
        table, summary = tb.build_extrapolated_table(xs, cells=cells, quarters=quarters, nu=nu,
                                                     element=args.element, near_cells=near_cells,
                                                     near_x_max=near_x_max)
        if MPI.COMM_WORLD.rank != 0:
            return None
        asym = summary.get("asymptotics")
        if asym and args.asymptote_to > xs[-1] and table[-1]["source"] == "fem":
            tb.extend_with_asymptote(table, asym, args.asymptote_to)
        header = tb.extrapolated_header(summary, nu, command) + [_provenance(summary)]
        tb.write_csv(args.out, table, header, columns=tb.EXTRAPOLATED_COLUMNS)
    summary["out"] = args.out
    summary.pop("asymptotics", None) if summary.get("asymptotics") is None else \
        summary["asymptotics"].pop("fits", None)
    return summary


def _provenance(summary):
    return (f"biofilm-mechanics {__version__}, python {platform.python_version()}, "
            f"{summary['mpi_ranks']} MPI rank(s), {summary['seconds']:.1f} s")
