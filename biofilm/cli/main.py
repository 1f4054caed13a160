"""The ``biofilm`` command line.

Each subcommand lives in the module that owns its concept and exposes two functions:

``configure(parser)``
    add the subcommand's options to an ``argparse`` parser;
``run(args) -> dict``
    do the work and return a JSON-serialisable summary.

Modules are imported only when their subcommand is used, so ``biofilm --help`` does not load dolfinx
or compile Numba kernels. Conventions shared by every subcommand:

* ``--json`` prints exactly one JSON object on stdout; logs and progress go to stderr;
* bad input prints one line ``error: <message>`` on stderr and exits with status 2, writing nothing
  (the API raises ``ValueError`` with the same message);
* a solver failure that survives its own recovery (cutback) prints ``error: solver failed: ...``
  with the failing step and residual history on stderr and exits with status 3;
* under ``mpirun`` only rank 0 prints.
"""

import argparse
import importlib
import importlib.util
import json
import math
import os
import sys

from biofilm import __version__

# name -> (module, one-line help). A module that is not importable yet is left out of the listing.
SUBCOMMANDS = {
    "info": ("biofilm.cli.info", "versions of the numerical stack and MPI status"),
    "smoke": ("biofilm.cli.smoke", "axisymmetric Lame hollow-sphere check of the dolfinx stack"),
    "mesh": ("biofilm.cli.mesh", "write an axisymmetric blister mesh and print its size"),
    "energy": ("biofilm.cli.energy", "elastic energy f(x) of the gel at one x = V / r_b^3"),
    "f-table": ("biofilm.cli.f_table", "tabulate f(x) with error bars (CSV, atomic)"),
    "grow": ("biofilm.cli.grow", "integrate the growth model eq. (14) for r_b(V)"),
    "regime-map": ("biofilm.cli.regime_map", "regime map over (M, H)"),
    "predict": ("biofilm.cli.predict", "physical prediction from agarose concentration"),
    "delaminate": ("biofilm.cli.delaminate", "cohesive-zone delamination trajectory"),
    "agents": ("biofilm.cli.agents", "agent-based simulation of a growing colony under a gel"),
    "fit": ("biofilm.cli.fit", "infer r_i, Gamma, eta from measured biofilm shapes"),
    "run": ("biofilm.cli.run", "the main job: regime map and contact angle vs agarose under out/"),
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line ``error: ...`` and exit status 2."""

    def error(self, message):
        fail(message)


def fail(message):
    """Print ``error: message`` on stderr and exit with status 2."""
    sys.stderr.write(f"error: {message}\n")
    sys.exit(2)


def _mpi_rank():
    for key in ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"):
        if key in os.environ:
            return int(os.environ[key])
    return 0


def _available():
    found = {}
    for name, (module, help_text) in SUBCOMMANDS.items():
        spec = importlib.util.find_spec(module.rsplit(".", 1)[0])
        if spec is None:
            continue
        try:
            if importlib.util.find_spec(module) is None:
                continue
        except ModuleNotFoundError:
            continue
        found[name] = (module, help_text)
    return found


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def build_parser(only=None):
    """Build the top-level parser; with ``only`` the named subcommand's module is imported."""

    parser = _Parser(prog="biofilm", description="Mechanics of biofilms confined by a hydrogel.")
    parser.add_argument("--version", action="version", version=f"biofilm-mechanics {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>", parser_class=_Parser)
    modules = {}
    for name, (module, help_text) in _available().items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        if name == only:
            mod = importlib.import_module(module)
            mod.configure(p)
            modules[name] = mod
    return parser, modules


def main(argv=None):
    """Entry point of the ``biofilm`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser, modules = build_parser(only=command)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        result = modules[args.command].run(args)
    except ValueError as exc:
        fail(str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__)
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except RuntimeError as exc:
        if not hasattr(exc, "history"):
            raise
        # A solver failure that survived cutback (e.g. continuum.fem.blister.ConvergenceError): the
        # reason, the failing step and the residual history, and exit status 3 (not bad input).
        sys.stderr.write(f"error: solver failed: {exc}\n")
        sys.stderr.write(json.dumps({"step": getattr(exc, "step", None),
                                     "history": _jsonable(exc.history)}) + "\n")
        return 3
    if _mpi_rank() == 0 and result is not None:
        result = _jsonable(result)
        if args.json:
            sys.stdout.write(json.dumps(result) + "\n")
        else:
            for key, value in result.items():
                sys.stdout.write(f"{key}: {value}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
