"""Physical parameters: agarose law, H and M from the seed's values, predictions in SI units."""

import math

import pytest

from continuum.model import parameters as P
from continuum.model.energy_function import DEFAULT_TABLE, load_default


def test_agarose_law_reference_values():
    """log10(mu / Pa) = 2.7 log10(c) + 9.4 (Nijjer et al. 2023, Supplementary Fig. 1):
    c = 0.005 -> 1.5 kPa, c = 0.02 -> 65 kPa."""
    assert P.agarose_modulus(0.5) == pytest.approx(10 ** (2.7 * math.log10(0.005) + 9.4))
    assert P.agarose_modulus(0.5) == pytest.approx(1.54e3, rel=0.01)
    assert P.agarose_modulus(2.0) == pytest.approx(65e3, rel=0.02)


def test_seed_dimensionless_groups():
    """H ~ 0.1 for the wild type; M ~ 0.2 at 0.5 % and ~ 8 at 2 % agarose."""
    wt = P.PhysicalParameters.from_agarose(0.5)
    assert wt.H == pytest.approx(2e12 * (0.6 / 3600) * 25e-12 / 0.08, rel=1e-12)
    assert wt.H == pytest.approx(0.104, rel=0.01)
    assert wt.M == pytest.approx(0.184, rel=0.01)
    assert P.PhysicalParameters.from_agarose(2.0).M == pytest.approx(7.8, rel=0.02)
    assert P.PhysicalParameters.from_agarose(2.0, eta=0.0).H == 0.0
    # H / M = (pi g r_i / 6) (eta / mu), the only group left in the friction-limited balance (16)
    assert wt.H / wt.M == pytest.approx(math.pi * wt.g * wt.r_i / 6 * wt.eta / wt.mu, rel=1e-12)


def test_cell_volume_and_mature_biofilm():
    assert P.CELL_VOLUME * 1e18 == pytest.approx(4.93, abs=0.01)
    V = P.cells_to_volume(1e4) / P.R_I_SEED**3
    assert 1e2 < V < 1e3


@pytest.mark.parametrize("bad", [dict(mu=0.0), dict(mu=1e3, eta=-1.0), dict(mu=1e3, r_i=0.0),
                                 dict(mu=1e3, Gamma=math.nan)])
def test_bad_parameters(bad):
    with pytest.raises(ValueError):
        P.PhysicalParameters(**bad)


@pytest.mark.parametrize("percent", [0.0, -1.0, 100.0, math.nan])
def test_bad_agarose(percent):
    with pytest.raises(ValueError):
        P.agarose_modulus(percent)


@pytest.fixture(scope="module")
def ef():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


def test_predict_units_and_trends(ef):
    """Stiffer gel -> flatter biofilm; friction -> larger contact angle; r_b >= r_i."""
    soft = P.predict(0.5, cells=1e4, ef=ef)
    stiff = P.predict(2.0, cells=1e4, ef=ef)
    mutant = P.predict(2.0, 0.0, cells=1e4, ef=ef)
    assert stiff["theta_deg"] < soft["theta_deg"]
    assert mutant["theta_deg"] < stiff["theta_deg"]
    assert mutant["method"] == "quasi-static"
    for out in (soft, stiff, mutant):
        assert out["r_b_um"] >= 5.0 - 1e-9
        assert out["volume_um3"] == pytest.approx(1e4 * P.CELL_VOLUME * 1e18)
    by_volume = P.predict(2.0, volume=1e4 * P.CELL_VOLUME, ef=ef)
    assert by_volume["r_b_um"] == pytest.approx(stiff["r_b_um"], rel=1e-12)


def test_predict_rejects_both_sizes():
    with pytest.raises(ValueError):
        P.predict(1.0, volume=1e-15, cells=10)
