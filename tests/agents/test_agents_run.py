"""Runs: determinism, checkpoint/resume (also after SIGKILL), CLI errors, frozen far gel vs full gel."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from agents.params import AgentParams
from agents.simulation import Simulation

BIOFILM = os.path.join(os.path.dirname(sys.executable), "biofilm")


def _arrays_equal(a, b):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.mark.parametrize("gel", [False, True])
def test_same_seed_gives_bit_identical_state(gel):
    runs = []
    for _ in range(2):
        sim = Simulation(AgentParams(gel=gel), generations=3, seed=5)
        sim.run()
        runs.append(sim)
    _arrays_equal(runs[0].state_arrays(), runs[1].state_arrays())
    assert runs[0].clock.steps == runs[1].clock.steps
    other = Simulation(AgentParams(gel=gel), generations=3, seed=6)
    other.run()
    assert not np.array_equal(other.cells.pos[:4], runs[0].cells.pos[:4])


def _runs_with_and_without(setting, generations, seed):
    """Two gel runs with ``Dynamics.<setting>`` False and True; asserts bit-identical states."""
    runs = []
    for value in (False, True):
        sim = Simulation(AgentParams(gel=True), generations=generations, seed=seed)
        setattr(sim.dynamics, setting, value)
        sim.run()
        runs.append(sim)
    _arrays_equal(runs[0].state_arrays(), runs[1].state_arrays())
    return runs


def test_threaded_and_serial_runs_give_bit_identical_state():
    # every step of a run through the threaded kernel (the gather kernel, forced on for a scene
    # below the size threshold) and through the serial one (the scatter kernel)
    runs = _runs_with_and_without("parallel", generations=4, seed=3)
    assert runs[0].clock.steps == runs[1].clock.steps > 100


def test_lists_carried_over_divisions_give_bit_identical_runs():
    # neighbour lists patched at every division (agents.forces.lists_after_division) against
    # lists rebuilt after every division: the same state, bit for bit, with far fewer builds
    runs = _runs_with_and_without("patch_divisions", generations=5, seed=4)
    assert runs[1].dynamics.patched_divisions >= 16
    assert runs[1].dynamics.list_builds < runs[0].dynamics.list_builds


def test_resume_gives_the_same_final_state(tmp_path):
    p = AgentParams(gel=True)
    full = Simulation(p, generations=3, seed=2, out=str(tmp_path / "full"), checkpoint_every=50,
                      snapshots=False)
    full.run()
    part = Simulation(p, generations=3, seed=2, out=str(tmp_path / "part"), checkpoint_every=50,
                      snapshots=False)
    part.run(max_steps=full.clock.steps // 2 + 17)  # "killed" 17 steps after a checkpoint or so
    resumed = Simulation.resume(str(tmp_path / "part"))
    assert resumed.clock.steps % 50 == 0 and resumed.clock.steps < full.clock.steps
    resumed.snapshots = False
    resumed.run()
    _arrays_equal(full.state_arrays(), resumed.state_arrays())
    assert resumed.clock.series == full.clock.series or [
        {k: v for k, v in r.items()} for r in resumed.clock.series] == full.clock.series
    with open(tmp_path / "full" / "observables.csv") as a, open(tmp_path / "part" / "observables.csv") as b:
        assert a.read() == b.read()


def _cli(*args, **kw):
    return subprocess.run([BIOFILM, "agents", *args], capture_output=True, text=True, **kw)


@pytest.mark.parametrize("bad", [["--R-c", "0.8"], ["--R-c", "1.2"], ["--E0", "-1"],
                                 ["--Ec", "-5"], ["--dt", "0"], ["--gel-stiffness", "-3"],
                                 ["--friction", "-1"], ["--generations", "2.5"],
                                 ["--tolerance", "0"], ["--threads", "0"], ["--threads", "1.5"],
                                 ["--threads", "100000"], ["--toughness", "0"],
                                 ["--toughness", "-0.02"], ["--toughness", "1e303"],
                                 ["--defect-radius", "0"], ["--defect-radius", "nan"],
                                 ["--interface-strength", "0"], ["--interface-strength", "inf"],
                                 ["--interface-strength", "1e-320"]])
def test_bad_parameters_exit_2_and_write_nothing(tmp_path, bad):
    out = tmp_path / "out"
    res = _cli(*bad, "--out", str(out), "--json", "--generations", "1") if "--generations" not in bad \
        else _cli(*bad, "--out", str(out), "--json")
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith("error: ") and len(res.stderr.strip().splitlines()) == 1
    assert res.stdout == ""
    assert not out.exists()


@pytest.mark.parametrize("bad", [["--toughness", "-1"], ["--toughness", "1e303"],
                                 ["--defect-radius", "-5"], ["--interface-strength", "0"],
                                 ["--interface-strength", "1e305", "--toughness", "1e-300"]])
def test_interface_options_are_named_in_their_error(bad):
    res = _cli(*bad, "--generations", "0", "--no-progress", "--json")
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.startswith(f"error: {bad[0]} ") and len(res.stderr.strip().splitlines()) == 1


def test_json_reports_the_continuum_parameters_of_the_options():
    # 0.01 N/m = 1e4 pN/um; mu = 162.5e3 / 2.5 = 65 kPa; M = 3 mu r_i / (2 pi Gamma) with r_i = 8 um;
    # H = 720 * 0.6 * 8^2 / (4e4) = 0.6912; u_c = 2 Gamma / 1e4 Pa = 2 um = r_i / 4
    res = _cli("--generations", "0", "--gel-stiffness", "162.5e3", "--toughness", "0.01",
               "--defect-radius", "8", "--interface-strength", "1e4", "--no-progress", "--json")
    assert res.returncode == 0, res.stderr
    mapped = json.loads(res.stdout)["continuum_parameters"]
    assert mapped["mu_Pa"] == pytest.approx(65.0e3, rel=1e-15)
    assert mapped["nu"] == 0.25
    assert mapped["M"] == pytest.approx(3 * 65.0e3 * 8 / (2 * math.pi * 1e4), rel=1e-15)
    assert mapped["H"] == pytest.approx(0.6912, rel=1e-15)
    assert mapped["sigma_max_over_mu"] == pytest.approx(1e4 / 65.0e3, rel=1e-15)
    assert mapped["critical_opening_over_r_i"] == pytest.approx(0.25, rel=1e-14)
    assert mapped["bond_law"] == "spring"
    # the cubic bond stores (9/16) sigma u_c: the same strength needs u_c = 16 Gamma / (9 sigma)
    cubic = json.loads(_cli("--generations", "0", "--gel-stiffness", "162.5e3", "--toughness", "0.01",
                            "--defect-radius", "8", "--interface-strength", "1e4", "--bond-law",
                            "cubic", "--no-progress", "--json").stdout)["continuum_parameters"]
    assert cubic["bond_law"] == "cubic"
    assert cubic["sigma_max_over_mu"] == pytest.approx(1e4 / 65.0e3, rel=1e-15)
    assert cubic["critical_opening_over_r_i"] == pytest.approx(16 / 9 / 8, rel=1e-14)
    without_gel = json.loads(_cli("--generations", "0", "--no-gel", "--no-progress", "--json").stdout)
    assert without_gel["continuum_parameters"]["M"] is None
    assert without_gel["continuum_parameters"]["H"] == pytest.approx(0.135, rel=1e-15)


def test_cli_json_summary_and_outputs(tmp_path):
    out = tmp_path / "run"
    res = _cli("--generations", "3", "--seed", "1", "--out", str(out), "--json")
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    for key in ("cells", "gel_particles", "generations", "r_b_um", "height_um", "theta_deg", "steps",
                "seconds", "max_overlap_over_R"):
        assert key in summary
    assert summary["cells"] >= 8 and summary["gel_particles"] > 0
    assert 0 < summary["theta_deg"] < 180
    assert (out / "observables.csv").exists() and (out / "checkpoint.npz").exists()
    assert (out / "snapshots" / "cells_final.vtu").exists()
    assert (out / "snapshots" / "gel_final.vtu").exists()
    assert (out / "colony.png").exists()
    import meshio

    mesh = meshio.read(out / "snapshots" / "cells_final.vtu")
    assert len(mesh.points) == 2 * summary["cells"]
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")]


@pytest.mark.slow
def test_sigkill_then_resume_matches_uninterrupted_run(tmp_path):
    args = ["--generations", "5", "--seed", "3", "--checkpoint-every", "200", "--no-progress",
            "--json"]
    ref = _cli(*args, "--out", str(tmp_path / "ref"))
    assert ref.returncode == 0, ref.stderr
    out = tmp_path / "killed"
    proc = subprocess.Popen([BIOFILM, "agents", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)  # ~100 steps past the first checkpoint: the kill lands between two of them
    assert proc.poll() is None, "the run ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    from agents.io import load_checkpoint

    _, meta = load_checkpoint(out / "checkpoint.npz")  # readable: never half-written
    killed_at = meta["clock"]["steps"]
    assert killed_at % 200 == 0 and 0 < killed_at < json.loads(ref.stdout)["steps"]
    res = _cli("--resume", "--out", str(out), "--no-progress", "--json")
    assert res.returncode == 0, res.stderr
    a, b = json.loads(ref.stdout), json.loads(res.stdout)
    for key in ("cells", "steps", "r_b_um", "height_um", "theta_deg", "max_overlap_over_R"):
        assert a[key] == b[key], key
    a_arr, _ = load_checkpoint(tmp_path / "ref" / "checkpoint.npz")
    b_arr, _ = load_checkpoint(out / "checkpoint.npz")
    _arrays_equal(a_arr, b_arr)


def test_frozen_far_gel_changes_nothing_near_the_cells():
    """Freezing gel particles farther than gel_freeze_distance from every cell against moving all of
    them: the cells' trajectory over the first generations agrees to a small fraction of R."""
    full = Simulation(AgentParams(gel_freeze_distance=0.0), generations=3, seed=4)
    frozen = Simulation(AgentParams(), generations=3, seed=4)
    assert frozen._mobile().shape[0] < full._mobile().shape[0]
    for sim in (full, frozen):
        while sim.clock.t < 3.0:
            sim.step()
    assert full.cells.n == frozen.cells.n
    diff = np.abs(full.cells.pos - frozen.cells.pos).max()
    # the adaptive steps differ (far particles move in one run only), so agreement is to the
    # tolerance of the step control, not to the last bit
    assert diff < 0.02 * AgentParams().R


def test_reused_last_stage_rate_equals_a_fresh_evaluation():
    # the error estimate's rate at the end state is reused as the next step's f(y0); it must be the
    # very bits a fresh evaluation of the next start state gives
    sim = Simulation(AgentParams(gel=True), generations=4, seed=3)
    checked = 0
    for _ in range(300):
        sim.step()
        cached = sim.stepper._fsal
        if cached is None:
            continue
        mobile = sim._mobile()
        gpos, bonded = sim._gel_arrays()
        y0 = sim.stepper._pack(sim.cells, gpos, mobile)
        if not (np.array_equal(cached[0], y0) and np.array_equal(cached[1], sim.cells.length)
                and np.array_equal(cached[2], mobile) and np.array_equal(cached[3], bonded)):
            continue
        f, k = sim.dynamics.packed_rate(y0, sim.cells.length, gpos.copy(), mobile, bonded)
        np.testing.assert_array_equal(f, cached[4])
        for a, b in zip(k, cached[5]):
            np.testing.assert_array_equal(a, b)
        checked += 1
    assert checked > 200
    assert sim.stepper.reused > 200


def test_step_checks_match_their_numpy_definitions():
    # the RKC step's loops over the packed state must give the very bits of the NumPy expressions
    # they replaced (row norms, ndarray.max with NaN propagating, np.isfinite): the step control
    # branches on them
    from agents.integrate import largest_motion, largest_motion_change, step_extent, unit_orientations

    rng = np.random.default_rng(3)
    n, m, R = 50, 40, 0.8
    clen = rng.uniform(0.5, 3.0, n)
    y0 = rng.standard_normal(6 * n + 3 * m)
    for gel_rows in (m, 0):
        size = 6 * n + 3 * gel_rows
        for poison in (None, 7, 6 * n + 4, 3 * n + 2):
            a = y0[:size]
            b = a + 0.01 * rng.standard_normal(size)
            if poison is not None and poison < size:
                b[poison] = np.nan
            d = b - a
            dpos = np.linalg.norm(d[:3 * n].reshape(n, 3), axis=1)
            dori = np.linalg.norm(d[3 * n:6 * n].reshape(n, 3), axis=1) * (0.5 * clen + R)
            dg = np.linalg.norm(d[6 * n:].reshape(-1, 3), axis=1) if gel_rows else np.zeros(1)
            expected = float(max((dpos + dori).max(), dg.max()))
            moved, finite = step_extent(a, b, clen, R)
            assert finite == bool(np.all(np.isfinite(b)))
            assert (np.isnan(moved) and np.isnan(expected)) or moved == expected
        ori = b[3 * n:6 * n].reshape(n, 3)
        unit = unit_orientations(b, n)
        np.testing.assert_array_equal(unit[3 * n:6 * n],
                                      (ori / np.linalg.norm(ori, axis=1)[:, None]).ravel())
        np.testing.assert_array_equal(np.delete(unit, np.s_[3 * n:6 * n]),
                                      np.delete(b, np.s_[3 * n:6 * n]))
    k0 = [rng.standard_normal((n, 3)), rng.standard_normal((n, 3)), rng.standard_normal((m, 3))]
    k1 = [x + rng.standard_normal(x.shape) for x in k0]
    assert (largest_motion_change(clen, R, *k0, *k1)
            == largest_motion(clen, R, k1[0] - k0[0], k1[1] - k0[1], k1[2] - k0[2]))
