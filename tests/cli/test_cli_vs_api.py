"""The command line gives what the Python API gives for the same inputs, and the main job's trends.

Every command here is one subprocess (``python -m biofilm``); its JSON or CSV is compared with the API
called in this process on the same energy table. Floats travel as ``repr`` in both JSON and CSV, so the
numbers must agree to round-off.
"""

import csv
import json
import math

import numpy as np
import pytest

from continuum.model.energy_function import DEFAULT_TABLE

needs_table = pytest.mark.skipif(not DEFAULT_TABLE.is_file(),
                                 reason=f"the FEM table {DEFAULT_TABLE} is not shipped yet")
SAME = dict(rel=1e-12, abs=1e-300)


def _json(run_cli, *args, cwd=None):
    code, out, err = run_cli(*args, "--json", cwd=cwd)
    assert code == 0, err
    return json.loads(out)


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


@needs_table
@pytest.mark.parametrize("H, M, V_max", [(0.1, 10.0, 1e3), (0.0, 0.05, 1e3), (10.0, 2.0, 1e4)])
def test_grow_equals_integrate(run_cli, H, M, V_max):
    from continuum.model.growth import integrate

    cli = _json(run_cli, "grow", "--H", H, "--M", M, "--V-max", V_max)
    api = integrate(H, M, V_max)
    assert cli["regime"] == str(api.regime[-1])
    assert cli["r_b"] == pytest.approx(float(api.r_b[-1]), **SAME)
    assert cli["theta_deg"] == pytest.approx(math.degrees(float(api.theta[-1])), **SAME)
    if math.isnan(api.V_star):
        assert cli["V_star"] is None
    else:
        assert cli["V_star"] == pytest.approx(api.V_star, **SAME)


@needs_table
def test_grow_cases_span_the_regimes(run_cli):
    # The three cases above are not one regime seen three times.
    from continuum.model.growth import integrate

    regimes = {str(integrate(H, M, V).regime[-1])
               for H, M, V in [(0.1, 10.0, 1e3), (0.0, 0.05, 1e3), (10.0, 2.0, 1e4)]}
    assert len(regimes) >= 2, regimes


@needs_table
@pytest.mark.parametrize("agarose, eta, cells", [(0.5, 2e12, 1e4), (2.0, 0.0, 1e3)])
def test_predict_equals_parameters_predict(run_cli, agarose, eta, cells):
    from continuum.model.parameters import predict

    cli = _json(run_cli, "predict", "--agarose", agarose, "--eta", eta, "--cells", cells)
    api = predict(agarose, eta, cells=cells)
    for key in ("H", "M", "regime", "theta_deg", "r_b_um", "V_star_um3"):
        if isinstance(api[key], float):
            assert cli[key] == pytest.approx(api[key], **SAME), key
        else:
            assert cli[key] == api[key], key


@needs_table
def test_regime_map_csv_equals_the_api_rows(run_cli, tmp_path):
    from continuum.model.regime_map import DEFAULT_H_RANGE, DEFAULT_M_RANGE, grid_axis, regime_map

    out = tmp_path / "map.csv"
    _json(run_cli, "regime-map", "--n-M", "5", "--n-H", "4", "--V-f", "300", "--out", out,
          "--no-progress")
    rows = _rows(out)
    # the CLI's defaults: the grid bounds, rtol = MAP_RTOL and atol = 1e-2 rtol = MAP_ATOL
    api = regime_map(grid_axis("M", *DEFAULT_M_RANGE, 5), grid_axis("H", *DEFAULT_H_RANGE, 4), 300.0)
    assert len(rows) == api.M.size * api.H.size == 20
    MM, HH = np.meshgrid(api.M, api.H)
    expected = {"M": MM, "H": HH, "theta_deg": np.degrees(api.theta), "r_b": api.r_b,
                "V_star": api.V_star, "x": api.x}
    for i, row in enumerate(rows):
        j, k = np.unravel_index(i, MM.shape)
        assert row["regime"] == api.regime[j, k], i
        for name, values in expected.items():
            v = float(values[j, k])
            if math.isnan(v):
                assert math.isnan(float(row[name])), (i, name)
            else:
                assert float(row[name]) == pytest.approx(v, **SAME), (i, name)
    assert len({row["regime"] for row in rows}) >= 2  # the grid crosses a regime boundary


def test_regime_map_cli_tolerances_are_the_api_defaults():
    # The CLI passes atol = 1e-2 rtol; the comparison above relies on that being MAP_ATOL.
    from continuum.model.regime_map import MAP_ATOL, MAP_RTOL

    assert MAP_ATOL == pytest.approx(1e-2 * MAP_RTOL, rel=1e-12)


def test_energy_equals_the_blister_at_level_1(run_cli):
    from continuum.fem.blister import Blister

    cli = _json(run_cli, "energy", "--x", "0.01")
    assert cli["level"] == 1
    problem = Blister(level=1)
    state, _ = problem.solve_to(0.01)
    problem.destroy()
    for key in ("f", "p", "h"):
        assert cli[key] == pytest.approx(getattr(state, key), rel=1e-10), key
    # and it is the Sneddon penny-crack limit f -> (3/4) x^2 to within the discretisation (x = 0.01
    # is still small: the finite-strain correction is below 1 %)
    assert cli["f"] == pytest.approx(0.75 * 0.01**2, rel=0.01)


@needs_table
def test_main_job_trends(run_cli, tmp_path):
    _json(run_cli, "run", "--out-dir", tmp_path / "out", "--n", "6", "--n-agarose", "6",
          cwd=tmp_path)
    rows = _rows(tmp_path / "out" / "contact_angle_vs_agarose.csv")
    curves = {}
    for row in rows:
        curves.setdefault((row["strain"], float(row["cells"])), []).append(
            (float(row["agarose_percent"]), float(row["theta_deg"])))
    assert sorted(curves) == [("mutant", 1e3), ("mutant", 1e4), ("wild_type", 1e3),
                              ("wild_type", 1e4)]
    for key, curve in curves.items():
        percent, theta = np.array(sorted(curve)).T
        assert percent[0] == pytest.approx(0.1) and percent[-1] == pytest.approx(3.0)
        # A stiffer gel flattens the biofilm: theta never rises with agarose, and across 0.1-3 %
        # it falls from a cavitation bulb (> 90 deg) to a flat lens (< 15 deg).
        assert np.all(np.diff(theta) <= 1e-9), (key, theta)
        assert theta[0] > 90.0 and theta[-1] < 15.0, (key, theta)
    for cells in (1e3, 1e4):
        wt, mutant = dict(curves[("wild_type", cells)]), dict(curves[("mutant", cells)])
        for percent in wt:
            if percent >= 0.5:
                # friction holds the wild type's front back: a taller biofilm than the mutant's
                assert mutant[percent] < wt[percent], (cells, percent)
