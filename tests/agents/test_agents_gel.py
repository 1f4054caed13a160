"""The particle gel is the linear-elastic solid it is set to be; gel-glass bonds; freezing far gel."""

import numpy as np
import pytest

import agents.gel as gel
from agents.gel import build_gel, lattice_springs, measure_youngs_modulus
from agents.params import AgentParams


@pytest.mark.parametrize("E, spacing", [(3750.0, 4.0), (6.5e4, 3.0)])
def test_measured_modulus_matches_setting(E, spacing):
    # E = 5k/(2a) and nu = 1/4 hold for the linear lattice; at 0.1 % strain the block measures
    # +0.07 % (geometric nonlinearity), so 0.2 % leaves room only for that
    measured, poisson = measure_youngs_modulus(E, spacing, n=6)
    assert measured == pytest.approx(E, rel=2e-3)
    assert poisson == pytest.approx(0.25, abs=1e-3)


def _uniform_weights(shape):
    pairs, weight = lattice_springs(shape)
    return pairs, np.ones_like(weight)


def test_uniform_spring_weights_would_miss_the_modulus(monkeypatch):
    # the calibration rests on the face/edge weights (1/2, 1/4 of k on free faces): the same block
    # with every spring at full k has stiff faces, which the measurement must see (+30 % at n = 6,
    # shrinking with the block as the surface fraction does), and a Poisson's ratio below 1/4
    pairs, weight = lattice_springs((4, 4, 4))
    assert set(np.round(np.unique(weight), 6)) == {0.25, 0.5, 1.0}
    E, spacing = 3750.0, 4.0
    weighted, nu_weighted = measure_youngs_modulus(E, spacing, n=6)
    monkeypatch.setattr(gel, "lattice_springs", _uniform_weights)
    miss = [measure_youngs_modulus(E, spacing, n=n)[0] / E - 1.0 for n in (4, 6)]
    _, nu_uniform = measure_youngs_modulus(E, spacing, n=6)
    assert abs(weighted / E - 1.0) < 2e-3 and nu_weighted == pytest.approx(0.25, abs=1e-3)
    assert miss[1] > 0.2 and miss[0] > miss[1]
    assert nu_uniform < 0.2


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


def test_cubic_bond_is_the_cohesive_law_stores_gamma_a2_and_breaks_at_its_opening():
    # the finite-element interface's law on one site: force = -grad energy, peak F_max at u_c / 3,
    # Gamma a^2 stored at u_c where the force vanishes, and the run breaks it there
    from agents.forces import bond_peak_force
    from agents.simulation import Simulation
    from agents.substrate import gel_glass_cubic_bond

    p = AgentParams(gel_bond_law="cubic", gel_bond_opening=3.0)
    F_max, u_c = bond_peak_force(p), p.gel_bond_opening
    anchor = np.array([1.0, -2.0, 0.8])
    direction = np.array([0.3, -0.4, 0.866])
    direction /= np.linalg.norm(direction)
    for s in (0.1, 1.0 / 3.0, 0.6, 0.95):
        x = anchor + s * u_c * direction
        fx, fy, fz, energy = gel_glass_cubic_bond(*x, *anchor, F_max, u_c)
        h = 1e-6
        grad = [(gel_glass_cubic_bond(*(x + h * e), *anchor, F_max, u_c)[3]
                 - gel_glass_cubic_bond(*(x - h * e), *anchor, F_max, u_c)[3]) / (2 * h)
                for e in np.eye(3)]
        assert np.allclose([fx, fy, fz], -np.array(grad), rtol=1e-6, atol=1e-6 * F_max)
        if s == 1.0 / 3.0:
            assert np.linalg.norm([fx, fy, fz]) == pytest.approx(F_max, rel=1e-12)
    _, _, _, stored = gel_glass_cubic_bond(*(anchor + u_c * direction), *anchor, F_max, u_c)
    assert stored == pytest.approx(p.Gamma * p.gel_spacing ** 2, rel=1e-12)
    assert gel_glass_cubic_bond(*(anchor + 1.5 * u_c * direction), *anchor, F_max, u_c)[:3] == (0, 0, 0)

    sim = Simulation(p, generations=3, seed=0)
    a, b = np.flatnonzero(sim.gel.bonded)[:2]
    sim.gel.pos[a] = sim.lattice.anchor[a] + [0.0, 0.0, 0.99 * u_c]
    sim.gel.pos[b] = sim.lattice.anchor[b] + [0.0, 0.0, 1.01 * u_c]
    sim._debond(np.array([a, b], dtype=np.int64))
    assert sim.gel.bonded[a] and not sim.gel.bonded[b]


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
