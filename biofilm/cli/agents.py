"""``biofilm agents``: grow a colony from one cell and print a JSON summary.

Example: ``biofilm agents --generations 10 --seed 1 --out out/agents --json``. A progress bar goes to
stderr; ``--resume`` continues from ``OUT/checkpoint.npz``. Bad parameters raise ValueError before
anything is written (the top-level CLI prints ``error: ...`` and exits with status 2).
"""

import os

from biofilm import validate

from agents.params import AgentParams
from agents.threads import set_threads


def configure(parser):
    """Add the options of the ``agents`` subcommand."""
    d = AgentParams()
    parser.add_argument("--generations", type=float, default=10,
                        help="stop at 2**G cells (integer, 0-16; default 10)")
    parser.add_argument("--seed", type=float, default=0, help="random seed (default 0)")
    parser.add_argument("--gel-stiffness", dest="gel_E", type=float, default=d.gel_E,
                        help=f"Young's modulus E of the particle gel in Pa (default {d.gel_E:g})")
    parser.add_argument("--friction", dest="eta", type=float, default=d.eta,
                        help=f"cell-glass friction eta in pN h/um^3 (default {d.eta:g}; "
                             "1 pN h/um^3 = 3.6e9 Pa s/m)")
    parser.add_argument("--no-gel", action="store_true", help="no confining gel")
    parser.add_argument("--out", default=None, help="output directory (default: write nothing)")
    parser.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.npz")
    parser.add_argument("--checkpoint-every", type=float, default=2000,
                        help="accepted steps between checkpoints (default 2000)")
    parser.add_argument("--tolerance", type=float, default=d.tolerance,
                        help=f"local error tolerance per step in um (default {d.tolerance:g})")
    parser.add_argument("--R-c", dest="R_c", type=float, default=d.R_c,
                        help=f"rigid core radius in um (default {d.R_c:g}, < R = {d.R:g})")
    parser.add_argument("--E0", type=float, default=d.E0, help=f"matrix contact stiffness, Pa (default {d.E0:g})")
    parser.add_argument("--Ec", type=float, default=d.Ec, help=f"core contact stiffness, Pa (default {d.Ec:g})")
    parser.add_argument("--dt", dest="dt_initial", type=float, default=d.dt_initial,
                        help=f"initial step in h (default {d.dt_initial:g})")
    parser.add_argument("--freeze-distance", dest="gel_freeze_distance", type=float,
                        default=d.gel_freeze_distance,
                        help="gel particles farther than this from every cell stay frozen (um; "
                             f"<= 0: never freeze; default {d.gel_freeze_distance:g})")
    parser.add_argument("--threads", type=float, default=None,
                        help="threads of the force kernel (default: NUMBA_NUM_THREADS, all cores); "
                             "1 on a machine shared with other jobs; any count gives the same bits")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _params(args):
    base = AgentParams()
    values = base.to_dict()
    for name in ("gel_E", "eta", "tolerance", "R_c", "E0", "Ec", "dt_initial", "gel_freeze_distance"):
        values[name] = getattr(args, name)
    values["gel"] = not args.no_gel
    return AgentParams(**values).validate()


def run(args):
    """Validate everything first, then run (or resume) and return the summary dict."""
    from agents.simulation import Simulation

    generations = validate.integer("generations", args.generations, minimum=0)
    seed = validate.integer("seed", args.seed, minimum=0)
    every = validate.integer("checkpoint-every", args.checkpoint_every, minimum=1)
    if args.threads is not None:
        set_threads(args.threads)
    if args.resume:
        if not args.out:
            raise ValueError("--resume needs --out DIR")
        sim = Simulation.resume(args.out, progress=not args.no_progress)
    else:
        params = _params(args)
        sim = Simulation(params, generations=generations, seed=seed, out=args.out,
                         checkpoint_every=every, progress=not args.no_progress)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
    return sim.run()
