"""The grow / regime-map / predict / run command lines: JSON keys, error lines, files."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from continuum.model.energy_function import DEFAULT_TABLE

BIOFILM = shutil.which("biofilm", path=os.path.dirname(sys.executable))
ENV = {k: v for k, v in os.environ.items() if k != "BIOFILM_F_TABLE"}


def cli(*args, cwd=None):
    if BIOFILM is None:
        pytest.skip("the biofilm console script is not installed next to this python")
    return subprocess.run([BIOFILM, *args], capture_output=True, text=True, env=ENV, cwd=cwd,
                          timeout=120)


needs_table = pytest.mark.skipif(not DEFAULT_TABLE.is_file(),
                                 reason=f"the FEM table {DEFAULT_TABLE} is not shipped yet")


@needs_table
@pytest.mark.parametrize("method", ["euler", "adaptive"])
def test_grow_json(tmp_path, method):
    out = tmp_path / "traj.csv"
    res = cli("grow", "--H", "0.1", "--M", "2", "--V-max", "1e3", "--method", method,
              "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    for key in ("H", "M", "regime", "exponent", "r_b", "theta_deg", "V_star",
                "rhs_evaluations", "seconds"):
        assert key in data
    assert data["regime"] in ("cavitation", "delamination", "friction-limited")
    header = [line for line in out.read_text().splitlines() if not line.startswith("#")][0]
    assert header.split(",")[:7] == ["V", "r_b", "x", "h", "theta", "theta_deg", "exponent"]
    assert "regime" in header


@pytest.mark.parametrize("args", [
    ["--H", "-1", "--M", "1", "--V-max", "10"],
    ["--H", "1", "--M", "0", "--V-max", "10"],
    ["--H", "1", "--M", "1", "--V-max", "1e-7"],
    ["--H", "nan", "--M", "1", "--V-max", "10"],
    ["--H", "1", "--M", "nan", "--V-max", "10"],
])
def test_grow_bad_input(tmp_path, args):
    res = cli("grow", *args, "--out", str(tmp_path / "x.csv"), "--json")
    assert res.returncode == 2
    assert res.stderr.startswith("error: ") and res.stderr.count("\n") == 1
    assert res.stdout == ""
    assert not os.listdir(tmp_path)


@needs_table
def test_predict_json():
    res = cli("predict", "--agarose", "1", "--cells", "1e4", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    for key in ("H", "M", "regime", "theta_deg", "r_b_um", "V_star_um3"):
        assert key in data
    assert data["M"] == pytest.approx(1.19, rel=0.01)


@pytest.mark.parametrize("args", [["--agarose", "0"], ["--agarose", "1", "--eta", "-1"],
                                  ["--agarose", "1", "--cells", "0"],
                                  ["--agarose", "1", "--volume", "1e-15", "--cells", "3"]])
def test_predict_bad_input(args):
    res = cli("predict", *args, "--json")
    assert res.returncode == 2 and res.stderr.startswith("error: ")


@needs_table
def test_regime_map_files(tmp_path):
    res = cli("regime-map", "--n-M", "6", "--n-H", "5", "--out", str(tmp_path / "m.csv"),
              "--plot", str(tmp_path / "m.png"), "--no-progress", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert sum(data["counts"].values()) == 30
    assert sorted(os.listdir(tmp_path)) == ["m.csv", "m.png"]


@pytest.mark.parametrize("args", [["--M-min", "0"], ["--H-max", "1e-4"], ["--n-M", "0"],
                                  ["--V-f", "-1"], ["--plot", "map.txt"]])
def test_regime_map_bad_input(tmp_path, args):
    res = cli("regime-map", *args, "--out", str(tmp_path / "m.csv"), "--json")
    assert res.returncode == 2 and res.stderr.startswith("error: ")
    assert not os.listdir(tmp_path)


@needs_table
def test_main_job_writes_figures_and_tables(tmp_path):
    res = cli("run", "--out-dir", str(tmp_path / "out"), "--n", "20", "--n-agarose", "8",
              cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "agarose %" in res.stdout
    assert sorted(os.listdir(tmp_path / "out")) == [
        "contact_angle_vs_agarose.csv", "contact_angle_vs_agarose.png",
        "regime_map.csv", "regime_map.png"]
