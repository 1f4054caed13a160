"""``biofilm f-table``: tabulate f(x) with error bars into a CSV (atomic, with a progress bar)."""

import platform
import shlex
import sys

from mpi4py import MPI

from biofilm import __version__, validate
from continuum.blister import check_nu
from continuum.table import build_table, default_x, write_csv


def configure(parser):
    """Options of ``biofilm f-table``."""
    parser.add_argument("--out", required=True, help="CSV file to write")
    parser.add_argument("--x-min", type=float, default=1e-4, help="smallest x (default 1e-4)")
    parser.add_argument("--x-max", type=float, default=1e3, help="largest x (default 1e3)")
    parser.add_argument("--n", type=int, default=43, help="number of log-spaced points (default 43)")
    parser.add_argument("--nu", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    parser.add_argument("--level", type=int, default=1,
                        help="finest refinement level; level-1 gives the error bar (default 1)")
    parser.add_argument("--R-out", type=float, default=50.0, help="gel truncation radius / r_b")


def run(args):
    """Validate everything first, then compute and write."""
    xs = default_x(args.x_min, args.x_max, args.n)
    nu = check_nu(args.nu)
    level = validate.integer("level", args.level, minimum=1)
    validate.positive("R-out", args.R_out)
    if not args.out.endswith(".csv"):
        raise ValueError(f"--out must name a .csv file, got {args.out!r}")
    table, summary = build_table(xs, levels=(level - 1, level), nu=nu, R_out=args.R_out)
    if MPI.COMM_WORLD.rank != 0:
        return None
    command = "biofilm f-table " + " ".join(shlex.quote(a) for a in sys.argv[2:] if a != "--json")
    header = [f"f(x) = U_e / (mu r_b^3) of the volume-controlled neo-Hookean blister (eq. 7), nu = {nu}",
              "p = f'(x) (pressure / mu), F = x f' - f, h = apex height / r_b; err_* = Richardson "
              "estimate |fine - coarse| / 3 of the fine level",
              f"levels {level - 1},{level}; R_out = {args.R_out} r_b; source=fit rows come from the "
              "large-x asymptote",
              f"made by: {command}",
              f"biofilm-mechanics {__version__}, python {platform.python_version()}, "
              f"{summary['mpi_ranks']} MPI rank(s), {summary['seconds']:.1f} s"]
    write_csv(args.out, table, header)
    summary["out"] = args.out
    summary["max_rel_err_f_fem"] = max(r["err_f"] / r["f"] for r in table if r["source"] == "fem")
    return summary
