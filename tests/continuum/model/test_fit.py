"""Inverse problem (continuum/model/fit.py, biofilm fit): recovery, coverage, identifiability, I/O."""

import json
import math
import os

import numpy as np
import pytest

from continuum.model import fit
from continuum.model.energy_function import DEFAULT_TABLE

pytestmark = pytest.mark.skipif(not DEFAULT_TABLE.is_file(),
                                reason=f"the FEM table {DEFAULT_TABLE} is not shipped")

# A coarse design in the paper's range: 9 concentrations x 2 sizes x 2 strains = 36 biofilms.
PERCENTS = [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0]
CELLS = [1e3, 1e4]
# Truth away from the seed values (the first start), so the optimiser has to move.
R_I, GAMMA, ETA = 3e-6, 0.03, 5e12
TRUTH = np.log([R_I, GAMMA, ETA])
STRAINS = {"wt": ETA, "mutant": 0.0}


def synthetic(sigma_deg=0.0, seed=0, **kw):
    return fit.synthetic(PERCENTS, CELLS, r_i=R_I, Gamma=GAMMA, eta=STRAINS,
                         sigma_deg=sigma_deg, seed=seed, **kw)


def test_zero_noise_recovers_truth():
    res = fit.fit(synthetic(), fixed_eta={"mutant": 0.0})
    est = res.estimates
    assert est["r_i"] == pytest.approx(R_I, rel=1e-3)
    assert est["Gamma"] == pytest.approx(GAMMA, rel=1e-3)
    assert est["eta[wt]"] == pytest.approx(ETA, rel=1e-3)
    s = fit.summary(res)
    assert s["residual_deg"] < 1e-3
    assert s["identifiable"]["r_i_um"] and s["identifiable"]["Gamma_N_per_m"]
    assert s["identifiable"]["eta_Pa_s_per_m"] == {"wt": True, "mutant": "fixed"}
    # all three regimes are present in this design
    assert min(s["regimes"].values()) > 0


def test_coverage_of_95_percent_wald_intervals():
    """100 seeded data sets with 2-degree noise: the 95 % Wald intervals cover the truth 88-99 times
    and their mean half-width matches the spread of the estimates (t quantile x their s.d.).

    Measured: coverage 93, 96, 95 / 100 (r_i, Gamma, eta_wt); mean half-width / (1.96 s.d.) 1.04,
    1.12, 1.04 (the t quantile of ~33 dof is 3.7 % above 1.96; the s.d. of 100 estimates is itself
    uncertain by 7 %); bias of the mean log-estimate within 1 standard error.
    """
    est, half, hits = [], [], np.zeros(3, dtype=int)
    for seed in range(100):
        res = fit.fit(synthetic(2.0, seed), fixed_eta={"mutant": 0.0}, n_starts=1)
        lo, hi = np.log(res.lower), np.log(res.upper)
        hits += (lo <= TRUTH) & (TRUTH <= hi)
        est.append(res.p)
        half.append(0.5 * (hi - lo))
    est, half = np.array(est), np.array(half)
    spread = est.std(axis=0, ddof=1)
    ratio = half.mean(axis=0) / (1.96 * spread)
    print(f"coverage r_i, Gamma, eta_wt: {hits.tolist()} / 100; half-width / (1.96 sd): {ratio}")
    assert np.all((hits >= 88) & (hits <= 99)), hits
    assert np.all((ratio > 0.85) & (ratio < 1.25)), ratio
    assert np.all(np.abs(est.mean(axis=0) - TRUTH) < 3 * spread / 10)


def test_radii_enter_the_fit():
    data = synthetic(2.0, 1, radius=True, sigma_radius_rel=0.05)
    res = fit.fit(data, fixed_eta={"mutant": 0.0}, n_starts=1)
    assert res.jac.shape[0] == 2 * data.n
    assert np.all(res.identifiable)
    assert np.all((np.log(res.lower) <= TRUTH + 0.3) & (TRUTH - 0.3 <= np.log(res.upper)))


def test_friction_limited_only_is_reported_not_printed():
    """Wild type at 1.5-3 % agarose and large sizes: every biofilm friction-limited."""
    data = fit.synthetic([1.5, 2.0, 2.5, 3.0], [1e4, 3e4], eta={"wt": 2e12}, sigma_deg=1.0,
                         seed=2)
    res = fit.fit(data, n_starts=1)
    s = fit.summary(res)
    assert s["regimes"]["friction-limited"] == data.n
    assert s["eta_Pa_s_per_m"]["wt"] is not None and s["identifiable"]["eta_Pa_s_per_m"]["wt"]
    assert s["eta_Pa_s_per_m"]["wt"] == pytest.approx(2e12, rel=0.3)
    assert s["r_i_um"] is None and s["identifiable"]["r_i_um"] is False
    assert s["intervals"]["r_i_um"] is None
    assert any("friction-limited" in n for n in s["identifiable"]["notes"])
    assert s["identifiable"]["unconstrained_combinations"]
    # the constrained direction is (almost) eta alone
    combo = s["identifiable"]["constrained_combinations"]
    assert any(abs(c["exponents"]["eta[wt]"]) == 1.0 and abs(c["exponents"]["r_i"]) < 0.2
               for c in combo)


def test_bootstrap_is_seeded_and_covers_estimate():
    """40 residual-bootstrap refits: the percentile interval contains the estimate and the refits'
    spread matches the Wald standard deviation (measured s.d. ratio 0.88, 0.97, 0.90; the s.d. of
    40 samples is uncertain by 11 %); the first refits do not depend on how many follow."""
    data = synthetic(2.0, 4)
    wald = fit.fit(data, fixed_eta={"mutant": 0.0}, n_starts=1)
    a = fit.fit(data, fixed_eta={"mutant": 0.0}, n_starts=1, bootstrap=40, seed=7)
    b = fit.fit(data, fixed_eta={"mutant": 0.0}, n_starts=1, bootstrap=3, seed=7)
    np.testing.assert_array_equal(a.bootstrap_samples[:3], b.bootstrap_samples)
    assert "bootstrap" in a.interval_method
    np.testing.assert_array_equal(a.p, wald.p)
    assert np.all((a.lower < np.exp(a.p)) & (np.exp(a.p) < a.upper))
    ratio = a.bootstrap_samples.std(axis=0, ddof=1) / wald.sd
    assert np.all((ratio > 0.7) & (ratio < 1.3)), ratio


def test_predict_rows_matches_parameters_predict():
    from continuum.model import parameters

    for pct, eta in ((0.3, 2e12), (0.5, 2e12), (2.0, 2e12), (0.5, 0.0), (2.0, 0.0)):
        ref = parameters.predict(pct, eta, cells=1e4)
        theta, r_b = fit.predict_rows(parameters.agarose_modulus(pct),
                                      1e4 * parameters.CELL_VOLUME, eta, parameters.R_I_SEED,
                                      parameters.GAMMA_SEED)
        assert math.degrees(theta[0]) == pytest.approx(ref["theta_deg"], rel=1e-4, abs=1e-4)
        assert r_b[0] * 1e6 == pytest.approx(ref["r_b_um"], rel=1e-5)


# --------------------------------------------------------------------------- CSV and CLI
def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def good_csv(tmp_path, radius=False):
    data = synthetic(2.0, 3)
    lines = ["# synthetic", "agarose_percent,volume_um3,theta_deg,r_b_um,group"]
    rb = data.r_b if not radius else synthetic(2.0, 3, radius=True, sigma_radius_rel=0.05).r_b
    for i in range(data.n):
        # float(): under numpy 2 the repr of a numpy scalar is 'np.float64(...)'
        r = f"{float(rb[i]) * 1e6!r}" if radius and i % 2 else ""
        lines.append(f"{float(data.agarose_percent[i])!r},{float(data.volume[i]) * 1e18!r},"
                     f"{math.degrees(data.theta[i])!r},{r},{data.group[i]}")
    return write(tmp_path, "\n".join(lines) + "\n")


def test_read_csv_units_and_cells(tmp_path):
    path = write(tmp_path, "mu_kPa,cells,cell_density_per_um3,contact_angle_deg,strain\n"
                           "1.5,1000,0.25,80,A\n65,1e4,0.25,10,B\n")
    d = fit.read_csv(path)
    np.testing.assert_allclose(d.mu, [1.5e3, 65e3])
    np.testing.assert_allclose(d.volume, [4000e-18, 4e4 * 1e-18])
    np.testing.assert_allclose(np.degrees(d.theta), [80, 10])
    assert d.groups == ["A", "B"] and np.all(np.isnan(d.r_b))


@pytest.mark.parametrize("text, message", [
    ("agarose_percent,volume_um3,theta_deg\n0.5,1e4,80\n1,abc,30\n", "row 3"),
    ("agarose_percent,volume_um3,theta_deg\n0.5,1e4,80\n1,1e4\n", "row 3"),
    ("agarose_percent,volume_um3,theta_deg\n0.5,1e4,190\n", "row 2"),
    ("agarose_percent,volume_um3,theta_deg\n0.5,-1,80\n", "row 2"),
    ("agarose_percent,volume,theta_deg\n0.5,1e4,80\n", "no unit"),
    ("volume_um3,theta_deg\n1e4,80\n", "agarose_percent"),
    ("agarose_percent,volume_um3,theta_deg\n", "no data rows"),
])
def test_read_csv_errors_name_the_row(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        fit.read_csv(write(tmp_path, text))


def test_parse_groups():
    from biofilm.cli.fit import parse_groups

    assert parse_groups("wt,dA:0,x:frictionless,y:2e12") == {"wt": None, "dA": 0.0, "x": 0.0,
                                                             "y": 2e12}
    with pytest.raises(ValueError):
        parse_groups("wt:-1")
    with pytest.raises(ValueError):
        parse_groups("wt,wt")


def test_cli_json_and_files(tmp_path, run_cli):
    data = good_csv(tmp_path, radius=True)
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("fit", data, "--groups", "wt,mutant:0", "--starts", "1",
                                   "--out", str(out), "--json")
    assert code == 0, stderr
    s = json.loads(stdout)
    for key in ("r_i_um", "Gamma_N_per_m", "eta_Pa_s_per_m", "intervals", "residual_deg",
                "identifiable"):
        assert key in s
    assert s["eta_Pa_s_per_m"]["mutant"] == 0.0
    assert s["n_radii"] == 18
    assert 0.5 < s["r_i_um"] / (R_I * 1e6) < 2
    assert s["intervals"]["r_i_um"][0] < s["r_i_um"] < s["intervals"]["r_i_um"][1]
    assert sorted(os.listdir(out)) == ["fit.csv", "fit.json", "fit.png"]
    assert json.loads((out / "fit.json").read_text())["r_i_um"] == s["r_i_um"]
    rows = [ln for ln in (out / "fit.csv").read_text().splitlines() if not ln.startswith("#")]
    assert rows[0].startswith("row,group,agarose_percent") and len(rows) == 37


def test_cli_malformed_row_writes_nothing(tmp_path, run_cli):
    data = write(tmp_path, "agarose_percent,volume_um3,theta_deg,group\n0.5,1e4,80,wt\n"
                           "1,1e4,thirty,wt\n")
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("fit", data, "--out", str(out), "--json")
    assert code == 2 and stdout == ""
    assert stderr.strip().count("\n") == 0 and stderr.startswith("error: ") and "row 3" in stderr
    assert not out.exists()


def test_cli_unknown_group_is_an_error(tmp_path, run_cli):
    data = good_csv(tmp_path)
    out = tmp_path / "out"
    code, _, stderr = run_cli("fit", data, "--groups", "nosuch:0", "--out", str(out))
    assert code == 2 and "nosuch" in stderr and not out.exists()


def test_modulus_input_and_outputs(tmp_path):
    """mu instead of agarose: fit, then the three files (figure on a modulus axis)."""
    src = synthetic(2.0, 5)
    data = fit.make_dataset(np.degrees(src.theta), src.volume, mu=src.mu, group=src.group)
    res = fit.fit(data, fixed_eta={"mutant": 0.0}, n_starts=1)
    # same data by another route: equal to the optimiser's tolerance (1.2e-8 seen on Debian 13)
    np.testing.assert_allclose(res.p, fit.fit(src, fixed_eta={"mutant": 0.0}, n_starts=1).p,
                               rtol=1e-6)
    files = fit.write_outputs(res, str(tmp_path / "o"), draws=10)
    assert all(os.path.getsize(p) > 0 for p in files.values())
    assert not [f for f in os.listdir(tmp_path / "o") if f.startswith(".tmp-")]
    saved = json.loads(open(files["json"]).read())
    assert saved["identifiable"]["r_i_um"] is True and saved["n_biofilms"] == 36
