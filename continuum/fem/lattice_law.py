r"""The stored energy of the agents' particle gel as a continuum: its Cauchy–Born law, averaged about z.

Units: stresses in the lattice's shear modulus mu = k / a (k the spring stiffness, a the spacing).

The lattice (``agents.gel``)
    A simple-cubic lattice of spacing a with linear springs of equal stiffness k along the cube
    edges and the face diagonals. Per lattice node there are 3 edge springs (rest length a) and 6
    face diagonals (rest length sqrt(2) a). Its small-strain elastic constants are C11 = 3 k / a,
    C12 = C44 = k / a: isotropic, lambda = mu = k / a, nu = 1/4, E = 5 k / (2 a).

Cauchy–Born energy
    The simple-cubic lattice is a Bravais lattice, so under a homogeneous deformation gradient F
    every spring L deforms to F L and the energy per reference volume a^3 is exactly

        W(F) = (1 / a^3) sum_L (k / 2) (|F L| - |L|)^2
             = mu sum_L (1 / 2) (|L| / a)^2 (|F n_L| - 1)^2,      n_L = L / |L|,

    over the 9 springs of a node: the edges (1,0,0), (0,1,0), (0,0,1) and the diagonals (1,+-1,0),
    (1,0,+-1), (0,1,+-1). It is the lattice's own finite-strain law: a linear spring stiffens in
    tension and softens in compression, unlike the neo-Hookean solid of the same small-strain
    constants (uniaxial secant modulus 1.135 E at +20 % strain against the neo-Hookean's 0.882 E;
    docs/agents.md, "The particle gel against the finite-element gel").

Average about the axis
    The lattice is cubic, the finite-element gel axisymmetric. An axisymmetric displacement has at
    azimuth phi the deformation gradient R_phi F R_phi^T, F its value in the (r, z, theta) frame;
    integrated over phi the lattice's energy is 2 pi times the average of W over the lattice's
    rotations about z. With the cube's z axis along the symmetry axis, that average takes the
    in-plane springs (the x and y edges, the (1,+-1,0) diagonals) to directions
    n_psi = cos psi e_r + sin psi e_theta and the inclined diagonals to
    m_psi = (cos psi e_r + e_z + sin psi e_theta) / sqrt(2), psi uniform:

        W_z(F) / mu = (1/2) (|F e_z| - 1)^2 + 3 <(|F n_psi| - 1)^2>_psi + 4 <(|F m_psi| - 1)^2>_psi.

    So the finite-element energy of any axisymmetric field equals the lattice's Cauchy–Born energy
    of it; only the lattice's non-axisymmetric relaxation is left out. The averages are periodic
    and smooth in psi: the trapezoid rule with 8 points over psi in [0, pi) for the first (|F n|
    has period pi) and 16 over [0, 2 pi) for the second is exact to 1e-9 relative at stretches of
    1.5 (measured against 2000 rotations of the lattice law); both integrands are even in psi, so
    5 and 9 distinct directions are evaluated.

Round-off
    |F n| - 1 is formed as (2 n.H n + |H n|^2) / (|F n| + 1) from the displacement gradient H, so
    that nothing of size 1 is subtracted (as for the neo-Hookean invariants in
    :mod:`continuum.fem.materials`).
"""

import math

import ufl

__all__ = ["LATTICE_NU", "lattice_energy", "lattice_directions"]

#: Poisson's ratio of the spring lattice (a central-force cubic lattice with equal edge and
#: diagonal stiffness): lambda = mu.
LATTICE_NU = 0.25

IN_PLANE_POINTS = 8  # trapezoid points over psi in [0, pi)
INCLINED_POINTS = 16  # trapezoid points over psi in [0, 2 pi)


def _even_trapezoid(points, period):
    """(psi, weight) of the trapezoid rule over one period for an integrand even in psi, folded
    onto psi in [0, period / 2]; weights sum to 1."""
    nodes = []
    for j in range(points // 2 + 1):
        weight = 1.0 if j in (0, points // 2) else 2.0
        nodes.append((j * period / points, weight / points))
    return nodes


def lattice_directions():
    """(weight, unit direction in (r, z, theta) components) of W_z / mu = sum weight (|F n| - 1)^2
    (module docstring); the weights sum to 1/2 + 3 + 4 = 15/2."""
    terms = [(0.5, (0.0, 1.0, 0.0))]
    for psi, w in _even_trapezoid(IN_PLANE_POINTS, math.pi):
        terms.append((3.0 * w, (math.cos(psi), 0.0, math.sin(psi))))
    root_half = math.sqrt(0.5)
    for psi, w in _even_trapezoid(INCLINED_POINTS, 2.0 * math.pi):
        terms.append((4.0 * w, (root_half * math.cos(psi), root_half, root_half * math.sin(psi))))
    return terms


def lattice_energy(H, mu=1.0):
    """W_z(F) of the module docstring, F = I + H, H the axisymmetric displacement gradient in
    (r, z, theta) components (:func:`continuum.fem.materials.displacement_gradient`)."""
    total = 0
    for weight, direction in lattice_directions():
        n = ufl.as_vector(direction)
        Hn = H * n
        stretch_sq_minus_1 = 2 * ufl.inner(n, Hn) + ufl.inner(Hn, Hn)
        stretch_minus_1 = stretch_sq_minus_1 / (ufl.sqrt(1 + stretch_sq_minus_1) + 1)
        total = total + weight * stretch_minus_1**2
    return mu * total
