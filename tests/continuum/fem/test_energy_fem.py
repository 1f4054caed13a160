"""Physics of the finite-element energy function f(x) (continuum.fem.blister, continuum.fem.table)."""

import csv
import json
import math
import os

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from continuum.fem.blister import Blister
from biofilm.cli.energy import energy
from continuum.fem.table import fem_path

#: A cheap extrapolated table for testing the command itself (not the shipped settings).
CHEAP = ("--element", "taylor-hood", "--cells", "4,5,6,7", "--asymptote-to", "0")
TABLE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "continuum", "data", "f_table.csv")


def read_table(path=TABLE):
    with open(path) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return rows


def test_small_x_matches_sneddon_penny_crack():
    # Sneddon's pressurised penny crack of radius r_b: an incompressible gel bonded to rigid glass has
    # Dundurs' beta = (1 - 2 nu) / (2 (1 - nu)) = 0, so the gel holds one half of the symmetric crack,
    # V = 8 (1 - nu^2) p r_b^3 / (3 E) and apex height 4 (1 - nu^2) p r_b / (pi E) with E = 3 mu:
    # p = (3/2) mu x, f = int p dx = (3/4) x^2, h = 3 x r_b / (2 pi) as x -> 0. Measured at level 1,
    # x = 1e-3: f, p, h, F within 1.2e-3, 1.2e-3, 0.9e-3, 1.3e-3.
    r = energy(1e-3, level=1)
    x = r["x"]
    assert abs(r["f"] / (0.75 * x**2) - 1) < 3e-3
    assert abs(r["p"] / (1.5 * x) - 1) < 3e-3
    assert abs(r["h"] / (3 * x / (2 * math.pi)) - 1) < 3e-3
    assert abs(r["F"] / (0.75 * x**2) - 1) < 3e-3


def test_discretisation_error_converges_at_second_order():
    x = 1e-4
    errors, sizes = [], []
    for n in (4, 6, 8):
        problem = Blister(level=0, cells_per_quarter=n)
        state, _ = problem.solve_to(x)
        errors.append(abs(state.f / (0.75 * x**2) - 1))
        sizes.append(1.0 / n)
        problem.destroy()
    slope = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    print("errors", errors, "observed order", slope)
    assert 1.7 < slope < 2.6
    assert errors[-1] < 2e-3


def test_work_of_the_pressure_equals_the_stored_energy():
    xs = np.logspace(-3, 1, 41)
    rows, failure = fem_path(xs, level=1)
    assert failure is None
    V = np.array([r["x"] for r in rows])
    p = np.array([r["p"] for r in rows])
    f = np.array([r["f"] for r in rows])
    # U(V) - U(V0) = int p dV, integrated in ln V where p V is smooth
    work = f[0] + CubicSpline(np.log(V), p * V).integrate(np.log(V[0]), np.log(V[-1]))
    assert abs(work - f[-1]) / f[-1] < 2e-5  # measured 6.4e-6
    # and the pressure rises monotonically (no limit point in p(V))
    assert np.all(np.diff(p) > 0)


def test_shipped_table_regenerates_within_its_error_bars():
    """Three points of the shipped table, recomputed by the same pipeline (all meshes, extrapolation,
    truncation correction), agree within their error bars; the header names the command."""
    from continuum.fem.table import build_extrapolated_table

    with open(TABLE) as fh:
        header = [line for line in fh if line.startswith("#")]
    assert any(line.startswith("# made by: biofilm f-table") for line in header)
    rows = read_table()
    fem = [r for r in rows if r["source"] == "fem"]
    # x = 1e-3, 0.1 and 10: the path to 10 takes a fifth of the table's time
    picks = [fem[10], fem[30], fem[50]]
    xs = [float(r["x"]) for r in picks]
    regenerated, summary = build_extrapolated_table(xs, show_progress=False)
    assert not summary["failures"]
    for r, g in zip(picks, regenerated):
        assert abs(g["f"] - float(r["f"])) <= float(r["err_f"]), (r["x"], g["f"], r["f"])
        # the path differs (3 points instead of the table's), the Newton tolerance does not
        assert abs(g["f_mesh"] - float(r["f_mesh"])) <= 1e-6 * g["f_mesh"]


def test_shipped_table_is_all_fem_to_1000_with_small_error_bars():
    rows = read_table()
    fem = [r for r in rows if r["source"] == "fem"]
    x = np.array([float(r["x"]) for r in fem])
    assert x[0] <= 1e-4 and x[-1] >= 1e3 and len(fem) >= 70
    assert all(r["source"] == "asymptote" for r in rows[len(fem):])
    f = np.array([float(r["f"]) for r in fem])
    # the exact small-x limit 3/4 x^2 (Sneddon), to 1e-4, and within the row's own error bar once the
    # O(x) term of f/x^2 (from the first two rows, 6.5e-6 of f at x = 1e-4) is taken off
    assert abs(f[0] / (0.75 * x[0] ** 2) - 1) < 1e-4
    slope = (f[1] / x[1] ** 2 - f[0] / x[0] ** 2) / (x[1] - x[0])
    assert abs(f[0] - (0.75 + slope * x[0]) * x[0] ** 2) <= float(fem[0]["err_f"])
    for r in fem:
        parts = [float(r[k]) for k in ("err_disc", "err_trunc", "err_incomp")]
        assert all(np.isfinite(parts)) and float(r["err_f"]) >= max(parts)
    # the error bar is 2e-4 or less everywhere, the crack-tip transition 0.15 < x < 0.7 included
    assert max(float(r["err_f"]) / float(r["f"]) for r in fem) < 2e-4


def test_shipped_table_work_equals_energy():
    """U_e = int p dV along the table, with p and dp/dx of each row (cubic Hermite in x), x >= 1e-2."""
    from scipy.interpolate import CubicHermiteSpline

    fem = [r for r in read_table() if r["source"] == "fem" and float(r["x"]) >= 1e-2 * 0.999]
    x, f, p, dp = (np.array([float(r[k]) for r in fem]) for k in ("x", "f", "p", "dp"))
    work = CubicHermiteSpline(x, p, dp)
    for i in range(1, x.size):
        assert abs(f[0] + work.integrate(x[0], x[i]) - f[i]) <= 1e-5 * f[i], x[i]


def test_compressible_tables_approach_the_incompressible_one():
    x = 0.1
    f = {nu: energy(x, nu=nu, level=1)["f"] for nu in (0.45, 0.49, 0.499, 0.5)}
    print(f)
    # at prescribed volume a more compressible gel stores less energy
    assert f[0.45] < f[0.49] < f[0.499] < f[0.5]
    gaps = [abs(f[nu] - f[0.5]) / f[0.5] for nu in (0.45, 0.49, 0.499)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 2e-3  # measured 1.82e-3: the O(1 - 2 nu) gap at nu = 0.499


def test_truncation_radius_is_negligible():
    x = 100.0
    values = []
    for R_out in (50.0, 100.0):
        rows, failure = fem_path([1e-2, 1, 10, x], level=1, R_out=R_out)
        assert failure is None
        values.append(rows[-1]["f"])
    assert abs(values[1] - values[0]) / values[1] < 5e-4  # measured 1.8e-4


#: Stored finite-element slope at the particle gel's nu = 1/4, read by tests/agents/test_agents_blister.py.
QUARTER = os.path.join(os.path.dirname(__file__), "..", "..", "data", "fe_blister_nu_quarter.json")


def test_quarter_nu_slope_regenerates_the_stored_reference():
    # the lowest accepted Poisson ratio, the lattice gel's 1/4: the small-x slope (p / mu) / x
    # (1.0695 measured, below the 1.1248 of nu = 0.3) is the stored figure the agents' test compares
    # with; the dead vertical load agrees with the follower pressure as x -> 0 (3e-4 apart at 1e-3),
    # not at finite x (1.0316 against 1.1276 at x = 0.5, measured)
    with open(QUARTER) as fh:
        stored = json.load(fh)
    slopes = {}
    for loading in ("follower", "dead"):
        problem = Blister(level=stored["level"], nu=stored["nu"], loading=loading)
        state, _ = problem.solve_to(stored["x"])
        slopes[loading, "small"] = state.p / stored["x"]
        state, _ = problem.solve_to(0.5)
        slopes[loading, "finite"] = state.p / 0.5
        problem.destroy()
    assert slopes["follower", "small"] == pytest.approx(stored["p_over_mu_per_x"], rel=2e-5)
    assert slopes["dead", "small"] == pytest.approx(slopes["follower", "small"], rel=1e-3)
    assert slopes["follower", "finite"] / slopes["dead", "finite"] - 1 > 0.05
    # one step from the undeformed gel straight to x = 0.5 reaches the state of the path (without
    # at least two Newton iterations it stopped at the linear solution, 3.6 % too stiff)
    problem = Blister(level=stored["level"], nu=stored["nu"], loading="dead")
    state, _ = problem.solve_to(0.5)
    problem.destroy()
    assert state.p / 0.5 == pytest.approx(slopes["dead", "finite"], rel=1e-4)  # 1.0e-5 measured
    problem = Blister(level=1, nu=0.3)
    state, _ = problem.solve_to(stored["x"])
    problem.destroy()
    assert state.p / stored["x"] > 1.02 * stored["p_over_mu_per_x"]


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="nu must be 0.5 or lie in"):
        Blister(nu=0.2)
    with pytest.raises(ValueError, match=r"nu must be 0.5 or lie in \[0.25, 0.5\)"):
        Blister(nu=0.2499)
    with pytest.raises(ValueError, match="loading must be one of"):
        Blister(loading="point")
    with pytest.raises(ValueError, match="x must be > 0"):
        energy(-1.0)


@pytest.mark.mpi
def test_energy_same_under_mpirun_2(run_cli):
    code1, out1, err1 = run_cli("energy", "--x", "0.01", "--json")
    code2, out2, err2 = run_cli("energy", "--x", "0.01", "--json", ranks=2)
    assert code1 == 0, err1
    assert code2 == 0, err2
    a, b = json.loads(out1), json.loads(out2)
    assert b["mpi_ranks"] == 2
    assert abs(a["f"] - b["f"]) / a["f"] < 1e-8


def test_f_table_cli_bad_input_writes_nothing(run_cli, tmp_path):
    out = tmp_path / "t.csv"
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--nu", "0.6")
    assert code == 2 and stderr.startswith("error:") and not out.exists()
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--x-min", "10", "--x-max", "1")
    assert code == 2 and not out.exists()
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--cells", "4,5")
    assert code == 2 and "--cells" in stderr and not out.exists()
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--near-cells", "12,16,x")
    assert code == 2 and "--near-cells" in stderr and not out.exists()
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--near-x-max", "-1")
    assert code == 2 and "near-x-max" in stderr and not out.exists()


def test_f_table_cli_writes_a_small_table(run_cli, tmp_path):
    out = tmp_path / "t.csv"
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--x-min", "1e-3", "--x-max", "1",
                                   "--n", "4", *CHEAP, "--json")
    assert code == 0, stderr
    rows = read_table(out)
    assert len(rows) == 4 and all(r["source"] == "fem" for r in rows)
    assert json.loads(stdout)["fem_points"] == 4
    assert {"err_disc", "err_trunc", "err_incomp", "dp"} <= set(rows[0])
    # the previous two-level method is still there
    code, stdout, stderr = run_cli("f-table", "--out", str(out), "--x-min", "1e-3", "--x-max", "1",
                                   "--n", "3", "--method", "richardson", "--json")
    assert code == 0, stderr
    assert len(read_table(out)) == 3 and json.loads(stdout)["levels"] == [0, 1]


@pytest.mark.mpi
def test_f_table_under_mpirun_2_matches_serial(run_cli, tmp_path):
    args = ["--x-min", "1e-3", "--x-max", "3", "--n", "6", *CHEAP]
    code1, _, err1 = run_cli("f-table", "--out", str(tmp_path / "a.csv"), *args)
    code2, _, err2 = run_cli("f-table", "--out", str(tmp_path / "b.csv"), *args, ranks=2)
    assert code1 == 0, err1
    assert code2 == 0, err2
    a, b = read_table(tmp_path / "a.csv"), read_table(tmp_path / "b.csv")
    assert [r["x"] for r in a] == [r["x"] for r in b]
    for ra, rb in zip(a, b):
        assert abs(float(ra["f"]) - float(rb["f"])) <= 1e-8 * float(ra["f"])


def test_save_fields_writes_paraview_files(run_cli, tmp_path):
    out = tmp_path / "fields"
    code, stdout, stderr = run_cli("energy", "--x", "0.5", "--level", "1", "--save-fields", str(out),
                                   "--json")
    assert code == 0, stderr
    pvd = out / "blister.pvd"
    assert pvd.exists()
    pieces = list(out.glob("*.vtu"))
    assert pieces, list(out.iterdir())
    text = pieces[0].read_text()
    assert "displacement" in text and "pressure" in text
    assert json.loads(stdout)["f"] > 0


def test_solver_failure_is_reported_not_returned():
    from biofilm.errors import ConvergenceError

    problem = Blister(level=0)
    # one Newton solve from the undeformed gel straight to x = 1000, no cutback allowed: must fail
    with pytest.raises(ConvergenceError) as info:
        problem.solve_to(1000.0, max_cutbacks=0)
    assert str(info.value).startswith("no convergence from V=0")
    assert info.value.step is not None and len(info.value.step) == 2
    assert problem.V == 0.0  # the failed step was undone, nothing half-converged is kept


def test_volume_projection_lands_on_the_volume_and_keeps_equilibrium():
    # From an equilibrium at x = 0.5, ask _accept for a volume 1e-6 larger after a "tiny" correction:
    # without projections it must refuse (the volume is off), with them it must move the state along
    # b = K^-1 g onto the volume while the residual stays at the equilibrium's level (K b = g, so the
    # step changes G = dPi - P g only at second order).
    problem = Blister(level=0)
    problem.solve_to(0.5)
    problem.newton(0.5, max_iterations=12)  # leaves K factorised and b = K^-1 g at the solution
    gb = problem.g.dot(problem.b)
    target = 0.5 * (1.0 + 1e-6)
    start = problem.snapshot()
    problem.volume_projections = 0
    assert not problem._accept(target, 1e-10, 1.0, True, gb)
    problem.restore(start)
    problem._assemble_residual()
    residual_before = problem.G.norm()
    problem.volume_projections = 3
    assert problem._accept(target, 1e-10, 1.0, True, gb)
    assert abs(problem.scalar("volume") - target) <= 1e-10 * target
    problem._assemble_residual()
    scale = abs(float(problem.P.value)) * problem.g.norm()
    assert problem.G.norm() <= residual_before + 1e-9 * scale
    assert float(problem.P.value) > start[1]  # more volume, more pressure (dp/dx > 0 here)
