"""studies.agents_vs_continuum: parameter mapping and the soft/stiff ordering (its --quick run is in
test_studies.py)."""

import numpy as np
import pytest

from agents.continuum_map import continuum_of
from agents.params import AgentParams
from continuum.model.energy_function import load_default
from studies import agents_vs_continuum as study


def test_the_study_maps_by_the_package_mapping():
    # the study has no mapping of its own: mu, M, H of each gel are agents.continuum_map's, and its
    # eq. (14) reference reads the f table of the lattice's nu = 1/4 (hand values of the mapping are
    # in tests/agents/test_agents_continuum_map.py)
    assert not hasattr(study, "dimensionless_groups")
    groups = {name: continuum_of(AgentParams(gel_E=study.gel_youngs_modulus(study.agarose_modulus(percent))))
              for name, percent in study.GELS.items()}
    for name, percent in study.GELS.items():
        assert groups[name].mu == pytest.approx(study.agarose_modulus(percent), rel=1e-14)
        assert groups[name].nu == 0.25
    # the seed's two regimes: the soft gel cavitates (M < 1), the stiff one can delaminate
    assert groups["soft"].M < 1.0 < groups["stiff"].M
    assert load_default(nu=groups["soft"].nu).nu == 0.25


def test_continuum_stiff_gel_is_flatter_at_mature_volumes():
    # on the table of the gel's own nu = 1/4, as the study integrates eq. (14)
    ef = load_default(nu=0.25)
    V = np.array([2.0, 5.0, 10.0, 40.0])
    out = {}
    for name, percent in study.GELS.items():
        c = continuum_of(AgentParams(gel_E=study.gel_youngs_modulus(study.agarose_modulus(percent))))
        out[name] = study.continuum_at(c.H, c.M, V, ef)
    rb_soft, th_soft = out["soft"][0], out["soft"][1]
    rb_stiff, th_stiff = out["stiff"][0], out["stiff"][1]
    # soft: pinned in the defect (cavitation) until its onset, stiff: delaminated early on and
    # always wider, hence flatter by tens of degrees
    np.testing.assert_allclose(rb_soft[:2], 1.0)
    assert rb_soft[-1] > 1.5
    assert np.all(rb_stiff > 1.5 * rb_soft)
    assert np.all(th_stiff < th_soft - 40.0)


@pytest.mark.slow
def test_agents_stiff_gel_is_flatter_too(tmp_path):
    # 64 cells (6 generations, about 15 s): the stiff gel (2 %) gives a clearly smaller contact
    # angle than the soft one (0.5 %) in the agents as well (seed scatter of theta ~ +-8 deg)
    result = study.compare(6, 1, str(tmp_path), progress=lambda *a: None)
    agents = result["stiff_flatter_than_soft"]["agents"]
    assert agents["stiff_flatter"]
    assert agents["theta_stiff_deg"] < agents["theta_soft_deg"] - 15.0
    assert result["stiff_flatter_than_soft"]["continuum"]["stiff_flatter"]


def test_agent_regime_checks_hold_the_acceptance_bounds():
    # the checks of studies.agent_regimes on constructed statistics: a cavitated colony inside the
    # bounds passes, one seed 11 % off r_i or one theta at 119 deg fails; a slope 0.09 off fails
    from studies import agent_regimes as regimes

    grid = np.geomspace(10.0, 100.0, 5)
    fe_rb, fe_th = np.ones(5), np.full(5, 150.0)
    stats = {"rb_mean": np.full(5, 1.05), "th_mean": np.full(5, 160.0),
             "rb_seeds": np.full((3, 5), 1.05), "th_seeds": np.full((3, 5), 160.0)}
    slopes = {"agents": 0.0, "cohesive_fe": 0.0}
    assert all(regimes._checks("cavitation", stats, fe_rb, fe_th, slopes).values())
    off = dict(stats, rb_seeds=stats["rb_seeds"].copy())
    off["rb_seeds"][2, 3] = 1.11
    assert not regimes._checks("cavitation", off, fe_rb, fe_th, slopes)["r_b_within_10_percent_of_r_i"]
    low = dict(stats, th_seeds=stats["th_seeds"].copy())
    low["th_seeds"][0, 0] = 119.0
    assert not regimes._checks("cavitation", low, fe_rb, fe_th, slopes)["theta_above_120_deg"]
    far = dict(stats, th_mean=np.full(5, 165.5))
    assert not regimes._checks("cavitation", far, fe_rb, fe_th, slopes)["theta_within_15_deg_of_fe"]
    lens = regimes._checks("delamination", stats, fe_rb * 0.84, fe_th, {"agents": 0.49,
                                                                        "cohesive_fe": 0.40})
    assert not lens["slope_within_0.08_of_fe"] and not lens["r_b_within_20_percent_of_fe"]
    assert regimes.log_slope(grid, grid**0.4) == pytest.approx(0.4, rel=1e-12)
