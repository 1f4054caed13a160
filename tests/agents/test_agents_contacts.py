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


def _random_gel_scene(rng, n_cells=60, n_gel=80):
    cpos = rng.uniform([-5, -5, 0.5], [5, 5, 4], size=(n_cells, 3))
    cori = rng.normal(size=(n_cells, 3))
    cori /= np.linalg.norm(cori, axis=1)[:, None]
    clen = rng.uniform(1.0, 3.0, n_cells)
    gpos = rng.uniform([-6, -6, 2.0], [6, 6, 8], size=(n_gel, 3))
    # a random spring network among close gel particles
    d = np.linalg.norm(gpos[:, None] - gpos[None], axis=2)
    i, j = np.nonzero(np.triu(d < 4.0, 1))
    pairs = np.stack([i, j], axis=1)
    rest = d[i, j] * rng.uniform(0.9, 1.1, len(i))
    stiff = rng.uniform(500, 2000, len(i))
    bonded = rng.uniform(size=n_gel) < 0.3
    anchor = gpos + rng.normal(size=gpos.shape) * 0.2
    return cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor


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
        scene = _random_gel_scene(rng)
        a = _assemble(scene, True, kp)
        b = _assemble(scene, False, kp)
        assert np.abs(a[0]).max() > 0 and np.abs(a[2]).max() > 0
        for x, y in zip(a, b):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-9)


def test_assembled_forces_are_the_gradient_of_the_total_energy():
    rng = np.random.default_rng(8)
    kp = pack(P, 1000.0)
    scene = list(_random_gel_scene(rng, n_cells=30, n_gel=40))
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
    cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor = _random_gel_scene(rng, 300, 200)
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


def test_verlet_lists_reused_across_moves_give_bit_identical_forces():
    # lists built once with a skin and reused while things move, turn and grow less than the skin
    # allows must give the very same bits as lists built for the current state and as all pairs
    # (sorted rows: same summation order; pairs out of contact add exact zeros)
    from agents.forces import assemble_with_lists
    from agents.neighbours import build_lists, lists_still_valid

    rng = np.random.default_rng(13)
    kp = pack(P, 1000.0)
    cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor = _random_gel_scene(rng, 120, 150)
    start, nbr, k, rst = springs_to_csr(len(gpos), pairs, stiff, rest)
    mobile = np.arange(0, len(gpos), 2, dtype=np.int64)
    skin = 0.6
    lists = build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, skin, True)
    ref = (cpos.copy(), cori.copy(), clen.copy(), gpos[mobile].copy())
    checked = 0
    for _ in range(20):
        cpos = cpos + rng.normal(size=cpos.shape) * 0.01
        cori = cori + rng.normal(size=cori.shape) * 0.01
        cori /= np.linalg.norm(cori, axis=1)[:, None]
        clen = clen + 0.005
        gpos = gpos.copy()
        gpos[mobile] += rng.normal(size=(len(mobile), 3)) * 0.01
        if not lists_still_valid(cpos, cori, clen, gpos, mobile, *ref, skin):
            break
        outs = []
        for ls in (lists, build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, 0.0, True),
                   build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, 0.0, False)):
            fc, mc = np.zeros_like(cpos), np.zeros_like(cpos)
            fg, area, en = np.zeros_like(gpos), np.zeros(len(cpos)), np.zeros(5)
            assemble_with_lists(cpos, cori, clen, gpos, mobile, bonded, anchor, start, nbr, k, rst, kp,
                                *ls, fc, mc, fg, area, en)
            outs.append((fc, mc, fg, area, en))
        for other in outs[1:]:
            for a, b in zip(outs[0], other):
                np.testing.assert_array_equal(a, b)
        assert np.any(outs[0][0])
        checked += 1
    assert checked >= 3
    # the segment-distance lists hold fewer pairs than the centre-distance range would
    all_pairs = build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, 0.0, False)
    assert lists[1].shape[0] < all_pairs[1].shape[0]


def test_list_build_threaded_or_with_cut_rows_gives_the_same_lists(monkeypatch):
    # rows found in parallel into fixed-capacity buffers; a row longer than the capacity is
    # retried, so tiny capacities, the threaded search and the serial one give the same lists
    from agents import neighbours

    rng = np.random.default_rng(14)
    cpos, cori, clen, gpos, *_ = _random_gel_scene(rng, 200, 300)
    mobile = np.arange(0, len(gpos), 3, dtype=np.int64)
    args = (cpos, cori, clen, gpos, mobile, P.R, P.R_gel, 0.6, True)
    reference = neighbours.build_lists(*args, parallel=False)
    assert reference[1].shape[0] > 2 * len(cpos) and reference[4].shape[0] > len(cpos)
    for parallel in (False, True):
        got = neighbours.build_lists(*args, parallel=parallel)
        for a, b in zip(reference, got):
            np.testing.assert_array_equal(a, b)
    monkeypatch.setattr(neighbours, "LIST_CAPACITY", (1, 1))
    for a, b in zip(reference, neighbours.build_lists(*args, parallel=True)):
        np.testing.assert_array_equal(a, b)
    # every listed pair is within range, and every pair within range is listed
    d_cc = reference[1].shape[0]
    brute = sum(1 for i in range(len(cpos)) for j in range(len(cpos)) if i != j
                and neighbours._segment_gap2(cpos, cori, clen, i, j) < (2 * P.R + 0.6) ** 2)
    assert d_cc == brute
    brute = sum(1 for i in range(len(cpos)) for g in range(len(gpos))
                if neighbours._point_gap2(*gpos[g], cpos, cori, clen, i) < (P.R + P.R_gel + 0.6) ** 2)
    assert reference[4].shape[0] == brute


def test_lists_hold_the_gel_particles_in_the_skin_band_beyond_the_outermost_cells():
    # the list search reaches range plus skin beyond the outermost cells on every side: particles
    # in the skin band past the cells' ends (once missed below the lowest cell: the search grid's
    # margin was the range alone)
    from agents import neighbours

    R, Rg, skin = P.R, P.R_gel, 0.6
    cpos = np.array([[0.0, 0.0, 1.0], [3.0, 0.5, 1.0]])
    cori = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    clen = np.array([3.0, 2.0])
    gap = R + Rg + 0.5 * skin
    gpos = np.array([[-1.5 - gap, 0.0, 1.0], [4.0 + gap, 0.5, 1.0], [0.0, -gap, 1.0],
                     [0.0, gap, 1.0], [0.0, 0.0, 1.0 + gap], [0.0, 20.0, 1.0]])
    mobile = np.arange(len(gpos), dtype=np.int64)
    expected = [{g for g in range(len(gpos))
                 if neighbours._point_gap2(*gpos[g], cpos, cori, clen, i) < (R + Rg + skin) ** 2}
                for i in range(2)]
    assert {0, 2, 3, 4} <= expected[0] and 1 in expected[1] and 5 not in expected[0] | expected[1]
    for parallel in (False, True):
        lists = neighbours.build_lists(cpos, cori, clen, gpos, mobile, R, Rg, skin, True,
                                   parallel=parallel)
        cg_start, cg_nbr = lists[3], lists[4]
        for i in range(2):
            assert set(cg_nbr[cg_start[i]:cg_start[i + 1]]) == expected[i]


def test_lists_after_division_hold_every_pair_in_range():
    # divide a third of the cells of a random scene after lists were built and the cells moved a
    # little: the carried-over lists must contain every pair the fresh (skin 0) lists contain, and
    # be valid exactly while the slack bound says so
    from agents import neighbours
    from agents.growth import divide
    from agents.state import Cells

    rng = np.random.default_rng(15)
    cpos, cori, clen, gpos, *_ = _random_gel_scene(rng, 150, 300)
    clen = clen + 2.0  # long enough to divide into two cells inside the envelope
    mobile = np.arange(0, len(gpos), 2, dtype=np.int64)
    skin = 0.6
    lists = neighbours.build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, skin, True)
    slack = np.zeros(len(cpos))
    moved = cpos + rng.normal(size=cpos.shape) * 0.005
    turned = cori + rng.normal(size=cori.shape) * 0.002
    turned /= np.linalg.norm(turned, axis=1)[:, None]
    before = Cells(moved, turned, clen + 0.01, clen / 2, np.ones(len(cpos)), np.zeros(len(cpos), dtype=np.int64))
    which = np.arange(0, len(cpos), 3, dtype=np.int64)
    after = divide(before, which, np.random.default_rng(1), P)
    patched, r_pos, r_ori, r_len, r_slack = neighbours.lists_after_division(
        len(gpos), mobile, lists[0], lists[1], lists[3], lists[4], which, before.pos, before.ori,
        before.length, after.pos, after.ori, after.length, cpos, cori, clen, slack)
    assert r_slack[which].min() > 0 and np.all(r_slack[len(cpos):] > 0), r_slack
    assert 2 * r_slack.max() < skin, r_slack.max()
    assert neighbours.lists_still_valid_with_slack(after.pos, after.ori, after.length, gpos, mobile, r_pos,
                                               r_ori, r_len, gpos[mobile], r_slack, skin)
    fresh = neighbours.build_lists(after.pos, after.ori, after.length, gpos, mobile, P.R, P.R_gel, 0.0,
                               True)

    def pairs(ls, which_list):
        start, nbr = (ls[0], ls[1]) if which_list == "cc" else (ls[3], ls[4])
        return {(i, int(j)) for i in range(len(start) - 1) for j in nbr[start[i]:start[i + 1]]}

    for kind in ("cc", "cg"):
        assert pairs(fresh, kind) <= pairs(patched, kind), kind
    assert len(pairs(fresh, "cc")) > len(after.pos)
    # the patched lists are well formed: symmetric with correct mirrors, sorted rows
    cc_start, cc_nbr, cc_mirror = patched[0], patched[1], patched[2]
    for i in range(len(after.pos)):
        row = cc_nbr[cc_start[i]:cc_start[i + 1]]
        assert np.all(np.diff(row) > 0)
        for q in range(cc_start[i], cc_start[i + 1]):
            assert cc_nbr[cc_mirror[q]] == i
    # a daughter that then moves by the skin invalidates them
    far = after.pos.copy()
    far[len(cpos)] += [skin, 0.0, 0.0]
    assert not neighbours.lists_still_valid_with_slack(far, after.ori, after.length, gpos, mobile, r_pos,
                                                   r_ori, r_len, gpos[mobile], r_slack, skin)


def test_lists_are_invalidated_by_a_rotation_alone():
    # a long cell turning about its centre sweeps its ends past the skin without moving its centre
    from agents.neighbours import lists_still_valid

    pos = np.zeros((2, 3))
    ori = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    clen = np.array([3.0, 3.0])
    gpos, mobile = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    ref = (pos.copy(), ori.copy(), clen.copy(), gpos)
    turned = ori.copy()
    turned[0] = [np.cos(0.3), np.sin(0.3), 0.0]
    assert lists_still_valid(pos, ori, clen, gpos, mobile, *ref, 0.6)
    assert not lists_still_valid(pos, turned, clen, gpos, mobile, *ref, 0.6)


def test_pairs_evaluated_once_give_both_cells_their_moments():
    # the kernel evaluates each cell-cell pair once and gives j the opposite force at its own contact
    # point; compare with evaluating every pair from both sides
    rng = np.random.default_rng(14)
    kp = pack(P, 1000.0)
    cpos, cori, clen = _random_gel_scene(rng, 80, 1)[:3]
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
