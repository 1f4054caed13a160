"""Physical parameters of the growth model (SI units) and the dimensionless groups H, M.

Supplementary Notes 2, after eq. (14):

    H = eta g r_i^2 / (4 Gamma)        (dimensionless friction)
    M = 3 mu r_i / (2 pi Gamma)        (dimensionless modulus)

with the gel modulus from the agarose law log10(mu / Pa) = 2.7 log10(c) + 9.4, c the agarose mass
fraction (1 % agarose is c = 0.01). The seed's values are the defaults: g = 0.6 / h, r_i = 5 um,
Gamma = 0.02 N/m, eta = 2e12 Pa s / m for the wild type and about 0 for the adhesin-less mutant.

Cell volume for ``--cells``: the agent model's cell-matrix composite is a spherocylinder of radius
R = 0.8 um; cells are born with cylinder length L0 = 1 um and divide at 2 L0, so the mean cylinder
length of an exponentially growing population is 2 ln 2 L0 = 1.39 um and the mean volume
pi R^2 (2 ln 2 L0) + 4/3 pi R^3 = 4.93 um^3 (:data:`CELL_VOLUME`). A mature biofilm of 1e4 cells
is then V = 4.9e4 um^3 = 394 r_i^3, in the O(1e2-1e3) range of V / r_i^3 that mature biofilms
reach (about 1e4 cells at the density plateau of Supplementary Fig. 2 of Nijjer et al., Nature
Physics 19, 1936 (2023)).
"""

import math
from dataclasses import dataclass

from biofilm import validate

__all__ = ["agarose_modulus", "friction_number", "modulus_number", "PhysicalParameters",
           "cells_to_volume", "predict", "agarose_sweep"]

HOUR = 3600.0
#: Growth rate g = 0.6 / h (seed), in 1/s.
G_SEED = 0.6 / HOUR
#: Initial defect radius r_i (m).
R_I_SEED = 5e-6
#: Gel-substrate adhesion energy Gamma (J/m^2 = N/m).
GAMMA_SEED = 0.02
#: Substrate friction coefficient of the wild type (Pa s / m).
ETA_WILD_TYPE = 2e12
#: Substrate friction of the adhesin-less mutant ("little friction"): taken as 0 (H = 0).
ETA_MUTANT = 0.0
#: Agarose law log10(mu / Pa) = SLOPE log10(c) + INTERCEPT, c the mass fraction.
AGAROSE_SLOPE = 2.7
AGAROSE_INTERCEPT = 9.4
#: Agarose concentrations (percent) the rheology law is calibrated on (Supplementary Fig. 1);
#: outside it the law is extrapolated and :func:`predict` warns (``biofilm.validate.RangeWarning``).
AGAROSE_CALIBRATED = (0.1, 3.0)
_R_CELL = 0.8e-6
_L0_CELL = 1.0e-6
#: Mean volume of one cell-matrix composite (m^3), see the module docstring.
CELL_VOLUME = math.pi * _R_CELL**2 * (2.0 * math.log(2.0) * _L0_CELL) + 4.0 / 3.0 * math.pi * _R_CELL**3
#: Cells in a mature biofilm (Supplementary Fig. 2: density plateau at ~1e4 cells).
MATURE_CELLS = 1e4


def agarose_modulus(percent, name="agarose percent"):
    """Shear modulus mu (Pa) of an agarose gel from log10 mu = 2.7 log10 c + 9.4 (Suppl. Fig. 1).

    Parameters
    ----------
    percent : float
        Agarose concentration in percent (mass); c = percent / 100.
    name : str
        What the messages call ``percent`` (the CLI: ``--agarose``).
    """
    percent = validate.in_range(name, percent, 0.0, 100.0, lo_open=True, hi_open=True)
    c = percent / 100.0  # 0 for a subnormal percent (5e-324): log10 would be a math domain error
    mu = 10.0 ** (AGAROSE_SLOPE * math.log10(c) + AGAROSE_INTERCEPT) if c > 0.0 else 0.0
    if mu <= 0.0:
        raise ValueError(f"agarose percent = {percent!r} gives mu = 0 Pa (below floating point): "
                         f"{name} must be larger")
    return mu


def friction_number(eta, g, r_i, Gamma):
    """H = eta g r_i^2 / (4 Gamma), the dimensionless friction of eq. (14)."""
    return eta * g * r_i**2 / (4.0 * Gamma)


def modulus_number(mu, r_i, Gamma):
    """M = 3 mu r_i / (2 pi Gamma), the dimensionless modulus of eq. (14)."""
    return 3.0 * mu * r_i / (2.0 * math.pi * Gamma)


@dataclass(frozen=True)
class PhysicalParameters:
    """Gel, adhesion and growth parameters in SI units.

    Each field against the symbol of Supplementary Notes 2 (Nijjer et al., Nature Physics 19, 1936
    (2023), "Notes"), eqs. (7)-(14); defaults are the values stated there:

    ======  =======  ==========================================  ======  ====================================
    symbol  field    meaning                                     unit    source of the default
    ======  =======  ==========================================  ======  ====================================
    mu      mu       shear modulus of the gel (eq. (7))          Pa      no default; agarose law below
    eta     eta      substrate friction coefficient (eq. (11))   Pa s/m  2e12 wild type: Notes, from the drag
                                                                         on cells in flow (Beroz et al.); 0
                                                                         for the adhesin-less mutant ("little
                                                                         friction")
    g       g        exponential growth rate, dV/dt = g V        1/s     0.6 / h: Notes (cell counts over time)
    r_i     r_i      radius of the initial gel-glass defect      m       5 um: Notes, fit of the mutant's
                                                                         contact-angle transition
    Gamma   Gamma    adhesion energy of the gel-glass bond       N/m     0.02: Notes, same fit
                     (eq. (7), U_d = Gamma pi (r_b^2 - r_i^2))
    ======  =======  ==========================================  ======  ====================================

    Derived (:attr:`H`, :attr:`M`, Notes after eq. (14)):

    * H = eta g r_i^2 / (4 Gamma), dimensionless friction (:func:`friction_number`);
    * M = 3 mu r_i / (2 pi Gamma), dimensionless modulus (:func:`modulus_number`);
    * mu(c) from the agarose law log10(mu / Pa) = 2.7 log10(c) + 9.4, c the agarose mass fraction
      (Notes, Supplementary Fig. 1: shear rheometry data of Zhang et al.), :func:`agarose_modulus`
      and :meth:`from_agarose`; c = 0.005 gives 1.5 kPa, c = 0.02 gives 65 kPa.

    At the defaults H = 0.104 and M = 0.18 (0.5 % agarose) to 7.8 (2 %).
    """

    mu: float
    eta: float = ETA_WILD_TYPE
    g: float = G_SEED
    r_i: float = R_I_SEED
    Gamma: float = GAMMA_SEED

    def __post_init__(self):
        validate.positive("mu", self.mu)
        validate.non_negative("eta", self.eta)
        validate.positive("g", self.g)
        validate.positive("r_i", self.r_i)
        validate.positive("Gamma", self.Gamma)

    @classmethod
    def from_agarose(cls, percent, name="agarose percent", **kwargs):
        """Parameters with mu from the agarose law; other fields as keyword arguments (``name``:
        what the messages call ``percent``)."""
        return cls(mu=agarose_modulus(percent, name), **kwargs)

    @property
    def H(self):
        """Dimensionless friction eta g r_i^2 / (4 Gamma)."""
        return friction_number(self.eta, self.g, self.r_i, self.Gamma)

    @property
    def M(self):
        """Dimensionless modulus 3 mu r_i / (2 pi Gamma)."""
        return modulus_number(self.mu, self.r_i, self.Gamma)

    def to_dimensionless_volume(self, V):
        """V / r_i^3 for a volume V in m^3."""
        return validate.positive("volume", V) / self.r_i**3

    def to_volume(self, V_tilde):
        """Volume in m^3 of a dimensionless volume V / r_i^3."""
        return V_tilde * self.r_i**3

    def to_length(self, r_tilde):
        """Length in m of a length in units of r_i."""
        return r_tilde * self.r_i


def cells_to_volume(cells):
    """Biofilm volume (m^3) of ``cells`` cells at :data:`CELL_VOLUME` each."""
    return validate.positive("cells", cells) * CELL_VOLUME


def predict(agarose_percent, eta=ETA_WILD_TYPE, *, volume=None, cells=None, g=G_SEED,
            r_i=R_I_SEED, Gamma=GAMMA_SEED, method="adaptive", ef=None, names=None):
    """Physical prediction: regime, contact angle, basal radius and onset for one biofilm.

    Parameters
    ----------
    agarose_percent : float
        Agarose concentration (percent, mass).
    eta : float
        Friction coefficient (Pa s / m); 0 for the adhesin-less mutant (quasi-static limit).
    volume : float, optional
        Biofilm volume (m^3).
    cells : float, optional
        Number of cells (volume = cells x CELL_VOLUME); default 1e4 (mature) when neither
        ``volume`` nor ``cells`` is given.
    g, r_i, Gamma : float
        Growth rate (1/s), defect radius (m), adhesion energy (N/m).
    method : {'adaptive', 'euler'}
        Integrator of eq. (14).
    ef : EnergyFunction, optional
        Defaults to the shipped FEM table.
    names : dict, optional
        What the messages call the inputs: keys ``"agarose"``, ``"eta"``, ``"volume"``,
        ``"cells"``, ``"g"``, ``"r_i"``, ``"Gamma"`` (the CLI passes its options, ``--r-i``, ...).

    Returns
    -------
    dict
        H, M, regime, theta_deg, r_b_um, V_star_um3 (None if onset beyond V), and inputs.

    Warns
    -----
    RangeWarning
        Agarose outside AGAROSE_CALIBRATED, or the trajectory beyond the f table's x_max.
    """
    from continuum.model import growth

    n = {"agarose": "agarose percent", "eta": "eta", "volume": "volume", "cells": "cells", "g": "g",
         "r_i": "r_i", "Gamma": "Gamma", **(names or {})}
    if volume is not None and cells is not None:
        raise ValueError(f"give either {n['volume']} or {n['cells']}, not both")
    if volume is None:
        cells = MATURE_CELLS if cells is None else validate.positive(n["cells"], cells)
        volume = cells_to_volume(cells)
        if not volume > 0.0:
            raise ValueError(f"{n['cells']} = {cells!r} gives a volume of 0 m^3 (below floating "
                             f"point); it must exceed V0 = {growth.DEFAULT_V0:g} r_i^3")
    else:
        volume = validate.positive(n["volume"], volume)
    validate.non_negative(n["eta"], eta)
    for key, value in (("g", g), ("r_i", r_i), ("Gamma", Gamma)):
        validate.positive(n[key], value)
    params = PhysicalParameters.from_agarose(agarose_percent, name=n["agarose"], eta=eta, g=g,
                                             r_i=r_i, Gamma=Gamma)
    inputs = (f"({n['agarose']} {agarose_percent!r} %, {n['eta']} {eta!r}, {n['g']} {g!r}, "
              f"{n['r_i']} {r_i!r}, {n['Gamma']} {Gamma!r}, volume {volume!r} m^3)")
    try:
        V_tilde = params.to_dimensionless_volume(volume)
        H, M = params.H, params.M
    except (OverflowError, ZeroDivisionError):
        raise ValueError(f"the inputs give H, M or V / r_i^3 beyond floating point {inputs}") from None
    if V_tilde <= growth.DEFAULT_V0:
        V0 = f"V0 = {growth.DEFAULT_V0:g} r_i^3"
        if cells is None:
            raise ValueError(f"{n['volume']} must exceed {V0}, got {volume!r} m^3 = {V_tilde:.3g} "
                             f"r_i^3 {inputs}")
        raise ValueError(f"{n['cells']} = {cells!r} gives {volume:.3g} m^3 = {V_tilde:.3g} r_i^3, "
                         f"which must exceed {V0} {inputs}")
    if not V_tilde <= growth.V_MAX_LIMIT:
        raise ValueError(f"volume / r_i^3 must be <= {growth.V_MAX_LIMIT:g}, got {V_tilde:.4g} "
                         f"{inputs}")
    for name, value, top in (("H = eta g r_i^2 / (4 Gamma)", H, growth.H_MAX),
                             ("M = 3 mu r_i / (2 pi Gamma)", M, growth.M_MAX)):
        if not value <= top:
            raise ValueError(f"{name} must be <= {top:g}, got {value:.4g} {inputs}")
    if not M > 0.0:
        raise ValueError(f"M = 3 mu r_i / (2 pi Gamma) must be > 0, got {M!r} {inputs}")
    if M < growth.M_MIN:  # growth.integrate would refuse it naming M, not the inputs
        raise ValueError(f"M = 3 mu r_i / (2 pi Gamma) must be >= {growth.M_MIN:g}, got {M:.4g} "
                         f"{inputs}")
    validate.warn_outside(n["agarose"], agarose_percent, *AGAROSE_CALIBRATED,
                          "the agarose rheology's calibrated range")
    traj = growth.integrate(params.H, params.M, V_tilde, method=method, ef=ef)
    s = traj.summary()
    um, um3 = 1e6, 1e18
    V_star = s["V_star"]
    return {
        "H": params.H, "M": params.M, "regime": s["regime"], "theta_deg": s["theta_deg"],
        "r_b_um": params.to_length(s["r_b"]) * um,
        "V_star_um3": None if math.isnan(V_star) else params.to_volume(V_star) * um3,
        "volume_um3": volume * um3, "cells": None if cells is None else float(cells),
        "cell_volume_um3": CELL_VOLUME * um3, "V_over_ri3": V_tilde, "x": s["x"],
        "exponent": s["exponent"], "friction_fraction": s["friction_fraction"],
        "agarose_percent": float(agarose_percent), "mu_Pa": params.mu, "eta_Pa_s_per_m": eta,
        "g_per_s": g, "r_i_m": r_i, "Gamma_N_per_m": Gamma, "method": s["method"],
    }


def agarose_sweep(percents, eta=ETA_WILD_TYPE, *, cells=MATURE_CELLS, method="adaptive", ef=None,
                  **kwargs):
    """:func:`predict` over several agarose concentrations (one biofilm size, one strain).

    Parameters
    ----------
    percents : array_like
        Agarose concentrations (percent).
    eta : float
        Friction coefficient (Pa s / m).
    cells : float
        Biofilm size in cells.
    **kwargs
        Passed to :func:`predict` (g, r_i, Gamma).

    Returns
    -------
    dict of list
        Column name -> values, one per concentration (keys of :func:`predict`).
    """
    rows = [predict(c, eta, cells=cells, method=method, ef=ef, **kwargs) for c in percents]
    return {key: [row[key] for row in rows] for key in rows[0]}
