"""``biofilm regime-map``: regime of eq. (14) at V_f over a log-spaced (M, H) grid.

Under ``mpirun -n K`` the grid points are dealt over the K ranks and rank 0 writes the CSV and the
figure (atomically).
"""

import os

from biofilm.files import check_target, transaction
from continuum.model import growth, regime_map, regimes

_FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".jpg", ".jpeg")


def configure(parser):
    """Options of ``biofilm regime-map``."""
    d = regimes
    m = regime_map
    parser.add_argument("--M-min", type=float, default=d.DEFAULT_M_RANGE[0])
    parser.add_argument("--M-max", type=float, default=d.DEFAULT_M_RANGE[1],
                        help=f"at most {growth.M_MAX:g}")
    parser.add_argument("--H-min", type=float, default=d.DEFAULT_H_RANGE[0])
    parser.add_argument("--H-max", type=float, default=d.DEFAULT_H_RANGE[1],
                        help=f"at most {growth.H_MAX:g}")
    parser.add_argument("--n-M", type=int, default=d.DEFAULT_N,
                        help=f"number of M values, 1 to {m.MAX_N}")
    parser.add_argument("--n-H", type=int, default=d.DEFAULT_N,
                        help=f"number of H values, 1 to {m.MAX_N}")
    parser.add_argument("--V-f", dest="V_f", type=float, default=d.DEFAULT_V_F,
                        help=f"final volume in units of r_i^3 (default 1e3, at most "
                             f"{growth.V_MAX_LIMIT:g})")
    parser.add_argument("--rtol", type=float, default=d.MAP_RTOL,
                        help="relative tolerance of the map's integrator, in [%g, %g] (default "
                             "%g; atol = rtol / 100)" % (*growth.RTOL_RANGE, d.MAP_RTOL))
    parser.add_argument("--out", help="CSV file, one row per grid point")
    parser.add_argument("--plot", help="figure (.png, .pdf, .svg)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _world():
    """MPI.COMM_WORLD when launched by mpirun with several ranks, else None (no MPI import)."""
    for key in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"):
        if int(os.environ.get(key, "1")) > 1:
            from mpi4py import MPI

            return MPI.COMM_WORLD
    return None


def run(args):
    """Compute the map; rank 0 writes the files and returns the summary (None elsewhere)."""
    M = regimes.grid_axis("M", args.M_min, args.M_max, args.n_M,
                          names=("--M-min", "--M-max", "--n-M"))
    H = regimes.grid_axis("H", args.H_min, args.H_max, args.n_H,
                          names=("--H-min", "--H-max", "--n-H"))
    atol = args.rtol * 1e-2
    regime_map.check_map_inputs(args.V_f, args.rtol, atol, names=("--V-f", "--rtol", "--rtol / 100"))
    if args.plot and os.path.splitext(args.plot)[1].lower() not in _FIGURE_SUFFIXES:
        raise ValueError(f"--plot must end in one of {', '.join(_FIGURE_SUFFIXES)}")
    # every rank checks (the same answer on a shared file system), so all of them stop together
    for option, path in (("--out", args.out), ("--plot", args.plot)):
        if path:
            check_target(path, option)
    if args.out and args.plot and os.path.abspath(args.out) == os.path.abspath(args.plot):
        raise ValueError(f"--out and --plot name the same file {args.out}")
    comm = _world()
    result = regimes.regime_map(M, H, args.V_f, comm=comm, progress=not args.no_progress,
                                rtol=args.rtol, atol=atol)
    if result is None:
        return None
    with transaction():  # the CSV and the figure together, or neither
        if args.out:
            result.to_csv(args.out)
        if args.plot:
            result.plot(args.plot)
    return {"n_M": int(M.size), "n_H": int(H.size), "V_f": args.V_f, "counts": result.counts(),
            "seconds": result.seconds, "integrator_steps": result.steps,
            "ranks": 1 if comm is None else comm.size, "out": args.out, "plot": args.plot}
