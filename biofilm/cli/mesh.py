"""``biofilm mesh``: write a blister mesh (gmsh .msh) and print its size."""

from biofilm.errors import SolverError
from biofilm.files import check_target, copy_file_atomic
from meshes.blister import MAX_CELLS, blister_msh, check_size, describe


def configure(parser):
    """Options of ``biofilm mesh``."""
    parser.add_argument("--level", type=int, default=1,
                        help=f"refinement level (default 1; at most {MAX_CELLS} cells in all)")
    parser.add_argument("--R-out", type=float, default=50.0, help="gel truncation radius / r_b")
    parser.add_argument("--cells-per-quarter", type=int, default=4,
                        help="cells along eta in [0, pi/2] at level 0 (default 4)")
    parser.add_argument("--order", type=int, default=2, help="geometry order 1 or 2 (default 2)")
    parser.add_argument("--out", default=None, help="copy the .msh here (default: cache only)")


def run(args):
    """Build (or reuse) the cached mesh; copy it to --out if given (sizes checked before meshing)."""
    if args.out is not None and not args.out.endswith(".msh"):
        raise ValueError(f"--out must name a .msh file, got {args.out!r}")
    if args.out is not None:
        check_target(args.out, "--out")
    if args.order not in (1, 2):
        raise ValueError(f"--order must be 1 or 2, got {args.order!r}")
    cells = check_size(args.level, args.R_out, args.cells_per_quarter, name="--level",
                       names={"R_out": "--R-out", "cells_per_quarter": "--cells-per-quarter"})
    path = blister_msh(args.level, args.R_out, args.cells_per_quarter, args.order)
    info = describe(path)
    if info["cells"] != cells or not info["signed_area_min"] > 0.0:
        raise SolverError(f"degenerate mesh {path}: {info['cells']} cells (expected {cells}), "
                          f"smallest signed area {info['signed_area_min']!r}")
    out = str(path)
    if args.out:
        copy_file_atomic(path, args.out)
        out = args.out
    info.update({"path": out, "level": args.level, "R_out": args.R_out, "order": args.order})
    return info
