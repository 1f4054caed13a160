"""The Cauchy–Born law of the agents' spring lattice (continuum.fem.lattice_law) in the FE gel."""

import json
import math
import os

import numpy as np
import pytest
import ufl
import dolfinx
import dolfinx.mesh
from mpi4py import MPI

from agents.gel import lattice_springs
from continuum.fem import _dolfinx as dfx
from continuum.fem.blister import Blister
from continuum.fem.lattice_law import lattice_energy

#: Secants (p / mu) / (V / r_i^3) of the FE gel with the lattice's law and with the neo-Hookean at
#: nu = 1/4, both under the lattice's dead load; read by tests/agents/test_agents_blister.py.
REFERENCE = os.path.join(os.path.dirname(__file__), "..", "..", "data", "fe_blister_lattice_law.json")


def cube_energy(F):
    """Spring energy of one lattice cube (a = k = 1) under the homogeneous F, from the springs of
    agents.gel (edges 1/4, face diagonals 1/2 of k): the Cauchy–Born density in units of mu = k / a."""
    corners = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], dtype=float)
    pairs, weight = lattice_springs((2, 2, 2))
    L = corners[pairs[:, 1]] - corners[pairs[:, 0]]
    stretched = np.linalg.norm(L @ F.T, axis=1)
    return float(np.sum(0.5 * weight * (stretched - np.linalg.norm(L, axis=1)) ** 2))


def test_lattice_law_is_the_average_about_the_axis_of_the_spring_lattice():
    # an axisymmetric gradient in (r, z, theta) components; in Cartesian (x = r, y = theta, z) at
    # azimuth phi it is R_phi F R_phi^T, and the law is the lattice's energy averaged over phi
    mesh = dolfinx.mesh.create_unit_square(MPI.COMM_SELF, 1, 1)
    dx = ufl.Measure("dx", domain=mesh)
    for H_rzt in (np.array([[0.5, 0.4, 0.0], [-0.3, -0.3, 0.0], [0.0, 0.0, 0.3]]),
                  np.array([[-0.2, 0.1, 0.0], [0.25, 0.35, 0.0], [0.0, 0.0, -0.15]])):
        H = dolfinx.fem.Constant(mesh, H_rzt)
        density = dfx.assemble_scalar(mesh, dfx.form(lattice_energy(H) * dx))
        F = np.eye(3) + H_rzt[[0, 2, 1]][:, [0, 2, 1]]  # to (r, theta, z)
        rotations = [np.array([[math.cos(p), -math.sin(p), 0], [math.sin(p), math.cos(p), 0],
                               [0, 0, 1]]) for p in np.linspace(0, 2 * math.pi, 720, endpoint=False)]
        average = np.mean([cube_energy(Rp @ F @ Rp.T) for Rp in rotations])
        assert density == pytest.approx(average, rel=1e-8)
    # small strain: the isotropic solid with lambda = mu (nu = 1/4): W = eps : eps + tr(eps)^2 / 2
    rng = np.random.default_rng(3)
    h = 1e-5 * rng.standard_normal(5)
    H_rzt = np.array([[h[0], h[1], 0.0], [h[2], h[3], 0.0], [0.0, 0.0, h[4]]])
    eps = 0.5 * (H_rzt + H_rzt.T)
    density = dfx.assemble_scalar(mesh, dfx.form(lattice_energy(dolfinx.fem.Constant(mesh, H_rzt)) * dx))
    assert density == pytest.approx(np.sum(eps * eps) + 0.5 * np.trace(eps) ** 2, rel=1e-3)


def secants(law, xs, level):
    problem = Blister(level=level, nu=0.25, loading="dead", law=law)
    values = []
    for x in xs:
        if problem.V < 0.1:
            problem.solve_to(min(x, 0.1))
        state, _ = problem.solve_to(x, max_step_ratio=1.1)
        values.append(state.p / x)
    problem.destroy()
    return values


def test_lattice_law_secants_regenerate_the_stored_reference():
    # the lattice law is the neo-Hookean of nu = 1/4 at small strain and softer at finite strain
    # (0.949 against 1.032 at x = 0.5, measured: springs soften in compression)
    with open(REFERENCE) as fh:
        stored = json.load(fh)
    lattice = secants("lattice", stored["x"], stored["level"])
    neo_hookean = secants("neo-hookean", stored["x"], stored["level"])
    assert lattice == pytest.approx(stored["lattice_law"], rel=2e-5)
    assert neo_hookean == pytest.approx(stored["neo_hookean"], rel=2e-5)
    small = secants("lattice", [1e-3], stored["level"])[0]
    assert small == pytest.approx(secants("neo-hookean", [1e-3], stored["level"])[0], rel=1e-3)
    assert neo_hookean[-1] / lattice[-1] - 1 > 0.07


def test_lattice_law_needs_the_lattice_poisson_ratio():
    with pytest.raises(ValueError, match="nu = 0.25"):
        Blister(level=0, nu=0.3, law="lattice")
    with pytest.raises(ValueError):
        Blister(level=0, nu=0.25, law="springs")
