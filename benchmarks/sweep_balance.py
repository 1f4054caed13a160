"""Benchmark: one 16-point ``delaminate`` sweep serially, on two mpi4py.futures workers and with
static striding over two processes; then a sweep SIGKILLed half-way and resumed, and the job-array
mode, each compared with the serial CSV (``python -m benchmarks.sweep_balance [--out DIR]``).

The points are M = 0.1 ... 10 (8 values, log-spaced) by V-max = 1, 3 at level 0: costs from about a
second to over ten (some small-M paths end in a solver failure, which is recorded like any point).

* serial: ``biofilm sweep SPEC --out DIR``;
* pool: ``mpirun -n 3 python -m mpi4py.futures -m biofilm sweep SPEC --out DIR`` (manager + 2 workers);
* static: two ``biofilm sweep`` processes at once, one on the even points and one on the odd ones
  (what ``tasks[rank::size]`` did), same task code and the same start-up cost per process;
* kill/resume: the serial command, SIGKILLed once half the records exist, then run again;
* array: ``--task-index 0 .. 15`` one after another.

Prints the wall times, the speed-ups, the load average before and after, and whether the resumed and
the array CSVs equal the serial one byte for byte.
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

from biofilm.files import write_json_atomic
from biofilm.sweep import point_key

ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")


def spec(points=None):
    grid = {"M": [float(f"{m:.4g}") for m in np.geomspace(0.1, 10.0, 8)], "V-max": [1.0, 3.0]}
    out = {"command": "delaminate", "fixed": {"level": 0, "per-decade": 4}}
    if points is None:
        out["grid"] = grid
    else:
        out["points"] = points
    return out


def all_points():
    g = spec()["grid"]
    return [{"M": m, "V-max": v} for m in g["M"] for v in g["V-max"]]


def sweep_cmd(spec_path, out, *extra):
    return [sys.executable, "-m", "biofilm", "sweep", spec_path, "--out", out, "--no-progress", *extra]


def timed(cmds):
    """Run the commands at once; wall seconds until the last one ends."""
    t0 = time.perf_counter()
    procs = [subprocess.Popen(c, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for c in cmds]
    for p, c in zip(procs, cmds):
        _, err = p.communicate()
        if p.returncode != 0:
            raise SystemExit(f"{' '.join(c)} failed: {err.decode()[-500:]}")
    return time.perf_counter() - t0


def csv_bytes(out):
    with open(os.path.join(out, "sweep.csv"), "rb") as fh:
        return fh.read()


def schedules(out, pts):
    """Makespans of two workers on the serial run's per-point seconds, in the spec's order: each
    point to the first free worker (what the pool does) and even/odd striding; the lower bound is
    half the total (a derived figure, for a loaded machine where the wall times say little)."""
    costs = []
    for p in pts:
        with open(os.path.join(out, "points", f"{point_key({'level': 0, 'per-decade': 4, **p})}.json")) as fh:
            costs.append(json.load(fh)["seconds"])
    free = [0.0, 0.0]
    for c in costs:
        k = free.index(min(free))
        free[k] += c
    total = sum(costs)
    return {"serial": total, "dynamic": max(free), "static": max(sum(costs[0::2]), sum(costs[1::2])),
            "bound": total / 2, "speedup_dynamic": total / max(free),
            "speedup_static": total / max(sum(costs[0::2]), sum(costs[1::2]))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join("out", "benchmarks", "sweep_balance"))
    ap.add_argument("--skip", nargs="*", default=[], choices=["kill", "array"])
    args = ap.parse_args(argv)
    shutil.rmtree(args.out, ignore_errors=True)
    os.makedirs(args.out)
    path = os.path.join(args.out, "spec.json")
    write_json_atomic(path, spec())
    pts = all_points()
    halves = []
    for k in (0, 1):
        halves.append(os.path.join(args.out, f"spec_{k}.json"))
        write_json_atomic(halves[-1], spec(pts[k::2]))
    res = {"load_before": os.getloadavg()}
    d = lambda name: os.path.join(args.out, name)  # noqa: E731
    res["serial_s"] = timed([sweep_cmd(path, d("serial"))])
    res["pool_s"] = timed([["mpirun", "--oversubscribe", "-n", "3", sys.executable, "-m", "mpi4py.futures", "-m", "biofilm",
                            "sweep", path, "--out", d("pool"), "--no-progress"]])
    res["static_s"] = timed([sweep_cmd(halves[0], d("static")), sweep_cmd(halves[1], d("static"))])
    res["load_after_timing"] = os.getloadavg()
    res["speedup_pool"] = res["serial_s"] / res["pool_s"]
    res["speedup_static"] = res["serial_s"] / res["static_s"]
    with open(os.path.join(d("serial"), "summary.json")) as fh:
        s = json.load(fh)
    res["ok"], res["failed"] = s["ok"], s["failed"]
    res["pool_csv_equal"] = csv_bytes(d("pool")) == csv_bytes(d("serial"))
    secs = []
    for name in sorted(os.listdir(os.path.join(d("serial"), "points"))):
        with open(os.path.join(d("serial"), "points", name)) as fh:
            secs.append(json.load(fh)["seconds"])
    res["point_seconds_min_max_sum"] = [min(secs), max(secs), sum(secs)]
    res["schedules_from_serial_costs"] = schedules(d("serial"), pts)
    if "kill" not in args.skip:
        cmd = sweep_cmd(path, d("killed"))
        proc = subprocess.Popen(cmd, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        records = os.path.join(d("killed"), "points")
        while proc.poll() is None:
            if os.path.isdir(records) and len(os.listdir(records)) >= len(pts) // 2:
                proc.send_signal(signal.SIGKILL)
                break
            time.sleep(0.2)
        proc.wait()
        finished = {n: os.stat(os.path.join(records, n)).st_mtime_ns for n in os.listdir(records)}
        out = subprocess.run(cmd + ["--json"], env=ENV, capture_output=True, text=True, check=True)
        again = json.loads(out.stdout)
        res["kill"] = {"returncode": proc.returncode, "finished_before_kill": len(finished),
                       "ran_on_resume": again["ran"], "skipped_on_resume": again["skipped"],
                       "records_untouched": all(os.stat(os.path.join(records, n)).st_mtime_ns == t
                                                for n, t in finished.items()),
                       "csv_equal_to_serial": csv_bytes(d("killed")) == csv_bytes(d("serial"))}
    if "array" not in args.skip:
        t0 = time.perf_counter()
        for i in range(len(pts)):
            subprocess.run(sweep_cmd(path, d("array"), "--task-index", str(i)), env=ENV, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        res["array"] = {"seconds": time.perf_counter() - t0,
                        "csv_equal_to_serial": csv_bytes(d("array")) == csv_bytes(d("serial"))}
    res["load_after"] = os.getloadavg()
    write_json_atomic(os.path.join(args.out, "result.json"), res)
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
