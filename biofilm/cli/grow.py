"""``biofilm grow``: integrate the growth model eq. (14) for one (H, M) and print the end state."""

import math

from biofilm import validate
from biofilm.files import check_target
from continuum.model import growth


def configure(parser):
    """Options of ``biofilm grow``."""
    parser.add_argument("--H", type=float, required=True,
                        help=f"dimensionless friction, 0 <= H <= {growth.H_MAX:g}")
    parser.add_argument("--M", type=float, required=True,
                        help=f"dimensionless modulus, 0 < M <= {growth.M_MAX:g}")
    parser.add_argument("--V-max", dest="V_max", type=float, required=True,
                        help=f"final volume in units of r_i^3, V0 < V_max <= "
                             f"{growth.V_MAX_LIMIT:g}")
    parser.add_argument("--method", choices=growth.METHODS, default="adaptive",
                        help="integrator (default adaptive; H = 0 is always quasi-static)")
    parser.add_argument("--V0", type=float, default=growth.DEFAULT_V0,
                        help=f"start volume, pinned r = 1 (default {growth.DEFAULT_V0:g})")
    parser.add_argument("--rtol", type=float, default=growth.DEFAULT_RTOL,
                        help="relative tolerance of the adaptive integrator, in [%g, %g] "
                             "(default %g)" % (*growth.RTOL_RANGE, growth.DEFAULT_RTOL))
    parser.add_argument("--atol", type=float, default=growth.DEFAULT_ATOL,
                        help="absolute tolerance of the adaptive integrator, in [%g, %g] "
                             "(default %g)" % (*growth.ATOL_RANGE, growth.DEFAULT_ATOL))
    parser.add_argument("--steps-per-decade", type=int, default=growth.DEFAULT_STEPS_PER_DECADE,
                        help=f"Euler steps per decade of V, 1 to {growth.STEPS_PER_DECADE_MAX}")
    parser.add_argument("--out", help="write the trajectory as CSV (atomic)")


def run(args):
    """Integrate and return the summary; all input is checked before anything is written."""
    growth.check_inputs(args.H, args.M, args.V_max, args.V0, args.method,
                        names={"H": "--H", "M": "--M", "V_max": "--V-max", "V0": "--V0"})
    growth.check_tolerances(args.rtol, args.atol, names=("--rtol", "--atol"))
    validate.integer("--steps-per-decade", args.steps_per_decade, minimum=1,
                     maximum=growth.STEPS_PER_DECADE_MAX)
    if args.out:
        check_target(args.out, "--out")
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
