"""Growth model eq. (14) against the shipped FEM energy table: exponents, onset, limits, orders."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from continuum.model import growth, regimes
from continuum.model.energy_function import DEFAULT_TABLE, EnergyFunction, load_default


@pytest.fixture(scope="module")
def ef():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


def fitted_slope(traj, V1, V2):
    """Least-squares slope of ln r_b against ln V over [V1, V2]; also the x range there."""
    m = (traj.V >= V1 * (1 - 1e-12)) & (traj.V <= V2 * (1 + 1e-12))
    assert m.sum() >= 10
    slope = np.polyfit(np.log(traj.V[m]), np.log(traj.r_b[m]), 1)[0]
    return slope, traj.x[m], traj.regime[m]


# ----------------------------------------------------------------------------- exponents
def test_toughness_exponent_two_fifths(ef):
    """H = 0, large M: quasi-static Griffith balance with x << 1 gives r_b ~ V^(2/5)."""
    traj = growth.integrate(0.0, 1e3, 1e3, ef=ef)
    slope, x, regime = fitted_slope(traj, 1e2, 1e3)
    assert x.max() < 0.02
    assert set(regime) == {regimes.DELAMINATION}
    # measured 0.4 + 3.1e-5 (x <= 0.0075: F = 3/4 x^2 (1 + O(x)) gives corrections ~ x / 10)
    assert slope == pytest.approx(0.4, abs=3e-4)


def power_law_energy(b):
    """A table of the exact F = x^b over 1e-4..1e3 (tail: the same power law beyond)."""
    x = np.logspace(-4, 3, 60)
    f = x**b / (b - 1.0) + 1000.0 * x  # x f' - f = x^b; the c x term keeps f, p > 0
    p = b * x ** (b - 1.0) / (b - 1.0) + 1000.0
    return EnergyFunction.from_arrays(x, f, p, x)


@pytest.mark.parametrize("b", [0.4, 0.5])
def test_friction_limited_exponent_is_b_over_3b_plus_1(b):
    """(16) with F = x^b: r^(3b+1) ~ V^b, so r_b ~ V^(b/(3b+1)) (1/5 for b = 1/2, 2/11 for 0.4).

    Measured over the last decade to V = 1e10: 2/11 - 4.9e-5 and 1/5 - 6.2e-6 (the approach to the
    power law is algebraic in V); the two exponents differ by 0.018.
    """
    traj = growth.integrate(1e3, 1e2, 1e10, ef=power_law_energy(b))
    slope, x, regime = fitted_slope(traj, 1e9, 1e10)
    assert x.min() > 1e3 and set(regime) == {regimes.FRICTION_LIMITED}
    assert slope == pytest.approx(b / (3 * b + 1), abs=5e-4)


def test_friction_limited_exponent_one_fifth(ef):
    """H/M = 10, x >> 1 on the FEM table: r_b ~ V^(b/(3b+1)) with b = d ln F / d ln x -> 1/2.

    The slope is compared with b/(3b+1) for the table's own local exponent b along the path, so a
    table with F ~ x^0.4 (slope 0.182) fails as surely as a wrong integrator. Measured over
    V = 1e11..1e12 (x = 2e4..5e4, b = 0.5016..0.5025): slope 0.20052, b/(3b+1) 0.20032. The table's
    rows above x = 1e3 are its asymptote f = p_inf x - 2 c x^(1/2) + d fitted to the FEM over
    x = 10..1e3, so b -> 1/2 here is the FEM's large-x behaviour carried by that fit.
    """
    traj = growth.integrate(1e3, 1e2, 1e12, ef=ef)
    slope, x, regime = fitted_slope(traj, 1e11, 1e12)
    assert x.min() > 1e4 and x.max() < ef.x_max
    assert set(regime) == {regimes.FRICTION_LIMITED}
    b = x * ef.dF(x) / ef.F(x)
    assert np.all(np.abs(b - 0.5) < 3e-3)
    assert slope == pytest.approx(np.mean(b / (3 * b + 1)), abs=1e-3)
    assert slope == pytest.approx(0.2, abs=2e-3)


def test_friction_small_x_exponent_two_sevenths(ef):
    """Friction dominant while x << 1 ((16) with F ~ 3/4 x^2): r_b ~ V^(2/7)."""
    traj = growth.integrate(1e2, 1e8, 1e3, ef=ef)
    slope, x, regime = fitted_slope(traj, 1e2, 1e3)
    assert x.max() < 0.01 and x.min() >= ef.x_min  # inside the FEM table
    assert set(regime) == {regimes.FRICTION_LIMITED}
    # measured 2/7 - 7.7e-6
    assert slope == pytest.approx(2.0 / 7.0, abs=1e-4)


@pytest.mark.parametrize("method", growth.METHODS)
def test_cavitation_exponent_zero(ef, method):
    """Soft gel (M small): the drive never pays for new interface, r stays exactly 1."""
    traj = growth.integrate(1.0, 1e-2, 1e3, method=method, ef=ef)
    assert np.all(traj.r_b == 1.0)
    assert np.all(traj.exponent == 0.0)
    assert set(traj.regime) == {regimes.CAVITATION}
    assert math.isnan(traj.V_star)
    assert traj.slope() == 0.0


# ----------------------------------------------------------------------------- onset
@pytest.mark.parametrize("M", [0.2, 1.0, 8.0, 1e3])
def test_onset_is_root_of_M_F_equals_one(ef, M):
    """V* equals the root of M F(V) = 1 at r = 1 to 1e-6, and r leaves 1 exactly there."""
    root = brentq(lambda V: M * ef.F(V) - 1.0, 1e-8, 1e8, xtol=1e-300, rtol=1e-15)
    traj = growth.integrate(0.1, M, 1e4, ef=ef)
    assert traj.V_star == pytest.approx(root, rel=1e-6)
    before = traj.V <= traj.V_star
    assert np.all(traj.r_b[before] == 1.0)
    assert np.all(traj.r_b[~before] > 1.0)
    assert np.all(traj.regime[traj.V < traj.V_star] == regimes.CAVITATION)
    euler = growth.integrate(0.1, M, 1e4, method="euler", ef=ef, steps_per_decade=1000)
    assert euler.V_star == pytest.approx(root, rel=10 ** (1 / 1000) - 1)


# ----------------------------------------------------------------------------- identities
def test_quasi_static_limit_satisfies_griffith_balance(ef):
    """H = 0: after onset M F(V/r^3) r = 1 (eq. (15)) to round-off, r non-decreasing, r >= 1."""
    M = 5.0
    traj = growth.integrate(0.0, M, 1e3, ef=ef)
    moving = traj.V > traj.V_star
    assert moving.sum() > 50
    residual = growth.griffith_residual(traj.r_b, M, ef.F(traj.x))
    assert np.max(np.abs(residual[moving])) < 1e-10
    assert np.all(residual[~moving] <= 1e-12)
    assert np.all(np.diff(traj.r_b) >= 0.0) and np.all(traj.r_b >= 1.0)


def test_small_friction_tends_to_quasi_static(ef):
    """H -> 0 converges to the H = 0 root of (15), the error linear in H (regular limit for r)."""
    qs = growth.integrate(0.0, 10.0, 1e3, ef=ef).r_b[-1]
    errs = np.array([abs(growth.integrate(H, 10.0, 1e3, ef=ef).r_b[-1] / qs - 1)
                     for H in (1e-4, 1e-5, 1e-6)])
    assert errs[-1] < 2e-4
    assert np.all((errs[:-1] / errs[1:] > 7) & (errs[:-1] / errs[1:] < 13)), errs


def test_exponent_column_matches_trajectory(ef):
    """The exact local exponent (from the ODE) agrees with the numerical slope of ln r_b."""
    traj = growth.integrate(0.5, 20.0, 1e3, ef=ef, samples_per_decade=200)
    lV, lr = np.log(traj.V), np.log(traj.r_b)
    fd = np.gradient(lr, lV)
    late = traj.V > 10 * traj.V_star
    assert np.max(np.abs(fd[late][1:-1] - traj.exponent[late][1:-1])) < 2e-3


def test_friction_limited_rate_tends_to_eq16(ef):
    """Deep in the friction-limited regime dr/dV approaches the balance (16)."""
    H, M = 1e3, 1e2
    traj = growth.integrate(H, M, 1e5, ef=ef)
    F = ef.F(traj.x[-1])
    full = growth.growth_rate(traj.V[-1], traj.r_b[-1], H, M, F)
    assert full == pytest.approx(growth.friction_limited_rate(traj.V[-1], H / M, F), rel=1e-3)
    assert traj.friction_fraction[-1] > 0.999


def test_contact_angle_is_spherical_cap(ef):
    """theta = 2 atan(h / r_b): small x gives 2 atan(3x / (2 pi)), and theta grows with x."""
    traj = growth.integrate(0.1, 1.0, 1e3, ef=ef)
    assert np.allclose(traj.theta, 2 * np.arctan(traj.h / traj.r_b), rtol=1e-14)
    small = traj.x < 1e-3
    assert np.allclose(traj.theta[small], 2 * np.arctan(1.5 * traj.x[small] / math.pi),
                       rtol=1e-3)
    order = np.argsort(traj.x)
    assert np.all(np.diff(traj.theta[order]) >= -1e-12)


# ----------------------------------------------------------------------------- integrators
def test_euler_is_first_order(ef):
    """Halving Euler's step halves its error against a tight Radau reference."""
    H, M, V = 1.0, 10.0, 1e3
    ref = growth.integrate(H, M, V, ef=ef, rtol=1e-12, atol=1e-14, ivp_method="Radau").r_b[-1]
    errs = [abs(growth.integrate(H, M, V, method="euler", ef=ef, steps_per_decade=n).r_b[-1]
                - ref) for n in (500, 1000, 2000, 4000)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - 1.0) < 0.1), orders


def test_adaptive_meets_its_tolerance(ef):
    """The default adaptive run agrees with a tight reference far below the Euler default."""
    for H, M in [(0.1, 1.0), (1e-3, 1e3), (10.0, 10.0)]:
        ref = growth.integrate(H, M, 1e3, ef=ef, rtol=1e-12, atol=1e-14, ivp_method="Radau")
        run = growth.integrate(H, M, 1e3, ef=ef)
        assert np.max(np.abs(run.r_b / ref.r_b - 1)) < 1e-6
        assert list(run.regime) == list(ref.regime)


def test_euler_and_adaptive_agree_on_labels(ef):
    a = growth.integrate(0.1, 1.0, 1e3, ef=ef)
    e = growth.integrate(0.1, 1.0, 1e3, method="euler", ef=ef)
    assert a.summary()["regime"] == e.summary()["regime"]
    assert e.r_b[-1] == pytest.approx(a.r_b[-1], rel=1e-3)


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("H, M, V", [(-1.0, 1.0, 10.0), (1.0, 0.0, 10.0), (1.0, -2.0, 10.0),
                                     (1.0, 1.0, growth.DEFAULT_V0), (math.nan, 1.0, 10.0),
                                     (1.0, math.nan, 10.0), (1.0, 1.0, math.inf)])
def test_bad_input_raises_one_line_value_error(H, M, V):
    with pytest.raises(ValueError) as err:
        growth.check_inputs(H, M, V)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("V, M, r_min", [(0.0, 1.0, 1.0), (10.0, -1.0, 1.0), (10.0, 1.0, 0.0),
                                         (math.nan, 1.0, 1.0), (10.0, math.inf, 1.0)])
def test_quasi_static_radius_rejects_bad_input(ef, V, M, r_min):
    with pytest.raises(ValueError):
        growth.quasi_static_radius(V, M, ef, r_min=r_min)
