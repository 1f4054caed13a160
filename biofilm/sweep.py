"""The sweep runner: many independent points of one computation, a record per point, resumable.

A sweep is a list of points (each a dict of parameters) and a task function that maps one point onto
a JSON-serialisable dict. :func:`run_sweep` runs every point that has no record yet under
``DIR/points/`` and writes, for each, one JSON record (written atomically through
:mod:`biofilm.files` by the process that computed it): the parameters, the task's result or its
failure (exit code and error line), the seconds it took, the package version, the git commit, the
numpy/numba/dolfinx versions, the host and the MPI rank. At the end it merges the records into
``DIR/sweep.csv`` (one row per point: parameters, then status, then results) and writes
``DIR/summary.json``.

* **Resume.** A point whose record exists is not run again, so a sweep killed half-way (SIGKILL, a
  SLURM time limit) is resumed by running the same command again; ``retry_failed=True`` also runs
  the points whose record is a failure. A record is named by a hash of the point's parameters, so
  reordering or extending the spec keeps the finished points.
* **Engines.** Under ``mpirun -n N python -m mpi4py.futures ...`` (``mpi4py.futures``' shared pool:
  rank 0 runs this code, ranks 1..N-1 are the workers) the points go to an
  :class:`mpi4py.futures.MPIPoolExecutor` one at a time as workers free up (dynamic load balancing,
  N - 1 workers). Otherwise they run one after another in this process. Under a plain ``mpirun``
  with several ranks a sweep refuses to start (every rank would run every point).
* **Job arrays.** ``task_index=I`` runs only point I (of the spec's order); the merged CSV is written
  once every point has a record, so the last job of an array writes it (every job that sees all
  records writes the same file).

Wall-clock fields (``seconds``, ``cpu_seconds``) stay in the records and out of the CSV, so the CSV
depends only on the points and their results: a resumed sweep's CSV equals an uninterrupted one's.
Spec files (TOML or JSON) are read and expanded by :func:`load_spec` and :func:`expand_spec`.
"""

import hashlib
import itertools
import json
import math
import os
import platform
import socket
import subprocess
import sys
import time
import tomllib

from biofilm import __version__
from biofilm.errors import SolverError
from biofilm.files import jsonable, write_csv_atomic, write_json_atomic

__all__ = ["load_spec", "expand_spec", "point_key", "pool_workers", "check_launch", "run_sweep",
           "run_point", "merge", "threads_per_task", "read_records", "study_results", "provenance", "EXIT_BAD_INPUT", "EXIT_SOLVER",
           "EXIT_OTHER", "TIMING_KEYS"]

EXIT_BAD_INPUT, EXIT_SOLVER, EXIT_OTHER = 2, 3, 1
#: Result keys kept out of the merged CSV (they differ from run to run of the same point).
TIMING_KEYS = ("seconds", "cpu_seconds")
SPEC_KEYS = ("command", "fixed", "grid", "points", "seeds", "seed_name")
_SCALAR = (str, int, float, bool)


# ---------------------------------------------------------------------------------------- specs

def load_spec(path):
    """The spec at ``path`` as a dict: TOML (``.toml``) or JSON (any other suffix)."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise ValueError(f"spec {path}: {exc.strerror or exc}") from None
    try:
        if path.endswith(".toml"):
            spec = tomllib.loads(data.decode())
        else:
            spec = json.loads(data)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise ValueError(f"spec {path}: not valid {'TOML' if path.endswith('.toml') else 'JSON'}: "
                         f"{first}") from None
    if not isinstance(spec, dict):
        raise ValueError(f"spec {path}: must be a table/object at the top level")
    return spec


def _check_value(where, name, value):
    if not isinstance(name, str) or not name:
        raise ValueError(f"spec: {where}: parameter names must be non-empty strings, got {name!r}")
    if not isinstance(value, _SCALAR) or (isinstance(value, float) and not math.isfinite(value)):
        raise ValueError(f"spec: {where}: {name} must be a number, string or boolean, got {value!r}")


def _check_table(where, table):
    if not isinstance(table, dict):
        raise ValueError(f"spec: {where} must be a table of parameter = value, got {table!r}")
    for name, value in table.items():
        _check_value(where, name, value)
    return dict(table)


def expand_spec(spec):
    """``(command, points)`` of a spec dict; every structural error is a ``ValueError``.

    Keys: ``command`` (the subcommand or task name, a string), ``fixed`` (parameters shared by
    every point), ``grid`` (parameter -> list of values: their cartesian product, in the order
    given, the last name varying fastest), ``points`` (a list of explicit parameter tables, after
    the grid's), ``seeds`` (an integer n for seeds 0..n-1, or a list of integers: every point is
    repeated once per seed, the seed in parameter ``seed_name``, default ``seed``). A point's own
    values override ``fixed``.
    """
    unknown = sorted(set(spec) - set(SPEC_KEYS))
    if unknown:
        raise ValueError(f"spec: unknown key(s) {', '.join(unknown)}; known: {', '.join(SPEC_KEYS)}")
    command = spec.get("command")
    if not isinstance(command, str) or not command:
        raise ValueError("spec: 'command' must name the subcommand to run, e.g. command = \"grow\"")
    fixed = _check_table("fixed", spec.get("fixed", {}))
    grid = spec.get("grid", {})
    if not isinstance(grid, dict):
        raise ValueError("spec: grid must be a table of parameter = [values]")
    axes = []
    for name, values in grid.items():
        if not isinstance(values, list):
            values = [values]
        if not values:
            raise ValueError(f"spec: grid.{name} is empty: give at least one value")
        for v in values:
            _check_value(f"grid.{name}", name, v)
        axes.append((name, values))
    explicit = spec.get("points", [])
    if not isinstance(explicit, list):
        raise ValueError("spec: points must be a list of parameter tables")
    base = []
    if axes:
        names = [n for n, _ in axes]
        base += [dict(zip(names, combo)) for combo in itertools.product(*(v for _, v in axes))]
    base += [_check_table(f"points[{i}]", p) for i, p in enumerate(explicit)]
    if not base:
        raise ValueError("spec: no points: give a non-empty [grid] and/or a list of points")
    seed_name = spec.get("seed_name", "seed")
    if not isinstance(seed_name, str) or not seed_name:
        raise ValueError("spec: seed_name must be a non-empty string")
    seeds = spec.get("seeds")
    if seeds is None:
        seeds = [None]
    elif isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            raise ValueError(f"spec: seeds must be >= 1, got {seeds}")
        seeds = list(range(seeds))
    elif isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool)
                                                   for s in seeds):
        seeds = list(seeds)
    else:
        raise ValueError(f"spec: seeds must be a positive integer or a non-empty list of integers, "
                         f"got {seeds!r}")
    points = []
    for p in base:
        for seed in seeds:
            point = {**fixed, **p}
            if seed is not None:
                point[seed_name] = seed
            points.append(point)
    keys = [point_key(p) for p in points]
    if len(set(keys)) != len(keys):
        dup = next(p for p, k in zip(points, keys) if keys.count(k) > 1)
        raise ValueError(f"spec: the point {json.dumps(dup, sort_keys=True)} appears more than once")
    return command, points


def point_key(params):
    """A short stable name of a point: a hash of its parameters (sorted JSON)."""
    text = json.dumps(jsonable(params), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------- engines

def _mpi_env_size():
    for key in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"):
        if key in os.environ:
            return int(os.environ[key])
    return 1


def pool_workers():
    """Workers of ``mpi4py.futures``' shared pool when run under ``python -m mpi4py.futures``
    (the size of ``MPI.COMM_WORLD`` minus the manager), else 0. Never imports MPI otherwise."""
    # python -m mpi4py.futures sets the module-level SharedPool of the package's core module before it
    # runs ours; that module is _lib in mpi4py 3.1 (Debian 12) and _core in mpi4py 4 (Debian 13)
    core = [sys.modules.get(f"mpi4py.futures.{name}") for name in ("_core", "_lib")]
    if all(getattr(mod, "SharedPool", None) is None for mod in core):
        return 0
    from mpi4py import MPI

    return MPI.COMM_WORLD.Get_size() - 1


def threads_per_task():
    """Threads for one task: the cores shared out over the pool's workers (all of them serially)."""
    return max(1, (os.cpu_count() or 1) // max(1, pool_workers()))


def check_launch():
    """Raise ``ValueError`` under a plain ``mpirun`` with several ranks (no shared pool)."""
    if _mpi_env_size() > 1 and pool_workers() == 0:
        raise ValueError("a sweep under mpirun needs mpi4py.futures: "
                         "mpirun -n N python -m mpi4py.futures -m biofilm sweep ... "
                         "(or -m studies.<name>)")


# ---------------------------------------------------------------------------------------- records

_GIT = {}


def _git_commit():
    if "commit" not in _GIT:
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        try:
            out = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True,
                                 text=True, timeout=10)
            _GIT["commit"] = out.stdout.strip() if out.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            _GIT["commit"] = None
    return _GIT["commit"]


def _version(module, dists):
    mod = sys.modules.get(module)
    if mod is not None and getattr(mod, "__version__", None):
        return str(mod.__version__)
    from importlib import metadata

    for dist in dists:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return None


def provenance():
    """Which code ran a point: package version, git commit, stack versions, host, rank, pid."""
    import numpy

    rank = None
    if "mpi4py.MPI" in sys.modules:
        rank = sys.modules["mpi4py.MPI"].COMM_WORLD.Get_rank()
    return {"package": "biofilm-mechanics", "version": __version__, "git_commit": _git_commit(),
            "python": platform.python_version(), "numpy": numpy.__version__,
            "numba": _version("numba", ("numba",)),
            "dolfinx": _version("dolfinx", ("fenics-dolfinx", "dolfinx")),
            "host": socket.gethostname(), "rank": rank, "pid": os.getpid()}


def _record_path(out_dir, key):
    return os.path.join(out_dir, "points", f"{key}.json")


def _exit_code(exc):
    if isinstance(exc, ValueError):
        return EXIT_BAD_INPUT
    if isinstance(exc, SolverError):
        return EXIT_SOLVER
    if isinstance(exc, SystemExit):
        return exc.code if isinstance(exc.code, int) else EXIT_OTHER
    return EXIT_OTHER


def _first_line(exc):
    text = str(exc).strip()
    return text.splitlines()[0] if text else exc.__class__.__name__


def run_point(task, index, params, out_dir):
    """Run ``task(params)`` and write its record; return the record. Runs in the worker.

    An exception of the task becomes a failed record (exit code 2 for ``ValueError``, 3 for
    :class:`biofilm.errors.SolverError`, 1 otherwise; its first line); ``KeyboardInterrupt``
    propagates and writes nothing.
    """
    t0 = time.perf_counter()
    record = {"index": index, "key": point_key(params), "parameters": params}
    try:
        result = task(params)
        record.update(status="ok", result=jsonable(result))
    except (Exception, SystemExit) as exc:
        record.update(status="failed", exit_code=_exit_code(exc),
                      error=f"{'solver failed: ' if isinstance(exc, SolverError) else ''}"
                            f"{_first_line(exc)}", error_type=exc.__class__.__name__)
    record["seconds"] = time.perf_counter() - t0
    record["provenance"] = provenance()
    write_json_atomic(_record_path(out_dir, record["key"]), record)
    return record


def read_records(out_dir, points):
    """``{index: record}`` of the points that have a readable record under ``out_dir``."""
    found = {}
    for i, p in enumerate(points):
        path = _record_path(out_dir, point_key(p))
        try:
            with open(path) as fh:
                rec = json.load(fh)
        except FileNotFoundError:
            continue
        except (OSError, json.JSONDecodeError):
            continue  # unreadable: treated as unfinished, so it runs again
        if rec.get("parameters") == jsonable(p):
            found[i] = rec
    return found


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return value


def merge(out_dir, points, records, comments=()):
    """Write ``out_dir/sweep.csv``: one row per recorded point, in the points' order."""
    params, results = [], []
    for i in sorted(records):
        for name in records[i]["parameters"]:
            if name not in params:
                params.append(name)
    for i in sorted(records):
        for name in (records[i].get("result") or {}):
            if name not in results and name not in TIMING_KEYS:
                results.append(name)
    # a result named like a parameter is left out where it only repeats the parameter, else it is
    # named result:<name>
    headers = []
    for name in list(results):
        if name in params:
            same = all(rec["parameters"].get(name) == (rec.get("result") or {}).get(name)
                       for rec in records.values() if rec.get("result"))
            if same:
                results.remove(name)
                continue
        headers.append(f"result:{name}" if name in params else name)
    names = params + ["status", "exit_code", "error"] + headers
    rows = []
    for i in sorted(records):
        rec = records[i]
        res = rec.get("result") or {}
        rows.append([_cell(rec["parameters"].get(n)) for n in params]
                    + [rec["status"], _cell(rec.get("exit_code")), _cell(rec.get("error"))]
                    + [_cell(res.get(n)) for n in results])
    path = os.path.join(out_dir, "sweep.csv")
    write_csv_atomic(path, list(comments), names, rows)
    return path


def _executor(workers):
    if workers > 0:
        from mpi4py.futures import MPIPoolExecutor

        return MPIPoolExecutor()
    return None


def run_sweep(points, task, out_dir, *, retry_failed=False, task_index=None, progress=True,
              label="sweep", comments=()):
    """Run the points of a sweep that have no record yet; merge; return the summary dict.

    ``task`` is a picklable function of one point's parameters returning a dict (under
    ``mpi4py.futures`` it runs in a worker process). ``task_index`` runs only that point (job-array
    mode). The merged CSV is (re)written whenever every point has a record.
    """
    check_launch()
    points = [dict(p) for p in points]
    if not points:
        raise ValueError("a sweep needs at least one point")
    if task_index is not None and not 0 <= task_index < len(points):
        raise ValueError(f"--task-index {task_index} out of range: the sweep has {len(points)} "
                         f"points (0..{len(points) - 1})")
    t0 = time.perf_counter()
    os.makedirs(os.path.join(out_dir, "points"), exist_ok=True)
    done = read_records(out_dir, points)
    wanted = range(len(points)) if task_index is None else [task_index]
    todo = [i for i in wanted
            if i not in done or (retry_failed and done[i]["status"] != "ok")]
    workers = pool_workers()
    ran = {}
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc=label, unit="point", file=sys.stderr)
    try:
        executor = _executor(workers) if len(todo) > 1 else None
        if executor is None:
            for i in todo:
                ran[i] = run_point(task, i, points[i], out_dir)
                if bar is not None:
                    bar.update()
        else:
            from concurrent.futures import as_completed

            with executor:
                futures = {executor.submit(run_point, task, i, points[i], out_dir): i for i in todo}
                for fut in as_completed(futures):
                    ran[futures[fut]] = fut.result()
                    if bar is not None:
                        bar.update()
    finally:
        if bar is not None:
            bar.close()
    done.update(ran)
    complete = len(done) == len(points)
    csv_path = merge(out_dir, points, done, comments) if complete else None
    failed = [i for i in sorted(done) if done[i]["status"] != "ok"]
    summary = {"points": len(points), "ran": len(ran), "skipped": len(wanted) - len(ran),
               "recorded": len(done), "ok": len(done) - len(failed), "failed": len(failed),
               "failed_points": [{"index": i, "parameters": done[i]["parameters"],
                                  "exit_code": done[i].get("exit_code"),
                                  "error": done[i].get("error")} for i in failed],
               "missing": [i for i in range(len(points)) if i not in done],
               "complete": complete, "workers": max(workers, 1),
               "engine": "mpi4py.futures" if workers > 0 else "serial",
               "task_index": task_index, "seconds": time.perf_counter() - t0,
               "out_dir": out_dir, "csv": csv_path}
    if complete:
        write_json_atomic(os.path.join(out_dir, "summary.json"), summary)
    return summary


def study_results(points, task, out_dir, label, what="point"):
    """A study's sweep: run ``points`` (failed ones again), then their results in point order.

    ``label`` names the progress bar (the study); ``what`` names a point in the error message.

    Returns ``(results, summary)``; a point that fails is a :class:`biofilm.errors.SolverError` naming
    every failure and where its record is, because a study's figure needs all of its points.
    """
    import sys

    from biofilm.errors import SolverError

    summary = run_sweep(points, task, out_dir, retry_failed=True, progress=sys.stderr.isatty(),
                        label=label)
    if summary["failed"]:
        raise SolverError(f"{summary['failed']} {what}(s) failed (records under {out_dir}): "
                          + "; ".join(f["error"] for f in summary["failed_points"]))
    found = read_records(out_dir, points)
    return [found[i]["result"] for i in range(len(points))], summary
