"""The three regimes of studies.agent_regimes in their order, at a modest size (512 cells).

The full points take hours (docs/agents.md, "The three regimes"); here each colony grows to 512 cells
(V ~ 23 r_i^3) with ten times the agents' ambient drag on every point, which makes the stiff-gel
colonies about seven times faster (docs/agents.md, "Speed") and is the same change for all three, so
the order of the regimes is what is tested, not the 4096-cell numbers.
"""

import dataclasses

import numpy as np
import pytest

GENERATIONS = 9
AMBIENT_DRAG_FACTOR = 10.0
WINDOW_DECADES = 0.5


def grow(name, seed=1):
    """(V / r_i^3, colony r_b / r_i, debonded radius / r_i) of one colony of the point ``name``."""
    from studies.agent_regimes import point_params
    from studies.agents_vs_continuum import run_agents

    params = point_params(name)
    params = dataclasses.replace(params, eta_ambient=AMBIENT_DRAG_FACTOR * params.eta_ambient)
    cols, _ = run_agents(params, GENERATIONS, seed)
    r_i = params.r_i
    return cols["volume_um3"] / r_i**3, cols["r_b_um"] / r_i, cols["debonded_radius_um"] / r_i


def debonding_slope(V, debonded):
    """d ln(debonded radius) / d ln V over the last WINDOW_DECADES of V (the radius at least r_i)."""
    window = V >= V[-1] / 10.0**WINDOW_DECADES
    return float(np.polyfit(np.log(V[window]), np.log(np.maximum(debonded[window], 1.0)), 1)[0])


@pytest.mark.slow
def test_delamination_spreads_faster_than_friction_and_cavitation_stays_pinned():
    # ~150 s. Seed 1: the debonded radius grows as V^0.74 without friction and V^0.43 with ten times
    # the wild-type friction over V = 7-23 r_i^3 (seeds 2 and 3: 0.63 / 0.56 and 0.60 / 0.49,
    # measured); the 0.2 % gel breaks no bond (debonded radius 0.8 r_i, inside the defect) and its
    # colony stays at the defect (r_b 1.009 r_i)
    V, r_b, debonded = grow("cavitation")
    assert V[-1] > 20.0
    assert debonded.max() <= 1.0
    assert abs(r_b[-1] - 1.0) < 0.1
    slopes = {}
    for name in ("delamination", "friction"):
        V, r_b, debonded = grow(name)
        assert V[-1] > 20.0 and debonded[-1] > 1.0
        slopes[name] = debonding_slope(V, debonded)
    print("slopes", slopes)
    assert slopes["delamination"] > slopes["friction"] > 0.0
