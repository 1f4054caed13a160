"""The steppers' accuracy against their tolerance, on relaxations whose solution is known.

* A gel particle bonded to the glass and pulled sideways: its bond is a linear spring k_b =
  2 Gamma a^2 / u_c^2 (docs/agents.md) and its drag gel_drag, so it relaxes as exp(-t / tau),
  tau = gel_drag / k_b, exactly.
* A flat cell pressed into the glass: it rises to its adhesive equilibrium along
  dz/dt = l e'(delta) / (eta_ambient L + normal_drag_ratio eta 2 l sqrt(R delta)), delta = R - z,
  e'(delta) = (15/4) E0 sqrt(R delta) - sigma0 sqrt(R / delta) (the glass line energy and the normal
  drag of docs/agents.md), solved here by scipy to 1e-12.

The tolerance bounds the local error estimate dt |f(y1) - f(y0)| / 2 of a step. What that means for
the trajectory differs between the steppers:

* RKC is first order: with steps chosen so that dt^2 |x''| / 2 ~ tol, about sqrt(x0 / tol) steps
  each leave an error tol, so the error grows to ~ sqrt(x0 tol), x0 the initial distance from
  equilibrium. Required: max error <= sqrt(x0 tol), falling by 5-20x over two decades of tol
  (sqrt: 10x).
* Heun propagates the second-order solution while its estimate is that of the embedded Euler
  step, so its error is of order tol itself. Required: max error <= tol, falling by more than 30x
  over two decades (linear: 100x).

Measured (numba 0.56) at tol = 1e-4, 1e-5, 1e-6: particle, RKC 0.31-0.32 sqrt(x0 tol) (9.6x over
the two decades) and Heun 0.23-0.26 tol (89x); cell, RKC 0.27 sqrt(x0 tol) (9.8x), Heun
0.43-0.52 tol (96x).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from agents.dynamics import Dynamics
from agents.gel import GelLattice
from agents.integrate import ChebyshevStepper, HeunStepper
from agents.params import AgentParams
from agents.state import Cells

TOLERANCES = (1e-4, 1e-5, 1e-6)
PULL = 0.05  # um: small against the displacement limit, so the error control sets the steps
PRESS = 0.05  # um into the glass (the equilibrium overlap is 6.8e-3 um)
LENGTH = 2.0


def params(tol, **kw):
    # the displacement limit (max_step_fraction R) is lifted so that only the tolerance sets dt
    return AgentParams(tolerance=tol, max_step_fraction=0.5, dt_initial=1e-7, **kw)


def no_cells():
    return Cells(pos=np.zeros((0, 3)), ori=np.zeros((0, 3)), length=np.zeros(0),
                 birth_length=np.zeros(0), rate=np.zeros(0), generation=np.zeros(0, dtype=np.int64))


def bonded_particle(p):
    """One mobile gel particle bonded to its anchor on the glass, no springs, no wall (k = 0)."""
    anchor = np.array([[0.0, 0.0, p.gel_bottom_height]])
    return GelLattice(reference=anchor.copy(), fixed=np.zeros(1, dtype=bool),
                      bottom=np.ones(1, dtype=bool), bonded=np.ones(1, dtype=bool),
                      anchor=anchor.copy(), pairs=np.zeros((0, 2), dtype=np.int64),
                      stiffness=np.zeros(0), rest=np.zeros(0), k=0.0, spacing=p.gel_spacing,
                      half_width=10.0, height=10.0)


def trajectory(stepper_kind, dynamics, cells, gpos, mobile, bonded, t_end, read):
    """Accepted (t, read(cells, gpos)) of a run of the named stepper from t = 0 to t_end."""
    times, values = [], []
    t, dt = 0.0, dynamics.params.dt_initial
    if stepper_kind == "rkc":
        stepper = ChebyshevStepper(dynamics)
    else:
        stepper = HeunStepper(dynamics)
    while t < t_end:
        if stepper_kind == "rkc":
            pos, ori, gpos, taken, dt, _ = stepper.step(cells, gpos, mobile, bonded, dt)
        else:
            ok, pos, ori, g, dt_next, _ = stepper.step(cells, gpos, mobile, bonded, dt)
            taken, dt = dt, dt_next
            if not ok:
                continue
            gpos = g
        cells.pos, cells.ori = pos, ori
        t += taken
        times.append(t)
        values.append(read(cells, gpos))
    return np.array(times), np.array(values)


def particle_error(stepper_kind, tol):
    p = params(tol)
    k_bond = 2.0 * p.Gamma * p.gel_spacing ** 2 / p.gel_bond_opening ** 2
    tau = p.gel_drag / k_bond
    lattice = bonded_particle(p)
    gpos = lattice.anchor + [[PULL, 0.0, 0.0]]
    t, x = trajectory(stepper_kind, Dynamics(p, lattice), no_cells(), gpos,
                      np.array([0], dtype=np.int64), np.ones(1, dtype=bool), 5.0 * tau,
                      lambda cells, g: g[0, 0] - lattice.anchor[0, 0])
    return np.abs(x - PULL * np.exp(-t / tau)).max()


def rise_rate(p):
    """dz/dt of a flat cell at height z (documented glass law and normal drag)."""
    root = math.sqrt(p.R)

    def rate(t, y):
        delta = p.R - y[0]
        force = LENGTH * (3.75 * p.E0 * root * math.sqrt(delta) - p.sigma0 * root / math.sqrt(delta))
        drag = (p.eta_ambient * (LENGTH + 2.0 * p.R)
                + p.normal_drag_ratio * p.eta * LENGTH * 2.0 * math.sqrt(p.R * delta))
        return [force / drag]

    return rate


def cell_error(stepper_kind, tol):
    p = params(tol, gel=False)
    z0 = p.R - PRESS
    cells = Cells(pos=np.array([[0.0, 0.0, z0]]), ori=np.array([[1.0, 0.0, 0.0]]),
                  length=np.array([LENGTH]), birth_length=np.array([1.0]), rate=np.array([0.0]),
                  generation=np.zeros(1, dtype=np.int64))
    # 0.02 h is 25 linearised time constants (normal drag over the stiffness l e''(delta_eq), 7.8e-4 h)
    t, z = trajectory(stepper_kind, Dynamics(p), cells, np.zeros((0, 3)), np.zeros(0, dtype=np.int64),
                      np.zeros(0, dtype=bool), 0.02, lambda cells, g: cells.pos[0, 2])
    exact = solve_ivp(rise_rate(p), (0.0, t[-1]), [z0], t_eval=t, method="Radau", rtol=1e-12,
                      atol=1e-14).y[0]
    assert exact[-1] == pytest.approx(p.R - 4.0 * p.sigma0 / (15.0 * p.E0), abs=1e-6)
    return np.abs(z - exact).max()


SCENES = {"bonded gel particle": (particle_error, PULL),
          "cell pressed into the glass": (cell_error, PRESS)}


@pytest.mark.parametrize("scene", SCENES)
def test_rkc_error_is_within_the_first_order_bound_of_its_tolerance(scene):
    error_of, x0 = SCENES[scene]
    errors = [error_of("rkc", tol) for tol in TOLERANCES]
    for tol, err in zip(TOLERANCES, errors):
        assert err <= math.sqrt(x0 * tol), (tol, err)
    assert 5.0 <= errors[0] / errors[-1] <= 20.0, errors


@pytest.mark.parametrize("scene", SCENES)
def test_heun_error_is_within_its_tolerance(scene):
    error_of, _ = SCENES[scene]
    errors = [error_of("heun", tol) for tol in TOLERANCES]
    for tol, err in zip(TOLERANCES, errors):
        assert err <= tol, (tol, err)
    assert errors[0] / errors[-1] >= 30.0, errors
