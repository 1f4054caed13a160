"""The agent model's physical parameters as the continuum model's: matched-physics references.

The continuum model (Supplementary Notes 2 of Nijjer et al., Nature Physics 19, 1936 (2023)) writes
the basal radius of a colony under a gel as eq. (14),

    H dr_b/dV = M F(V / r_b^3) / V - 1 / (V r_b)        (lengths in r_i, volumes in r_i^3),

with the two groups defined right after it,

    M = 3 mu r_i / (2 pi Gamma)        (dimensionless modulus; mu the gel's shear modulus)
    H = eta g r_i^2 / (4 Gamma)        (dimensionless friction)

and, for a gel of Young's modulus E and Poisson ratio nu, mu = E / (2 (1 + nu)). The cohesive
finite-element model of the continuum package takes besides M the interface strength sigma_max in
units of mu and the gel's nu (units r_i and mu; its fracture energy is Gamma / (mu r_i) = 3 / (2 pi M)).

The agents' gel-glass interface is a linear bond per bottom particle that stores Gamma per area and
breaks at the opening u_c (``gel_bond_opening``, docs/agents.md), so its traction rises linearly to
the strength

    sigma_max = 2 Gamma / u_c                    (Gamma = sigma_max u_c / 2, the triangle's area)

and the critical opening in units of r_i is u_c / r_i = 3 / (pi M sigma_max / mu). With the cubic bond
(``gel_bond_law`` "cubic", :func:`agents.substrate.gel_glass_cubic_bond`) the site carries the
finite-element interface's own law, Gamma = (9/16) sigma_max u_c, so

    sigma_max = 16 Gamma / (9 u_c)               (u_c / r_i = 8 / (3 pi M sigma_max / mu))

and the cohesive reference runs with the agents' law itself. The particle gel's
Poisson ratio is that of its lattice, 1/4 (:data:`LATTICE_POISSON_RATIO`).

Units: the agents' um, h, pN make every group dimensionless as it stands: M is Pa um / (pN/um) and
Pa = pN/um^2; H is (pN h/um^3)(1/h) um^2 / (pN/um). No conversion factor enters; the test compares
with :mod:`continuum.model.parameters` in SI units.

The inverse needs the two scales the groups divide out, r_i (length) and g (time): a
:class:`ContinuumParameters` carries them, so the map is one to one.
"""

import math
from dataclasses import asdict, dataclass

from biofilm import validate

__all__ = ["LATTICE_POISSON_RATIO", "ContinuumParameters", "to_continuum", "from_continuum",
           "continuum_of", "interface_strength", "bond_opening", "BOND_OPENING_FACTOR"]

#: Poisson ratio of the particle gel: a central-force simple-cubic lattice with equal edge and face
#: diagonal springs has lambda = mu, nu = 1/4 (agents.gel; measured by gel.measure_youngs_modulus).
LATTICE_POISSON_RATIO = 0.25


@dataclass(frozen=True)
class ContinuumParameters:
    """The continuum model's parameters of one agent run, with the scales that make it invertible.

    ======================= ======================================================== =========
    field                   meaning                                                  unit
    ======================= ======================================================== =========
    mu                      shear modulus of the gel, E / (2 (1 + nu))               Pa
    nu                      Poisson ratio of the gel                                 1
    M                       3 mu r_i / (2 pi Gamma), eq. (14)                        1
    H                       eta g r_i^2 / (4 Gamma), eq. (14)                        1
    sigma_max_over_mu       interface strength over mu: 2 Gamma / u_c (spring),      1
                            16 Gamma / (9 u_c) (cubic)
    r_i                     initial defect radius, the length unit                   um
    g                       growth rate, the time unit                               1/h
    bond_law                "spring" or "cubic": the agents' gel-glass bond          -
    ======================= ======================================================== =========
    """

    mu: float
    nu: float
    M: float
    H: float
    sigma_max_over_mu: float
    r_i: float
    g: float
    bond_law: str = "spring"

    @property
    def critical_opening_over_r_i(self):
        """u_c / r_i of the agents' bond: (Gamma / (mu r_i)) / (sigma_max / mu) times 2 (spring)
        or 16 / 9 (cubic)."""
        return BOND_OPENING_FACTOR[self.bond_law] * 3.0 / (2.0 * math.pi * self.M
                                                           * self.sigma_max_over_mu)

    def to_dict(self):
        """Plain dict of the fields and the critical opening (JSON-serialisable)."""
        return dict(asdict(self), critical_opening_over_r_i=self.critical_opening_over_r_i)


#: u_c sigma_max / Gamma of each gel-glass bond law: the linear spring's triangle, the cubic law's 16/9.
BOND_OPENING_FACTOR = {"spring": 2.0, "cubic": 16.0 / 9.0}


def _check_law(law):
    return validate.choice("bond_law", law, tuple(BOND_OPENING_FACTOR))


def interface_strength(Gamma, u_c, law="spring"):
    """Peak traction (Pa) of a bond storing ``Gamma`` (pN/um) that breaks at ``u_c`` (um)."""
    return BOND_OPENING_FACTOR[_check_law(law)] * Gamma / u_c


def bond_opening(Gamma, sigma_max, law="spring"):
    """Opening u_c (um) at which a bond of peak traction ``sigma_max`` (Pa) has stored ``Gamma``."""
    return BOND_OPENING_FACTOR[_check_law(law)] * Gamma / sigma_max


def _check_poisson_ratio(nu):
    # E = 2 (1 + nu) mu and a positive bulk modulus bound an isotropic solid's nu to (-1, 1/2]
    return validate.in_range("nu", nu, -1.0, 0.5, lo_open=True)


def to_continuum(E, nu, Gamma, u_c, eta, g, r_i, bond_law="spring"):
    """The continuum parameters of the agents' physical ones (units of :mod:`agents.params`).

    Parameters
    ----------
    E : float
        Young's modulus of the gel (Pa), ``AgentParams.gel_E``.
    nu : float
        Poisson ratio of the gel (:data:`LATTICE_POISSON_RATIO` for the particle gel).
    Gamma : float
        Gel-glass adhesion energy per area (pN/um = 1e-6 N/m), ``AgentParams.Gamma``.
    u_c : float
        Opening at which a gel-glass bond breaks (um), ``AgentParams.gel_bond_opening``.
    eta : float
        Cell-glass friction per contact area (pN h/um^3), ``AgentParams.eta``.
    g : float
        Volume growth rate (1/h), ``AgentParams.growth_rate``.
    r_i : float
        Initial defect radius (um), ``AgentParams.r_i``.
    bond_law : {"spring", "cubic"}
        ``AgentParams.gel_bond_law``.

    Returns
    -------
    ContinuumParameters
        mu = E / (2 (1 + nu)), M = 3 mu r_i / (2 pi Gamma), H = eta g r_i^2 / (4 Gamma) (eq. (14)
        of the Supplementary Notes), sigma_max / mu (:func:`interface_strength`), r_i, g and the law.
    """
    E = validate.positive("E", E)
    nu = _check_poisson_ratio(nu)
    Gamma = validate.positive("Gamma", Gamma)
    u_c = validate.positive("u_c", u_c)
    eta = validate.non_negative("eta", eta)
    g = validate.positive("g", g)
    r_i = validate.positive("r_i", r_i)
    bond_law = _check_law(bond_law)
    mu = E / (2.0 * (1.0 + nu))
    return ContinuumParameters(mu=mu, nu=nu, M=3.0 * mu * r_i / (2.0 * math.pi * Gamma),
                               H=eta * g * r_i ** 2 / (4.0 * Gamma),
                               sigma_max_over_mu=interface_strength(Gamma, u_c, bond_law) / mu,
                               r_i=r_i, g=g, bond_law=bond_law)


def from_continuum(c):
    """The inverse of :func:`to_continuum`: a dict with the keys E, nu, Gamma, u_c, eta, g, r_i,
    bond_law.

    Gamma = 3 mu r_i / (2 pi M), eta = 4 Gamma H / (g r_i^2), E = 2 (1 + nu) mu and
    u_c = :func:`bond_opening` of sigma_max = (sigma_max / mu) mu.
    """
    mu = validate.positive("mu", c.mu)
    nu = _check_poisson_ratio(c.nu)
    M = validate.positive("M", c.M)
    H = validate.non_negative("H", c.H)
    strength = validate.positive("sigma_max_over_mu", c.sigma_max_over_mu) * mu
    r_i = validate.positive("r_i", c.r_i)
    g = validate.positive("g", c.g)
    Gamma = 3.0 * mu * r_i / (2.0 * math.pi * M)
    law = _check_law(c.bond_law)
    return {"E": 2.0 * (1.0 + nu) * mu, "nu": nu, "Gamma": Gamma,
            "u_c": bond_opening(Gamma, strength, law), "eta": 4.0 * Gamma * H / (g * r_i ** 2), "g": g,
            "r_i": r_i, "bond_law": law}


def continuum_of(params):
    """:func:`to_continuum` of an :class:`agents.params.AgentParams` (the particle gel's nu = 1/4)."""
    return to_continuum(params.gel_E, LATTICE_POISSON_RATIO, params.Gamma, params.gel_bond_opening,
                        params.eta, params.growth_rate, params.r_i, params.gel_bond_law)
