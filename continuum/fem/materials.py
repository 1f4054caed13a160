"""Axisymmetric finite-strain kinematics and neo-Hookean stored-energy densities.

Coordinates are (R, Z) in the reference meridian plane; the displacement is (u_r, u_z); the hoop
stretch is 1 + u_r / R. All energies are per unit reference volume, in units of the shear modulus mu.
"""

import ufl

__all__ = ["displacement_gradient", "deformation_gradient", "log1p", "invariants", "lame_lambda",
           "neo_hookean_mixed"]


def displacement_gradient(u, R):
    """H = Grad u in (r, z, theta) for an axisymmetric displacement; H_thth = u_r / R."""
    return ufl.as_tensor([[u[0].dx(0), u[0].dx(1), 0],
                          [u[1].dx(0), u[1].dx(1), 0],
                          [0, 0, u[0] / R]])


def deformation_gradient(u, R):
    """F = I + H, with the hoop stretch F_thth = 1 + u_r / R."""
    return ufl.Identity(3) + displacement_gradient(u, R)


def log1p(j, switch=1e-4):
    """ln(1 + j) without the round-off of forming 1 + j when |j| is small (UFL has no log1p)."""
    series = j - j**2 / 2 + j**3 / 3 - j**4 / 4
    return ufl.conditional(ufl.lt(abs(j), switch), series, ufl.ln(1 + j))


def invariants(H):
    """(I1 - 3, ln J) of F = I + H, evaluated from H so that nothing of size 1 is subtracted.

    Forming I1 = tr(F^T F) and subtracting 3 leaves a round-off of 1e-16 at every quadrature point;
    integrated over the gel (volume ~ R_out^3 = 1e5 r_b^3) that is an absolute error of 1e-11 in f,
    which was 0.1 % of f at x = 1e-4 and 16 % at x = 1e-5. From H the error is relative to the strain.
    """
    trH = ufl.tr(H)
    I1_minus_3 = 2 * trH + ufl.inner(H, H)
    J_minus_1 = trH + 0.5 * (trH**2 - ufl.tr(H * H)) + ufl.det(H)
    return I1_minus_3, log1p(J_minus_1)


def lame_lambda(mu, nu):
    """First Lame parameter lambda = 2 mu nu / (1 - 2 nu) (infinite at nu = 1/2)."""
    return 2.0 * mu * nu / (1.0 - 2.0 * nu)


def neo_hookean_mixed(H, q, mu=1.0, inv_lambda=0.0):
    """Mixed (displacement, pressure) neo-Hookean energy density.

        psi = mu/2 (I1 - 3 - 2 ln J) + q ln J - q^2 / (2 lambda)

    with H = F - I the displacement gradient. Stationarity in q gives q = lambda ln J and hence the compressible density
    mu/2 (I1 - 3 - 2 ln J) + lambda/2 (ln J)^2; with ``inv_lambda = 0`` it enforces ln J = 0 exactly
    (incompressible, nu = 1/2), where psi reduces to W = mu/2 (I1 - 3). One formulation thus covers
    nu in [0.25, 1/2] (continuum.fem.blister.check_nu) without volumetric locking.
    """
    I1_minus_3, lnJ = invariants(H)
    return 0.5 * mu * (I1_minus_3 - 2 * lnJ) + q * lnJ - 0.5 * inv_lambda * q**2
