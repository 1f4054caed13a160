"""Neighbour lists: every pair within range plus skin is listed, the threaded search and any row
capacity give the same lists, lists reused while the rebuild rule allows (or carried over a division)
give the very same force bits, and the rule catches moves, turns and a changed mobile set."""

import numpy as np

from agents import neighbours
from agents.forces import assemble_with_lists, pack
from agents.gel import springs_to_csr
from agents.neighbours import NeighbourList, build_lists, lists_still_valid
from agents.params import AgentParams

from agent_scenes import random_gel_scene

P = AgentParams()


def test_verlet_lists_reused_across_moves_give_bit_identical_forces():
    # lists built once with a skin and reused while things move, turn and grow less than the skin
    # allows must give the very same bits as lists built for the current state and as all pairs
    # (sorted rows: same summation order; pairs out of contact add exact zeros)
    rng = np.random.default_rng(13)
    kp = pack(P, 1000.0)
    cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor = random_gel_scene(rng, 120, 150)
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
    rng = np.random.default_rng(14)
    cpos, cori, clen, gpos, *_ = random_gel_scene(rng, 200, 300)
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
    from agents.growth import divide
    from agents.state import Cells

    rng = np.random.default_rng(15)
    cpos, cori, clen, gpos, *_ = random_gel_scene(rng, 150, 300)
    clen = clen + 2.0  # long enough to divide into two cells inside the envelope
    mobile = np.arange(0, len(gpos), 2, dtype=np.int64)
    skin = 0.6
    lists = NeighbourList.build(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, skin)
    moved = cpos + rng.normal(size=cpos.shape) * 0.005
    turned = cori + rng.normal(size=cori.shape) * 0.002
    turned /= np.linalg.norm(turned, axis=1)[:, None]
    before = Cells(moved, turned, clen + 0.01, clen / 2, np.ones(len(cpos)), np.zeros(len(cpos), dtype=np.int64))
    which = np.arange(0, len(cpos), 3, dtype=np.int64)
    after = divide(before, which, np.random.default_rng(1), P)
    patched = lists.after_division(len(gpos), which, before, after)
    assert patched.n_cells == after.n and patched.skin == skin
    assert np.array_equal(patched.mobile, mobile) and np.array_equal(patched.ref_gel, gpos[mobile])
    # the reference: the build's for the cells that did not divide, their own now for the daughters
    new = np.concatenate([which, np.arange(len(cpos), after.n)])
    kept = np.setdiff1d(np.arange(len(cpos)), which)
    np.testing.assert_array_equal(patched.ref_pos[new], after.pos[new])
    np.testing.assert_array_equal(patched.ref_pos[kept], cpos[kept])
    r_slack = patched.slack
    assert r_slack[new].min() > 0 and not np.any(r_slack[kept]), r_slack
    assert 2 * r_slack.max() < skin, r_slack.max()
    assert patched.still_valid(after.pos, after.ori, after.length, gpos, mobile)
    fresh = NeighbourList.build(after.pos, after.ori, after.length, gpos, mobile, P.R, P.R_gel, 0.0)

    def pairs(ls, which_list):
        start, nbr = (ls.cc_start, ls.cc_nbr) if which_list == "cc" else (ls.cg_start, ls.cg_nbr)
        return {(i, int(j)) for i in range(len(start) - 1) for j in nbr[start[i]:start[i + 1]]}

    for kind in ("cc", "cg"):
        assert pairs(fresh, kind) <= pairs(patched, kind), kind
    assert len(pairs(fresh, "cc")) > len(after.pos)
    # the patched lists are well formed: symmetric with correct mirrors, sorted rows
    for i in range(len(after.pos)):
        row = patched.cc_nbr[patched.cc_start[i]:patched.cc_start[i + 1]]
        assert np.all(np.diff(row) > 0)
        for q in range(patched.cc_start[i], patched.cc_start[i + 1]):
            assert patched.cc_nbr[patched.cc_mirror[q]] == i
    # a daughter that then moves by the skin invalidates them
    far = after.pos.copy()
    far[len(cpos)] += [skin, 0.0, 0.0]
    assert not patched.still_valid(far, after.ori, after.length, gpos, mobile)


def test_neighbour_list_is_invalid_for_another_mobile_set_or_past_the_skin():
    # the rebuild rule: lists built for one set of mobile gel particles say nothing about another
    # (a released particle is in no list), and a cell moved by half the skin may meet another that
    # moved towards it
    rng = np.random.default_rng(16)
    cpos, cori, clen, gpos, *_ = random_gel_scene(rng, 40, 60)
    mobile = np.arange(0, len(gpos), 2, dtype=np.int64)
    skin = 0.6
    lists = NeighbourList.build(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, skin)
    assert lists.n_cells == len(cpos) and not np.any(lists.slack)
    np.testing.assert_array_equal(lists.arrays[4],
                                  build_lists(cpos, cori, clen, gpos, mobile, P.R, P.R_gel, skin, True)[4])
    assert lists.still_valid(cpos, cori, clen, gpos, mobile)
    assert not lists.still_valid(cpos, cori, clen, gpos, mobile + 1)
    assert not lists.still_valid(cpos, cori, clen, gpos, mobile[:-1])
    nudged = cpos.copy()
    nudged[3, 0] += 0.49 * skin
    assert lists.still_valid(nudged, cori, clen, gpos, mobile)
    nudged[3, 0] += 0.02 * skin
    assert not lists.still_valid(nudged, cori, clen, gpos, mobile)
    gel = gpos.copy()
    gel[mobile[0], 2] += 0.99 * skin
    assert lists.still_valid(cpos, cori, clen, gel, mobile)
    gel[mobile[0], 2] += 0.02 * skin
    assert not lists.still_valid(cpos, cori, clen, gel, mobile)


def test_lists_are_invalidated_by_a_rotation_alone():
    # a long cell turning about its centre sweeps its ends past the skin without moving its centre
    pos = np.zeros((2, 3))
    ori = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    clen = np.array([3.0, 3.0])
    gpos, mobile = np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    ref = (pos.copy(), ori.copy(), clen.copy(), gpos)
    turned = ori.copy()
    turned[0] = [np.cos(0.3), np.sin(0.3), 0.0]
    assert lists_still_valid(pos, ori, clen, gpos, mobile, *ref, 0.6)
    assert not lists_still_valid(pos, turned, clen, gpos, mobile, *ref, 0.6)
