"""Growth is exponential in volume; division conserves volume and places daughters end to end inside
the mother's envelope, the new poles' missing volume kept as a reserve that becomes length."""

import numpy as np
import pytest
from numpy.random import PCG64, Generator

from agents.contacts import cell_cell_contact
from agents.growth import divide, grow, ready_to_divide
from agents.params import AgentParams
from agents.state import Cells

P = AgentParams()


def _cells(n, rng):
    ori = rng.normal(size=(n, 3))
    ori /= np.linalg.norm(ori, axis=1)[:, None]
    birth = rng.uniform(0.9, 1.1, n)
    return Cells(pos=rng.normal(size=(n, 3)) * 10, ori=ori,
                 length=2 * birth + 4 * P.R / 3 + rng.uniform(0, 0.01, n), birth_length=birth,
                 rate=np.full(n, 0.6), generation=np.zeros(n, dtype=np.int64))


def test_growth_is_exponential_in_volume():
    rng = np.random.default_rng(1)
    cells = _cells(5, rng)
    cells.length[:] = 1.0
    v0 = cells.volumes(P.R)
    for _ in range(100):
        grow(cells, P.R, 0.01, P.septum_time)
    np.testing.assert_allclose(cells.volumes(P.R), v0 * np.exp(0.6 * 1.0), rtol=1e-12)


def test_reserve_turns_into_length_and_growth_stays_exponential_in_volume():
    rng = np.random.default_rng(11)
    cells = _cells(5, rng)
    cells.length[:] = 0.7
    cells.reserve[:] = P.R / 3
    v0 = cells.volumes(P.R)
    for _ in range(100):
        grow(cells, P.R, 0.01, P.septum_time)
    # total volume exponential, whatever the reserve does
    np.testing.assert_allclose(cells.volumes(P.R), v0 * np.exp(0.6 * 1.0), rtol=1e-12)
    # the reserve decays with the septum time and has become length
    np.testing.assert_allclose(cells.reserve, P.R / 3 * np.exp(-1.0 / P.septum_time), rtol=1e-10)
    assert np.all(cells.reserve < 1e-4)


def test_division_conserves_volume_and_counts():
    rng = np.random.default_rng(2)
    cells = _cells(50, rng)
    which = ready_to_divide(cells, P.R)
    assert len(which) == 50
    v_before = cells.volumes(P.R).sum()
    out = divide(cells, which, Generator(PCG64(3)), P)
    assert out.n == 100
    assert out.volumes(P.R).sum() == pytest.approx(v_before, rel=1e-13)
    # each mother's two daughters: volumes add up to the mother's
    vm = cells.volumes(P.R)
    vd = out.volumes(P.R)
    np.testing.assert_allclose(vd[:50] + vd[50:], vm, rtol=1e-13)
    np.testing.assert_array_equal(out.generation, 1)
    # birth length = cylinder-equivalent length of the daughter's volume
    np.testing.assert_allclose(out.birth_length, out.length + out.reserve, rtol=1e-13)
    # each daughter keeps R/3 of cylinder length (the volume its new pole lacks) in reserve
    np.testing.assert_allclose(out.reserve, P.R / 3, rtol=1e-9)


def test_daughters_stay_inside_the_mother_envelope():
    # the outer pole of each daughter is where the mother's pole was: no new overlap with
    # neighbours beyond the mother's (up to the orientation noise, which turns each daughter about
    # its own centre)
    rng = np.random.default_rng(8)
    cells = _cells(200, rng)
    p = AgentParams(orientation_kappa=1e12)
    out = divide(cells, np.arange(200), Generator(PCG64(9)), p)
    for i in range(200):
        n, c, l = cells.ori[i], cells.pos[i], cells.length[i]
        tips = sorted([np.dot(out.pos[k] - c, n) + s * (0.5 * out.length[k] + P.R)
                       for k in (i, 200 + i) for s in (-1, 1)])
        assert tips[0] == pytest.approx(-(0.5 * l + P.R), abs=1e-12)
        assert tips[-1] == pytest.approx(0.5 * l + P.R, abs=1e-12)
        # the new poles meet at the division plane (caps touching)
        assert tips[2] - tips[1] == pytest.approx(0.0, abs=1e-12)


def test_daughters_are_end_to_end_with_small_noise():
    rng = np.random.default_rng(4)
    cells = _cells(200, rng)
    out = divide(cells, np.arange(200), Generator(PCG64(5)), P)
    for i in range(200):
        j = 200 + i
        r = cell_cell_contact(out.pos[i], out.ori[i], out.length[i], out.pos[j], out.ori[j],
                              out.length[j], P.R, P.E0, P.Ec, P.R - P.R_c)
        assert r[7] < 0.05 * P.R  # at most a slight overlap from the orientation noise
        assert np.dot(out.ori[i], cells.ori[i]) > 0.9
    split = out.length[:200] - out.length[200:]
    assert 0.5 * P.length_noise < np.std(split) / 2 < 2 * P.length_noise
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", out.ori[:200], cells.ori), -1, 1)))
    # von Mises-Fisher kappa = 100: typical deviation ~ 1/sqrt(kappa) rad = 5.7 degrees
    assert 3.0 < np.median(angle) < 10.0


def test_same_generator_state_gives_same_daughters():
    rng = np.random.default_rng(6)
    cells = _cells(10, rng)
    a = divide(cells, np.arange(10), Generator(PCG64(7)), P)
    b = divide(cells, np.arange(10), Generator(PCG64(7)), P)
    np.testing.assert_array_equal(a.pos, b.pos)
    np.testing.assert_array_equal(a.ori, b.ori)
