"""``biofilm sweep``: run one subcommand over a grid of parameters, a record per point (docs/sweeps.md).

    biofilm sweep SPEC --out DIR [--json] [--retry-failed] [--task-index I] [--no-progress]
    mpirun -n N python -m mpi4py.futures -m biofilm sweep SPEC --out DIR   (N - 1 workers)

SPEC (TOML or JSON) names the subcommand and its parameters::

    command = "grow"
    fixed = { V-max = 1000 }
    grid = { M = [1, 10], H = [0.01, 0.1] }
    points = [ { M = 100, H = 1 } ]
    seeds = 2            # for a subcommand with a --seed option

A parameter is an option of the subcommand, spelt as on its command line without the dashes
(``V-max``) or as its Python name (``V_max``); a boolean is a flag (true: given). Every point is
parsed by the subcommand's own parser before anything runs, so an unknown parameter or a value of
the wrong type is bad input (exit 2, nothing written). A string value may contain ``{point}``, the
point's own folder ``DIR/points/<key>/`` (for a subcommand's ``--out``). The engine
(:mod:`biofilm.sweep`) runs the points, writes the records, resumes, merges.
"""

import argparse
import functools
import importlib
import os

from biofilm import sweep as engine

#: Subcommands that run finite elements: their tasks get their own communicator (COMM_SELF).
FE_COMMANDS = ("delaminate", "energy", "smoke", "mesh", "f-table")


def configure(parser):
    """Options of ``biofilm sweep``."""
    parser.add_argument("spec", metavar="SPEC", help="sweep spec (.toml, or JSON)")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder of the records and the CSV")
    parser.add_argument("--retry-failed", action="store_true",
                        help="run the points whose record is a failure again")
    parser.add_argument("--task-index", type=int, default=None, metavar="I",
                        help="run only point I (job arrays; default $SLURM_ARRAY_TASK_ID if set)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


class _PointParser(argparse.ArgumentParser):
    """The subcommand's parser, raising ``ValueError`` instead of exiting."""

    def error(self, message):
        raise ValueError(message)


def _subcommand_parser(command):
    from biofilm.cli.main import SUBCOMMANDS

    if command == "sweep" or command not in SUBCOMMANDS:
        known = ", ".join(n for n in SUBCOMMANDS if n != "sweep")
        raise ValueError(f"spec: unknown command {command!r}; known: {known}")
    module = importlib.import_module(SUBCOMMANDS[command][0])
    parser = _PointParser(prog=f"biofilm {command}", add_help=False)
    module.configure(parser)
    return module, parser


def _argv(command, parser, params, point_dir):
    """The command line of one point for ``parser``; unknown names are a ``ValueError``."""
    by_name = {}
    for action in parser._actions:
        for opt in action.option_strings:
            by_name[opt.lstrip("-")] = action
        by_name.setdefault(action.dest, action)
    argv, positional = [], []
    for name, value in params.items():
        action = by_name.get(name)
        if action is None:
            raise ValueError(f"spec: unknown parameter {name!r} of biofilm {command}")
        if isinstance(value, str):
            value = value.replace("{point}", point_dir)
        if not action.option_strings:
            positional.append(str(value))
            continue
        flag = action.option_strings[-1]
        if action.nargs == 0:
            if not isinstance(value, bool):
                raise ValueError(f"spec: {name} of biofilm {command} is a flag: give true or false")
            if value:
                argv.append(flag)
            continue
        if isinstance(value, bool):
            raise ValueError(f"spec: {name} of biofilm {command} takes a value, not {value}")
        argv += [flag, repr(value) if isinstance(value, float) else str(value)]
    return argv + positional


def parse_point(command, params, out_dir):
    """The argparse namespace of one point, checked by the subcommand's own parser."""
    module, parser = _subcommand_parser(command)
    point_dir = os.path.join(out_dir, "points", engine.point_key(params))
    return module, parser.parse_args(_argv(command, parser, params, point_dir))


def cli_task(command, out_dir, threads, params):
    """One point: the subcommand's ``run`` on the parsed parameters (runs in the worker)."""
    module, args = parse_point(command, params, out_dir)
    args.json = True
    if command in FE_COMMANDS:
        from mpi4py import MPI

        args.comm = MPI.COMM_SELF
    if command == "agents" and getattr(args, "threads", None) is None:
        args.threads = threads
    if hasattr(args, "no_progress"):
        args.no_progress = True
    if any(isinstance(v, str) and "{point}" in v for v in params.values()):
        os.makedirs(os.path.join(out_dir, "points", engine.point_key(params)), exist_ok=True)
    return module.run(args)


def run(args):
    """Expand the spec, check every point, run the sweep; the engine's summary."""
    spec = engine.load_spec(args.spec)
    command, points = engine.expand_spec(spec)
    index = args.task_index
    if index is None and os.environ.get("SLURM_ARRAY_TASK_ID", "").strip():
        text = os.environ["SLURM_ARRAY_TASK_ID"].strip()
        if not text.isdigit():
            raise ValueError(f"$SLURM_ARRAY_TASK_ID must be an integer, got {text!r}")
        index = int(text)
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ValueError(f"--out {args.out} exists and is not a directory")
    for p in points:  # every point is valid before anything runs or is written
        parse_point(command, p, args.out)
    engine.check_launch()
    task = functools.partial(cli_task, command, args.out, engine.threads_per_task())
    summary = engine.run_sweep(points, task, args.out, retry_failed=args.retry_failed,
                               task_index=index, progress=not args.no_progress,
                               label=f"sweep {command}",
                               comments=[f"# biofilm sweep {os.path.basename(args.spec)}: {command}, "
                                         f"{len(points)} points"])
    summary["command"] = command
    return summary
