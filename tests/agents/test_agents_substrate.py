"""A single cell on the glass relaxes to its adhesive equilibrium height and lies flat."""

import numpy as np
import pytest

from agents.dynamics import Dynamics
from agents.integrate import ChebyshevStepper, HeunStepper
from agents.params import AgentParams
from agents.state import Cells


@pytest.mark.parametrize("sigma0", [100.0, 300.0])
def test_single_cell_reaches_adhesive_equilibrium_height(sigma0):
    # a tight tolerance: the default one lets the cell jitter about the stiff equilibrium by ~1e-3 um
    p = AgentParams(gel=False, sigma0=sigma0, tolerance=1e-4)
    # start pressed into the glass and tilted
    n = np.array([1.0, 0.0, 0.03])
    n /= np.linalg.norm(n)
    cells = Cells(pos=np.array([[0.0, 0.0, p.R - 0.1]]), ori=n[None].copy(), length=np.array([2.0]),
                  birth_length=np.array([1.0]), rate=np.array([0.0]),
                  generation=np.zeros(1, dtype=np.int64))
    heun = HeunStepper(Dynamics(p))
    empty = np.zeros((0, 3))
    mobile = np.zeros(0, dtype=np.int64)
    bonded = np.zeros(0, dtype=bool)
    dt, t = 1e-5, 0.0
    while t < 5.0:
        ok, pos, ori, _, dt_next, _ = heun.step(cells, empty, mobile, bonded, dt)
        if ok:
            cells.pos, cells.ori = pos, ori
            t += dt
        dt = dt_next
    # e'(delta) = 0 for the line density F_H(delta) - 2 sigma0 sqrt(R delta): delta = 4 sigma0 / (15 E0)
    expected = p.R - 4.0 * sigma0 / (15.0 * p.E0)
    assert cells.pos[0, 2] == pytest.approx(expected, abs=2e-4)
    assert abs(cells.ori[0, 2]) < 1e-3


def test_chebyshev_stepper_reaches_the_same_equilibrium_and_is_stable():
    p = AgentParams(gel=False)
    n = np.array([1.0, 0.0, 0.03])
    n /= np.linalg.norm(n)
    cells = Cells(pos=np.array([[0.0, 0.0, p.R - 0.1]]), ori=n[None].copy(), length=np.array([2.0]),
                  birth_length=np.array([1.0]), rate=np.array([0.0]),
                  generation=np.zeros(1, dtype=np.int64))
    stepper = ChebyshevStepper(Dynamics(p))
    empty, mobile, bonded = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
    dt, t, stages = 1e-5, 0.0, []
    while t < 5.0:
        pos, ori, _, taken, dt, _ = stepper.step(cells, empty, mobile, bonded, dt)
        cells.pos, cells.ori = pos, ori
        t += taken
        stages.append(stepper.last_stages)
    expected = p.R - 4.0 * p.sigma0 / (15.0 * p.E0)
    assert cells.pos[0, 2] == pytest.approx(expected, abs=2e-4)
    assert abs(cells.ori[0, 2]) < 1e-3
    # the stiff glass contact needs several stages once the step has grown (this is the point)
    assert max(stages) >= 2
