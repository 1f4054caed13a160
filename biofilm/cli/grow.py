"""``biofilm grow``: integrate the growth model eq. (14) for one (H, M) and print the end state."""

import math

from biofilm import validate
from continuum.model import growth


def configure(parser):
    """Options of ``biofilm grow``."""
    parser.add_argument("--H", type=float, required=True, help="dimensionless friction H >= 0")
    parser.add_argument("--M", type=float, required=True, help="dimensionless modulus M > 0")
    parser.add_argument("--V-max", dest="V_max", type=float, required=True,
                        help="final volume in units of r_i^3")
    parser.add_argument("--method", choices=growth.METHODS, default="adaptive",
                        help="integrator (default adaptive; H = 0 is always quasi-static)")
    parser.add_argument("--V0", type=float, default=growth.DEFAULT_V0,
                        help=f"start volume, pinned r = 1 (default {growth.DEFAULT_V0:g})")
    parser.add_argument("--rtol", type=float, default=growth.DEFAULT_RTOL,
                        help="relative tolerance of the adaptive integrator")
    parser.add_argument("--atol", type=float, default=growth.DEFAULT_ATOL,
                        help="absolute tolerance of the adaptive integrator")
    parser.add_argument("--steps-per-decade", type=int, default=growth.DEFAULT_STEPS_PER_DECADE,
                        help="Euler steps per decade of V")
    parser.add_argument("--out", help="write the trajectory as CSV (atomic)")


def run(args):
    """Integrate and return the summary; all input is checked before anything is written."""
    growth.check_inputs(args.H, args.M, args.V_max, args.V0, args.method)
    validate.positive("rtol", args.rtol)
    validate.positive("atol", args.atol)
    traj = growth.integrate(args.H, args.M, args.V_max, method=args.method, V0=args.V0,
                            rtol=args.rtol, atol=args.atol,
                            steps_per_decade=args.steps_per_decade)
    out = traj.summary()
    if args.out:
        traj.to_csv(args.out)
        out["out"] = args.out
    if math.isnan(out["V_star"]):
        out["V_star"] = None
    return out
