"""``biofilm smoke``: the axisymmetric Lame hollow sphere, an end-to-end check of the dolfinx stack.

Solves :func:`continuum.fem.lame.convergence` on several refinement levels and reports the L2 errors
against the exact solution and their observed orders.
"""

from mpi4py import MPI

from biofilm import validate
from continuum.fem.lame import convergence


def configure(parser):
    """Options of ``biofilm smoke``."""
    parser.add_argument("--levels", type=int, default=4, help="number of refinement levels (default 4)")
    parser.add_argument("--nu", type=float, default=0.3, help="Poisson ratio (default 0.3)")


def run(args):
    """Run the convergence study and return errors, orders and the finest error."""
    validate.integer("levels", args.levels, minimum=2)
    validate.in_range("nu", args.nu, -1.0, 0.5, lo_open=True, hi_open=True)
    rows, orders = convergence(range(args.levels), nu=args.nu)
    return {"errors": [r["error_L2"] for r in rows], "orders": orders,
            "finest_error": rows[-1]["error_L2"], "u_r_inner": rows[-1]["u_r_inner"],
            "u_r_inner_exact": rows[-1]["u_r_inner_exact"], "dofs": [r["dofs"] for r in rows],
            "mpi_ranks": MPI.COMM_WORLD.size}
