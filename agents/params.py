"""Parameters of the agent-based model, with documented defaults (units um, h, pN; Pa = pN/um^2).

Sources of the values (column "source" of :class:`AgentParams`):

* **seed**: Nijjer et al., Nature Physics 19, 1936 (2023), Supplementary Notes 1-2 and the parameter
  estimates given with them;
* **ABM**: the values used by the same group's public agent code, github.com/kmnam/biofilm-ABMs
  (units um and h), for the same two-layer Hertz contact law;
* **choice**: a modelling or numerical choice of this package, with its reason (docs/agents.md
  gives the longer ones).
"""

from dataclasses import asdict, dataclass, fields

from biofilm import validate

__all__ = ["AgentParams", "GEL_BOND_LAWS"]

# 1 N/m = 1e12 pN / 1e6 um; 1 Pa s/m = (pN/um^2)(h/3600)/(1e6 um).
N_PER_M = 1.0e6
#: the gel-glass bond laws (AgentParams.gel_bond_law): the linear spring and the cubic cohesive law
GEL_BOND_LAWS = ("spring", "cubic")
PA_S_PER_M = 1.0 / 3.6e9


@dataclass
class AgentParams:
    """All parameters of one agent-based run.

    Symbols are those of eqs. (1)-(6) of the seed's Supplementary Notes 1 where it names the
    quantity ("-" where it does not). Units: um, h, pN, Pa = pN/um^2; energy per area pN/um =
    1e-6 N/m; friction per area pN h/um^3 = 3.6e9 Pa s/m.

    ======= =================== ================================= ========= ===============================
    symbol  field               meaning                           unit      source
    ======= =================== ================================= ========= ===============================
    R       R                   radius of the cell-matrix         um        ABM: 0.8
                                composite, eqs. (1)-(3)
    R_c     R_c                 radius of the rigid inner cell    um        ABM: 0.35-0.5; 0.5 used
                                (between 0 and R), eqs. (1), (3)
    E_0     E0                  contact stiffness of the matrix,  Pa        ABM: 3900
                                eqs. (1), (3)
    E_c     Ec                  contact stiffness of the rigid    Pa        ABM: 3.9e5-3.9e6; the lower end
                                cell, eqs. (1), (3)                         (the stiffest contacts set the
                                                                            step)
    l_0     birth_length        cylinder length (caps excluded)   um        ABM: 1.0
                                at birth; a cell divides when its
                                volume doubles
    g       growth_rate         volume growth rate, dV/dt = g V   1/h       seed: 0.6
    -       growth_noise        relative s.d. of the per-cell     1         choice: 0.1, so that divisions
                                rate g_i = g (1 + growth_noise              do not stay synchronous
                                xi), xi ~ N(0, 1)
    -       length_noise        s.d. of the daughters' length     um        ABM: 0.01
                                split
    kappa   orientation_kappa   von Mises-Fisher concentration of 1         ABM: 100
                                the daughters' orientation noise
    -       septum_time         time in which a daughter's        h         choice: 0.1 (a new pole forms
                                reserve (its half of the 2 pi R^3           over minutes; daughters born
                                / 3 that the two new poles lack)            inside the mother's envelope
                                turns into length,                          conserve volume exactly)
                                :mod:`agents.growth`
    sigma_0 sigma0              cell-glass adhesion energy per    pN/um     ABM: 100
                                contact area
    eta_ABS eta                 cell-glass friction per contact   pN h/um^3 ABM: 720 (seed: 2e12 Pa s/m =
                                area (force eta v when sliding)             556)
    -       normal_drag_ratio   drag against motion normal to the 1         choice: 1 (the adhesins resist
                                glass, in units of the sliding              peeling as they resist sliding)
                                friction
    -       eta_ambient         isotropic drag per cell length    pN h/um^2 choice: 10 (the ABM's 0.072
                                (the viscous matrix)                        makes the stable step over 100x
                                                                            smaller; 10 is a few % of a
                                                                            basal cell's friction)
    -       gel                 whether the confining gel is      -         -
                                present
    E_ABS   gel_E               Young's modulus of the particle   Pa        seed: E = 2 (1 + 1/4) mu with
                                gel                                         mu = 1.5 kPa at 0.5 % agarose
                                                                            (log10 mu = 2.7 log10 c + 9.4)
                                                                            and the lattice's Poisson ratio
                                                                            1/4
    R_gel   R_gel               contact radius of a               um        choice: 2.8 = 0.7 gel_spacing:
                                coarse-grained gel particle, eqs.           no hole of the lattice lets a
                                (3)-(6)                                     cell of radius R through
    -       gel_spacing         spacing of the simple-cubic gel   um        choice: 4.0 (a few cell
                                lattice                                     diameters: the gel is
                                                                            coarse-grained)
    gamma   gamma_cell_gel      gamma_cell-gel: cell-gel adhesion pN/um     choice: = sigma0 (the seed
                                energy per area, eq. (4)                    gives no value)
    Gamma   Gamma               gel-glass adhesion energy per     pN/um     seed: 0.02 N/m = 2e4 pN/um
                                area
    r_i     r_i                 radius of the initial gel-glass   um        seed: 5
                                defect
    u_c     gel_bond_opening    opening at which a gel-glass bond um        choice: 1.0, a quarter of the
                                breaks; its stiffness k_b from              spacing (a bond as soft as the
                                k_b u_c^2 / 2 = Gamma                       gel's springs lets the colony
                                gel_spacing^2                               lift the gel without debonding)
    -       gel_bond_law        the gel-glass bond: "spring"      -         choice: "spring"; "cubic" is
                                (linear to u_c) or "cubic"                  the finite-element interface's
                                (the cohesive law of                        law, stiffer before its peak at
                                continuum/fem/cohesive_law.py,              u_c / 3 (docs/agents.md)
                                peak force 16 Gamma a^2 / (9 u_c))
    -       gel_bottom_height   height of the bottom gel layer's  um        choice: R, so that a cell lying
                                centres above the glass                     on the glass cannot slip under
                                                                            the bonded bottom layer
    -       gel_drag            drag of one gel particle          pN h/um   choice: 50 (a bond relaxes in
                                                                            ~1e-3 h, the gel around the
                                                                            colony in ~0.1 h, fast against
                                                                            1/g = 1.7 h)
    -       gel_box_factor      half-width and height of the gel  1         choice: 3 (its side and top
                                box over the expected final                 faces are held fixed: the far
                                colony radius                               field)
    -       gel_freeze_distance gel particles farther than this   um        choice: 12 (the cells'
                                from every cell centre line stay            trajectory agrees with an
                                frozen; <= 0 never freezes                  all-mobile gel within 0.02 R,
                                                                            tested)
    -       integrator          "rkc": damped                     -         choice: "rkc" (stiff contacts
                                Runge-Kutta-Chebyshev, stages               cost ~sqrt(rho dt) evaluations
                                from the spectral radius rho;               per step instead of rho dt)
                                "heun": Heun-Euler pair
    -       tolerance           local error allowed per step, as  um        choice: 0.1 = R/8 (the
                                the largest displacement of a               observables show no trend over
                                cell end or particle                        0.02-0.2 um,
                                                                            benchmarks/agents_tolerance.py)
    -       max_step_fraction   largest displacement per step     1         choice: 0.1
                                over R
    -       dt_initial, dt_max, first, largest and smallest step  h         choice: 1e-4, 5e-3, 1e-9
            dt_min
    ======= =================== ================================= ========= ===============================
    """

    R: float = 0.8
    R_c: float = 0.5
    E0: float = 3900.0
    Ec: float = 3.9e5
    birth_length: float = 1.0
    growth_rate: float = 0.6
    growth_noise: float = 0.1
    length_noise: float = 0.01
    orientation_kappa: float = 100.0
    septum_time: float = 0.1
    sigma0: float = 100.0
    eta: float = 720.0
    normal_drag_ratio: float = 1.0
    eta_ambient: float = 10.0
    gel: bool = True
    gel_E: float = 3750.0
    R_gel: float = 2.8
    gel_spacing: float = 4.0
    gamma_cell_gel: float = 100.0
    Gamma: float = 0.02 * N_PER_M
    r_i: float = 5.0
    gel_bond_opening: float = 1.0
    gel_bond_law: str = "spring"
    gel_bottom_height: float = 0.8
    gel_drag: float = 50.0
    gel_box_factor: float = 3.0
    gel_freeze_distance: float = 12.0
    integrator: str = "rkc"
    tolerance: float = 0.1
    max_step_fraction: float = 0.1
    dt_initial: float = 1.0e-4
    dt_max: float = 5.0e-3
    dt_min: float = 1.0e-9

    def validate(self):
        """Raise ValueError with a one-line message if any parameter is out of range; return self."""
        for name in ("R", "E0", "Ec", "birth_length", "growth_rate", "eta_ambient", "R_gel", "gel_spacing",
                     "gel_E", "gel_drag", "tolerance", "dt_initial", "dt_max", "dt_min",
                     "gel_bond_opening", "gel_bottom_height", "orientation_kappa", "septum_time"):
            validate.positive(name, getattr(self, name))
        for name in ("growth_noise", "length_noise", "sigma0", "eta", "normal_drag_ratio",
                     "gamma_cell_gel", "Gamma", "r_i"):
            validate.non_negative(name, getattr(self, name))
        validate.finite("gel_freeze_distance", self.gel_freeze_distance)
        validate.in_range("R_c", self.R_c, 0.0, self.R, lo_open=True, hi_open=True)
        validate.in_range("growth_noise", self.growth_noise, 0.0, 0.5)
        validate.in_range("max_step_fraction", self.max_step_fraction, 0.0, 0.5, lo_open=True)
        validate.in_range("gel_box_factor", self.gel_box_factor, 1.5, 20.0)
        if self.dt_min > self.dt_max or self.dt_initial > self.dt_max:
            raise ValueError(f"need dt_min <= dt_initial <= dt_max, got {self.dt_min}, "
                             f"{self.dt_initial}, {self.dt_max}")
        if self.length_noise >= 0.25 * self.birth_length:
            raise ValueError(f"length_noise must be < birth_length / 4, got {self.length_noise}")
        validate.choice("integrator", self.integrator, ("rkc", "heun"))
        validate.choice("gel_bond_law", self.gel_bond_law, GEL_BOND_LAWS)
        if not isinstance(self.gel, bool):
            raise ValueError(f"gel must be True or False, got {self.gel!r}")
        return self

    @property
    def division_length(self):
        """Cylinder length at which the volume is twice the birth volume (um)."""
        return 2.0 * self.birth_length + 4.0 * self.R / 3.0

    def to_dict(self):
        """Plain dict of all fields (JSON-serialisable)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data):
        """Inverse of :meth:`to_dict`, ignoring unknown keys; validated."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names}).validate()
