"""The particle gel is the linear-elastic solid it is set to be; gel-glass bonds; freezing far gel."""

import numpy as np
import pytest

from agents.gel import build_gel, lattice_springs, measure_youngs_modulus, spring_constant
from agents.params import AgentParams


@pytest.mark.parametrize("E, spacing", [(3750.0, 4.0), (6.5e4, 3.0)])
def test_measured_modulus_matches_setting_within_10_percent(E, spacing):
    measured, poisson = measure_youngs_modulus(E, spacing, n=6)
    assert measured == pytest.approx(E, rel=0.10)
    assert poisson == pytest.approx(0.25, abs=0.02)


def test_uniform_spring_weights_would_miss_the_modulus():
    # the calibration depends on the face/edge weights: a block whose surface springs had full
    # stiffness would be stiffer by more than 10 % at n = 4 (guards against silently dropping them)
    pairs, weight = lattice_springs((4, 4, 4))
    assert set(np.round(np.unique(weight), 6)) == {0.25, 0.5, 1.0}
    interior = (weight == 1.0).sum()
    assert interior < len(weight)
    assert spring_constant(1000.0, 2.0) == pytest.approx(800.0)


def test_gel_box_is_bonded_outside_the_defect_and_fixed_far_away():
    p = AgentParams()
    lat = build_gel(p, 64, np.array([[0, 0, p.R]]), np.array([[1.0, 0, 0]]), np.array([1.0]))
    r = np.hypot(lat.reference[:, 0], lat.reference[:, 1])
    assert not lat.bonded[r < p.r_i].any()
    assert lat.bonded[lat.bottom & (r > p.r_i)].all()
    assert lat.fixed[np.abs(lat.reference[:, 0]) >= lat.half_width - 1e-9].all()
    assert lat.fixed[lat.reference[:, 2] >= lat.reference[:, 2].max() - 1e-9].all()
    # no particle overlaps the founder cell
    rel = lat.reference - np.array([0, 0, p.R])
    s = np.clip(rel[:, 0], -0.5, 0.5)
    d = np.linalg.norm(rel - s[:, None] * np.array([1.0, 0, 0]), axis=1)
    assert d.min() >= p.R + p.R_gel


def test_gel_glass_bond_breaks_at_its_opening_and_stores_gamma_a2():
    from agents.forces import bond_stiffness
    from agents.simulation import Simulation

    p = AgentParams()
    sim = Simulation(p, generations=3, seed=0)
    k_b = bond_stiffness(p)
    assert 0.5 * k_b * p.gel_bond_opening ** 2 == pytest.approx(p.Gamma * p.gel_spacing ** 2)
    bonded = np.flatnonzero(sim.gel.bonded)
    a, b = bonded[:2]
    sim.gel.pos[a] = sim.lattice.anchor[a] + [0.0, 0.0, 0.99 * p.gel_bond_opening]
    sim.gel.pos[b] = sim.lattice.anchor[b] + [0.0, 0.0, 1.01 * p.gel_bond_opening]
    sim._debond(np.array([a, b], dtype=np.int64))
    assert sim.gel.bonded[a] and not sim.gel.bonded[b]
    # irreversible: back at its anchor the broken bond stays broken
    sim.gel.pos[b] = sim.lattice.anchor[b]
    sim._debond(np.array([a, b], dtype=np.int64))
    assert not sim.gel.bonded[b]
    assert sim.observe()["debonded_radius_um"] >= np.hypot(*sim.lattice.anchor[b, :2]) - 1e-9


def test_release_check_finds_exactly_the_particles_near_a_centre_line():
    # near_cells prunes bins by their distance: it must give the brute-force answer, including
    # particles just inside and just outside the distance of the longest cell's ends
    from agents.gel import near_cells

    rng = np.random.default_rng(5)
    n, distance = 300, 3.0
    cpos = rng.uniform([-8, -8, 0.5], [8, 8, 6], size=(n, 3))
    cori = rng.normal(size=(n, 3))
    cori /= np.linalg.norm(cori, axis=1)[:, None]
    clen = rng.uniform(0.5, 3.0, n)
    clen[0] = 6.0
    end = cpos[0] + 0.5 * clen[0] * cori[0]
    gpos = np.vstack([rng.uniform(-16, 16, size=(4000, 3)),
                      end + (distance - 1e-6) * cori[0], end + (distance + 1e-6) * cori[0]])
    candidates = np.arange(0, len(gpos), dtype=np.int64)[::-1].copy()

    x = gpos[candidates][:, None, :]
    s = np.clip(np.einsum("gcd,cd->gc", x - cpos, cori), -0.5 * clen, 0.5 * clen)
    gap = np.linalg.norm(cpos + s[..., None] * cori - x, axis=2)
    brute = gap.min(axis=1) < distance
    got = near_cells(gpos, candidates, cpos, cori, clen, distance)
    np.testing.assert_array_equal(got, brute)
    assert 0 < brute.sum() < len(brute) and brute[1]
