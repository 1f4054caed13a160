"""Regime classification (continuum.model.regimes): the balance of the terms of eq. (14)."""

import numpy as np
import pytest

from continuum.model import growth, regimes
from continuum.model.energy_function import DEFAULT_TABLE, load_default


@pytest.fixture(scope="module")
def ef():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


def test_classification_follows_the_balance_of_terms():
    """Pinned -> cavitation; friction share < 1/2 -> delamination; >= 1/2 -> friction-limited."""
    M = 2.0
    F = np.array([0.1, 0.5, 0.6, 0.5, 2.0])
    r = np.array([1.0, 1.0, 1.0, 1.5, 1.0])
    # M F r = 0.2, 1.0, 1.2, 1.5, 4.0 -> phi = 0, 0, 1/6, 1/3, 3/4
    assert list(regimes.classify(M, F, r)) == [regimes.CAVITATION, regimes.CAVITATION,
                                               regimes.DELAMINATION, regimes.DELAMINATION,
                                               regimes.FRICTION_LIMITED]
    phi = regimes.friction_fraction(M, F, r)
    assert np.allclose(phi, [0, 0, 1 / 6, 1 / 3, 3 / 4])


def test_friction_fraction_is_the_friction_term_share(ef):
    """phi computed from the state equals H dr/dV / (M F / V) along a trajectory."""
    H, M = 0.3, 4.0
    traj = growth.integrate(H, M, 1e3, ef=ef)
    F = ef.F(traj.x)
    share = H * growth.growth_rate(traj.V, traj.r_b, H, M, F) / growth.elastic_drive(
        traj.V, traj.r_b, M, F)
    assert np.allclose(share, traj.friction_fraction, atol=1e-12)


def test_regimes_imports_nothing_of_the_model():
    """One direction: growth imports regimes, regime_map imports growth; regimes imports neither."""
    import ast

    tree = ast.parse(open(regimes.__file__).read())
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    # the lazy re-export of the map's names is the one allowed import, inside __getattr__
    lazy = {n.module for f in tree.body if isinstance(f, ast.FunctionDef) and f.name == "__getattr__"
            for n in ast.walk(f) if isinstance(n, ast.ImportFrom)}
    assert {m for m in imported - lazy if m.startswith("continuum")} == set()
    assert lazy == {"continuum.model"}
    assert regimes.regime_map is __import__("continuum.model.regime_map", fromlist=["x"]).regime_map
