"""The regime map (continuum.model.regime_map): its compiled integrator against growth.integrate, the
one evaluator of F, the map's regions, files, step cap and MPI split."""

import csv
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from biofilm.errors import SolverError
from continuum.model import growth, regime_map, regimes
from continuum.model.energy_function import (DEFAULT_TABLE, TAIL_POWER_LAW, F_dF_kernel,
                                             load_default)


@pytest.fixture(scope="module")
def ef():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


# ----------------------------------------------------------------------------- one evaluator of F
def test_the_one_evaluator_is_EnergyFunction_F_inside_and_beyond_the_table(ef):
    """F_dF_kernel (both integrators) equals EnergyFunction.F and dF, above x_max too."""
    assert ef.asymptote is not None
    xs = np.concatenate([np.geomspace(ef.x_min / 100, ef.x_max, 400),
                         np.geomspace(ef.x_max * (1 + 1e-9), 1e4 * ef.x_max, 100)])
    F, dF = np.array([F_dF_kernel(float(x), *ef.kernel_data()) for x in xs]).T
    # inside the table scipy's PPoly and the kernel's Horner sum round differently (measured 3.6e-15)
    assert np.allclose(F, ef.F(xs), rtol=1e-14, atol=0)
    assert np.allclose(dF, ef.dF(xs), rtol=1e-14, atol=0)
    big = xs > ef.x_max
    # bit for bit on the large-x asymptote F = c x^(1/2) - (d + e)
    assert np.array_equal(F[big], ef.F(xs[big]))
    # and the scalar method of the adaptive integrator is the same compiled function
    assert all(ef.F_dF_scalar(float(x)) == F_dF_kernel(float(x), *ef.kernel_data()) for x in xs)
    # that asymptote is not the power law tangent at x_max (a distinct answer the evaluator avoids)
    x = 1e3 * ef.x_max
    assert abs(ef.F(x) / (ef.a_tail * x**ef.b_tail) - 1) > 1e-3


# ----------------------------------------------------------------------------- two integrators
def test_kernel_agrees_with_solve_ivp(ef):
    """The compiled Rosenbrock map kernel reproduces the adaptive solve_ivp trajectory end."""
    rng = np.random.default_rng(3)
    M = 10 ** rng.uniform(-1, 3, 25)
    H = 10 ** rng.uniform(-3, 3, 25)
    r, V_star, _ = regime_map.final_states(M, H, 1e3, ef)
    for k in range(M.size):
        ref = growth.integrate(H[k], M[k], 1e3, ef=ef, rtol=1e-11, atol=1e-13)
        assert r[k] == pytest.approx(ref.r_b[-1], rel=2e-6)
        if not np.isnan(ref.V_star):
            assert V_star[k] == pytest.approx(ref.V_star, rel=1e-12)


# (M, H, V_f): runs ending at x = V_f / r_b^3 from 2.7e5 to 1.1e6, beyond the table's x_max = 1e5; the
# first two start beyond it too (onset V* = 1.7e5 and 4.4e4 with r = 1).
BEYOND = [(1e-3, 1.0, 1e7), (2e-3, 10.0, 1e7), (0.1, 100.0, 1e8), (1.0, 1e3, 1e8)]


def test_integrators_agree_on_paths_beyond_the_table(ef):
    """r_b(V_f), V* and the regime agree between growth.integrate and the map kernel for x > x_max.

    Measured: |r_map / r_ivp - 1| <= 3.7e-7 at the map's rtol 1e-6; with the kernel's F replaced by
    the power law tangent at x_max the same runs differ by 4.5e-5 to 2.8e-4.
    """
    M = np.array([c[0] for c in BEYOND])
    H = np.array([c[1] for c in BEYOND])
    for k, (Mk, Hk, V_f) in enumerate(BEYOND):
        ref = growth.integrate(Hk, Mk, V_f, ef=ef, rtol=1e-11, atol=1e-13)
        assert ref.x[-1] > 2.5 * ef.x_max
        r, V_star, _ = regime_map.final_states(M[k:k + 1], H[k:k + 1], V_f, ef)
        assert r[0] == pytest.approx(ref.r_b[-1], rel=2e-6)
        assert V_star[0] == pytest.approx(ref.V_star, rel=1e-12)
        F = ef.F(V_f / r**3)
        assert regimes.classify(Mk, F, r)[0] == ref.regime[-1]
        rmap = regime_map.regime_map([Mk], [Hk], V_f, ef)
        assert rmap.regime[0, 0] == ref.regime[-1]
        assert rmap.r_b[0, 0] == r[0]


def test_the_comparison_sees_a_different_tail(ef, monkeypatch):
    """The agreement above is not automatic: the map kernel with a power-law tail misses by > 2e-5."""
    breaks, coef, c_small, _ = ef.kernel_data()
    power = (breaks, coef, c_small, np.array([TAIL_POWER_LAW, ef.a_tail, ef.b_tail]))
    monkeypatch.setattr(ef, "kernel_data", lambda: power)
    M, H, V_f = BEYOND[1]
    ref = growth.integrate(H, M, V_f, ef=ef, rtol=1e-11, atol=1e-13)
    r = regime_map.final_states([M], [H], V_f, ef)[0][0]
    assert abs(r / ref.r_b[-1] - 1) > 2e-5


def test_step_cap_is_a_solver_error_never_a_result(ef):
    with pytest.raises(SolverError, match="steps"):
        regime_map.final_states([10.0], [1e-3], 1e3, ef, max_steps=5)
    r, _, steps = regime_map.final_states([10.0], [1e-3], 1e3, ef)
    assert steps[0] > 5 and r[0] > 1.0


def test_failed_solve_ivp_is_a_solver_error(ef, monkeypatch):
    """A solve_ivp that stops short of V_max raises SolverError (exit status 3), not a trajectory."""
    real = growth.solve_ivp

    def short(fun, t_span, y0, **kw):
        sol = real(fun, (t_span[0], 0.5 * (t_span[0] + t_span[1])), y0,
                   **{k: v for k, v in kw.items() if k != "t_eval"})
        sol.status, sol.message = -1, "step size too small"
        return sol

    monkeypatch.setattr(growth, "solve_ivp", short)
    with pytest.raises(SolverError, match="short of V_max"):
        growth.integrate(0.1, 10.0, 1e3, ef=ef)


# ----------------------------------------------------------------------------- the map
def test_map_regions(ef):
    """Soft gels cavitate, stiff gels with little friction delaminate, large H is friction-limited."""
    M = regime_map.grid_axis("M", 1e-2, 1e3, 12)
    H = regime_map.grid_axis("H", 1e-3, 1e3, 10)
    rmap = regime_map.regime_map(M, H, 1e3, ef)
    assert rmap.regime.shape == (10, 12)
    assert np.all(rmap.regime[:, 0] == regimes.CAVITATION)
    assert rmap.regime[0, -1] == regimes.DELAMINATION
    assert rmap.regime[-1, -1] == regimes.FRICTION_LIMITED
    assert np.all(np.isnan(rmap.V_star[:, 0])) and np.all(rmap.r_b[:, 0] == 1.0)
    # more friction -> smaller footprint, larger contact angle (column by column)
    assert np.all(np.diff(rmap.r_b, axis=0) <= 1e-9)
    assert np.all(np.diff(rmap.theta, axis=0) >= -1e-9)


def test_map_files(ef, tmp_path):
    M = regime_map.grid_axis("M", 1e-1, 1e2, 5)
    H = regime_map.grid_axis("H", 1e-2, 1e1, 4)
    rmap = regime_map.regime_map(M, H, 1e2, ef)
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
        regime_map.grid_axis("M", *bad)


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
