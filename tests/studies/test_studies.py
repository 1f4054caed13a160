"""Every study's ``--quick`` mode, run in-process into tmp_path, and one physical number it produces.

Like a gallery of examples that must keep running, but each test also asserts a result that the
physics fixes and a wrong model would miss. Quick-run times (2-core VM, shared, load ~7) are in the
comments; every one is under 30 s, so none is marked slow (the two FE studies run serially here).
"""

import math

import numpy as np
import pytest


def _run(module, tmp_path, *extra):
    return module.main(["--quick", "--out-dir", str(tmp_path), *extra])


def _run_with_outputs(module, tmp_path, stem):
    """The quick run, its figure and CSV written, and its JSON the returned dict."""
    import json

    result = _run(module, tmp_path)
    for suffix in (".png", ".csv"):
        assert (tmp_path / (stem + suffix)).stat().st_size > 0
    with open(tmp_path / (stem + ".json")) as fh:
        assert json.load(fh) == json.loads(json.dumps(result))
    return result


@pytest.mark.parametrize("name", ["energy_function", "regime_map", "contact_angle_vs_agarose",
                                  "ode_convergence", "fit_example", "cohesive_vs_energy_model",
                                  "delamination_bifurcation", "agents_vs_continuum",
                                  "fe_regime_map", "agent_regimes", "agent_regime_map"])
def test_every_study_prints_help_without_running(name, capsys):
    import importlib

    module = importlib.import_module(f"studies.{name}")
    with pytest.raises(SystemExit) as stop:
        module.main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "--out-dir" in out and "--quick" in out


def test_energy_function_small_x_limit(tmp_path):
    # ~1 s. Sneddon: f -> 3/4 x^2 as x -> 0; the table's first point is 7.7e-6 from it
    # (docs/energy-function.md), so 1e-4 is the target of the table, not a loose bound.
    from studies import energy_function as study

    out = _run(study, tmp_path)
    assert (tmp_path / "energy_function.png").stat().st_size > 0
    assert out["f_over_x2_at_x_min"] == pytest.approx(0.75, abs=1e-4)


def test_regime_map_delamination_exponent(tmp_path):
    # ~3 s. H = 0, M = 1e3: r_b ~ V^(2/5) once x = V / r_b^3 >> 1, from F ~ c x^(1/2) in
    # M F r_b = 1; the last decade (V = 1e4 ... 1e5, x ~ 1e3) gives 0.400012 (the -d of
    # F = c x^(1/2) - d is 2 % of F there and bends the slope by about 1e-5).
    from studies import regime_map as study

    out = _run(study, tmp_path)
    assert (tmp_path / "regime_map.csv").stat().st_size > 0
    delamination = next(v for k, v in out["slopes"].items() if k.startswith("delamination"))
    assert delamination["slope_last_decade"] == pytest.approx(0.4, abs=1e-4)


def test_contact_angle_falls_with_agarose_and_mutant_is_flatter(tmp_path):
    # ~2 s. A stiffer gel (more agarose) flattens the biofilm; without basal friction the mutant
    # spreads further at 2 % agarose, i.e. a smaller contact angle than the wild type (measured
    # 9.2 / 5.8 / 4.7 deg against 14.1 / 15.3 / 17.0 deg at 1e3 / 1e4 / 3e4 cells).
    from studies import contact_angle_vs_agarose as study

    out = _run(study, tmp_path)
    assert out["compare_percent"] == pytest.approx(2.0)
    curves = out["curves"]
    for curve in curves.values():
        assert np.all(np.diff(curve["theta_deg"]) <= 1e-9), curve["strain"]
        assert curve["theta_first_deg"] > 90.0 > curve["theta_last_deg"]
    for cells in (1e3, 1e4, 3e4):
        wt, mutant = curves[f"wild_type_{cells:g}"], curves[f"mutant_{cells:g}"]
        assert mutant["theta_compare_deg"] < wt["theta_compare_deg"] - 1.0


def test_ode_convergence_euler_is_first_order(tmp_path):
    # ~3 s. Forward Euler in V: the error of r_b halves with the step (orders 1.001, 1.001, 1.000).
    from studies import ode_convergence as study

    out = _run(study, tmp_path)
    (case,) = out["cases"].values()
    assert case["euler_orders"][-1] == pytest.approx(1.0, abs=0.01)


def test_fit_example_recovers_gamma(tmp_path):
    # ~5 s. 20 synthetic biofilms with 2-degree noise: the 95 % interval of Gamma contains the
    # true 0.02 N/m ([0.0182, 0.0209] measured), and is informative (narrower than +-20 %).
    from studies import fit_example as study

    out = _run(study, tmp_path)
    lo, hi = out["summary"]["intervals"]["Gamma_N_per_m"]
    true = out["truth"]["Gamma"]
    assert lo < true < hi
    assert hi - lo < 0.4 * true


def test_cohesive_approaches_energy_model_at_the_strongest_interface(tmp_path):
    # ~12 s serial (two FE paths to V = 1.5). At sigma_max = 1.4 mu, l_c = 0.1 r_i and the
    # cohesive r_b(1.5) is 3.2 % below the Griffith r_b of the energy model (1.737 r_i).
    from studies import cohesive_vs_energy_model as study

    out = _run(study, tmp_path)
    strongest = max(out["cases"].values(), key=lambda c: c["sigma_max"])
    assert strongest["V"] == pytest.approx(1.5)
    assert strongest["r_b"] == pytest.approx(strongest["r_b_energy_model"], rel=0.05)


def test_fe_regime_map_agrees_with_eq_14_on_its_quick_points(tmp_path):
    # ~25 s serial (two FE paths to V = 3): a pinned cavitating point and a friction-limited one
    # (friction fraction 0.9 at V = 3 in eq. (14)); the FE exponent there follows eq. (14)'s.
    from studies import fe_regime_map as study

    out = _run(study, tmp_path)
    assert out["agree"] == out["points"] == 2
    rows = {(r["M"], r["H"]): r for r in out["rows"]}
    pinned, friction = rows[(0.01, 1e-3)], rows[(10.0, 10.0)]
    assert pinned["regime"] == "cavitation" and pinned["r_b"] == 1.0
    assert friction["regime"] == "friction-limited"
    assert friction["exponent"] == pytest.approx(friction["exponent_ode"], abs=0.05)
    assert friction["max_energy_balance_error"] < 0.01
    assert (tmp_path / "fe_regime_map.png").stat().st_size > 0


def test_delamination_bifurcation_energy_balance(tmp_path):
    # ~22 s serial (four FE paths to V = 3). Work of the pressure = gel energy + interface energy
    # + energy released in stepped-over jumps, to the step control's tolerance 2e-3 of the work,
    # on the uniform, the tough-edge (two jumps) and the random-toughness paths.
    from studies import delamination_bifurcation as study

    out = _run(study, tmp_path)
    errors = [r["max_energy_balance_error"] for r in out["initiation"]]
    errors += out["random"]["max_energy_balance_error"]
    assert len(errors) == 4
    assert max(errors) < 2e-3
    assert all(math.isclose(r["V_final"], 3.0, rel_tol=1e-9) for r in out["initiation"])


def test_agents_vs_continuum_quick(tmp_path):
    # ~10 s. 3 generations: 8 cells, V = 0.28 r_i^3, below both gels' onset volumes, so the
    # continuum interface is still pinned at the defect edge (r_b = r_i) while the agents' colony
    # is a dome of 8 cells on either gel.
    import json

    from studies import agents_vs_continuum as study

    result = _run(study, tmp_path)
    for name in ("agents_vs_continuum.png", "agents_vs_continuum.csv"):
        assert (tmp_path / name).stat().st_size > 0
    with open(tmp_path / "agents_vs_continuum.json") as fh:
        assert json.load(fh) == json.loads(json.dumps(result))
    for name in study.GELS:
        gel = result["gels"][name]
        assert gel["cells"] == 2 ** study.QUICK_GENERATIONS
        assert 0.0 < gel["agents"]["theta_deg"] < 180.0
        assert gel["continuum"]["r_b_over_ri"] == pytest.approx(1.0, abs=1e-9)
        # the reference reads the f table of the gel's own nu = 1/4; on the incompressible one the
        # pinned dome is 0.4 deg flatter (measured 15.42 against 14.98 deg, h(1/4) > h(1/2) here)
        assert (gel["nu"], gel["f_table"]) == (0.25, "f_table_nu0.25.csv")
        assert gel["continuum_incompressible"]["r_b_over_ri"] == pytest.approx(1.0, abs=1e-9)
        assert gel["continuum"]["theta_deg"] > gel["continuum_incompressible"]["theta_deg"] + 0.2
        # the cohesive finite-element reference with the agents' interface law (same Gamma via M,
        # strength 2 Gamma / u_c in units of mu, nu = 1/4, H) ran over the agents' volumes and is
        # pinned at the defect edge too, like eq. (14) before its onset
        fe = gel["cohesive_fe"]
        assert not fe["failed"] and fe["error"] is None
        assert fe["settings"]["sigma_max_over_mu"] == pytest.approx(gel["sigma_max_over_mu"], rel=1e-12)
        assert fe["settings"]["nu"] == 0.25 and fe["settings"]["H"] == gel["H"]
        assert fe["V_reached_over_ri3"] == pytest.approx(gel["V_final_over_ri3"], rel=1e-9)
        assert fe["r_b_over_ri"] >= 1.0 - 1e-12
        assert fe["r_b_over_ri"] == pytest.approx(gel["continuum"]["r_b_over_ri"], abs=1e-9)
    # the FE dome against eq. (14) at V = 0.279 r_i^3 (measured 2026-12-21): the soft gel's strong
    # interface (26 mu) acts as a bonded face, 15.36 against 15.42 deg; under the stiff gel's weak
    # one (0.62 mu) the dome is 1.32 deg flatter (14.08 against 15.41), likely the interface opening
    # elastically beyond r_i so that part of V lies outside the defect (not separated by a run)
    soft, stiff = result["gels"]["soft"], result["gels"]["stiff"]
    assert soft["cohesive_fe"]["theta_deg"] == pytest.approx(soft["continuum"]["theta_deg"], abs=0.3)
    assert (stiff["continuum"]["theta_deg"] - 2.0 < stiff["cohesive_fe"]["theta_deg"]
            < stiff["continuum"]["theta_deg"] - 0.5)


def test_agent_regimes_quick(tmp_path):
    # ~16 s. 3 generations (8 cells, V up to 0.28 r_i^3): every point is still pinned at the defect
    # edge in both references, so the two continuum models must agree where the agents are not
    # yet compared: on the 0.2 % gel's strong interface (308 mu, level-0 base cells) the FE dome is
    # eq. (14)'s within 0.3 deg (measured 15.63 against 15.43 deg at V = 0.279 r_i^3), under the
    # 2 % gel's weak one (0.62 mu) 0.5-2 deg flatter, as in the agents_vs_continuum quick test.
    from studies import agent_regimes as study

    result = _run_with_outputs(study, tmp_path, "agent_regimes")
    points = result["points"]
    assert set(points) == set(study.POINTS) and result["seeds"] == [1]
    assert points["cavitation"]["M"] < 0.1 and points["delamination"]["H"] == 0.0
    assert points["friction"]["H"] == pytest.approx(10.0 * points["cavitation"]["H"], rel=1e-12)
    for name, p in points.items():
        assert p["cells"] == [2 ** study.QUICK_GENERATIONS]
        fe = p["cohesive_fe"]
        assert not fe["failed"] and fe["settings"]["nu"] == 0.25
        np.testing.assert_allclose(fe["r_b_over_ri"], 1.0, atol=1e-9)
        np.testing.assert_allclose(p["eq14"]["r_b_over_ri"], 1.0, atol=1e-9)
        assert set(p["checks"]) >= {"r_b_within_20_percent_of_fe", "theta_within_15_deg_of_fe"}
    cav = points["cavitation"]
    assert cav["cohesive_fe"]["h_min"] == pytest.approx(0.08)
    np.testing.assert_allclose(cav["cohesive_fe"]["theta_deg"], cav["eq14"]["theta_deg"], atol=0.3)
    stiff = points["delamination"]
    assert (stiff["eq14"]["theta_deg"][-1] - 2.0 < stiff["cohesive_fe"]["theta_deg"][-1]
            < stiff["eq14"]["theta_deg"][-1] - 0.5)


def test_agent_regime_map_quick(tmp_path):
    # ~8 s. 3 generations (8 cells, V = 0.28 r_i^3): no gel-glass bond has broken under either gel,
    # and eq. (14) is pinned there too (its onset is V* = 0.48 on the 2 % gel), so both points are
    # cavitation in both models.
    from studies import agent_regime_map as study

    result = _run_with_outputs(study, tmp_path, "agent_regime_map")
    rows = result["rows"]
    assert [r["cells"] for r in rows] == [8, 8]
    assert [r["regime"] for r in rows] == [r["regime_eq14"] for r in rows] == ["cavitation"] * 2
    assert rows[0]["M"] < 0.02 < 7.0 < rows[1]["M"]
    assert rows[0]["H"] == pytest.approx(0.135, rel=1e-12) and result["agree"] == 2


@pytest.mark.parametrize("M, H, expected", [(7.756, 1.35, "friction-limited"),
                                            (7.756, 0.0135, "delamination"),
                                            (1.194, 0.135, "friction-limited"),
                                            (0.0155, 1.35, "cavitation")])
def test_agent_regime_rule_from_kinematics_matches_eq_14(M, H, expected):
    # The agents' rule reads the friction fraction from the path alone, X = H r_b dr_b/d ln V and
    # phi = X / (1 + X); on eq. (14)'s own path that is 1 - 1 / (M F r_b), the definition. A wrong
    # power of r_b or a missing H would put phi off by far more than the fit's 0.03.
    from continuum.model import growth
    from continuum.model.energy_function import load_default
    from studies.agent_regime_map import classify_path

    ode = growth.integrate(H, M, 95.0, ef=load_default(nu=0.25))
    late = ode.V >= 1.0
    regime, phi, r_b, slope = classify_path(H, ode.V[late], ode.r_b[late], ode.r_b[-1])
    assert regime == str(ode.regime[-1]) == expected
    assert phi == pytest.approx(float(ode.friction_fraction[-1]), abs=0.03)
    assert r_b == pytest.approx(float(ode.r_b[-1]), rel=0.01)
