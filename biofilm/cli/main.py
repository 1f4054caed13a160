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
* an input outside the range where the model is calibrated or tabulated (a
  :class:`biofilm.validate.RangeWarning`) prints one line ``warning: <message>`` on stderr per
  warning and, with ``--json``, the list of them under ``"warnings"`` (the key is present only when
  there is a warning);
* stdout carries the result and nothing else: while a subcommand runs, file descriptor 1 points at
  stderr, so output of compiled libraries (LSODA's Fortran messages, C printf) cannot reach stdout;
* under ``mpirun`` only rank 0 prints, except a file error on another rank, which that rank reports
  as ``error: rank <k>: ...``.
"""

import argparse
import contextlib
import importlib
import importlib.util
import json
import os
import sys
import time
import warnings

from biofilm import __version__
from biofilm.errors import ConvergenceError, SolverError
from biofilm.files import jsonable
from biofilm.validate import RangeWarning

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
    sys.stderr.flush()
    if _mpi_rank() != 0:
        # Open MPI 5 ends the whole job when the first rank exits non-zero: let rank 0 print its line
        time.sleep(2.0)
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


def _flush_c_stdio():
    """fflush(NULL): push out what C code buffered for its stdout before fd 1 moves."""
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _stdout_to_stderr(json_mode):
    """Point file descriptor 1 at stderr for the duration of the block, then restore it.

    Python's own ``print`` keeps working: with ``json_mode`` it goes to stderr too (stdout carries
    only the JSON); without, ``sys.stdout`` writes to the real stdout (a command's table).
    """
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    _flush_c_stdio()
    try:
        saved = os.dup(1)
    except OSError:  # no stdout at all: nothing to protect
        yield
        return
    try:
        os.dup2(2, 1)
    except OSError:
        os.close(saved)
        yield
        return
    previous = sys.stdout
    replaced = None
    if not json_mode and previous is sys.__stdout__ and previous is not None:
        replaced = os.fdopen(os.dup(saved), "w", buffering=1,
                             encoding=getattr(previous, "encoding", None) or "utf-8")
        sys.stdout = replaced
    try:
        yield
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
        with contextlib.suppress(Exception):
            if sys.__stdout__ is not None:
                sys.__stdout__.flush()
        _flush_c_stdio()
        if replaced is not None:
            sys.stdout = previous
            with contextlib.suppress(Exception):
                replaced.close()
        os.dup2(saved, 1)
        os.close(saved)


def _run_recording(module, args):
    """``module.run(args)`` with fd 1 on stderr; returns (result, RangeWarning messages)."""
    failure, result = None, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RangeWarning)
        try:
            with _stdout_to_stderr(getattr(args, "json", False)):
                result = module.run(args)
        except SolverError as exc:
            failure = exc
    # (read once the recording has ended: showing another warning inside it would append to it)
    messages = _range_messages(caught)
    if failure is not None:
        failure.range_warnings = messages  # main says them before the error line
        raise failure
    return result, messages


def _range_messages(caught):
    """The distinct first lines of the RangeWarnings among ``caught``; any other warning is shown
    as Python would have shown it."""
    messages = []
    for w in caught:
        if issubclass(w.category, RangeWarning):
            text = _first_line(w.message)
            if text not in messages:
                messages.append(text)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return messages


def main(argv=None):
    """Entry point of the ``biofilm`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # gfortran buffers its stdout unit when it is not a terminal and would flush it at exit, after
    # fd 1 is restored; unbuffered, LSODA's messages leave while fd 1 points at stderr.
    os.environ.setdefault("GFORTRAN_UNBUFFERED_PRECONNECTED", "y")
    command = next((a for a in argv if not a.startswith("-")), None)
    parser, modules = build_parser(only=command)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        result, warned = _run_recording(modules[args.command], args)
    except ValueError as exc:
        fail(_first_line(exc))
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    except SolverError as exc:
        # A computation that stopped at a cap or did not converge after its own recovery: not bad
        # input, so its own status; the failing step and residual history follow the error line,
        # a range warning that foretold the stop precedes it.
        for text in getattr(exc, "range_warnings", ()):
            _say(f"warning: {text}")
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
    for text in warned:
        _say(f"warning: {text}")
    if _mpi_rank() == 0 and result is not None:
        result = jsonable(result)
        if warned and isinstance(result, dict):
            result["warnings"] = list(warned)
        try:
            if args.json:
                sys.stdout.write(json.dumps(result) + "\n")
            else:
                for key, value in result.items():
                    sys.stdout.write(f"{key}: {value}\n")
            sys.stdout.flush()
        except BrokenPipeError:
            # the reader went away (`biofilm ... | head -c 10`): one line, not a traceback; stdout
            # is pointed at /dev/null so the interpreter's final flush cannot fail again
            with contextlib.suppress(OSError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            sys.stderr.write("error: stdout: the reader closed the pipe\n")
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
