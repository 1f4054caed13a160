"""``biofilm sweep``: a grow sweep serially, under mpi4py.futures, as a job array; bad specs."""

import csv
import json
import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import ROOT

GROW = """
command = "grow"
fixed = { V-max = 100 }
grid = { M = [1.0, 10.0], H = [0.01, 0.1] }
points = [ { M = 100.0, H = 1.0, method = "euler" }, { M = -1.0, H = 0.1 } ]
"""


def _spec(tmp_path, text=GROW, name="grow.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _rows(out):
    with open(os.path.join(out, "sweep.csv")) as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def test_grow_sweep_matches_grow_and_records_the_failure(run_cli, tmp_path):
    out = str(tmp_path / "out")
    code, stdout, stderr = run_cli("sweep", _spec(tmp_path), "--out", out, "--json", "--no-progress")
    assert code == 0, stderr
    summary = json.loads(stdout)
    assert (summary["points"], summary["ok"], summary["failed"]) == (6, 5, 1)
    assert summary["failed_points"][0]["exit_code"] == 2
    assert "M must be > 0, got -1.0" in summary["failed_points"][0]["error"]
    rows = _rows(out)
    assert [r["status"] for r in rows] == ["ok"] * 5 + ["failed"]
    # the point M = 10, H = 0.1 gives what `biofilm grow` gives on its own
    code, stdout, _ = run_cli("grow", "--H", "0.1", "--M", "10", "--V-max", "100", "--json")
    alone = json.loads(stdout)
    row = next(r for r in rows if (r["M"], r["H"]) == ("10.0", "0.1"))
    assert float(row["r_b"]) == alone["r_b"] and row["regime"] == alone["regime"]
    assert rows[4]["result:method"] == "euler"
    # a rerun runs nothing; --retry-failed runs only the failed point again
    code, stdout, _ = run_cli("sweep", _spec(tmp_path), "--out", out, "--json", "--no-progress")
    assert json.loads(stdout)["ran"] == 0
    code, stdout, _ = run_cli("sweep", _spec(tmp_path), "--out", out, "--json", "--no-progress",
                              "--retry-failed")
    assert json.loads(stdout)["ran"] == 1


def test_job_array_indices_one_by_one_give_the_same_csv(run_cli, tmp_path):
    spec = _spec(tmp_path)
    whole, parts = str(tmp_path / "whole"), str(tmp_path / "parts")
    assert run_cli("sweep", spec, "--out", whole, "--no-progress")[0] == 0
    for i in range(6):
        assert not os.path.exists(os.path.join(parts, "sweep.csv"))  # merged once all are there
        code, _, stderr = run_cli("sweep", spec, "--out", parts, "--no-progress", "--task-index", i)
        assert code == 0, stderr
    with open(os.path.join(whole, "sweep.csv"), "rb") as a, open(os.path.join(parts, "sweep.csv"), "rb") as b:
        assert a.read() == b.read()
    code, _, stderr = run_cli("sweep", spec, "--out", parts, "--task-index", 6)
    assert code == 2 and stderr.strip().startswith("error: --task-index 6 out of range")


@pytest.mark.parametrize("text, words", [
    ('command = "nosuch"\ngrid = { M = [1.0] }', "unknown command 'nosuch'"),
    ('command = "grow"\nfixed = { V-max = 10, H = 0.1 }\ngrid = { M = [1.0], colour = ["red"] }',
     "unknown parameter 'colour'"),
    ('command = "grow"\nfixed = { V-max = 10, H = 0.1 }\ngrid = { M = [] }', "grid.M is empty"),
    ('command = "grow"\nfixed = { V-max = 10, H = 0.1 }\ngrid = { M = [1.0, "stiff"] }',
     "invalid float value: 'stiff'"),
    ('command = "grow"\ngrid = { M = [1.0] }', "required"),
    ('command = "grow"\ngrid = { M = [1.0', "not valid TOML"),
])
def test_malformed_spec_is_one_error_line_exit_2_and_nothing_written(run_cli, tmp_path, text, words):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("sweep", _spec(tmp_path, text), "--out", str(out), "--json")
    assert code == 2
    assert stderr.count("\n") == 1 and stderr.startswith("error: ") and words in stderr, stderr
    assert stdout == "" and not out.exists()


@pytest.mark.mpi
def test_grow_sweep_under_mpi4py_futures_matches_serial(run_cli, tmp_path):
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    spec = _spec(tmp_path)
    serial, pooled = str(tmp_path / "serial"), str(tmp_path / "pooled")
    assert run_cli("sweep", spec, "--out", serial, "--no-progress")[0] == 0
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    proc = subprocess.run([mpirun, "--oversubscribe", "-n", "3", sys.executable, "-m", "mpi4py.futures", "-m", "biofilm",
                           "sweep", spec, "--out", pooled, "--json", "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert (summary["engine"], summary["workers"]) == ("mpi4py.futures", 2)
    assert summary["failed"] == 1, summary["failed_points"]
    ranks = {json.load(open(os.path.join(pooled, "points", f)))["provenance"]["rank"]
             for f in os.listdir(os.path.join(pooled, "points"))}
    assert ranks <= {1, 2} and ranks  # the manager (rank 0) computes nothing
    with open(os.path.join(serial, "sweep.csv"), "rb") as a, open(os.path.join(pooled, "sweep.csv"), "rb") as b:
        assert a.read() == b.read()


@pytest.mark.mpi
def test_sweep_under_plain_mpirun_refuses(run_cli, tmp_path):
    out = tmp_path / "out"
    code, _, stderr = run_cli("sweep", _spec(tmp_path), "--out", str(out), ranks=2)
    assert code != 0 and "needs mpi4py.futures" in stderr and not out.exists()


@pytest.mark.mpi
def test_finite_element_sweep_under_mpi4py_futures_runs_each_point_alone(run_cli, tmp_path):
    # PETSc starts on COMM_SELF in the pool's processes: before that, the first dolfinx import hung
    # (PetscInitialize is collective over its world). f(x) at two x equals `biofilm energy` alone.
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    spec = _spec(tmp_path, 'command = "energy"\nfixed = { level = 1 }\ngrid = { x = [0.01, 0.1] }\n',
                 "energy.toml")
    out = str(tmp_path / "out")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    proc = subprocess.run([mpirun, "--oversubscribe", "-n", "3", sys.executable, "-m", "mpi4py.futures", "-m", "biofilm",
                           "sweep", spec, "--out", out, "--json", "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["ok"] == 2
    rows = _rows(out)
    code, stdout, _ = run_cli("energy", "--x", "0.1", "--level", "1", "--json")
    alone = json.loads(stdout)
    assert float(rows[1]["f"]) == pytest.approx(alone["f"], rel=1e-12)
    assert rows[1]["mpi_ranks"] == "1"
