"""Cohesive-zone delamination (continuum.fem.cohesive): energy balance, limits, irreversibility, CLI."""

import json
import math
import os

import pytest

from continuum.fem.cohesive import (CohesiveBlister, cohesive_length, default_settings, delaminate,
                                    fracture_energy, trajectory, volume_path)
from continuum.model.energy_function import load_default


@pytest.fixture(scope="module")
def stiff_path():
    """M = 10, sigma_max = mu, level 0, grown past the onset of delamination to V = 1.5 r_i^3."""
    out = []
    result = delaminate(10.0, 1.5, sigma_max=1.0, level=0, per_decade=6, problem_out=out)
    return result, out[0]


def test_fracture_energy_is_the_definition_of_M():
    assert fracture_energy(10.0) == pytest.approx(3.0 / (20.0 * math.pi), rel=1e-15)


def test_energy_balance_along_the_path(stiff_path):
    result, _ = stiff_path
    assert result.samples[-1].r_b > 1.2  # the front has moved: the balance includes dissipation
    # Measured on this path (level 0, grading 0.5): 8.9e-4 at most, just after the onset and at the
    # first step; the Hermite quadrature of W leaves O(dV^5) per step.
    for sample in result.samples:
        assert sample.energy_balance_error < 2e-3, sample


def test_dissipation_is_gamma_times_the_delaminated_area(stiff_path):
    # Griffith: the broken ring costs Gamma pi (r_b^2 - 1); the process zone ahead of r_b adds a
    # part of Gamma over its area, so the ratio lies a little above one.
    result, _ = stiff_path
    last = result.samples[-1]
    griffith = fracture_energy(10.0) * math.pi * (last.r_b**2 - 1.0)
    ahead = fracture_energy(10.0) * math.pi * ((last.r_b + last.process_zone) ** 2 - 1.0)
    assert griffith < last.dissipated < ahead


def test_default_mesh_grading_matches_the_finer_grading(stiff_path):
    # The default mesh grows its cells twice as fast away from the base as grading 0.25; that
    # shortcut must not move the path: r_b, U_e, p and h within 2e-3 (grading 1.0 misses p by 2.8e-3).
    result, _ = stiff_path
    finer = delaminate(10.0, 1.5, sigma_max=1.0, level=0, per_decade=6, grading=0.25)
    assert result.dofs < 0.7 * finer.dofs
    a, b = result.samples[-1], finer.samples[-1]
    assert a.r_b > 1.2
    for name in ("r_b", "U_e", "p", "h"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=2e-3), name


def test_before_onset_the_gel_tends_to_the_clamped_blister_as_sigma_grows():
    # r_b = r_i, so x = V. The intact interface has the compliance 1/K0 = 4 delta_c / (27 sigma_max)
    # ~ Gamma / sigma_max^2, which softens the gel near the tip: the stored energy lies below f(x) of
    # the clamped energy model and must approach it as sigma_max grows (K0 ~ sigma_max^2).
    ef = load_default()
    deficits = []
    for sigma in (1.0, 2.0):
        problem = CohesiveBlister(10.0, sigma_max=sigma, r_fine=2.0, level=0)
        samples = trajectory(problem, [0.01, 0.03])
        assert all(s.r_b == 1.0 for s in samples)
        s = samples[-1]
        deficits.append(1.0 - (s.U_e + s.interface_energy) / float(ef.f(s.V)))
    assert 0.0 < deficits[1] < deficits[0] < 0.1
    assert deficits[1] < 0.6 * deficits[0]


def test_interface_does_not_heal_on_unloading(stiff_path):
    result, problem = stiff_path
    last = result.samples[-1]
    work_before = problem.work
    problem.solve_to(0.6 * last.V, max_step_ratio=1.25)
    r_b, _ = problem.front()
    U_e, interface, dissipated = problem.energies()
    assert r_b == pytest.approx(last.r_b, abs=1e-12)
    # nothing dissipated or restored (measured: 1.4e-5, the history's nodal interpolation)
    assert dissipated == pytest.approx(last.dissipated, rel=5e-5)
    assert problem.work < work_before  # the gel pushed the biofilm back: negative work
    assert abs(problem.work - U_e - interface) < 2.5e-3 * problem.work  # measured 1.14e-3


def test_relax_to_reaches_the_newton_equilibrium_on_a_stable_path():
    # Where a plain Newton step exists, the damped pseudo-time relaxation used to cross
    # snap-throughs must end at an equilibrium next to Newton's, without healing. Not the same one:
    # damage admits equilibria in which part of the process zone has unloaded elastically (the
    # damped pseudo-steps hold the interface back, so some of it unloads), and those arrest the
    # front a little earlier (here 0.4 % of r_b, 7 % of a base cell, pressure 3 % higher, while
    # Newton's equilibrium is the same to 1e-11 for load steps of 1 % and 25 %).
    ends = []
    for relax in (False, True):
        problem = CohesiveBlister(10.0, sigma_max=1.0, r_fine=2.5, level=0)
        trajectory(problem, volume_path(1.0, 0.1, 4))
        r_start = problem.front()[0]
        assert r_start > 1.05  # delaminating: the history matters
        if relax:
            assert problem.relax_to(1.2) >= 1
        else:
            problem.solve_to(1.2, max_step_ratio=1.25)
        ends.append((problem.front()[0], float(problem.P.value), problem.energies()[2]))
    (r_newton, p_newton, d_newton), (r_relax, p_relax, d_relax) = ends
    assert r_newton - r_start > 0.1  # the front moved by more than a cell
    assert abs(r_relax - r_newton) < 0.1 * problem.h_min
    assert p_relax == pytest.approx(p_newton, rel=0.05)
    assert d_relax == pytest.approx(d_newton, rel=0.02)


def test_small_M_cavitates_like_the_clamped_blister():
    # M = 0.2 (soft gel, tough interface): the energy model's onset is far beyond V = 4, so the front
    # must stay at the defect edge while the bulb grows, and with a strong, stiff interface
    # (sigma_max = 100 mu, K0 = 1.6e4 mu / r_i) the bulb is the clamped blister's: apex height
    # h(x = V) of the shipped table. Nothing breaks, so the process zone is not resolved (h_min).
    problem = CohesiveBlister(0.2, sigma_max=100.0, r_fine=3.0, h_min=0.04)
    samples = trajectory(problem, volume_path(4.0, 0.1, 2), max_step_ratio=1.5)
    assert all(s.r_b == 1.0 for s in samples)
    h_clamped = float(load_default().h(4.0))
    assert samples[-1].h == pytest.approx(h_clamped, rel=0.03)


def test_default_settings_follow_the_regime_of_M():
    # M = 10 (delamination from V = 0.4): the measured defaults (strength mu, Taylor-Hood, level rule).
    ref = default_settings(10.0)
    assert (ref["sigma_max"], ref["pressure"]) == (1.0, "continuous")
    l_ref = cohesive_length(fracture_energy(10.0), 1.0)
    assert ref["h_min"] == pytest.approx(l_ref / 2.5)
    # M = 100: the same cohesive length and mesh (strength mu would need cells of l_c / 2.5 = 0.0076).
    large = default_settings(100.0)
    assert large["pressure"] == "continuous" and large["sigma_max"] < 1.0
    assert cohesive_length(fracture_energy(100.0), large["sigma_max"]) == pytest.approx(l_ref, rel=1e-12)
    assert large["h_min"] == pytest.approx(ref["h_min"], rel=1e-12)
    # Small M (cavitation: the energy model's onset is V* = 1.8e3 at M = 0.01): an interface far
    # stronger than the cavity pressure the bulb reaches (plateau 5/2 mu, 3.4 mu at V = 1e3), with
    # the cohesive length and the base cells of the M = 10 path, and the dg0 pressure for the long
    # cavitation path.
    small = default_settings(0.01)
    assert small["sigma_max"] > 5 * 3.4
    assert cohesive_length(fracture_energy(0.01), small["sigma_max"]) == pytest.approx(l_ref, rel=1e-12)
    assert small["h_min"] == pytest.approx(ref["h_min"], rel=1e-12)
    assert small["pressure"] == "dg0"
    assert sorted(small["defaulted"]) == ["h_min", "opened", "pressure", "sigma_max"]
    # Intermediate M: stronger than mu, the dg0 pressure and the C1 opened indicator where the path
    # leaves a cavitated bulb (1 < V* <= 50; V* = 24 at M = 0.1); Taylor-Hood from M ~ 2 on.
    assert [default_settings(M)["pressure"] for M in (0.1, 1.0, 3.0)] == ["dg0", "dg0", "continuous"]
    # ... and dg1 for a nearly incompressible gel on the long cavitation path (V* > 50) only
    assert [default_settings(M, nu=0.49)["pressure"] for M in (0.01, 0.1, 10.0)] == [
        "dg1", "dg0", "continuous"]
    assert default_settings(0.01, nu=0.45, H=1.0)["pressure"] == "dg1"
    assert default_settings(0.01, nu=0.25)["pressure"] == "dg0"
    # ... and dg0 on the strongly friction-limited paths (H >= 1) at every M
    assert [default_settings(10.0, H=H)["pressure"] for H in (0.0, 0.316, 1.0, 100.0)] == [
        "continuous", "continuous", "dg0", "dg0"]
    assert 1.0 < default_settings(1.0)["sigma_max"] < default_settings(0.1)["sigma_max"]
    # ... at 0.4 of the M = 10 rule's strength there: a process zone 1 / 0.4^2 longer, on cells of
    # H_LEVEL0 = 0.08 r_i
    bulb = default_settings(0.1)
    assert cohesive_length(fracture_energy(0.1), bulb["sigma_max"]) == pytest.approx(l_ref / 0.16,
                                                                                     rel=1e-12)
    assert bulb["h_min"] == pytest.approx(0.08, rel=1e-12)
    assert [default_settings(M)["opened"] for M in (0.01, 0.1, 1.0, 3.0, 10.0, 100.0)] == [
        "damage", "energy", "energy", "damage", "damage", "damage"]
    # ... and under strong friction without a bulb the debonded area friction resists
    assert [default_settings(M, H=100.0)["opened"] for M in (0.01, 0.1, 10.0, 100.0)] == [
        "damage", "energy", "area", "area"]
    assert [default_settings(10.0, H=H)["opened"] for H in (1e-3, 5.6, 10.0)] == [
        "damage", "damage", "area"]
    assert [default_settings(100.0, H=H)["opened"] for H in (0.0, 1e-3, 5.6)] == [
        "damage", "area", "area"]
    # Whatever the caller sets is kept.
    mine = default_settings(0.01, sigma_max=300.0, pressure="continuous", h_min=0.04, opened="softening")
    assert mine == {"sigma_max": 300.0, "pressure": "continuous", "h_min": 0.04, "opened": "softening",
                    "defaulted": []}


def test_cli_small_M_cavitates_with_the_defaults(run_cli, tmp_path):
    # M = 0.01 with nothing but the defaults: with the old ones (sigma_max = mu, Taylor-Hood) Newton
    # stopped at V ~ 20 (dg0: V ~ 1.1). The front must stay pinned at the defect edge (cavitation,
    # eq. (14) at small M) while the bulb grows past a hemisphere at the cavity's pressure plateau.
    code, out, err = run_cli("delaminate", "--M", "0.01", "--V-max", "30", "--per-decade", "4",
                             "--json", cwd=tmp_path)
    assert code == 0, err
    summary = json.loads(out)
    assert set(summary["defaults"]) == {"sigma_max", "pressure", "h_min", "opened"}
    assert summary["pressure"] == "dg0" and summary["sigma_max"] == summary["defaults"]["sigma_max"]
    assert summary["r_b"] == 1.0 and summary["V_star"] is None
    assert summary["theta_deg"] > 120.0
    assert 2.5 < summary["p"] < 3.4
    assert summary["max_energy_balance_error"] < 1e-3
    assert summary["jumps_stepped_over"] == [] and summary["snaps_crossed"] == []
    assert summary["newton_cycles_accepted"] == 0


def test_compressible_gel_cavitates_with_the_defaults():
    # M = 0.01 at nu = 0.49: on dg0 Newton found no equilibrium past V = 17.3 (the crack-tip cell of
    # the defect edge); the default dg1 must carry the bulb past a hemisphere with the front pinned,
    # at the cavity pressure of the dg0 path where that one completes (nu = 0.45: within 0.4 %
    # at V = 394.6 when measured), and its energy balanced.
    stiff = delaminate(0.01, 30.0, nu=0.49, per_decade=4)
    assert stiff.pressure == "dg1" and stiff.newton_failures == 0
    assert stiff.samples[-1].r_b == 1.0 and stiff.V_star is None
    assert stiff.samples[-1].theta_deg > 120.0 and 2.5 < stiff.samples[-1].p < 3.4
    assert max(s.energy_balance_error for s in stiff.samples if s.work > 0) < 1e-2
    on_dg1 = delaminate(0.01, 30.0, nu=0.45, per_decade=4)
    on_dg0 = delaminate(0.01, 30.0, nu=0.45, per_decade=4, pressure="dg0")
    assert on_dg1.pressure == "dg1"
    assert on_dg1.samples[-1].p == pytest.approx(on_dg0.samples[-1].p, rel=5e-3)
    assert on_dg1.samples[-1].h == pytest.approx(on_dg0.samples[-1].h, rel=5e-3)


@pytest.mark.slow
def test_lens_after_a_bulb_runs_to_the_end_with_the_defaults():
    # M = 0.1: a cavitated bulb to V ~ 30, then a lens. With l_c = 0.19 r_i Newton cycled at the
    # front and the path stopped at V = 761.6 (exit 3); the default strength of the bulb range
    # (l_c = 1.19 r_i) must carry it to V = 1e3 without one failed solve or snap crossing, on the
    # delamination branch of the energy model (r_b 5.7 % below it at V = 1e3 when measured; the
    # gap is O(l_c / r_b)), its exponent over the last decade near the model's (0.505 there, on its
    # way down to 2/5; the cohesive path, which left the edge later, 0.557 when measured).
    result = delaminate(0.1, 1e3)
    assert result.newton_failures == 0 and result.snaps == [] and result.cycled == []
    from continuum.model.growth import quasi_static_radius

    r_model = quasi_static_radius(1e3, 0.1)
    assert 0.9 * r_model < result.samples[-1].r_b < r_model
    model_slope = math.log(r_model / quasi_static_radius(1e2, 0.1)) / math.log(10.0)
    assert abs(result.slope(1.0) - model_slope) < 0.08
    assert result.regime()[0] == "delamination"
    assert max(abs(s.energy_balance_error) for s in result.samples if s.work > 0) < 1e-2


def test_cli_explicit_settings_override_the_defaults(run_cli, tmp_path):
    code, out, err = run_cli("delaminate", "--M", "0.01", "--V-max", "0.05", "--per-decade", "2",
                             "--sigma-max", "50", "--pressure", "continuous", "--h-min", "0.1",
                             "--opened", "damage", "--json", cwd=tmp_path)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["defaults"] == {}
    assert (summary["sigma_max"], summary["pressure"], summary["h_min"]) == (50.0, "continuous", 0.1)
    code, out, err = run_cli("delaminate", "--M", "0.01", "--V-max", "0.05", "--per-decade", "2",
                             "--sigma-max", "50", "--json", cwd=tmp_path)
    assert code == 0, err
    summary = json.loads(out)
    assert set(summary["defaults"]) == {"pressure", "h_min", "opened"} and summary["sigma_max"] == 50.0
    assert summary["pressure"] == "dg0"
    # l_c = 4 Gamma / 50^2 at M = 0.01 is 0.076 r_i: the level rule puts l_c / 2.5 per cell
    assert summary["h_min"] == pytest.approx(4 * fracture_energy(0.01) / 50.0**2 / 2.5, rel=1e-9)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="M must be"):
        CohesiveBlister(-1.0)
    with pytest.raises(ValueError, match="sigma_max must be"):
        CohesiveBlister(1.0, sigma_max=0.0)
    with pytest.raises(ValueError, match="opened must be one of"):
        CohesiveBlister(1.0, opened="sometimes")
    with pytest.raises(ValueError, match="grading must lie in"):
        CohesiveBlister(1.0, grading=1.5)


@pytest.mark.parametrize("args, message", [
    (["--M", "-1"], "M must be"),
    (["--M", "1", "--sigma-max", "-2"], "sigma_max must be"),
    (["--M", "1", "--nu", "0.7"], "nu must be"),
    (["--M", "1", "--out", "traj.txt"], "--out must name a .csv"),
    (["--M", "1", "--grading", "0"], "grading must be"),
])
def test_cli_bad_input_exit_2(run_cli, tmp_path, args, message):
    code, out, err = run_cli("delaminate", *args, "--V-max", "0.1", "--json", cwd=tmp_path)
    assert code == 2
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
    assert os.listdir(tmp_path) == []


@pytest.mark.mpi
def test_cli_same_under_mpirun_2(run_cli, tmp_path):
    args = ("delaminate", "--M", "10", "--V-max", "0.9", "--level", "0", "--per-decade", "4",
            "--json")
    code1, out1, err1 = run_cli(*args, "--out", str(tmp_path / "serial.csv"))
    code2, out2, err2 = run_cli(*args, "--out", str(tmp_path / "mpi.csv"), ranks=2)
    assert code1 == 0, err1
    assert code2 == 0, err2
    one, two = json.loads(out1), json.loads(out2)
    assert two["mpi_ranks"] == 2
    assert one["r_b"] > 1.0
    for key in ("r_b", "U_e", "dissipated", "p", "h"):
        assert two[key] == pytest.approx(one[key], rel=1e-7), key
    assert (tmp_path / "serial.csv").read_text().splitlines()[3:] != []


def test_comparison_study_quick_mode_trend(tmp_path):
    # The cohesive r_b(V) must approach the energy model's as sigma_max grows at fixed Gamma.
    from studies import cohesive_vs_energy_model as study

    summary = study.main(["--quick", "--out-dir", str(tmp_path)])
    low, high = summary["cases"]["M10_s0.7_l0"], summary["cases"]["M10_s1.4_l0"]
    assert high["r_b"] > low["r_b"]  # a weaker interface lags: the process zone carries load
    gap_low = abs(low["r_b"] / low["r_b_energy_model"] - 1.0)
    gap_high = abs(high["r_b"] / high["r_b_energy_model"] - 1.0)
    assert gap_high < 0.7 * gap_low
    for name in ("summary.json", "trajectories.csv", "cohesive_vs_energy_model.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_unstable_jump_is_detected_and_its_energy_released():
    # Random toughness (seed 0 of the bifurcation study, M = 1): near V = 5.8 the front jumps and
    # Newton converges past it. The gap the gel and the interface leave, W - U_e - interface (computed
    # from the assembled energies and the pressure's work, not from the released-energy accumulator),
    # must open at the recorded jump by the recorded energy (measured 2.4 % of W) and stay closed
    # elsewhere. The uniform path has no jump (test_stable_path_has_no_jumps).
    from studies.delamination_bifurcation import random_toughness

    # (Taylor-Hood, the pressure space these figures were measured with; the default at M = 1 is dg0)
    result = delaminate(1.0, 10.0, sigma_max=1.0, level=0, r_fine=8.420330154069285,
                        toughness=random_toughness(0, 0.5, 0.3), opened="damage",
                        pressure="continuous")
    assert result.jumps, "no jump detected"
    for jump in result.jumps:
        assert jump["energy_released"] > 0.0
    first = min(j["V"] for j in result.jumps)
    assert any(s.V < first for s in result.samples) and result.samples[-1].V > first
    for s in result.samples:
        gap = s.work - s.U_e - s.interface_energy
        recorded = sum(j["energy_released"] for j in result.jumps if j["V"] <= s.V)
        # Measured: |gap - recorded| <= 6.7e-4 W (at V = 0.01, where W is tiny), <= 8.2e-5 W from
        # V = 1 on, 4.2e-6 W in the sample just before the jump.
        assert abs(gap - recorded) < 1.5e-3 * s.work, s
        if s.V >= 1.0:
            assert abs(gap - recorded) < 2e-4 * s.work, s
    last = result.samples[-1]
    assert last.work - last.U_e - last.interface_energy > 0.01 * last.work  # a real jump, not noise


def test_stable_path_has_no_jumps(stiff_path):
    result, _ = stiff_path
    assert result.jumps == [] and result.samples[-1].released == 0.0


def test_cli_writes_all_of_its_files_or_none(run_cli, tmp_path):
    # --save-fields whose target already holds a folder named like the field file: the fields cannot be
    # published after the solve, so neither the trajectory CSV nor the profile may appear either
    fields = tmp_path / "fields"
    (fields / "delamination.pvd").mkdir(parents=True)
    args = ("delaminate", "--M", "10", "--V-max", "0.9", "--level", "0", "--per-decade", "4",
            "--out", str(tmp_path / "t.csv"), "--profile", str(tmp_path / "p.csv"),
            "--save-fields", str(fields))
    code, out, err = run_cli(*args)
    assert code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1
    assert sorted(os.listdir(tmp_path)) == ["fields"]
    assert os.listdir(fields) == ["delamination.pvd"]
    # and with a clean target all three appear
    code, out, err = run_cli(*args[:-1], str(tmp_path / "fields2"))
    assert code == 0, err
    assert {"t.csv", "p.csv", "fields2"} <= set(os.listdir(tmp_path))
    assert any(name.endswith(".pvd") for name in os.listdir(tmp_path / "fields2"))


def test_energy_opened_indicator_default_at_intermediate_M():
    # M = 1 (onset V* = 1.6 in the energy model, 6.1 at the default strength: a bulb that
    # delaminates) takes opened = "energy" by default: the C1 cavity volume chi = psi / Gamma.
    # Against the secant damage chi on the same short path the front must agree to the spread of the
    # indicators (damage against softening: 0.8 % at M = 10, V = 3; measured here r_b(10) = 1.4477
    # against 1.4368), and the energy balance must close as well (2.9e-4 at most, damage 5.6e-4).
    energy = delaminate(1.0, 10.0, per_decade=4)
    damage = delaminate(1.0, 10.0, per_decade=4, opened="damage")
    assert energy.opened == "energy" and energy.defaults["opened"] == "energy"
    assert energy.samples[-1].r_b > 1.2
    assert energy.samples[-1].r_b == pytest.approx(damage.samples[-1].r_b, rel=0.02)
    assert max(s.energy_balance_error for s in energy.samples) < 2e-3


def test_steps_refused_down_to_the_last_cutback_end_in_a_convergence_error():
    # A converged step that _accept_step refuses is halved like a failed one; when the last of the
    # cutbacks is such a refusal (no Newton history) solve_to still raises ConvergenceError naming
    # it, not a KeyError.
    from biofilm.errors import ConvergenceError

    problem = CohesiveBlister(10.0, r_fine=3.0)
    problem.jump_tolerance, problem.jump_min_step = -1.0, 0.0  # every step opens a "jump": refused
    with pytest.raises(ConvergenceError, match="refused"):
        problem.solve_to(0.05, max_cutbacks=2)


def test_a_step_below_round_off_is_a_convergence_error_not_a_zero_friction_step():
    # A step carried over at a size that rounds V0 exp(step) to V0 would be a step of no growth
    # time, whose friction coefficient Gamma H / (2 pi ln(V / V_n)) does not exist: solve_to stops
    # with ConvergenceError naming the step (which trajectory then crosses like a snap-through),
    # not with the friction law's ValueError
    from biofilm.errors import ConvergenceError

    problem = CohesiveBlister(10.0, r_fine=3.0, H=1.0)
    problem.solve_to(0.05, max_step_ratio=1.25)
    problem._log_step = 1e-18
    with pytest.raises(ConvergenceError, match="round-off") as info:
        problem.solve_to(0.06)
    assert info.value.step == (problem.V, problem.V)
