"""Basal friction in the cohesive finite-element model (continuum.fem.friction_law, H of delaminate)."""

import json
import math
import os

import numpy as np
import pytest

from continuum.fem.cohesive import crossing_volume, delaminate, fracture_energy
from continuum.fem.friction_law import H_MAX, check_friction, friction_potential_coefficient
from continuum.model import growth
from continuum.model.regimes import PHI_FRICTION


def test_friction_potential_coefficient_is_eta_over_8_pi_dt():
    # eta = 4 Gamma H / (g r_i^2) and dt = ln(V / V_n) / g: k = eta / (8 pi dt), by hand.
    Gamma, H, V_n, V = 0.3, 2.5, 1.0, 1.2
    eta, dt = 4.0 * Gamma * H, math.log(V / V_n)
    assert friction_potential_coefficient(H, Gamma, V_n, V) == pytest.approx(
        eta / (8.0 * math.pi * dt), rel=1e-14)
    # time runs forward when the volume falls; no friction for H = 0 or from the undeformed state
    assert friction_potential_coefficient(H, Gamma, V, V_n) == pytest.approx(
        friction_potential_coefficient(H, Gamma, V_n, V), rel=1e-14)
    assert friction_potential_coefficient(0.0, Gamma, V_n, V) == 0.0
    assert friction_potential_coefficient(H, Gamma, 0.0, V) == 0.0
    with pytest.raises(ValueError, match="zero length"):
        friction_potential_coefficient(H, Gamma, 1.0, 1.0)


@pytest.mark.parametrize("bad", [-1.0, H_MAX * 2, math.inf, math.nan])
def test_check_friction_refuses(bad):
    with pytest.raises(ValueError, match="H must"):
        check_friction(bad)


@pytest.fixture(scope="module")
def friction_path():
    """M = 10, H = 1 (friction takes about 3/4 of the drive by V = 10), defaults, to V = 10."""
    return delaminate(10.0, 10.0, H=1.0, per_decade=4)


def test_friction_path_follows_eq_14(friction_path):
    # The cohesive model with friction against eq. (14) at the same H and M on the shipped table.
    # Measured (level 0, sigma_max = mu, the fine base to 1.25 r_b of eq. (14) at V = 10): -0.7 %
    # at V = 10; larger just past the onset, which the process zone delays as at H = 0.
    samples = friction_path.samples
    V = np.array([s.V for s in samples])
    r_b = np.array([s.r_b for s in samples])
    ode = friction_path.model_radius(V)
    late = V >= 5.0
    assert np.all(np.abs(r_b[late] / ode[late] - 1.0) < 0.02), (r_b[late], ode[late])
    assert abs(r_b[-1] / ode[-1] - 1.0) < 0.015


def test_friction_path_energy_balance_includes_the_friction_dissipation(friction_path):
    samples = friction_path.samples
    friction = np.array([s.friction for s in samples])
    assert np.all(np.diff(friction) >= 0.0)  # k (dA)^2 >= 0: friction only dissipates
    # it is a large share of the work, so the balance below could not hold without it
    assert friction[-1] > 0.2 * samples[-1].work
    for s in samples:
        assert s.energy_balance_error < 0.01, s
    without = abs(samples[-1].work - samples[-1].U_e - samples[-1].interface_energy) / samples[-1].work
    assert without > 0.2


def test_friction_path_is_classified_friction_limited(friction_path):
    summary = friction_path.summary()
    ode = growth.integrate(1.0, 10.0, 10.0)
    assert summary["regime"] == str(ode.regime[-1]) == "friction-limited"
    assert summary["H"] == 1.0 and summary["friction_dissipated"] > 0.0
    # local exponent over the last half-decade: between 1/5 and 2/5, as the ODE's (0.35 here)
    assert summary["exponent"] == pytest.approx(ode.slope(), abs=0.03)


def test_vanishing_friction_recovers_the_frictionless_path():
    # H -> 0 must approach H = 0 continuously: the friction force k (A - A_n) and its rank-one
    # tangent vanish with H. A wrong sign or a force without the 1/ln(V/V_n) would not.
    # The same with the pressure on the friction area (opened "area"), which is "energy" as c -> 1.
    for opened, frictionless in (("damage", "damage"), ("area", "energy")):
        plain = delaminate(10.0, 1.0, per_decade=4, opened=frictionless)
        tiny = delaminate(10.0, 1.0, H=1e-6, per_decade=4, opened=opened)
        for a, b in zip(plain.samples, tiny.samples):
            assert b.r_b == pytest.approx(a.r_b, rel=1e-5)
            assert b.p == pytest.approx(a.p, rel=1e-5)
        assert plain.samples[-1].r_b > 1.1
        assert tiny.samples[-1].friction < 1e-5 * tiny.samples[-1].work


def test_strong_friction_presses_on_the_friction_area():
    # M = 100, H = 100: the cavity pressure (1.1-1.6 mu) is far above the interface strength
    # (0.32 mu). With the pressure on the secant damage it pried the softening interface open ahead
    # of the cavity (a process zone of 2.05 r_i, r_b 11 % above eq. (14), 118 failed solves to
    # V = 5); on the friction area, the default here, the zone stays short and r_b near eq. (14).
    path = delaminate(100.0, 5.0, H=100.0, per_decade=4)
    assert path.opened == "area"
    assert max(s.process_zone for s in path.samples) < 0.3
    assert path.samples[-1].p > 3 * path.sigma_max
    r_b = path.samples[-1].r_b
    assert abs(r_b / path.model_radius([5.0])[-1] - 1.0) < 0.05
    assert max(s.energy_balance_error for s in path.samples if s.work > 0) < 0.01


def test_strong_friction_with_a_short_process_zone_follows_eq_14_from_the_onset():
    # M = 10, H = 100 at sqrt(2) times the default strength (l_c halved, 0.096 r_i): r_b within
    # 1.5 % of eq. (14) from eq. (14)'s onset on (1.15 % measured; 1.8 % at the default strength,
    # whose longer process zone pushes the front ahead), and friction takes over within x 1.5 of
    # eq. (14)'s volume: at the onset, V = 0.72 against 0.564 (docs/cohesive.md, "Friction against
    # eq. (14)"). Interpolating the friction fraction across its jump at the onset gave x 1.53.
    path = delaminate(10.0, 10.0, H=100.0, sigma_max=math.sqrt(2.0))
    V = np.array([s.V for s in path.samples])
    r_b = np.array([s.r_b for s in path.samples])
    ode = growth.integrate(100.0, 10.0, 10.0)
    after = V >= ode.V_star
    assert after.sum() >= 10 and r_b[-1] > 1.3
    assert np.all(np.abs(r_b[after] / path.model_radius(V)[after] - 1.0) < 0.015)
    ratio = path.friction_onset() / crossing_volume(ode.V, ode.friction_fraction, PHI_FRICTION)
    assert 1.0 / 1.5 < ratio < 1.5, ratio


def test_fracture_energy_units_of_friction_law():
    # Gamma / (mu r_i) = 3 / (2 pi M), the same Gamma the potential's k is built on
    assert fracture_energy(10.0) * 2 * math.pi * 10.0 / 3.0 == pytest.approx(1.0, rel=1e-15)


def test_cli_friction_json(run_cli, tmp_path):
    code, out, err = run_cli("delaminate", "--M", "10", "--H", "1", "--V-max", "2", "--per-decade", "4",
                             "--json", cwd=tmp_path)
    assert code == 0, err
    summary = json.loads(out)
    assert summary["H"] == 1.0 and summary["friction_dissipated"] > 0.0
    assert summary["regime"] in ("delamination", "friction-limited")
    assert 0.0 < summary["exponent"] < 1.0
    assert summary["newton_failures"] >= 0 and summary["newton_iterations"] > 0


@pytest.mark.parametrize("value", ["-1", "1e5", "nan"])
def test_cli_bad_friction_exit_2(run_cli, tmp_path, value):
    code, out, err = run_cli("delaminate", "--M", "10", "--H", value, "--V-max", "1", "--json",
                             cwd=tmp_path)
    assert code == 2 and out == ""
    assert err.startswith("error: --H must") and err.count("\n") == 1
    assert os.listdir(tmp_path) == []


def test_a_front_jump_under_friction_stops_the_path():
    # Friction resists the rate of the debonded area, so the front cannot jump: a crossing that moves
    # it by more than a base cell and sets free more than FRICTION_CROSSING_RELEASE of the work is a
    # lost path (ConvergenceError, exit 3), while the same crossing without friction, one that leaves
    # the front where it was (a cavitated bulb snapping) or one that sets free little passes.
    from types import SimpleNamespace

    from biofilm.errors import ConvergenceError
    from continuum.fem.cohesive import FRICTION_CROSSING_RELEASE, CohesiveBlister

    check = CohesiveBlister.check_friction_crossing
    state = SimpleNamespace(H=100.0, h_min=0.076, work=10.0, V=4.16)
    released = 2.0 * FRICTION_CROSSING_RELEASE * state.work
    with pytest.raises(ConvergenceError, match="front jumped from r_b = 1.163 to 1.386"):
        check(state, 1.163, 1.386, released)
    check(state, 1.0, 1.0, released)  # the front stayed
    check(state, 1.163, 1.163 + 0.5 * state.h_min, released)  # within a cell
    check(state, 1.163, 1.386, 0.5 * FRICTION_CROSSING_RELEASE * state.work)  # little set free
    check(SimpleNamespace(H=0.0, h_min=0.076, work=10.0, V=4.16), 1.163, 1.386, released)
    with pytest.raises(ConvergenceError, match="creating"):  # a crossing that creates energy
        check(state, 3.595, 3.703, -released)


def test_an_output_the_path_cannot_reach_is_retried_with_cautious_steps(monkeypatch):
    # One failure at the third output volume (as when Newton finds no equilibrium there): the walk
    # is redone from the second output with the blister's 4 / 8 step control, and lands on the same
    # equilibria as the undisturbed path (to the Newton tolerance).
    from biofilm.errors import ConvergenceError
    from continuum.fem import cohesive
    from continuum.fem.blister import Blister

    volumes = [0.5, 0.8, 1.2, 1.5]
    plain = cohesive.trajectory(cohesive.CohesiveBlister(10.0, r_fine=3.0, H=1.0), volumes, snaps=[])
    problem = cohesive.CohesiveBlister(10.0, r_fine=3.0, H=1.0)
    walk, calls = cohesive._walk_to, []

    def failing_once(problem, V, *args):
        calls.append(V)
        if V == volumes[2] and calls.count(V) == 1:
            walk(problem, V, *args)  # the state moves on before the failure, as it would
            raise ConvergenceError("no equilibrium (injected)", step=None)
        return walk(problem, V, *args)

    monkeypatch.setattr(cohesive, "_walk_to", failing_once)
    retried = cohesive.trajectory(problem, volumes, snaps=[])
    assert problem.cautious_steps_from == volumes[1]
    assert (problem.step_grow_at_most, problem.step_shrink_above) == (
        Blister.step_grow_at_most, Blister.step_shrink_above)
    assert [s.V for s in retried] == volumes
    for a, b in zip(plain, retried):
        assert b.r_b == pytest.approx(a.r_b, rel=1e-5) and b.p == pytest.approx(a.p, rel=1e-5)
    def failing(*args):
        raise ConvergenceError("again", step=None)

    monkeypatch.setattr(cohesive, "_walk_to", failing)
    with pytest.raises(ConvergenceError, match="again"):  # a second failure is not retried
        cohesive.trajectory(problem, [2.0], snaps=[])
