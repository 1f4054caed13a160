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
* a solver failure (:class:`biofilm.errors.SolverError` and its subclasses: a cap reached, or Newton
  failing after cutback) prints ``error: solver failed: ...`` as its first stderr line, then, for a
  :class:`biofilm.errors.ConvergenceError`, one JSON line with the failing step and residual history,
  and exits with status 3;
* a file that cannot be read or written (``OSError``) prints one line ``error: <file>: <reason>`` and
  exits with status 2;
* under ``mpirun`` only rank 0 prints, except a file error on another rank, which that rank reports
  as ``error: rank <k>: ...``.
"""

import argparse
import importlib
import importlib.util
import json
import os
import sys

from biofilm import __version__
from biofilm.errors import ConvergenceError, SolverError
from biofilm.files import jsonable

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
    "sweep": ("biofilm.cli.sweep", "run a subcommand over a grid of parameters, a record per point"),
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line ``error: ...`` and exit status 2."""

    def error(self, message):
        fail(message)


def fail(message):
    """Print ``error: message`` on stderr (rank 0 under MPI) and exit with status 2."""
    _say(f"error: {message}")
    sys.exit(2)


def _say(line):
    if _mpi_rank() == 0:
        sys.stderr.write(line + "\n")


def _first_line(exc):
    text = str(exc)
    return text.splitlines()[0] if text.strip() else exc.__class__.__name__


def _os_message(exc):
    if exc.strerror and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror}"
    return _first_line(exc)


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
        fail(_first_line(exc))
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except SolverError as exc:
        # A computation that stopped at a cap or did not converge after its own recovery: not bad
        # input, so its own status; the failing step and residual history follow the error line.
        _say(f"error: solver failed: {_first_line(exc)}")
        if isinstance(exc, ConvergenceError) and (exc.history or exc.step is not None):
            _say(json.dumps(jsonable({"step": exc.step, "history": exc.history})))
        return 3
    except OSError as exc:
        # A file that cannot be read or written (permission, full disk, missing folder): one line.
        # Input and solver errors are collective (every rank validates the same input, Newton's
        # residual is a global reduction), but a file error can be one rank's own: that rank says so.
        rank = _mpi_rank()
        sys.stderr.write(f"error: {_os_message(exc)}\n" if rank == 0 else
                         f"error: rank {rank}: {_os_message(exc)}\n")
        return 2
    if _mpi_rank() == 0 and result is not None:
        result = jsonable(result)
        if args.json:
            sys.stdout.write(json.dumps(result) + "\n")
        else:
            for key, value in result.items():
                sys.stdout.write(f"{key}: {value}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
