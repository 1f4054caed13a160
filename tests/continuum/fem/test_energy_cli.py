"""``biofilm energy`` over the whole table range: bounded options, honest and non-zero error bars."""

import json

import pytest

from biofilm.cli.energy import X_MAX, X_MIN, energy, energy_path, max_level
from continuum.model.energy_function import load_default


def _one_error_line(stderr):
    lines = [line for line in stderr.splitlines() if line.strip()]
    return len(lines) == 1 and lines[0].startswith("error: ")


@pytest.mark.parametrize("args", [
    ("energy", "--x", "0.5", "--level", "100"),          # the cell count overflowed gmsh's int
    ("energy", "--x", "0.5", "--level", str(max_level() + 1)),  # beyond the memory bound
    ("energy", "--x", str(2 * X_MAX)),
    ("energy", "--x", str(X_MIN / 2)),
])
def test_energy_out_of_bounds_is_refused_before_computing(run_cli, tmp_path, args):
    fields = tmp_path / "fields"
    code, stdout, stderr = run_cli(*args, "--save-fields", str(fields), "--json")
    assert code == 2, (stdout, stderr)
    assert _one_error_line(stderr), stderr
    assert stdout == "" and not fields.exists()


@pytest.mark.parametrize("option", [("--level", "100"), ("--level", "7"), ("--R-out", "inf"),
                                    ("--cells-per-quarter", "100000")])
def test_mesh_size_is_bounded_before_meshing(run_cli, tmp_path, option):
    out = tmp_path / "m.msh"
    code, stdout, stderr = run_cli("mesh", *option, "--out", str(out), "--json")
    assert code == 2, (stdout, stderr)
    assert _one_error_line(stderr), stderr
    assert stdout == "" and not out.exists()


def _honest(result, table):
    """|f - f_table| <= 2 (err_f + err_f_table) at result's x."""
    x = result["x"]
    return abs(result["f"] - table.f(x)) <= 2 * (result["err_f"] + table.err_f(x))


def test_energy_at_the_top_of_the_range_agrees_with_the_table(run_cli):
    # One volume step from V = 0 toward x >= 0.3 fails on level 1; before the path through x = 1e-2,
    # x >= ~300 ended in "no convergence from V=0".
    code, stdout, stderr = run_cli("energy", "--x", str(X_MAX), "--json")
    assert code == 0, stderr
    r = json.loads(stdout)
    table = load_default()
    assert r["err_f"] > 0 and _honest(r, table), (r, table.f(X_MAX), table.err_f(X_MAX))
    # the bar is not vacuous: measured err_f / f = 1.9e-3, |f - table| / f = 1.2e-3
    assert r["err_f"] < 4e-3 * r["f"]
    # at x = 1000 the truncation at R_out = 50 is the larger part (measured 1.7e-3 of f against 8e-4)
    assert r["err_trunc"] > r["err_f"] / 2


def test_error_bar_does_not_vanish_where_the_two_levels_cross():
    # f_1 - f_0 changes sign at x = 0.8944 (bisected to 1e-4): the Richardson estimate alone is ~0
    # there while f_1 is 3.2e-4 of f off the table; the spread of the two extrapolations is not.
    x = 0.8944
    r = energy(x)
    table = load_default()
    assert r["err_f"] > 1e-4 * r["f"], r
    assert _honest(r, table), (r, table.f(x), table.err_f(x))


@pytest.mark.parametrize("x", [X_MIN, 0.1])
def test_error_bar_is_positive_and_honest_at_small_x(x):
    r = energy(x)
    table = load_default()
    assert r["err_f"] > 0 and r["err_trunc"] > 0
    assert _honest(r, table), (r, table.f(x), table.err_f(x))


def test_every_fem_row_of_the_table_is_within_the_combined_bars():
    # the four meshes walked once through the table's 71 FEM rows (1e-4 ... 1e3): measured worst
    # |f - f_table| / (err_f + err_f_table) = 1.02 (x = 0.06), so 0.51 of the bound asserted here;
    # err_f / f between 3.6e-4 and 1.9e-3
    table = load_default()
    rows = [float(x) for x in table.x_table if x <= X_MAX]  # the rows with source=fem
    results = energy_path(rows)
    ratios = [abs(r["f"] - table.f(r["x"])) / (r["err_f"] + table.err_f(r["x"])) for r in results]
    worst = max(range(len(ratios)), key=ratios.__getitem__)
    print(f"worst |f - f_table| / (err_f + err_table) = {ratios[worst]:.3f} at x = {rows[worst]:.4g}; "
          f"err_f / f in [{min(r['err_f'] / r['f'] for r in results):.2e}, "
          f"{max(r['err_f'] / r['f'] for r in results):.2e}]")
    assert len(results) == 71
    assert all(r["err_f"] > 0 for r in results)
    assert ratios[worst] <= 2.0
    assert max(r["err_f"] / r["f"] for r in results) < 4e-3  # a bar that still says something


@pytest.mark.mpi
def test_mpirun_spreads_the_meshes_and_gives_the_serial_bits(run_cli):
    # each rank solves whole meshes on its own (no partition), so the numbers are the serial ones
    serial = run_cli("energy", "--x", "2", "--json")
    parallel = run_cli("energy", "--x", "2", "--json", ranks=2)
    assert serial[0] == 0 and parallel[0] == 0, (serial[2], parallel[2])
    a, b = json.loads(serial[1]), json.loads(parallel[1])
    assert b["mpi_ranks"] == 2
    for key in ("f", "p", "F", "h", "err_f", "err_disc", "err_trunc"):
        assert a[key] == b[key], key
