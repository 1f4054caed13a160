"""``biofilm mesh``: write a blister mesh (gmsh .msh) and print its size."""

from biofilm.files import check_target, copy_file_atomic
from meshes.blister import blister_msh, describe


def configure(parser):
    """Options of ``biofilm mesh``."""
    parser.add_argument("--level", type=int, default=1, help="refinement level (default 1)")
    parser.add_argument("--R-out", type=float, default=50.0, help="gel truncation radius / r_b")
    parser.add_argument("--cells-per-quarter", type=int, default=4,
                        help="cells along eta in [0, pi/2] at level 0 (default 4)")
    parser.add_argument("--order", type=int, default=2, help="geometry order 1 or 2 (default 2)")
    parser.add_argument("--out", default=None, help="copy the .msh here (default: cache only)")


def run(args):
    """Build (or reuse) the cached mesh; copy it to --out if given."""
    if args.out is not None and not args.out.endswith(".msh"):
        raise ValueError(f"--out must name a .msh file, got {args.out!r}")
    if args.out is not None:
        check_target(args.out, "--out")
    path = blister_msh(args.level, args.R_out, args.cells_per_quarter, args.order)
    out = str(path)
    if args.out:
        copy_file_atomic(path, args.out)
        out = args.out
    info = describe(path)
    info.update({"path": out, "level": args.level, "R_out": args.R_out, "order": args.order})
    return info
