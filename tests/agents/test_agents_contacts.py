"""Every force and moment of eqs. (1)-(6) and of the glass against a central difference of its energy,
Newton's third law and torque balance of pairs, and cell lists against all pairs."""

import numpy as np
import pytest

from agents.contacts import (NEARLY_PARALLEL, cell_cell_contact, cell_gel_adhesion_energy, cell_gel_adhesion_force,
                             cell_gel_contact, hertz_two_layer_energy, hertz_two_layer_force)
from agents.forces import assemble, pack
from agents.gel import spring_forces, springs_to_csr
from agents.params import AgentParams
from agents.substrate import cell_glass_contact

from agent_scenes import random_gel_scene

P = AgentParams()
R, DC, E0, EC = P.R, P.R - P.R_c, P.E0, P.Ec


def rotate(n, axis, angle):
    """Rodrigues rotation of n about the unit axis."""
    axis = np.asarray(axis, float)
    return (n * np.cos(angle) + np.cross(axis, n) * np.sin(angle)
            + axis * axis.dot(n) * (1 - np.cos(angle)))


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("delta", [0.05, 0.2, 0.29, 0.31, 0.45])
def test_hertz_force_is_energy_derivative_on_both_branches(delta):
    h = 1e-6
    fd = (hertz_two_layer_energy(delta + h, R, E0, EC, DC)
          - hertz_two_layer_energy(delta - h, R, E0, EC, DC)) / (2 * h)
    assert hertz_two_layer_force(delta, R, E0, EC, DC) == pytest.approx(fd, rel=1e-7)


def test_hertz_law_values_of_eq1():
    # soft branch 5/2 E0 sqrt(R) d^1.5, core branch adds Ec on the excess over R - R_c
    d = 0.1
    assert hertz_two_layer_force(d, R, E0, EC, DC) == pytest.approx(2.5 * E0 * R ** 0.5 * d ** 1.5)
    d = DC + 0.05
    expect = 2.5 * R ** 0.5 * (E0 * DC ** 1.5 + EC * 0.05 ** 1.5)
    assert hertz_two_layer_force(d, R, E0, EC, DC) == pytest.approx(expect)
    # continuous at the branch point
    assert hertz_two_layer_force(DC * (1 - 1e-12), R, E0, EC, DC) == pytest.approx(
        hertz_two_layer_force(DC * (1 + 1e-12), R, E0, EC, DC), rel=1e-9)


@pytest.mark.parametrize("delta", [0.01, 0.3, 0.8])
def test_adhesion_force_is_minus_energy_derivative(delta):
    h = 1e-6
    R_eq = 1.2
    fd = (cell_gel_adhesion_energy(delta + h, R_eq, 100.0)
          - cell_gel_adhesion_energy(delta - h, R_eq, 100.0)) / (2 * h)
    assert cell_gel_adhesion_force(delta, R_eq, 100.0) == pytest.approx(-fd, rel=1e-7)
    assert cell_gel_adhesion_force(delta, R_eq, 100.0) == pytest.approx(np.pi * delta * R_eq * 100)


def _cc_energy(ci, ni, li, cj, nj, lj):
    return cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, EC, DC)[6]


def _pairs(rng, count):
    out = []
    while len(out) < count:
        ci = rng.normal(size=3) * 0.3
        ni = unit(rng.normal(size=3))
        cj = ci + rng.normal(size=3) * 0.9
        nj = unit(rng.normal(size=3))
        li, lj = rng.uniform(0.8, 2.5, 2)
        r = cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, EC, DC)
        # both branches are sampled; nearly parallel pairs (blended contact point) are tested apart
        if 0.02 < r[7] < 0.5 and 1 - ni.dot(nj) ** 2 > NEARLY_PARALLEL:
            out.append((ci, ni, li, cj, nj, lj))
    return out


def test_cell_cell_force_and_moment_match_energy_gradient():
    rng = np.random.default_rng(3)
    branches = set()
    for ci, ni, li, cj, nj, lj in _pairs(rng, 40):
        r = cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, EC, DC)
        branches.add(r[7] > DC)
        h = 1e-6
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            fd = (_cc_energy(ci + e, ni, li, cj, nj, lj) - _cc_energy(ci - e, ni, li, cj, nj, lj)) / (2 * h)
            assert r[k] == pytest.approx(-fd, rel=1e-5, abs=1e-6 * np.abs(np.array(r[:3])).max())
            axis = np.zeros(3)
            axis[k] = 1.0
            fd = (_cc_energy(ci, rotate(ni, axis, h), li, cj, nj, lj)
                  - _cc_energy(ci, rotate(ni, axis, -h), li, cj, nj, lj)) / (2 * h)
            assert r[3 + k] == pytest.approx(-fd, rel=1e-5, abs=1e-6 * np.abs(np.array(r[:3])).max())
    assert branches == {True, False}


def test_cell_cell_third_law_and_zero_torque_about_contact():
    rng = np.random.default_rng(4)
    for ci, ni, li, cj, nj, lj in _pairs(rng, 40):
        a = np.array(cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, EC, DC))
        b = np.array(cell_cell_contact(cj, nj, lj, ci, ni, li, R, E0, EC, DC))
        scale = np.abs(a[:3]).max()
        np.testing.assert_allclose(a[:3], -b[:3], atol=1e-12 * scale)
        # total angular momentum balance about the origin: M_i + c_i x F_i + M_j + c_j x F_j = 0
        total = a[3:6] + np.cross(ci, a[:3]) + b[3:6] + np.cross(cj, b[:3])
        np.testing.assert_allclose(total, 0.0, atol=1e-9 * scale)
        assert a[6] == pytest.approx(b[6])


def test_cell_gel_force_moment_and_third_law():
    rng = np.random.default_rng(5)
    R_gel, gamma = P.R_gel, 300.0
    found = 0
    while found < 30:
        ci = rng.normal(size=3) * 0.2
        ni = unit(rng.normal(size=3))
        li = rng.uniform(0.8, 2.5)
        xk = ci + unit(rng.normal(size=3)) * rng.uniform(2.9, 3.6)
        r = cell_gel_contact(ci, ni, li, xk, R, R_gel, E0, EC, DC, gamma)
        if not 0.01 < r[7] < 0.5:
            continue
        found += 1

        def energy(c, n, x):
            return cell_gel_contact(c, n, li, x, R, R_gel, E0, EC, DC, gamma)[6]

        h = 1e-6
        scale = abs(np.array(r[:3])).max()
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            fd = (energy(ci + e, ni, xk) - energy(ci - e, ni, xk)) / (2 * h)
            assert r[k] == pytest.approx(-fd, rel=1e-5, abs=1e-6 * scale)
            # the particle feels -F: derivative with respect to the particle position
            fd_g = (energy(ci, ni, xk + e) - energy(ci, ni, xk - e)) / (2 * h)
            assert -r[k] == pytest.approx(-fd_g, rel=1e-5, abs=1e-6 * scale)
            fd = (energy(ci, rotate(ni, e / h, h), xk) - energy(ci, rotate(ni, e / h, -h), xk)) / (2 * h)
            assert r[3 + k] == pytest.approx(-fd, rel=1e-5, abs=1e-6 * scale)
        # torque about the particle centre vanishes for the pair (force along the line of centres)
        total = np.array(r[3:6]) + np.cross(ci - xk, r[:3])
        np.testing.assert_allclose(total, 0.0, atol=1e-9 * scale)


def test_cell_gel_adhesion_changes_sign_of_force_at_small_overlap():
    # attraction pi R_eq gamma delta beats the delta^1.5 repulsion for small delta (eq. 3 vs 4)
    ci, ni = np.zeros(3), np.array([1.0, 0, 0])
    xk = np.array([0.0, 0.0, R + P.R_gel - 1e-3])
    r = cell_gel_contact(ci, ni, 1.0, xk, R, P.R_gel, E0, EC, DC, 100.0)
    assert r[2] > 0  # pulled up towards the particle
    xk = np.array([0.0, 0.0, R + P.R_gel - 0.2])
    r = cell_gel_contact(ci, ni, 1.0, xk, R, P.R_gel, E0, EC, DC, 100.0)
    assert r[2] < 0  # pushed down


GLASS_CASES = [  # centre height, orientation, length: flat, tilted, one end in contact, vertical, core
    (0.79, unit([1, 0, 0]), 2.0), (0.795, unit([1, 0.3, 1e-5]), 2.0), (0.75, unit([1, 0, 0.05]), 2.5),
    (0.9, unit([1, 0.2, 0.3]), 2.0), (1.4, unit([0.1, 0, 1]), 1.5), (0.4, unit([1, 0, 0.02]), 1.2),
    (0.55, unit([0.3, 1, 0.2]), 1.8), (0.799, unit([1, 0, 0]), 2.0), (0.7985, unit([1, 0, 0.001]), 2.0)]


@pytest.mark.parametrize("z, n, length", GLASS_CASES)
def test_cell_glass_force_and_moment_match_energy_gradient(z, n, length):
    c = np.array([0.3, -0.2, z])

    def energy(c_, n_):
        return cell_glass_contact(c_, n_, length, R, E0, EC, DC, P.sigma0)[4]

    r = cell_glass_contact(c, n, length, R, E0, EC, DC, P.sigma0)
    assert r[4] != 0.0
    h = 1e-7
    scale = max(abs(r[0]), 1e-3)
    e = np.array([0, 0, h])
    fd = (energy(c + e, n) - energy(c - e, n)) / (2 * h)
    assert r[0] == pytest.approx(-fd, rel=2e-5, abs=2e-5 * scale)
    for k, axis in enumerate(np.eye(3)):
        fd = (energy(c, rotate(n, axis, h)) - energy(c, rotate(n, axis, -h))) / (2 * h)
        assert r[1 + k] == pytest.approx(-fd, rel=2e-5, abs=2e-5 * scale * length)


def test_cell_glass_flat_energy_is_line_density_times_length():
    # a flat cell at overlap d: U = l [F_H(d)... integrated] = l (5/2 E0 sqrt(R) d^1.5 - 2 sigma0 sqrt(R d))
    d, length = 0.02, 2.0
    r = cell_glass_contact(np.array([0, 0, R - d]), np.array([1.0, 0, 0]), length, R, E0, EC, DC,
                           P.sigma0)
    expect = length * (2.5 * E0 * R ** 0.5 * d ** 1.5 - 2 * P.sigma0 * (R * d) ** 0.5)
    assert r[4] == pytest.approx(expect, rel=1e-10)
    assert r[5] == pytest.approx(length * 2 * (R * d) ** 0.5, rel=1e-10)


def _assemble(scene, use_lists, kp):
    cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor = scene
    start, nbr, k, rst = springs_to_csr(len(gpos), pairs, stiff, rest)
    fc, mc = np.zeros_like(cpos), np.zeros_like(cpos)
    fg, area, en = np.zeros_like(gpos), np.zeros(len(cpos)), np.zeros(5)
    mobile = np.arange(len(gpos), dtype=np.int64)
    assemble(cpos, cori, clen, gpos, mobile, bonded, anchor, start, nbr, k, rst, kp, use_lists,
             fc, mc, fg, area, en)
    return fc, mc, fg, area, en


def test_cell_lists_give_the_same_forces_as_all_pairs():
    rng = np.random.default_rng(7)
    kp = pack(P, 1000.0)
    for _ in range(3):
        scene = random_gel_scene(rng)
        a = _assemble(scene, True, kp)
        b = _assemble(scene, False, kp)
        assert np.abs(a[0]).max() > 0 and np.abs(a[2]).max() > 0
        for x, y in zip(a, b):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("params", [P, AgentParams(gel_bond_law="cubic", gel_bond_opening=0.6)],
                         ids=["spring bond", "cubic bond"])
def test_assembled_forces_are_the_gradient_of_the_total_energy(params):
    # the bonds sit 0.2 um (rms per axis) from their anchors: the cubic one on both sides of its peak
    rng = np.random.default_rng(8)
    kp = pack(params, 1000.0)
    scene = list(random_gel_scene(rng, n_cells=30, n_gel=40))
    fc, mc, fg, area, en = _assemble(scene, True, kp)
    h = 1e-6

    def total(sc):
        return _assemble(sc, True, kp)[4].sum()

    for i in rng.choice(30, 5, replace=False):
        for k in range(3):
            plus, minus = [s.copy() for s in scene], [s.copy() for s in scene]
            plus[0][i, k] += h
            minus[0][i, k] -= h
            fd = (total(plus) - total(minus)) / (2 * h)
            assert fc[i, k] == pytest.approx(-fd, rel=1e-4, abs=1e-4 * np.abs(fc).max())
    for g in rng.choice(40, 5, replace=False):
        for k in range(3):
            plus, minus = [s.copy() for s in scene], [s.copy() for s in scene]
            plus[3][g, k] += h
            minus[3][g, k] -= h
            fd = (total(plus) - total(minus)) / (2 * h)
            assert fg[g, k] == pytest.approx(-fd, rel=1e-4, abs=1e-4 * np.abs(fg).max())


def test_gel_spring_forces_match_energy_gradient():
    rng = np.random.default_rng(9)
    x = rng.uniform(0, 6, size=(20, 3))
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    i, j = np.nonzero(np.triu(d < 4.0, 1))
    pairs = np.stack([i, j], axis=1)
    rest = d[i, j] * rng.uniform(0.8, 1.2, len(i))
    start, nbr, k, rst = springs_to_csr(20, pairs, rng.uniform(1, 3, len(i)), rest)
    f = np.zeros_like(x)
    spring_forces(x, start, nbr, k, rst, f)
    h = 1e-6
    for p in range(20):
        for c in range(3):
            xp, xm = x.copy(), x.copy()
            xp[p, c] += h
            xm[p, c] -= h
            ep = spring_forces(xp, start, nbr, k, rst, np.zeros_like(x))
            em = spring_forces(xm, start, nbr, k, rst, np.zeros_like(x))
            assert f[p, c] == pytest.approx(-(ep - em) / (2 * h), rel=1e-5, abs=1e-7)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-10)


def test_regularised_adhesion_width_is_c1_and_below_equilibrium():
    from agents.substrate import ADHESION_REGULARISATION as dr, adhesion_width

    below, above = adhesion_width(dr * (1 - 1e-9)), adhesion_width(dr * (1 + 1e-9))
    assert below[0] == pytest.approx(above[0], rel=1e-6)
    assert below[1] == pytest.approx(above[1], rel=1e-6)
    assert adhesion_width(0.0)[0] == 0.0
    assert dr < 4 * P.sigma0 / (15 * P.E0)


def test_nearly_parallel_cells_have_smooth_moment_and_balanced_pair_forces():
    # two side-by-side cells: as the angle between them crosses zero the exact closest pair jumps
    # from one end to the other; the blended contact point keeps the moment arm continuous
    ci, cj = np.zeros(3), np.array([0.0, 1.4, 0.0])
    arms = []
    for angle in np.linspace(-0.02, 0.02, 81):
        nj = np.array([np.cos(angle), np.sin(angle), 0.0])
        a = np.array(cell_cell_contact(ci, np.array([1.0, 0, 0]), 2.0, cj, nj, 2.0, R, E0, EC, DC))
        b = np.array(cell_cell_contact(cj, nj, 2.0, ci, np.array([1.0, 0, 0]), 2.0, R, E0, EC, DC))
        np.testing.assert_allclose(a[:3], -b[:3], atol=1e-9)
        total = a[3:6] + b[3:6] + np.cross(cj, b[:3])
        np.testing.assert_allclose(total, 0.0, atol=1e-9 * np.abs(a[:3]).max())
        arms.append(a[5] / a[1] if a[1] else 0.0)
    assert np.abs(np.diff(arms)).max() < 0.05  # no jump of the arm (would be ~2 um)
    assert abs(arms[40]) < 1e-12  # exactly parallel: middle of the overlap


def test_threaded_kernel_gives_bit_identical_forces():
    # the threaded kernel gathers pair buffers, the serial one adds each pair to both bodies: the
    # same additions in the same order, so the same bits (energies included)
    from agents.forces import assemble_parallel, assemble_serial

    rng = np.random.default_rng(12)
    kp = pack(P, 1000.0)
    cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor = random_gel_scene(rng, 300, 200)
    start, nbr, k, rst = springs_to_csr(len(gpos), pairs, stiff, rest)
    mobile = np.arange(len(gpos), dtype=np.int64)
    outs = []
    for kernel in (assemble_serial, assemble_parallel):
        fc, mc = np.zeros_like(cpos), np.zeros_like(cpos)
        fg, area, en = np.zeros_like(gpos), np.zeros(len(cpos)), np.zeros(5)
        kernel(cpos, cori, clen, gpos, mobile, bonded, anchor, start, nbr, k, rst, kp, True,
               fc, mc, fg, area, en)
        outs.append((fc, mc, fg, area, en))
    for a, b in zip(*outs):
        np.testing.assert_array_equal(a, b)
    assert np.all(outs[0][4] != 0.0) and np.any(outs[0][2])


def test_pairs_evaluated_once_give_both_cells_their_moments():
    # the kernel evaluates each cell-cell pair once and gives j the opposite force at its own contact
    # point; compare with evaluating every pair from both sides
    rng = np.random.default_rng(14)
    kp = pack(P, 1000.0)
    cpos, cori, clen = random_gel_scene(rng, 80, 1)[:3]
    gpos = np.zeros((0, 3))
    fc, mc = np.zeros_like(cpos), np.zeros_like(cpos)
    fg, area, en = np.zeros_like(gpos), np.zeros(len(cpos)), np.zeros(5)
    assemble(cpos, cori, clen, gpos, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.bool_),
             gpos, np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0),
             kp, True, fc, mc, fg, area, en)
    from agents.substrate import cell_glass_contact

    f_ref, m_ref = np.zeros_like(cpos), np.zeros_like(cpos)
    contacts = 0
    for i in range(len(cpos)):
        w = cell_glass_contact(cpos[i], cori[i], clen[i], R, E0, EC, DC, P.sigma0)
        f_ref[i, 2] += w[0]
        m_ref[i] += w[1:4]
        for j in range(len(cpos)):
            if j != i:
                r = cell_cell_contact(cpos[i], cori[i], clen[i], cpos[j], cori[j], clen[j], R, E0,
                                      EC, DC)
                f_ref[i] += r[:3]
                m_ref[i] += r[3:6]
                contacts += r[7] > 0
    assert contacts > 20
    scale = np.abs(f_ref).max()
    np.testing.assert_allclose(fc, f_ref, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(mc, m_ref, rtol=0, atol=1e-9 * scale * 5)


# side by side along x, 1.4 um apart (overlap 0.2 um), the neighbour shifted by 0.4 um along the
# axis, so the overlap of the two centre lines is [-0.6, 1] on cell i and its middle is off centre
PARALLEL_I = (np.zeros(3), np.array([1.0, 0.0, 0.0]), 2.0)
PARALLEL_J_CENTRE, PARALLEL_J_LENGTH = np.array([0.4, 1.4, 0.0]), 2.0


def _exact_arm_on_i(turn_axis, angle):
    """Arclength on cell i of the true closest point to cell j turned by ``angle`` about
    ``turn_axis``: about z (in the plane of the pair) j's end at t = -l/2 comes closest; about y
    (out of that plane) j's centre does."""
    if turn_axis == "z":
        return PARALLEL_J_CENTRE[0] - 0.5 * PARALLEL_J_LENGTH * np.cos(angle)
    return PARALLEL_J_CENTRE[0]


@pytest.mark.parametrize("turn_axis", ["z", "y"])
@pytest.mark.parametrize("angle", [1e-3, 3e-3, 1e-2, 3e-2, 0.05, 0.06, 0.07, 0.1])
def test_nearly_parallel_contact_against_the_energy_gradient(turn_axis, angle):
    """The blended contact (docs/agents.md, eq. (1)): the overlap, hence the force's magnitude, is
    the true one, so |F| is that of the energy gradient; its direction, between the blended points,
    leans from the gradient's by at most about half the angle between the axes (the blended points
    face each other across the mean axis, the true pair across i's own axis); and the moment is the
    gradient's with the contact point moved from the true closest point s* to the documented blend
    s_b = s_m + w (s* - s_m), s_m the middle of the overlap, w = clip((sin^2 - T/2) / (T/2), 0, 1),
    T = NEARLY_PARALLEL. Outside the band (0.1 rad) force and moment are the gradient's."""
    ci, ni, li = PARALLEL_I
    axis = {"z": np.array([0.0, 0.0, 1.0]), "y": np.array([0.0, 1.0, 0.0])}[turn_axis]
    cj, nj, lj = PARALLEL_J_CENTRE, rotate(ni, axis, angle), PARALLEL_J_LENGTH
    r = np.array(cell_cell_contact(ci, ni, li, cj, nj, lj, R, E0, EC, DC))
    force, moment = r[:3], r[3:6]
    h = 1e-7
    grad_f = np.array([-(_cc_energy(ci + h * e, ni, li, cj, nj, lj)
                         - _cc_energy(ci - h * e, ni, li, cj, nj, lj)) / (2 * h)
                       for e in np.eye(3)])
    grad_m = np.array([-(_cc_energy(ci, rotate(ni, e, h), li, cj, nj, lj)
                         - _cc_energy(ci, rotate(ni, e, -h), li, cj, nj, lj)) / (2 * h)
                       for e in np.eye(3)])
    size = np.linalg.norm(grad_f)
    fd_error = 1e-6 * size  # central differences at h = 1e-7 on energies of ~50 pN um

    s_true = _exact_arm_on_i(turn_axis, angle)
    # the energy depends only on the true shortest distance: its moment acts at s*
    np.testing.assert_allclose(grad_m, s_true * np.cross(ni, grad_f), atol=fd_error * li)

    assert np.linalg.norm(force) == pytest.approx(size, rel=1e-6)
    lean = np.arccos(np.clip(force.dot(grad_f) / (np.linalg.norm(force) * size), -1.0, 1.0))
    assert lean <= 0.55 * angle + 1e-6

    sin2 = np.sin(angle) ** 2
    # j's ends project onto i's axis at cj_x -+ (lj/2) cos(angle); the overlap is clipped to i
    reach = 0.5 * lj * np.cos(angle)
    middle = 0.5 * (max(cj[0] - reach, -0.5 * li) + min(cj[0] + reach, 0.5 * li))
    w = min(max((sin2 - 0.5 * NEARLY_PARALLEL) / (0.5 * NEARLY_PARALLEL), 0.0), 1.0)
    s_blend = middle + w * (s_true - middle)
    np.testing.assert_allclose(moment, s_blend * np.cross(ni, force), atol=1e-9 * size)
    # so the moment departs from the gradient's by the move of the contact point, and by the lean
    departure = moment - grad_m - (s_blend - s_true) * np.cross(ni, force)
    assert np.linalg.norm(departure) <= abs(s_true) * np.linalg.norm(force - grad_f) + 2 * fd_error * li
    if sin2 >= NEARLY_PARALLEL:
        np.testing.assert_allclose(force, grad_f, rtol=1e-6, atol=fd_error)
        np.testing.assert_allclose(moment, grad_m, rtol=1e-6, atol=fd_error * li)


def _has_nearly_parallel_contact(i, cpos, cori, clen):
    for j in range(len(cpos)):
        if j != i:
            r = cell_cell_contact(cpos[i], cori[i], clen[i], cpos[j], cori[j], clen[j], R, E0, EC, DC)
            if r[7] > 0 and 1 - cori[i].dot(cori[j]) ** 2 < NEARLY_PARALLEL:
                return True
    return False


def test_assembled_moments_are_the_orientation_gradient_of_the_total_energy():
    # turning one cell by a small angle about each axis changes the energy of the whole scene (its
    # cell, gel and glass contacts) by minus the assembled moment times the angle
    rng = np.random.default_rng(18)
    kp = pack(P, 1000.0)
    scene = list(random_gel_scene(rng, n_cells=30, n_gel=40))
    fc, mc, fg, area, en = _assemble(scene, True, kp)
    cpos, cori, clen = scene[:3]
    h = 1e-6

    def total(sc):
        return _assemble(sc, True, kp)[4].sum()

    # cells that touch something (a moment to test), none in the nearly parallel band
    candidates = [i for i in range(30) if np.abs(mc[i]).max() > 1.0
                  and not _has_nearly_parallel_contact(i, cpos, cori, clen)]
    assert len(candidates) >= 8
    glass = 0
    for i in candidates[:8]:
        glass += cpos[i, 2] - 0.5 * clen[i] * abs(cori[i, 2]) < R
        for k, axis in enumerate(np.eye(3)):
            plus, minus = [s.copy() for s in scene], [s.copy() for s in scene]
            plus[1][i] = rotate(cori[i], axis, h)
            minus[1][i] = rotate(cori[i], axis, -h)
            fd = (total(plus) - total(minus)) / (2 * h)
            assert mc[i, k] == pytest.approx(-fd, rel=1e-4, abs=1e-4 * np.abs(mc).max())
        # no moment about the cell's own axis (turning about it leaves the cell as it is)
        assert abs(mc[i].dot(cori[i])) <= 1e-9 * np.abs(mc[i]).max()
    assert glass >= 1
