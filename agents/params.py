"""Parameters of the agent-based model, with documented defaults (units um, h, pN; Pa = pN/um^2).

Where a value comes from is given next to each field: "seed" is Supplementary Notes 1/2 and its
parameter estimates, "ABM" the same group's public agent code as summarised in REFERENCE.md, and
"choice" a numerical or modelling choice of this package (explained in docs/agents.md).
"""

from dataclasses import asdict, dataclass, fields

from biofilm import validate

# 1 N/m = 1e12 pN / 1e6 um; 1 Pa s/m = (pN/um^2)(h/3600)/(1e6 um).
N_PER_M = 1.0e6
PA_S_PER_M = 1.0 / 3.6e9


@dataclass
class AgentParams:
    """All parameters of one agent-based run.

    Attributes
    ----------
    R : float
        Radius of the cell-matrix composite (um). ABM: 0.8.
    R_c : float
        Radius of the rigid inner cell (um), 0 < R_c < R. ABM: 0.35-0.5.
    E0 : float
        Contact stiffness of the extracellular matrix, eq. (1) (Pa). ABM: 3900.
    Ec : float
        Contact stiffness of the rigid cell, eq. (1) (Pa). ABM: 3.9e5-3.9e6 (lower end used).
    birth_length : float
        Length of the cylindrical part at birth (um). ABM: 1.0; division when the volume doubles.
    growth_rate : float
        Volume growth rate g (1/h). Seed: 0.6.
    growth_noise : float
        Relative s.d. of the per-cell growth rate (choice: 0.1).
    length_noise : float
        S.d. of the daughter length split (um). ABM: 0.01.
    orientation_kappa : float
        Concentration of the daughter orientation noise (von Mises-Fisher). ABM: 100.
    septum_time : float
        Relaxation time (h) in which a daughter's new pole takes up its share of the mother's volume
        (choice: 0.1 h = 6 min). Daughters are born inside the mother's envelope (same end points);
        the volume that two hemispherical caps lack there against the cylinder they replace,
        2 pi R^3 / 3, is kept as a per-cell reserve that turns into length at this rate, so volume
        is conserved exactly (:mod:`agents.growth`).
    sigma0 : float
        Cell-glass adhesion energy per area (pN/um = 1e-6 N/m). ABM: 100.
    eta : float
        Cell-glass friction per contact area (pN h/um^3). Seed: 2e12 Pa s/m = 556; ABM: 720.
    normal_drag_ratio : float
        Drag against motion normal to the glass, as a multiple of ``eta`` (choice: 1.0).
    eta_ambient : float
        Isotropic drag per cell length (pN h/um^2) standing for the viscous matrix (choice: 10;
        the ABM's 0.072 makes the stable step over 100 times smaller, see docs/agents.md).
    gel : bool
        Whether the confining gel is present.
    gel_E : float
        Young's modulus of the particle gel (Pa). Seed: mu ~ 1.5 kPa (0.5 % agarose), E = 2.5 mu.
    R_gel : float
        Radius of a coarse-grained gel particle (um) in eqs. (3)-(6) (choice: 2.8).
    gel_spacing : float
        Lattice spacing of the gel particles (um) (choice: 4.0; with R_gel = 2.8 the largest hole of
        the lattice admits no cell of radius R = 0.8, see docs/agents.md).
    gamma_cell_gel : float
        Cell-gel adhesion energy per area, eq. (4) (pN/um). Not in the seed; choice: = sigma0.
    Gamma : float
        Gel-glass adhesion energy per area (pN/um). Seed: 0.02 N/m = 2e4 pN/um.
    r_i : float
        Radius of the initial gel-glass defect (um). Seed: 5.
    gel_bond_opening : float
        Opening (um) at which a gel-glass bond breaks; its stiffness follows from
        ``k_b u_c^2 / 2 = Gamma a^2`` (choice: 1.0, a quarter of the lattice spacing).
    gel_bottom_height : float
        Height of the centres of the bottom gel layer above the glass (um) (choice: R, so that a
        cell lying on the glass cannot slip under the bonded bottom layer).
    gel_drag : float
        Drag of one gel particle (pN h/um) (choice: 50, a bond relaxes in ~1e-3 h and the
        gel around the colony in ~0.1 h, fast against the growth time 1/g = 1.7 h).
    gel_box_factor : float
        Half-width of the gel box as a multiple of the expected final colony radius (choice: 3).
    gel_freeze_distance : float
        Gel particles farther than this from every cell centre line stay frozen (um); <= 0 never
        freezes (choice: 12).
    integrator : str
        "rkc" (default): first-order damped Runge-Kutta-Chebyshev, step set by the displacement rule,
        stages by the spectral radius; "heun": Heun-Euler with error control by ``tolerance``.
    tolerance : float
        Local error tolerance of the adaptive step per step (um). Choice: 0.1 (= R/8): the
        observables show no trend over 0.02 ... 0.2 um (benchmarks/agents_tolerance.py), and 13
        generations with 0.1 / 0.1 ended within 3.4 % in r_b, 1 % in height, 0.3 deg in theta and 0.6 %
        in max overlap of 0.05 / 0.05, at 0.71 of the CPU time (docs/benchmarks.md).
    max_step_fraction : float
        Maximum displacement per step as a fraction of R. Choice: 0.1 (see ``tolerance``).
    dt_initial, dt_max, dt_min : float
        Step bounds (h).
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
