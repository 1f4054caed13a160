"""Regime classification and the regime map (compiled kernel, CSV, figure, MPI split)."""

import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from continuum.model import growth, regimes
from continuum.model.energy_function import DEFAULT_TABLE, load_default


@pytest.fixture(scope="module")
def ef():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


def test_classification_follows_the_balance_of_terms():
    """Pinned -> cavitation; friction share < 1/2 -> delamination; >= 1/2 -> friction-limited."""
    M = 2.0
    F = np.array([0.1, 0.5, 0.6, 0.5, 2.0])
    r = np.array([1.0, 1.0, 1.0, 1.5, 1.0])
    # M F r = 0.2, 1.0, 1.2, 1.5, 4.0 -> phi = 0, 0, 1/6, 1/3, 3/4
    assert list(regimes.classify(M, F, r)) == [regimes.CAVITATION, regimes.CAVITATION,
                                               regimes.DELAMINATION, regimes.DELAMINATION,
                                               regimes.FRICTION_LIMITED]
    phi = regimes.friction_fraction(M, F, r)
    assert np.allclose(phi, [0, 0, 1 / 6, 1 / 3, 3 / 4])


def test_friction_fraction_is_the_friction_term_share(ef):
    """phi computed from the state equals H dr/dV / (M F / V) along a trajectory."""
    H, M = 0.3, 4.0
    traj = growth.integrate(H, M, 1e3, ef=ef)
    F = ef.F(traj.x)
    share = H * growth.growth_rate(traj.V, traj.r_b, H, M, F) / growth.elastic_drive(
        traj.V, traj.r_b, M, F)
    assert np.allclose(share, traj.friction_fraction, atol=1e-12)


def test_kernel_agrees_with_solve_ivp(ef):
    """The compiled Rosenbrock map kernel reproduces the adaptive solve_ivp trajectory end."""
    rng = np.random.default_rng(3)
    M = 10 ** rng.uniform(-1, 3, 25)
    H = 10 ** rng.uniform(-3, 3, 25)
    r, V_star, _ = regimes.final_states(M, H, 1e3, ef)
    for k in range(M.size):
        ref = growth.integrate(H[k], M[k], 1e3, ef=ef, rtol=1e-11, atol=1e-13)
        assert r[k] == pytest.approx(ref.r_b[-1], rel=2e-6)
        if not np.isnan(ref.V_star):
            assert V_star[k] == pytest.approx(ref.V_star, rel=1e-12)


def test_map_regions(ef):
    """Soft gels cavitate, stiff gels with little friction delaminate, large H is friction-limited."""
    M = regimes.grid_axis("M", 1e-2, 1e3, 12)
    H = regimes.grid_axis("H", 1e-3, 1e3, 10)
    rmap = regimes.regime_map(M, H, 1e3, ef)
    assert rmap.regime.shape == (10, 12)
    assert np.all(rmap.regime[:, 0] == regimes.CAVITATION)
    assert rmap.regime[0, -1] == regimes.DELAMINATION
    assert rmap.regime[-1, -1] == regimes.FRICTION_LIMITED
    assert np.all(np.isnan(rmap.V_star[:, 0])) and np.all(rmap.r_b[:, 0] == 1.0)
    # more friction -> smaller footprint, larger contact angle (column by column)
    assert np.all(np.diff(rmap.r_b, axis=0) <= 1e-9)
    assert np.all(np.diff(rmap.theta, axis=0) >= -1e-9)


def test_map_files(ef, tmp_path):
    M = regimes.grid_axis("M", 1e-1, 1e2, 5)
    H = regimes.grid_axis("H", 1e-2, 1e1, 4)
    rmap = regimes.regime_map(M, H, 1e2, ef)
    rmap.to_csv(tmp_path / "m.csv")
    rmap.plot(tmp_path / "m.png")
    with open(tmp_path / "m.csv") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    assert len(rows) == 20
    assert {row["regime"] for row in rows} <= set(regimes.REGIMES)
    assert (tmp_path / "m.png").stat().st_size > 10000
    assert sorted(os.listdir(tmp_path)) == ["m.csv", "m.png"]  # no temporary files left


@pytest.mark.parametrize("bad", [(0.0, 1.0, 3), (1.0, 0.5, 3), (1.0, 2.0, 0), (float("nan"), 1, 3)])
def test_grid_axis_rejects_bad_ranges(bad):
    with pytest.raises(ValueError):
        regimes.grid_axis("M", *bad)


@pytest.mark.mpi
def test_mpirun_splits_the_grid_and_rank0_writes_the_same_map(ef, tmp_path):
    biofilm = shutil.which("biofilm", path=os.path.dirname(sys.executable))
    if shutil.which("mpirun") is None or biofilm is None:
        pytest.skip("mpirun or the biofilm console script is not available")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    env.pop("BIOFILM_F_TABLE", None)
    args = ["regime-map", "--n-M", "9", "--n-H", "7", "--no-progress", "--json"]
    serial = subprocess.run([biofilm, *args, "--out", str(tmp_path / "s.csv")], env=env,
                            capture_output=True, text=True, timeout=120)
    assert serial.returncode == 0, serial.stderr
    par = subprocess.run(["mpirun", "-n", "2", biofilm, *args, "--out", str(tmp_path / "p.csv")],
                         env=env, capture_output=True, text=True, timeout=120)
    assert par.returncode == 0, par.stderr
    lines = par.stdout.splitlines()
    assert len(lines) == 1  # only rank 0 prints
    assert json.loads(lines[0])["ranks"] == 2
    body = [open(tmp_path / n).read().split("\n", 1)[1] for n in ("s.csv", "p.csv")]
    assert body[0] == body[1]
