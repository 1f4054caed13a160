"""``biofilm energy``: the elastic energy f(x) at one x, with its Richardson error bar."""

import os
import time

from mpi4py import MPI

from biofilm import validate
from continuum.fem.blister import Blister, check_nu, DEFAULT_LEVEL
from continuum.fem.table import ORDER


def energy(x, nu=0.5, level=DEFAULT_LEVEL, save_fields=None, comm=MPI.COMM_WORLD):
    """f, p, F, h at x on ``level``, err_f from ``level - 1``; optionally write the fields (XDMF).

    Parameters
    ----------
    x : float
        Dimensionless volume V / r_b^3 (> 0).
    nu : float
        Poisson ratio (0.5 or [0.3, 0.5)).
    level : int
        Refinement level (>= 1; level - 1 is solved too, for the error bar).
    save_fields : str or None
        Directory for ``blister.pvd`` (displacement and pressure, ParaView-readable VTK).
    """
    x = validate.positive("x", x)
    nu = check_nu(nu)
    level = validate.integer("level", level, minimum=1)
    t0 = time.perf_counter()
    states = {}
    for lv in (level - 1, level):
        problem = Blister(level=lv, nu=nu, comm=comm)
        states[lv], _ = problem.solve_to(x)
        if lv == level and save_fields:
            from continuum.fem import _dolfinx as dfx

            os.makedirs(save_fields, exist_ok=True)
            u = problem.w.sub(0).collapse()
            q = problem.w.sub(1).collapse()
            u.name, q.name = "displacement", "pressure"
            dfx.write_fields(os.path.join(save_fields, "blister.pvd"), problem.mesh,
                           {"displacement": u, "pressure": q})
        problem.destroy()
    fine, coarse = states[level], states[level - 1]
    return {"x": x, "f": fine.f, "p": fine.p, "F": fine.F, "h": fine.h,
            "err_f": abs(fine.f - coarse.f) / (2**ORDER - 1), "nu": nu, "level": level,
            "newton_iterations": fine.newton_iterations, "seconds": time.perf_counter() - t0,
            "mpi_ranks": comm.size}


def configure(parser):
    """Options of ``biofilm energy``."""
    parser.add_argument("--x", type=float, required=True, help="dimensionless volume V / r_b^3")
    parser.add_argument("--nu", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    parser.add_argument("--level", type=int, default=DEFAULT_LEVEL,
                        help=f"refinement level (default {DEFAULT_LEVEL})")
    parser.add_argument("--save-fields", metavar="DIR", default=None,
                        help="write displacement and pressure to DIR/blister.pvd (ParaView)")


def run(args):
    """Run :func:`energy` from parsed arguments."""
    if args.save_fields is not None and os.path.exists(args.save_fields) \
            and not os.path.isdir(args.save_fields):
        raise ValueError(f"--save-fields {args.save_fields} exists and is not a directory")
    return energy(args.x, args.nu, args.level, args.save_fields,
                  comm=getattr(args, "comm", None) or MPI.COMM_WORLD)  # a sweep passes COMM_SELF
