"""Resume of `biofilm agents`: the last row written once, finished runs left alone, conflicting
options refused, damaged checkpoints named, run folders not mixed, wall-clock checkpoints."""

import hashlib
import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from agents import io, simulation
from agents.params import AgentParams
from agents.simulation import Simulation

BIOFILM = os.path.join(os.path.dirname(sys.executable), "biofilm")


def _cli(*args):
    return subprocess.run([BIOFILM, "agents", *args, "--no-progress", "--json"],
                          capture_output=True, text=True)


def _one_error_line(res, *words):
    assert res.returncode == 2, res.stderr
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _files(folder):
    """{relative path: (sha256, mtime_ns)} of every file under ``folder``."""
    found = {}
    for root, _, names in os.walk(folder):
        for name in names:
            path = os.path.join(root, name)
            with open(path, "rb") as fh:
                digest = hashlib.sha256(fh.read()).hexdigest()
            found[os.path.relpath(path, folder)] = (digest, os.stat(path).st_mtime_ns)
    return found


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished 3-generation gel run through the CLI: (folder, summary, files)."""
    out = tmp_path_factory.mktemp("runs") / "done"
    res = _cli("--generations", "3", "--seed", "1", "--out", str(out))
    assert res.returncode == 0, res.stderr
    return out, json.loads(res.stdout), _files(out)


def _copy_of(finished, tmp_path):
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(finished[0], out)
    return out


# ------------------------------------------------------------------ the last row, finished runs
def test_kill_between_end_checkpoint_and_last_files_writes_the_last_row_once(tmp_path, monkeypatch):
    p = AgentParams(gel=False)
    ref = Simulation(p, generations=3, seed=2, out=str(tmp_path / "ref"), snapshots=False)
    ref.run()
    killed = Simulation(p, generations=3, seed=2, out=str(tmp_path / "killed"), snapshots=False)

    def killed_here(path, rows):
        raise KeyboardInterrupt("killed after the end checkpoint, before the CSV")

    monkeypatch.setattr(simulation.io, "write_series", killed_here)
    with pytest.raises(KeyboardInterrupt):
        killed.run()
    monkeypatch.undo()
    assert not (tmp_path / "killed" / io.SERIES).exists()
    resumed = Simulation.resume(str(tmp_path / "killed"))
    resumed.snapshots = False
    resumed.run()
    with open(tmp_path / "ref" / io.SERIES) as a, open(tmp_path / "killed" / io.SERIES) as b:
        assert a.read() == b.read()
    assert len(resumed.clock.series) == len(ref.clock.series)
    _, meta = io.load_checkpoint(tmp_path / "killed" / io.CHECKPOINT)
    assert meta["finished"] is True


def test_resuming_a_finished_run_changes_nothing(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    before = _files(out)
    for _ in range(2):
        res = _cli("--resume", "--out", str(out))
        assert res.returncode == 0, res.stderr
        summary = json.loads(res.stdout)
        assert _files(out) == before  # same bytes, not even rewritten
        assert {k: v for k, v in summary.items() if k != "out"} == \
            {k: v for k, v in finished[1].items() if k != "out"}


def test_a_finished_run_missing_a_final_file_gets_it_back_unchanged(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    os.unlink(out / io.SERIES)
    res = _cli("--resume", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert _files(out)[io.SERIES][0] == finished[2][io.SERIES][0]


def test_a_finished_checkpoint_of_before_the_flag_is_recognised(finished, tmp_path):
    # checkpoints written before runs were marked finished: the last one holds the final row
    out = _copy_of(finished, tmp_path)
    arrays, meta = io.load_checkpoint(out / io.CHECKPOINT)
    del meta["finished"], meta["checkpoint_seconds"]
    io.save_checkpoint(str(out / io.CHECKPOINT), arrays, meta)
    os.unlink(out / io.SERIES)
    assert Simulation.resume(str(out)).finished
    res = _cli("--resume", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert _files(out)[io.SERIES][0] == finished[2][io.SERIES][0]


# ------------------------------------------------------------------ conflicting options
@pytest.mark.parametrize("option", [["--seed", "2"], ["--friction", "5"], ["--gel-stiffness", "100"],
                                    ["--no-gel"], ["--tolerance", "0.2"], ["--R-c", "0.4"],
                                    ["--E0", "4000"], ["--Ec", "1e6"], ["--dt", "0.001"],
                                    ["--freeze-distance", "3"], ["--generations", "2"],
                                    ["--toughness", "0.03"], ["--defect-radius", "6"],
                                    ["--interface-strength", "1e4"], ["--bond-law", "cubic"]])
def test_resume_refuses_options_that_differ_from_the_checkpoint(finished, tmp_path, option):
    out = _copy_of(finished, tmp_path)
    before = _files(out)
    _one_error_line(_cli("--resume", "--out", str(out), *option), option[0])
    assert _files(out) == before


def test_resume_accepts_options_equal_to_the_checkpoint_and_checkpoint_cadence(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    d = AgentParams()
    res = _cli("--resume", "--out", str(out), "--seed", "1", "--friction", repr(d.eta),
               "--gel-stiffness", repr(d.gel_E), "--generations", "3", "--checkpoint-every", "7",
               "--checkpoint-seconds", "5", "--toughness", "0.02", "--defect-radius", "5",
               "--interface-strength", "4e4", "--bond-law", "spring")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["steps"] == finished[1]["steps"]
    assert json.loads(res.stdout)["continuum_parameters"] == finished[1]["continuum_parameters"]


def test_resume_with_more_generations_extends_the_run(tmp_path):
    out = tmp_path / "grow"
    res = _cli("--generations", "2", "--seed", "4", "--no-gel", "--out", str(out))
    assert res.returncode == 0, res.stderr
    rows = len(open(out / io.SERIES).read().splitlines())
    res = _cli("--resume", "--out", str(out), "--generations", "3")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["cells"] >= 8
    text = open(out / io.SERIES).read().splitlines()
    times = [float(line.split(",")[0]) for line in text[1:]]
    assert times == sorted(times) and len(set(times)) == len(times)  # the old last row is gone
    assert len(text) > rows


def test_resume_refuses_to_outgrow_the_gel_built_for_the_run(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    _one_error_line(_cli("--resume", "--out", str(out), "--generations", "12"), "gel", "--generations")


# ------------------------------------------------------------------ damaged checkpoints
def _truncated(data):
    return data[: len(data) // 2]


def _flipped(data):
    middle = len(data) // 2
    return data[:middle] + bytes(b ^ 0xFF for b in data[middle:middle + 64]) + data[middle + 64:]


@pytest.mark.parametrize("damage", ["truncated", "flipped", "text", "npy", "no-meta", "empty"])
def test_a_damaged_checkpoint_is_one_error_line_naming_it(finished, tmp_path, damage):
    out = _copy_of(finished, tmp_path)
    path = out / io.CHECKPOINT
    data = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(_truncated(data))
    elif damage == "flipped":
        path.write_bytes(_flipped(data))
    elif damage == "text":
        path.write_text("not a checkpoint\n")
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "npy":
        with open(path, "wb") as fh:
            np.save(fh, np.zeros(3))
    else:
        with zipfile.ZipFile(path, "w") as z:
            with open(tmp_path / "a.npy", "wb") as fh:
                np.save(fh, np.zeros(3))
            z.write(tmp_path / "a.npy", "cell_pos.npy")
    before = _files(out)
    _one_error_line(_cli("--resume", "--out", str(out)), str(path), "damaged checkpoint")
    assert _files(out) == before
    with pytest.raises(ValueError, match="damaged checkpoint"):
        Simulation.resume(str(out))


# ------------------------------------------------------------------ run folders
def test_a_new_run_refuses_a_folder_holding_a_run(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    before = _files(out)
    _one_error_line(_cli("--generations", "1", "--out", str(out)), "--resume", "--overwrite")
    assert _files(out) == before


def test_overwrite_replaces_the_old_run_files_only(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    assert (out / "snapshots" / "cells_g03.vtu").exists()
    res = _cli("--generations", "1", "--out", str(out), "--overwrite")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["cells"] == 2
    assert not (out / "snapshots" / "cells_g03.vtu").exists()  # no snapshot of the old run left
    assert sorted(os.listdir(out / "snapshots")) == ["cells_final.vtu", "cells_g01.vtu",
                                                     "gel_final.vtu", "gel_g01.vtu"]


@pytest.mark.parametrize("overwrite", [[], ["--overwrite"]])
def test_a_folder_with_foreign_files_is_refused_even_with_overwrite(finished, tmp_path, overwrite):
    out = _copy_of(finished, tmp_path)
    (out / "notes.txt").write_text("mine\n")
    before = _files(out)
    _one_error_line(_cli("--generations", "1", "--out", str(out), *overwrite), "notes.txt")
    assert _files(out) == before
    lone = tmp_path / "lone"
    lone.mkdir()
    (lone / "data.csv").write_text("x\n")
    _one_error_line(_cli("--generations", "1", "--out", str(lone), *overwrite), "not empty")
    assert os.listdir(lone) == ["data.csv"]


def test_an_out_that_is_a_file_is_refused(tmp_path):
    out = tmp_path / "file"
    out.write_text("x\n")
    _one_error_line(_cli("--generations", "1", "--out", str(out), "--overwrite"), "not a folder")
    assert out.read_text() == "x\n"


def test_resume_and_overwrite_exclude_each_other(finished, tmp_path):
    out = _copy_of(finished, tmp_path)
    _one_error_line(_cli("--resume", "--overwrite", "--out", str(out)), "--overwrite")


# ------------------------------------------------------------------ wall-clock checkpoints
def test_checkpoints_by_wall_clock_resume_to_the_same_state(tmp_path):
    p = AgentParams(gel=True)
    full = Simulation(p, generations=3, seed=2, snapshots=False)
    full.run()
    part = Simulation(p, generations=3, seed=2, out=str(tmp_path / "part"), snapshots=False,
                      checkpoint_every=10 ** 9, checkpoint_seconds=1e-6)
    stop = full.clock.steps // 2 + 3
    part.run(max_steps=stop)
    _, meta = io.load_checkpoint(tmp_path / "part" / io.CHECKPOINT)
    assert meta["clock"]["steps"] == stop  # without the wall clock: no checkpoint before the end
    resumed = Simulation.resume(str(tmp_path / "part"))
    resumed.snapshots = False
    resumed.run()
    for k, v in full.state_arrays().items():
        np.testing.assert_array_equal(v, resumed.state_arrays()[k], err_msg=k)


@pytest.mark.parametrize("bad", [["--checkpoint-seconds", "0"], ["--checkpoint-seconds", "-1"],
                                 ["--checkpoint-seconds", "1e6"], ["--checkpoint-seconds", "nan"],
                                 ["--checkpoint-every", "0"], ["--checkpoint-every", "2.5"],
                                 ["--checkpoint-every", "1e10"]])
def test_checkpoint_options_are_bounded(tmp_path, bad):
    out = tmp_path / "out"
    _one_error_line(_cli("--generations", "1", "--out", str(out), *bad), bad[0].lstrip("-"))
    assert not out.exists()


# ------------------------------------------------------------------ the code that wrote a checkpoint
def test_resume_warns_when_other_agent_sources_wrote_the_checkpoint(finished, tmp_path):
    import warnings

    from biofilm.validate import RangeWarning

    out = _copy_of(finished, tmp_path)
    path = out / io.CHECKPOINT
    arrays, meta = io.load_checkpoint(path)
    assert meta["kernel_sources"] == simulation.kernel_sources() == finished[1]["kernel_sources"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        Simulation.resume(str(out))                  # the same sources: silent
    meta["kernel_sources"] = "0" * 16
    io.save_checkpoint(path, arrays, meta)
    with pytest.warns(RangeWarning, match="other agent sources"):
        Simulation.resume(str(out))
    res = _cli("--resume", "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "warning:" in res.stderr and "other agent sources" in res.stderr
