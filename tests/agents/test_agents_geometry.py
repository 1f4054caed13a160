"""Shortest distance between centre-line segments against a brute-force reference."""

import numpy as np
import pytest

from agents.geometry import point_segment, segment_distance


def brute_force(c1, n1, l1, c2, n2, l2, samples=801):
    """Minimum over a fine grid in (s, t), refined by a second grid around the best cell."""
    s = np.linspace(-l1 / 2, l1 / 2, samples)
    # for each s the best t is the clamped projection: exact in t, sampled in s
    p = c1[None] + s[:, None] * n1[None]
    tt = np.clip((p - c2[None]) @ n2, -l2 / 2, l2 / 2)
    d = np.linalg.norm(p - c2[None] - tt[:, None] * n2[None], axis=1)
    k = np.argmin(d)
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, samples - 1)]
    s = np.linspace(lo, hi, samples)
    p = c1[None] + s[:, None] * n1[None]
    tt = np.clip((p - c2[None]) @ n2, -l2 / 2, l2 / 2)
    return np.linalg.norm(p - c2[None] - tt[:, None] * n2[None], axis=1).min()


def unit(v):
    return v / np.linalg.norm(v)


def random_pairs(rng, count):
    for m in range(count):
        c1, c2 = rng.normal(size=3), rng.normal(size=3) * 1.5
        n1 = unit(rng.normal(size=3))
        kind = m % 4
        if kind == 0:
            n2 = n1.copy()  # exactly parallel
        elif kind == 1:
            n2 = -n1  # antiparallel
        elif kind == 2:
            n2 = unit(n1 + 1e-9 * rng.normal(size=3))  # nearly parallel
        else:
            n2 = unit(rng.normal(size=3))
        yield c1, n1, rng.uniform(0.1, 4), c2, n2, rng.uniform(0.1, 4)


def test_segment_distance_matches_brute_force_including_parallel():
    rng = np.random.default_rng(11)
    for c1, n1, l1, c2, n2, l2 in random_pairs(rng, 400):
        d, s, t = segment_distance(c1, n1, l1, c2, n2, l2)
        assert abs(s) <= l1 / 2 + 1e-12 and abs(t) <= l2 / 2 + 1e-12
        ref = brute_force(c1, n1, l1, c2, n2, l2)
        assert np.linalg.norm(d) == pytest.approx(ref, abs=1e-7)


def test_crossing_segments_have_zero_distance_at_the_crossing():
    c1, n1 = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    c2, n2 = np.array([0.3, -0.4, 0]), unit(np.array([0.0, 1, 0]))
    d, s, t = segment_distance(c1, n1, 2.0, c2, n2, 2.0)
    assert np.linalg.norm(d) == pytest.approx(0.0, abs=1e-14)
    assert s == pytest.approx(0.3) and t == pytest.approx(0.4)


def test_parallel_overlapping_segments_touch_at_the_middle_of_the_overlap():
    c1, n = np.array([0.0, 0, 0]), np.array([1.0, 0, 0])
    c2 = np.array([1.0, 1.0, 0])
    d, s, t = segment_distance(c1, n, 2.0, c2, n, 2.0)  # overlap of x in [0, 1]
    assert s == pytest.approx(0.5) and t == pytest.approx(-0.5)
    np.testing.assert_allclose(d, [0, -1, 0])


def test_point_segment_clamps_to_the_ends():
    assert point_segment(5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0) == 1.0
    assert point_segment(0.2, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0) == pytest.approx(0.2)
