"""studies.agents_vs_continuum: parameter mapping and the soft/stiff ordering (its --quick run is in
test_studies.py)."""

import math

import numpy as np
import pytest

from agents.params import AgentParams
from studies import agents_vs_continuum as study


def test_mapping_onto_H_and_M_by_hand():
    p = AgentParams(gel_E=3750.0)
    g = study.dimensionless_groups(p)
    # hand values: mu = E / 2.5 (nu = 1/4), eta = 720 pN h/um^3 = 720 * 3.6e9 Pa s/m,
    # g = 0.6 / 3600 /s, r_i = 5e-6 m, Gamma = 2e4 pN/um = 0.02 N/m
    mu = 3750.0 / 2.5
    eta = 720.0 * 3.6e9
    assert g["mu_Pa"] == pytest.approx(mu)
    assert g["eta_Pa_s_per_m"] == pytest.approx(eta)
    assert g["Gamma_N_per_m"] == pytest.approx(0.02)
    assert g["H"] == pytest.approx(eta * (0.6 / 3600) * 25e-12 / (4 * 0.02))
    assert g["M"] == pytest.approx(3 * mu * 5e-6 / (2 * math.pi * 0.02))
    # the seed's two regimes: the soft gel cavitates (M < 1), the stiff one can delaminate
    soft = study.dimensionless_groups(AgentParams(gel_E=study.gel_youngs_modulus(
        study.agarose_modulus(study.GELS["soft"]))))
    stiff = study.dimensionless_groups(AgentParams(gel_E=study.gel_youngs_modulus(
        study.agarose_modulus(study.GELS["stiff"]))))
    assert soft["M"] < 1.0 < stiff["M"]


def test_continuum_stiff_gel_is_flatter_at_mature_volumes():
    from continuum.model.energy_function import load_default

    ef = load_default()
    V = np.array([2.0, 5.0, 10.0, 40.0])
    out = {}
    for name, percent in study.GELS.items():
        p = AgentParams(gel_E=study.gel_youngs_modulus(study.agarose_modulus(percent)))
        g = study.dimensionless_groups(p)
        out[name] = study.continuum_at(g["H"], g["M"], V, ef)
    rb_soft, th_soft = out["soft"][0], out["soft"][1]
    rb_stiff, th_stiff = out["stiff"][0], out["stiff"][1]
    # soft: pinned in the defect (cavitation) until its onset V* ~ 9.5 r_i^3, stiff: delaminated
    # from V* ~ 0.44 r_i^3 on and always wider, hence flatter by tens of degrees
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
