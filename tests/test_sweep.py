"""The sweep engine (biofilm.sweep): spec expansion, records, resume after SIGKILL, failures."""

import json
import os
import signal
import subprocess
import sys

import pytest

from biofilm import sweep

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# A task module for subprocesses: it squares x, fails on x < 0, and SIGKILLs its own process at
# the point whose x is $KILL_AT (the sweep dies there as if killed from outside).
TASKS = '''
import os, signal, sys
from biofilm import sweep

def square(params):
    if params["x"] < 0:
        raise ValueError(f"x must be >= 0, got {params['x']}")
    if str(params["x"]) == os.environ.get("KILL_AT"):
        os.kill(os.getpid(), signal.SIGKILL)
    return {"y": params["x"] ** 2, "seconds": 0.1}

if __name__ == "__main__":
    points = [{"x": float(x)} for x in sys.argv[2].split(",")]
    print(sweep.run_sweep(points, square, sys.argv[1], progress=False)["ran"])
'''


def test_grid_points_and_seeds_expand_in_order():
    command, points = sweep.expand_spec({"command": "grow", "fixed": {"V-max": 10, "M": 1.0},
                                         "grid": {"M": [1.0, 2.0], "H": [0.1, 0.2]},
                                         "points": [{"M": 5.0}], "seeds": 2})
    assert command == "grow"
    assert len(points) == (4 + 1) * 2
    assert points[0] == {"V-max": 10, "M": 1.0, "H": 0.1, "seed": 0}
    assert points[1] == {"V-max": 10, "M": 1.0, "H": 0.1, "seed": 1}
    assert points[2]["H"] == 0.2 and points[4]["M"] == 2.0  # the last grid name varies fastest
    assert points[-1] == {"V-max": 10, "M": 5.0, "seed": 1}
    assert len({sweep.point_key(p) for p in points}) == len(points)


@pytest.mark.parametrize("spec, words", [
    ({"command": "grow", "grid": {"M": []}}, "grid.M is empty"),
    ({"command": "grow"}, "no points"),
    ({"grid": {"M": [1.0]}}, "'command'"),
    ({"command": "grow", "grid": {"M": [[1.0]]}}, "must be a number"),
    ({"command": "grow", "grid": {"M": [1.0]}, "seeds": 0}, "seeds"),
    ({"command": "grow", "grid": {"M": [1.0]}, "sweeps": 1}, "unknown key"),
    ({"command": "grow", "points": [{"M": 1.0}, {"M": 1.0}]}, "more than once"),
])
def test_malformed_specs_are_value_errors(spec, words):
    with pytest.raises(ValueError, match=words):
        sweep.expand_spec(spec)


def _sweep(tmp_path, out, xs, kill_at=None):
    script = tmp_path / "tasks.py"
    script.write_text(TASKS)
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("KILL_AT", None)
    if kill_at is not None:
        env["KILL_AT"] = str(kill_at)
    return subprocess.run([sys.executable, str(script), str(out), ",".join(map(str, xs))],
                          capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=120)


def test_a_sweep_killed_half_way_resumes_only_the_unfinished_points(tmp_path):
    xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    killed = _sweep(tmp_path, tmp_path / "a", xs, kill_at=3.0)
    assert killed.returncode == -signal.SIGKILL
    records = sorted((tmp_path / "a" / "points").glob("*.json"))
    assert len(records) == 3  # x = 0, 1, 2 finished before the kill
    assert not (tmp_path / "a" / "sweep.csv").exists()
    before = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in records}
    resumed = _sweep(tmp_path, tmp_path / "a", xs)
    assert resumed.returncode == 0, resumed.stderr
    assert resumed.stdout.split() == ["3"]  # only the three unfinished points ran
    for name, (mtime, data) in before.items():
        path = tmp_path / "a" / "points" / name
        assert (path.stat().st_mtime_ns, path.read_bytes()) == (mtime, data)
    whole = _sweep(tmp_path, tmp_path / "b", xs)
    assert whole.returncode == 0 and whole.stdout.split() == ["6"]
    assert (tmp_path / "a" / "sweep.csv").read_bytes() == (tmp_path / "b" / "sweep.csv").read_bytes()
    assert not list((tmp_path / "a").rglob(".tmp-*"))


def test_a_failed_point_is_recorded_and_the_others_complete(tmp_path):
    done = _sweep(tmp_path, tmp_path / "c", [1.0, -1.0, 2.0])
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert (summary["ok"], summary["failed"]) == (2, 1)
    failed = summary["failed_points"][0]
    assert failed["parameters"] == {"x": -1.0} and failed["exit_code"] == 2
    assert failed["error"] == "x must be >= 0, got -1.0"
    lines = (tmp_path / "c" / "sweep.csv").read_text().splitlines()
    assert lines[0] == "x,status,exit_code,error,y"  # wall-clock "seconds" stays out of the CSV
    assert lines[1:] == ["1.0,ok,,,1.0", "-1.0,failed,2,\"x must be >= 0, got -1.0\",", "2.0,ok,,,4.0"]
    rec = json.loads(next(p for p in (tmp_path / "c" / "points").glob("*.json")
                          if '"x": -1.0' in p.read_text()).read_text())
    assert rec["status"] == "failed" and rec["provenance"]["version"]
    assert {"numpy", "numba", "dolfinx", "git_commit", "host", "rank"} <= set(rec["provenance"])


def _cube_or_fail(params):
    if params["x"] < 0:
        raise ValueError(f"x must be >= 0, got {params['x']}")
    return {"y": params["x"] ** 3}


def test_study_results_come_in_point_order_and_a_failure_is_a_solver_error(tmp_path):
    from biofilm.errors import SolverError

    points = [{"x": 3.0}, {"x": 1.0}, {"x": 2.0}]
    results, summary = sweep.study_results(points, _cube_or_fail, str(tmp_path / "a"), "test")
    assert [r["y"] for r in results] == [27.0, 1.0, 8.0] and summary["ok"] == 3
    with pytest.raises(SolverError, match=r"1 path\(s\) failed .*x must be >= 0, got -1.0"):
        sweep.study_results(points + [{"x": -1.0}], _cube_or_fail, str(tmp_path / "b"), "test",
                            what="path")
