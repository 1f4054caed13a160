r"""The cubic, mixed-mode, irreversible traction–separation law of the gel–glass interface.

Units: lengths r_i, stresses mu, energies mu r_i^3 (energies per area mu r_i). The functions that build
energies take UFL expressions (they are differentiated by UFL into the residual and the exact tangent of
:class:`continuum.fem.cohesive.CohesiveBlister`); the scalar helpers also take floats and arrays.

Fracture energy
    The modulus number of eq. (14) of the model (Nijjer et al., Nat. Phys. 19, 1936 (2023),
    Supplementary Note 2) is M = 3 mu r_i / (2 pi Gamma), so Gamma / (mu r_i) = 3 / (2 pi M).

Openings
    The glass is rigid and at rest, so the separation of the gel's face from it is its displacement on
    the base z = 0: delta_n = u_z (lift-off) and delta_t = u_r (slip). The effective opening is
    lambda = sqrt(<delta_n>_+^2 + beta^2 delta_t^2), beta weighting slip against lift-off (beta = 1:
    the law does not distinguish the modes). Compression, delta_n < 0, is not an opening.

Envelope (the traction of a monotonically opened interface)
    t(k) = (27/4) sigma_max s (1 - s)^2,  s = k / delta_c,  for 0 <= k <= delta_c;  t = 0 beyond.
    dt/ds = (27/4) sigma_max (1 - s)(1 - 3 s) vanishes at s = 1/3, where t = (27/4)(1/3)(4/9)
    sigma_max = sigma_max: the strength is the peak traction, reached at delta_c / 3. At s = 1 both t
    and dt/ds vanish, so the envelope ends without a corner (C1 everywhere).

Energy per area and the traction as its derivative
    phi(k) = int_0^k t dk' = (27/4) sigma_max delta_c (s^2/2 - 2 s^3/3 + s^4/4), since
    int_0^s s'(1 - s')^2 ds' = s^2/2 - 2 s^3/3 + s^4/4. For a mixed opening the energy per area on
    loading is phi(lambda), and the traction vector is its derivative with respect to the openings,
    (T_n, T_t) = phi'(lambda) d lambda / d(delta_n, delta_t) = S(lambda) (delta_n, beta^2 delta_t),
    with the secant stiffness S(k) = t(k) / k = (27/4) (sigma_max / delta_c) (1 - s)^2.

Fracture energy as the area under the envelope; critical opening
    Gamma = phi(delta_c) = (27/4) sigma_max delta_c (1/2 - 2/3 + 1/4) = (9/16) sigma_max delta_c,
    so the traction vanishes at the critical opening delta_c = 16 Gamma / (9 sigma_max).
    The intact stiffness is K0 = S(0) = 27 sigma_max / (4 delta_c); its compliance 1 / K0 =
    4 delta_c / (27 sigma_max) = 64 Gamma / (243 sigma_max^2).

Cohesive length
    The length over which an elastic solid of plane-strain modulus E* stores Gamma per area at a stress
    sigma_max, l_c = E* Gamma / sigma_max^2, with E* = E / (1 - nu^2) = 2 mu / (1 - nu) (E = 2 mu (1 +
    nu)), i.e. 4 mu for the incompressible gel. It is the scale of the process zone (where the
    interface softens, delta_c / 3 < kappa < delta_c), which the base mesh must resolve. As sigma_max
    grows at fixed Gamma both l_c and 1 / K0 vanish and the law tends to the clamped interface with a
    sharp Griffith crack of the energy model.

Irreversibility (damage that never heals)
    kappa = max(kappa_hist, lambda), kappa_hist the largest lambda reached at an earlier converged
    state. The energy per area is
        psi(lambda; kappa) = D(kappa) + S(kappa) lambda^2 / 2,   D(kappa) = phi(kappa) - S(kappa) kappa^2 / 2.
    On loading (lambda = kappa) psi = phi(lambda); below the history the interface unloads along the
    secant to the origin with the traction S(kappa) (delta_n, beta^2 delta_t). psi and its derivative
    are continuous across lambda = kappa (D + S kappa^2 / 2 = phi and S kappa = t), the C1 property
    Newton needs. D is the energy dissipated: the area between the envelope and the secant; dD/dkappa
    = -S'(kappa) kappa^2 / 2 >= 0 (S falls), so damage only dissipates, and D(delta_c) = Gamma: a
    fully broken interface has dissipated the fracture energy.

Contact
    The gel does not enter the glass: K_c <delta_n>_-^2 / 2 with K_c = max(K0, CONTACT_STIFFNESS). The
    normal stiffness is then continuous through delta_n = 0 (K0 on both sides where K0 dominates) and
    compression never damages (it does not enter lambda).

Where the biofilm fills the gap: the opened indicator chi(s) in [0, 1] weights the interface in the
cavity volume (:func:`opened_indicator`).

Why this law: (i) the traction vanishes at the finite opening delta_c, so "r_b is where the cohesive
traction has vanished" is sharp (an exponential law never fully breaks); (ii) envelope and psi are C1,
which Newton needs: a bilinear law (corners at the peak and at the end) made Newton cycle between
branches at the onset of delamination (failures down to volume steps of 1e-4 at M = 10, sigma_max =
mu, level 0); (iii) it tends to the energy model as sigma_max grows at fixed Gamma (above).
"""

import dataclasses
import math

import ufl

from biofilm import validate

__all__ = ["OPENED", "OPENED_RAMP_START", "CONTACT_STIFFNESS", "fracture_energy", "cohesive_length",
           "critical_opening", "CubicLaw", "effective_opening_squared", "envelope",
           "interface_energy_density", "energy_fraction", "opened_indicator", "history_maximum"]

# Where the biofilm pressure acts on the interface, as chi(s), s = kappa / delta_c: the start of the
# ramp of chi (None: the secant damage 1 - S / K0). See opened_indicator.
OPENED_RAMP_START = {"damage": None, "opening": 0.0, "softening": 1.0 / 3.0, "energy": None,
                     "area": None}
OPENED = tuple(OPENED_RAMP_START)
CONTACT_STIFFNESS = 100.0  # floor of the compression penalty, mu / r_i
MAX_HISTORY_WIDTH = 0.1  # of delta_c: beyond it the rounding moves the envelope's peak (at delta_c / 3)


def fracture_energy(M):
    """Gamma / (mu r_i) = 3 / (2 pi M), the definition of M in eq. (14) solved for Gamma."""
    return 3.0 / (2.0 * math.pi * validate.positive("M", M))


def cohesive_length(Gamma, sigma_max, nu=0.5):
    """l_c = E* Gamma / sigma_max^2 with E* = 2 mu / (1 - nu) (units of r_i, mu = 1)."""
    return 2.0 / (1.0 - nu) * Gamma / sigma_max**2


def critical_opening(gamma, sigma_max):
    """delta_c = 16 Gamma / (9 sigma_max): where the cubic envelope's traction vanishes
    (Gamma = (9/16) sigma_max delta_c). Works on floats, arrays and UFL expressions."""
    return 16.0 * gamma / (9.0 * sigma_max)


@dataclasses.dataclass(frozen=True)
class CubicLaw:
    """The cubic mixed-mode traction–separation law (module docstring), units of mu and r_i.

    Parameters
    ----------
    Gamma : float
        Fracture energy (area under the traction envelope).
    sigma_max : float
        Strength (peak traction).
    beta : float
        Weight of the tangential opening in the effective opening.
    history_width : float
        Width, in units of delta_c, over which the maximum kappa = max(kappa_hist, lambda) is rounded
        (:func:`history_maximum`); 0: the exact maximum.
    """

    Gamma: float
    sigma_max: float
    beta: float = 1.0
    history_width: float = 0.0

    def __post_init__(self):
        validate.positive("Gamma", self.Gamma)
        validate.positive("sigma_max", self.sigma_max)
        if not (math.isfinite(self.beta) and self.beta >= 0.0):
            raise ValueError(f"beta must be finite and >= 0, got {self.beta!r}")
        validate.in_range("history_width", self.history_width, 0.0, MAX_HISTORY_WIDTH)

    @property
    def delta_c(self):
        """Opening at which the traction vanishes, 16 Gamma / (9 sigma_max)."""
        return critical_opening(self.Gamma, self.sigma_max)

    @property
    def K0(self):
        """Initial (intact) stiffness S(0) = 27 sigma_max / (4 delta_c)."""
        return 27.0 * self.sigma_max / (4.0 * self.delta_c)


def effective_opening_squared(u, beta):
    """lambda^2 = <u_z>_+^2 + beta^2 u_r^2 on the base z = 0 (the glass is at rest).

    Written as u_z^2 - <u_z>_-^2: the same value, but at u_z = 0 exactly (every node of the base at
    the undeformed start) UFL differentiates the conditional on one side only, and with <u_z>_+^2
    that side has no normal stiffness, so Newton's first step saw a base free to move vertically
    (46 iterations with cutbacks for the first volume step at level 0, M = 10).
    """
    return u[1] ** 2 - ufl.min_value(u[1], 0.0) ** 2 + beta**2 * u[0] ** 2


def history_maximum(kappa_hist, lam2, width):
    """kappa = max(kappa_hist, lambda), rounded near lambda = kappa_hist so that it is C2 in u.

    The rounding acts on the squares, which are smooth in u (lambda itself has a cone at u = 0):
    kappa^2 = kappa_hist^2 + (X + a(X)) / 2 with X = lambda^2 - kappa_hist^2 and a(X) the C2 even
    quartic that equals |X| with its first two derivatives at |X| = b,
    a = 3 b / 8 + 3 X^2 / (4 b) - X^4 / (8 b^3), over the band b = 2 w kappa_hist of the squares
    (where kappa_hist >> w: lambda within w of kappa_hist). Outside the band kappa is the exact maximum; inside it
    exceeds it by at most 3 w / 16. Where nothing has opened yet (kappa_hist = 0) the maximum is
    lambda^2 itself, already smooth, so the band closes there and the undeformed state keeps zero
    energy. ``width`` w 0 (a float) gives the exact maximum, ufl.max_value.
    """
    if isinstance(width, (int, float)) and width == 0.0:
        return ufl.max_value(kappa_hist, ufl.sqrt(lam2))
    x = lam2 - kappa_hist**2
    band = 2.0 * width * kappa_hist + 1e-30 * width**2  # > 0: the quartic's 1 / b stays finite
    rounded = 3.0 * band / 8.0 + 3.0 * x**2 / (4.0 * band) - x**4 / (8.0 * band**3)
    absolute = ufl.conditional(ufl.lt(abs(x), band), rounded, abs(x))
    return ufl.sqrt(kappa_hist**2 + 0.5 * (x + absolute))


def envelope(kappa, gamma, law):
    """(phi, S): potential and secant stiffness t / kappa of the cubic envelope at opening kappa.

    ``gamma`` is the local fracture energy (a UFL expression: Gamma times a field for random
    toughness); delta_c scales with it at fixed sigma_max.
    """
    delta_c = critical_opening(gamma, law.sigma_max)
    s = ufl.min_value(kappa / delta_c, 1.0)
    c = 27.0 / 4.0 * law.sigma_max
    phi = c * delta_c * (s**2 / 2 - 2 * s**3 / 3 + s**4 / 4)
    S = c / delta_c * (1 - s) ** 2
    return phi, S


def _width(law, delta_c):
    return 0.0 if law.history_width == 0.0 else law.history_width * delta_c


def interface_energy_density(u, kappa_hist, gamma, law):
    """(psi, dissipated density D, kappa) of the irreversible law at the current u (module docstring);
    psi includes the contact penalty."""
    lam2 = effective_opening_squared(u, law.beta)
    # The shift keeps the derivative of sqrt finite at lambda = 0 (the undeformed start); it adds
    # phi(1e-12 delta_c) ~ 1e-24 Gamma per unit area.
    delta_c = critical_opening(gamma, law.sigma_max)
    lam = ufl.sqrt(lam2 + (1e-12 * delta_c) ** 2)
    kappa = history_maximum(kappa_hist, lam**2, _width(law, delta_c))
    phi, S = envelope(kappa, gamma, law)
    dissipated = phi - 0.5 * S * kappa**2
    K0 = 27.0 * law.sigma_max / (4.0 * delta_c)
    # At least CONTACT_STIFFNESS mu / r_i: a weak, tough interface (M = 0.01, sigma_max = mu has
    # K0 = 0.08) would otherwise let the gel sink deep into the glass.
    contact = 0.5 * ufl.max_value(K0, CONTACT_STIFFNESS) * ufl.min_value(u[1], 0.0) ** 2
    return dissipated + 0.5 * S * lam2 + contact, dissipated, kappa


def energy_fraction(u, kappa_hist, gamma, law):
    """psi / Gamma without the contact penalty: the share of the fracture energy the interface holds
    or has spent, D(kappa) / Gamma + S(kappa) lambda^2 / (2 Gamma), in [0, 1].

    0 on the undeformed interface, 1 where it has broken (D(delta_c) = Gamma, S = 0), 6 s^2 to leading
    order while it is elastic (s = lambda / delta_c). Unlike any function of kappa alone it is C1 in
    u across loading/unloading, because psi is (module docstring: d psi / d kappa = 0 at
    lambda = kappa), so a term of the energy that depends on it keeps Newton's tangent continuous.
    """
    lam2 = effective_opening_squared(u, law.beta)
    delta_c = critical_opening(gamma, law.sigma_max)
    lam = ufl.sqrt(lam2 + (1e-12 * delta_c) ** 2)
    kappa = history_maximum(kappa_hist, lam**2, _width(law, delta_c))
    phi, S = envelope(kappa, gamma, law)
    return (phi - 0.5 * S * kappa**2 + 0.5 * S * lam2) / gamma


def opened_indicator(kappa, gamma, law, opened, stored_fraction=None):
    """chi in [0, 1]: the part of the interface the biofilm fills, as a function of s = kappa / delta_c.

    ``opened`` is ``"damage"`` (chi = 1 - S / K0 = s (2 - s), the secant damage), ``"opening"``
    (chi = s), ``"softening"`` (a smoothstep from 0 at the peak traction, s = 1/3, to 1 where the
    traction is gone, s = 1), ``"energy"`` (chi = :func:`energy_fraction`, passed as
    ``stored_fraction``; C1 in u, where the others are only C0 across loading/unloading) or
    ``"area"`` (chi = the weight of the debonded area that basal friction resists, the same
    energy fraction on the opening scale c delta_c of :mod:`continuum.fem.friction_law`, passed as
    ``stored_fraction``; "energy" when there is no friction, c = 1).

    chi is a continuous function of the current kappa = max(kappa_hist, lambda(u)), so the cavity
    volume V(u) is differentiated with everything else and the tangent stays the exact Hessian of the
    Lagrangian. Because V depends on chi(kappa(u)), the pressure also pulls on the softening interface
    with a traction of order P s chi'(s): a later start (a ramp from s = 2/3) exceeds sigma_max when
    P ~ sigma_max and Newton fails at the onset. Two cheaper variants were measured and rejected
    (M = 10, sigma_max = mu, level 0, to V = 3): a 0/1 indicator switches the pressure on over a
    node's whole support at once, and Newton then cycles at the first broken node even for volume
    steps of 1e-4; chi frozen at the last step's history lags the front and loses energy to first
    order in the step (work - stored energy 1.2 %, 6 %, 8 % of the work for steps of 2 %, 10 %, 30 %
    in V).
    """
    if opened in ("energy", "area"):
        if stored_fraction is None:
            raise ValueError(f'opened="{opened}" needs the stored_fraction of energy_fraction')
        return stored_fraction
    s = ufl.min_value(kappa / critical_opening(gamma, law.sigma_max), 1.0)
    start = OPENED_RAMP_START[opened]
    if start is None:
        return 1.0 - (1.0 - s) ** 2
    ramp = ufl.max_value(s - start, 0.0) / (1.0 - start)
    return ramp if start == 0.0 else ramp**2 * (3.0 - 2.0 * ramp)  # smoothstep: no corners
