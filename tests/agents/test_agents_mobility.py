"""The mobility of one cell on the glass: a known force or moment gives the velocity or angular velocity
of the drag tensors of docs/agents.md ("Mobility"), the expected values worked out here from the
documented formulas (matrix drag eta_ambient L, friction eta A on the in-plane motion,
normal_drag_ratio eta A on the normal motion, rotational drag (xi_a + xi_s) L^2 / 12)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from agents.dynamics import Dynamics, pack_rate
from agents.params import AgentParams
from agents.state import Cells

# distinct from 1 so that a normal drag taken from the in-plane one (or the reverse) shows
NORMAL_RATIO = 3.0
LENGTH = 2.0


def one_cell(params, centre, orientation, length=LENGTH):
    n = np.asarray(orientation, float)
    return Cells(pos=np.array([centre], float), ori=(n / np.linalg.norm(n))[None].copy(),
                 length=np.array([length]), birth_length=np.array([1.0]), rate=np.array([0.0]),
                 generation=np.zeros(1, dtype=np.int64))


def equilibrium_overlap(p):
    """Overlap of a flat cell where the glass line energy is stationary, docs/agents.md."""
    return 4.0 * p.sigma0 / (15.0 * p.E0)


def contact_area_by_quadrature(p, centre_z, n_z, length):
    """int 2 sqrt(R delta(s)) ds over the centre line, delta(s) = R - z(s) where positive."""
    def width(s):
        delta = p.R - (centre_z + s * n_z)
        return 2.0 * math.sqrt(p.R * delta) if delta > 0.0 else 0.0

    half = 0.5 * length
    # the integrand has a square-root edge where the line leaves the glass: split there
    points = []
    if n_z != 0.0:
        s_edge = (p.R - centre_z) / n_z
        if -half < s_edge < half:
            points = [s_edge]
    return quad(width, -half, half, points=points or None, epsabs=1e-13, epsrel=1e-12)[0]


def rates_under_load(p, cells, force, moment):
    """Packed rate [v, dn/dt] of the cell with ``force`` and ``moment`` added to those of the scene,
    and the scene's own force, moment and contact area."""
    dyn = Dynamics(p)
    none3, mobile, bonded = np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
    fc, mc, fg, area = dyn.forces(cells, none3, mobile, bonded)
    mp = np.array([p.R, p.eta_ambient, p.eta, p.normal_drag_ratio, p.gel_drag])
    f = np.empty(6)
    vc, wc, vg = np.empty((1, 3)), np.empty((1, 3)), np.empty((0, 3))
    pack_rate(fc + np.asarray(force, float), mc + np.asarray(moment, float), fg, area, cells.length,
              cells.ori, mobile, mp, f, vc, wc, vg)
    return f[:3], f[3:], wc[0], fc[0], mc[0], area[0]


@pytest.fixture(params=[720.0, 0.0], ids=["wild-type friction", "no friction"])
def flat_cell(request):
    p = AgentParams(gel=False, eta=request.param, normal_drag_ratio=NORMAL_RATIO)
    delta = equilibrium_overlap(p)
    cells = one_cell(p, [1.5, -0.5, p.R - delta], [1.0, 0.0, 0.0])
    total = LENGTH + 2.0 * p.R
    xi_a = p.eta_ambient * total
    xi_s = p.eta * LENGTH * 2.0 * math.sqrt(p.R * delta)
    return p, cells, total, xi_a, xi_s


def test_flat_cell_contact_area_is_its_length_times_the_contact_width(flat_cell):
    p, cells, *_ = flat_cell
    area = rates_under_load(p, cells, np.zeros(3), np.zeros(3))[5]
    assert area == pytest.approx(LENGTH * 2.0 * math.sqrt(p.R * equilibrium_overlap(p)), rel=1e-12)


@pytest.mark.parametrize("direction", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, -0.8, 0.0]],
                         ids=["along the axis", "across the axis", "oblique"])
def test_force_parallel_to_the_glass_meets_ambient_drag_plus_friction(flat_cell, direction):
    p, cells, total, xi_a, xi_s = flat_cell
    force = 25.0 * np.array(direction)
    v, dn, w, f_rest, m_rest, _ = rates_under_load(p, cells, force, np.zeros(3))
    # the cell sits at its adhesive equilibrium: the scene adds (next to) nothing to the load
    assert np.abs(f_rest).max() < 1e-9 * 25.0 and np.abs(m_rest).max() < 1e-9 * 25.0
    np.testing.assert_allclose(v, force / (xi_a + xi_s), rtol=1e-12, atol=1e-12 * 25.0 / xi_a)
    np.testing.assert_allclose(dn, 0.0, atol=1e-12)


def test_normal_force_meets_the_normal_drag(flat_cell):
    p, cells, total, xi_a, xi_s = flat_cell
    v = rates_under_load(p, cells, [0.0, 0.0, -40.0], np.zeros(3))[0]
    assert v[2] == pytest.approx(-40.0 / (xi_a + NORMAL_RATIO * xi_s), rel=1e-12)
    np.testing.assert_allclose(v[:2], 0.0, atol=1e-12)


@pytest.mark.parametrize("axis", [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
                         ids=["turning in the glass plane", "tilting off the glass"])
def test_moment_perpendicular_to_the_axis_meets_the_rotational_drag(flat_cell, axis):
    p, cells, total, xi_a, xi_s = flat_cell
    moment = 12.0 * np.array(axis)
    v, dn, w, *_ = rates_under_load(p, cells, np.zeros(3), moment)
    omega = moment / ((xi_a + xi_s) * total ** 2 / 12.0)
    np.testing.assert_allclose(w, omega, rtol=1e-12, atol=1e-15)
    # the axis x turns as omega x n
    np.testing.assert_allclose(dn, np.cross(omega, cells.ori[0]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)


def test_tilted_cell_with_one_end_off_the_glass_moves_by_its_partial_contact_area():
    # the friction is weighted by the contact area of the part of the centre line on the glass,
    # computed here by quadrature of the contact width
    p = AgentParams(gel=False, normal_drag_ratio=NORMAL_RATIO)
    n = np.array([0.99, 0.0, 0.02])
    n /= np.linalg.norm(n)
    cells = one_cell(p, [0.0, 0.0, p.R - 0.01], n)
    area_expected = contact_area_by_quadrature(p, p.R - 0.01, n[2], LENGTH)
    overlaps = p.R - (cells.pos[0, 2] + np.array([-0.5, 0.5]) * LENGTH * n[2])
    assert overlaps[0] > 0.0 > overlaps[1]
    force = np.array([10.0, 5.0, 0.0])
    v, _, _, f_rest, _, area = rates_under_load(p, cells, force, np.zeros(3))
    assert area == pytest.approx(area_expected, rel=1e-9)
    assert f_rest[0] == 0.0 and f_rest[1] == 0.0  # the glass pushes only normal to itself
    xi = p.eta_ambient * (LENGTH + 2.0 * p.R) + p.eta * area_expected
    np.testing.assert_allclose(v[:2], force[:2] / xi, rtol=1e-9)
