"""Benchmark: the shipped f table's mesh paths on two engines, timed end to end, rows compared
(``python -m benchmarks.f_table_engines [--out DIR] [--repeat 2]``).

The paths are those of ``biofilm f-table`` with its defaults (71 x from 1e-4 to 1e3;
``continuum.fem.table.path_tasks``: 8, 10, 12, 16, 20 cells to x = 1000, 24 and 28 cells to x = 2, the
4-cell mesh at 4, 5, 6 quarters), each walked by ``continuum.fem.table.run_path`` on one process:

* **own**: ``mpirun -n 2 python -m benchmarks.f_table_engines --engine own``: the table's static
  schedule (``continuum.fem.table.schedule``: longest first onto the least-loaded of the 2 ranks, from
  the estimated costs n^2.2 m), results gathered on rank 0;
* **runner**: ``mpirun -n 3 python -m mpi4py.futures -m benchmarks.f_table_engines --engine runner``:
  the same points (longest first) as the points of a ``biofilm.sweep.run_sweep`` sweep (one record per
  path), on 2 workers and a manager, each path to the next free worker.

``--bind`` sets the processes' binding (by default mpirun binds the 2 ranks of ``-n 2`` to a core
each and, on 2 cores, nothing of ``-n 3``; ``core`` binds both, the manager sharing a core with a
worker; ``none`` binds neither). Each repetition runs the two back to back, from process start to
exit (imports, meshes from the cache, form compilation included), and prints the wall times, the load average before and after, each
path's seconds, whether the two tables (the rows of ``build_extrapolated_table`` before the
asymptote rows) are byte for byte equal, and their largest relative difference from the FEM rows of
the shipped ``continuum/data/f_table.csv`` (row by row; some of that file's x values differ from
today's ``default_x`` in the last bit, e.g. 9.999999999999999e-05 for 1e-4, and f differs at the
Newton tolerance, ~1e-8, not bit for bit).
"""

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
import time

ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
SHIPPED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "continuum", "data",
                       "f_table.csv")


def engine(name, csv_path, records):
    """Build the table's FEM rows on engine ``name`` and write them (rank 0 / the manager)."""
    from mpi4py import MPI

    from continuum.fem import table as tb
    from biofilm.sweep import read_records, run_sweep

    def on_runner(points):
        run_sweep(points, tb.run_path, records, progress=False, label="f-table")
        found = read_records(records, points)
        return [found[i]["result"] for i in range(len(points))]

    xs = tb.default_x(1e-4, 1e3, 71)
    table, summary = tb.build_extrapolated_table(
        xs, show_progress=False, run_paths=on_runner if name == "runner" else None)
    if name == "own" and MPI.COMM_WORLD.rank != 0:
        return
    tb.write_csv(csv_path, table, [], columns=tb.EXTRAPOLATED_COLUMNS)
    with open(csv_path + ".json", "w") as fh:
        json.dump({"path_seconds": summary["path_seconds"], "seconds": summary["seconds"],
                   "fem_points": summary["fem_points"], "failures": summary["failures"]}, fh)


def fem_rows(path):
    with open(path) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return [{k: r[k] for k in ("x", "f", "p", "F", "h", "dp", "err_f", "f_mesh")} for r in rows
            if r["source"] == "fem"]


def shipped_difference(path):
    """Largest relative difference of each column from the shipped table's FEM rows (row by row)."""
    ours, shipped = fem_rows(path), fem_rows(SHIPPED)
    if len(ours) != len(shipped):
        return {"rows": [len(ours), len(shipped)]}
    return {k: max(abs(float(a[k]) - float(b[k])) / abs(float(b[k])) for a, b in zip(ours, shipped))
            for k in ("x", "f", "f_mesh", "err_f")}


def timed(cmd):
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr.decode()[-800:]}")
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join("out", "benchmarks", "f_table_engines"))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--bind", choices=("default", "core", "none"), default="default",
                    help="process binding: mpirun's defaults (default: -n 2 binds each rank to a core, "
                         "-n 3 on 2 cores binds nothing), core (both bound; the runner's manager shares "
                         "a core with a worker) or none")
    ap.add_argument("--engine", choices=("own", "runner"), help=argparse.SUPPRESS)
    ap.add_argument("--csv", help=argparse.SUPPRESS)
    ap.add_argument("--records", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.engine:
        return engine(args.engine, args.csv, args.records)
    shutil.rmtree(args.out, ignore_errors=True)
    os.makedirs(args.out)
    me = [sys.executable, "-m", "benchmarks.f_table_engines"]
    bind = {"default": ([], []), "none": (["--bind-to", "none"], ["--bind-to", "none"]),
            "core": (["--bind-to", "core"], ["--bind-to", "core:overload-allowed"])}[args.bind]
    results = []
    for k in range(args.repeat):
        res = {"repeat": k, "bind": args.bind, "load_before": os.getloadavg()}
        own, run = (os.path.join(args.out, f"{e}_{k}.csv") for e in ("own", "runner"))
        res["own_s"] = timed(["mpirun", *bind[0], "-n", "2", *me, "--engine", "own", "--csv", own])
        res["load_between"] = os.getloadavg()
        res["runner_s"] = timed(["mpirun", "--oversubscribe", *bind[1], "-n", "3", sys.executable, "-m", "mpi4py.futures",
                                 "-m", "benchmarks.f_table_engines", "--engine", "runner", "--csv", run,
                                 "--records", os.path.join(args.out, f"records_{k}")])
        res["load_after"] = os.getloadavg()
        with open(own, "rb") as a, open(run, "rb") as b:
            res["rows_equal"] = a.read() == b.read()
        res["vs_shipped"] = shipped_difference(own)
        for e, path in (("own", own), ("runner", run)):
            with open(path + ".json") as fh:
                s = json.load(fh)
            res[e + "_path_seconds"] = s["path_seconds"]
            res[e + "_fem_points"] = s["fem_points"]
        res["runner_over_own"] = res["runner_s"] / res["own_s"]
        results.append(res)
        print(json.dumps(res), flush=True)
    with open(os.path.join(args.out, "results.json"), "w") as fh:
        json.dump(results, fh, indent=2)
    return None


if __name__ == "__main__":
    main()
