"""The map of the agents' physical parameters onto the continuum model's (agents.continuum_map):
values worked out by hand, agreement with continuum.model.parameters in SI units, and a round trip."""

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.continuum_map import (LATTICE_POISSON_RATIO, ContinuumParameters, continuum_of,
                                  from_continuum, to_continuum)
from agents.params import AgentParams
from continuum.model.parameters import friction_number, modulus_number


def test_default_run_maps_onto_the_documented_groups():
    # E = 3750 Pa, nu = 1/4 -> mu = 3750 / 2.5 = 1500 Pa; Gamma = 2e4 pN/um, r_i = 5 um:
    # M = 3 * 1500 * 5 / (2 pi 2e4) = 9 / (16 pi); eta = 720, g = 0.6: H = 720 * 0.6 * 25 / 8e4 =
    # 0.135; u_c = 1 um: sigma_max = 2 * 2e4 / 1 = 4e4 Pa = 80/3 mu; u_c / r_i = 1/5
    c = continuum_of(AgentParams())
    assert c.mu == 1500.0
    assert c.nu == 0.25
    assert c.M == pytest.approx(9.0 / (16.0 * math.pi), rel=1e-15)
    assert c.H == pytest.approx(0.135, rel=1e-15)
    assert c.sigma_max_over_mu == pytest.approx(80.0 / 3.0, rel=1e-15)
    assert c.critical_opening_over_r_i == pytest.approx(0.2, rel=1e-14)
    assert (c.r_i, c.g) == (5.0, 0.6)


def test_stiff_gel_of_the_comparison_study():
    # docs/agents.md: 2 % agarose, E = 162.5 kPa at nu = 1/4 (mu = 65 kPa): M = 7.76
    c = continuum_of(AgentParams(gel_E=162.5e3))
    assert c.mu == pytest.approx(65.0e3, rel=1e-15)
    assert c.M == pytest.approx(3 * 65.0e3 * 5 / (2 * math.pi * 2e4), rel=1e-15)
    assert round(c.M, 2) == 7.76


@pytest.mark.parametrize("gel_E, eta, r_i, Gamma", [(3750.0, 720.0, 5.0, 2e4), (1.2e5, 7200.0, 3.0, 5e3),
                                                    (800.0, 0.0, 12.0, 4e4)])
def test_groups_equal_the_continuum_models_in_si_units(gel_E, eta, r_i, Gamma):
    # um, h, pN against m, s, N: Pa is Pa, 1 pN/um = 1e-6 N/m, 1 pN h/um^3 = 3.6e9 Pa s/m
    c = to_continuum(gel_E, 0.25, Gamma, 1.0, eta, 0.6, r_i)
    mu = gel_E / 2.5
    assert c.M == pytest.approx(modulus_number(mu, r_i * 1e-6, Gamma * 1e-6), rel=1e-12)
    assert c.H == pytest.approx(friction_number(eta * 3.6e9, 0.6 / 3600.0, r_i * 1e-6, Gamma * 1e-6),
                                rel=1e-12, abs=1e-300)


def test_lattice_poisson_ratio_is_the_gel_calibration():
    # agents.gel: E = 5 k / (2 a) with mu = k / a, so E / mu = 2.5 = 2 (1 + nu)
    assert 2.0 * (1.0 + LATTICE_POISSON_RATIO) == 2.5


def _log_uniform(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


PHYSICAL = st.fixed_dictionaries({
    "E": _log_uniform(1.0, 1e7), "nu": st.floats(-0.99, 0.5), "Gamma": _log_uniform(1.0, 1e7),
    "u_c": _log_uniform(1e-3, 1e2), "eta": st.one_of(st.just(0.0), _log_uniform(1e-2, 1e6)),
    "g": _log_uniform(1e-3, 10.0), "r_i": _log_uniform(0.1, 1e3),
    "bond_law": st.sampled_from(["spring", "cubic"])})


def _close(a, b):
    if isinstance(b, str):
        return a == b
    return a == pytest.approx(b, rel=1e-12, abs=0.0)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(physical=PHYSICAL)
def test_physical_to_continuum_and_back_is_the_identity(physical):
    back = from_continuum(to_continuum(**physical))
    assert back.keys() == physical.keys()
    for name, value in physical.items():
        assert _close(back[name], value), name


CONTINUUM = st.builds(ContinuumParameters, mu=_log_uniform(1.0, 1e7), nu=st.floats(-0.99, 0.5),
                      M=_log_uniform(1e-3, 1e3),
                      H=st.one_of(st.just(0.0), _log_uniform(1e-4, 1e3)),
                      sigma_max_over_mu=_log_uniform(1e-2, 1e3), r_i=_log_uniform(0.1, 1e3),
                      g=_log_uniform(1e-3, 10.0), bond_law=st.sampled_from(["spring", "cubic"]))


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(continuum=CONTINUUM)
def test_continuum_to_physical_and_back_is_the_identity(continuum):
    again = to_continuum(**from_continuum(continuum))
    for field in dataclasses.fields(ContinuumParameters):
        assert _close(getattr(again, field.name), getattr(continuum, field.name)), field.name


@pytest.mark.parametrize("name, value", [("E", 0.0), ("nu", 0.6), ("nu", -1.0), ("Gamma", 0.0),
                                         ("u_c", -1.0), ("eta", -1.0), ("g", 0.0), ("r_i", 0.0),
                                         ("r_i", float("nan"))])
def test_inputs_outside_their_domain_are_refused(name, value):
    physical = {"E": 3750.0, "nu": 0.25, "Gamma": 2e4, "u_c": 1.0, "eta": 720.0, "g": 0.6, "r_i": 5.0}
    physical[name] = value
    with pytest.raises(ValueError, match=name):
        to_continuum(**physical)


@pytest.mark.parametrize("law, factor", [("spring", 2.0), ("cubic", 16.0 / 9.0)])
def test_strength_and_critical_opening_are_those_of_the_bond_law(law, factor):
    # the spring stores the triangle sigma u_c / 2, the cubic law (9/16) sigma u_c: Gamma either way
    c = to_continuum(3750.0, 0.25, 2e4, 1.5, 720.0, 0.6, 5.0, bond_law=law)
    assert c.sigma_max_over_mu * c.mu == pytest.approx(factor * 2e4 / 1.5, rel=1e-14)
    assert c.critical_opening_over_r_i == pytest.approx(1.5 / 5.0, rel=1e-14)
    with pytest.raises(ValueError, match="bond_law"):
        to_continuum(3750.0, 0.25, 2e4, 1.5, 720.0, 0.6, 5.0, bond_law="linear")
