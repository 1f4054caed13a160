"""Axisymmetric finite-strain kinematics and neo-Hookean stored-energy densities.

Coordinates are (R, Z) in the reference meridian plane; the displacement is (u_r, u_z); the hoop
stretch is 1 + u_r / R. All energies are per unit reference volume, in units of the shear modulus mu.
"""

import ufl


def deformation_gradient(u, R):
    """F = I + Grad u in (r, z, theta) for an axisymmetric displacement; F_thth = 1 + u_r / R."""
    return ufl.as_tensor([[1 + u[0].dx(0), u[0].dx(1), 0],
                          [u[1].dx(0), 1 + u[1].dx(1), 0],
                          [0, 0, 1 + u[0] / R]])


def lame_lambda(mu, nu):
    """First Lame parameter lambda = 2 mu nu / (1 - 2 nu) (infinite at nu = 1/2)."""
    return 2.0 * mu * nu / (1.0 - 2.0 * nu)


def neo_hookean_mixed(F, q, mu=1.0, inv_lambda=0.0):
    """Mixed (displacement, pressure) neo-Hookean energy density.

        psi = mu/2 (I1 - 3 - 2 ln J) + q ln J - q^2 / (2 lambda)

    Stationarity in q gives q = lambda ln J and hence the compressible density
    mu/2 (I1 - 3 - 2 ln J) + lambda/2 (ln J)^2; with ``inv_lambda = 0`` it enforces ln J = 0 exactly
    (incompressible, nu = 1/2), where psi reduces to W = mu/2 (I1 - 3). One formulation thus covers
    nu in [0.3, 1/2] without volumetric locking.
    """
    J = ufl.det(F)
    I1 = ufl.tr(F.T * F)
    lnJ = ufl.ln(J)
    return 0.5 * mu * (I1 - 3 - 2 * lnJ) + q * lnJ - 0.5 * inv_lambda * q**2


def stored_energy_density(F, mu=1.0, lmbda=None):
    """Pure-displacement neo-Hookean density mu/2 (I1 - 3 - 2 ln J) + lambda/2 (ln J)^2 (for checks)."""
    J = ufl.det(F)
    psi = 0.5 * mu * (ufl.tr(F.T * F) - 3 - 2 * ufl.ln(J))
    if lmbda is not None:
        psi = psi + 0.5 * lmbda * ufl.ln(J) ** 2
    return psi
