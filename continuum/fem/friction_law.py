r"""Basal friction of the growing biofilm as an incremental potential on the debonded area.

Units: lengths r_i, stresses mu, energies mu r_i^3, volumes r_i^3; time in units of 1 / g.

Rayleigh dissipation (Nijjer et al., Nat. Phys. 19, 1936 (2023), Supplementary Note 2)
    The basal layer slides outwards with v_r = (dr_b/dt) r / r_b (eq. (10)), so the Rayleigh function
    D = pi int_0^{r_b} eta v_r^2 r dr (eq. (8)) is D = pi eta r_b^2 (dr_b/dt)^2 / 4 (eq. (11)). With
    the debonded area A = pi r_b^2, dA/dt = 2 pi r_b dr_b/dt and

        D = eta (dA/dt)^2 / (16 pi),

    a function of the rate of the debonded area alone. The force it puts on A is
    dD/d(dA/dt) = eta (dA/dt) / (8 pi); times dA/dr_b = 2 pi r_b it is eta pi r_b^2 (dr_b/dt) / 2, the
    left-hand side of eq. (12).

Clock
    The biofilm grows as dV/dt = g V, so a volume step from V_n to V takes dt = ln(V / V_n) / g
    (|ln| when the volume falls: time still runs forward).

Incremental potential (backward Euler in A)
    The step minimises the stored energies plus dt D((A - A_n) / dt) = (k / 2) (A - A_n)^2 with

        k = eta / (8 pi dt) = Gamma H / (2 pi r_i^2 ln(V / V_n)),

    using H = eta g r_i^2 / (4 Gamma) (the definition in eq. (14)). Its gradient k (A - A_n) dA/dw is
    the friction force above at the rate (A - A_n) / dt, so the stationarity condition of the step in
    the limit of a sharp front (A = pi r_b^2, small process zone) is eq. (12) discretised in time, and
    H enters exactly as in eq. (14). The friction dissipated over the step is the force times the
    change of A, integrated by the trapezoid rule between the forces at the two ends of the step (its
    exact value is int eta (dA/dt)^2 / (8 pi) dt).

Where A is measured
    A = pi r_i^2 + int_interface (psi / Gamma) 2 pi R dR, psi the cohesive energy per area the
    interface holds or has dissipated (:func:`continuum.fem.cohesive_law.energy_fraction`): 1 where
    it has broken, so A = pi r_b^2 for a sharp crack, and in between the share of the fracture energy
    taken up. Its rate is what the sliding basal layer follows. psi is C1 in the displacement across
    loading/unloading, so the friction term keeps Newton's tangent continuous. Measured (H = 1,
    M = 10, sigma_max = mu, level 0, V = 1e-2 ... 10): with the secant damage s (2 - s) as weight
    (linear in s, so the elastic opening of the intact base counts as debonding, and C0 in u) Newton
    cycled at the second step (energy error stuck at 1e-3); with the dissipated fraction
    D / Gamma = 4 s^3 - 3 s^4 (still C0) the path took 117 solves of which 38 failed, 1353 Newton
    iterations and two snap-through crossings; with psi / Gamma 86 solves, 1 failed, 423 iterations,
    none crossed, and r_b(10) within 0.8 % of eq. (14).

Process zone under friction
    The friction force f per unit debonded area acts where A changes, in the process zone, on top of
    the cohesive traction: the front resists with Gamma + f. Measured on the cohesive law's own
    opening scale (psi / Gamma), friction scales the law by 1 + f / Gamma, strength included, so the
    process zone shrinks to l_c / (1 + f / Gamma) and the base mesh (l_c / 2.5 a cell) no longer
    resolves it once friction dominates (M = 10, H = 0.1: f / Gamma ~ 7 by V = 1e3; Newton found no
    equilibrium past V = 324). Measured instead on the same cubic fraction with the opening scale
    c delta_c, the peak friction traction is f 16 / (9 c delta_c), and the zone of the combined law,
    E* (Gamma + f) / sigma_eff^2, stays at l_c = E* Gamma / sigma_max^2 for c = sqrt(1 + f / Gamma).
    c follows the friction force: after every converged step it is set from that step's f (and A_n
    re-measured with it), so the area measure is as sharp as the law's while friction is weak.
    Measured: c fixed at its largest value on the path (from eq. (14)) let the front run ahead of
    eq. (14) while f was still small (M = 10, H = 100: r_b = 2.08 at V = 5.4 against 1.3); following f,
    r_b(30) = 1.768 against eq. (14)'s 1.714.

Lag
    Any area measured from the interface's state trails the broken front: A = pi r_A^2 with r_A a
    little inside r_b (by about the width of the measure's zone), so a step dr of the front changes A
    by 2 pi r_A dr, not 2 pi r_b dr, and friction on A would be (r_A / r_b)^2 too weak. The step
    coefficient therefore carries (r_b / r_A)^2 = pi r_b^2 / A_n of the last converged state (at
    least 1), which makes (k/2)(A - A_n)^2 the potential of the sharp front pi r_b^2 to first order.
    Measured (M = 10, H = 100, V to 1e3): r_b(1e3) = 3.908 against eq. (14)'s 3.785 (+3.3 %); without
    the factor 4.031 (+6.5 %).
"""

import math

from biofilm import validate

__all__ = ["H_MAX", "PHI_CAP", "check_friction", "friction_potential_coefficient",
           "friction_opening_factor"]

#: Largest friction number accepted. Paths are measured up to H = 1e3 (docs/cohesive.md); at 1e4 the
#: friction term of eq. (14) exceeds the adhesion term by 1e4 already at r_b = 1, i.e. the front is
#: held at the defect edge over the whole range of volumes the package tabulates.
H_MAX = 1e4


def check_friction(H):
    """H as a float in [0, H_MAX]; ValueError naming it otherwise."""
    value = validate.finite("H", H)
    if not 0.0 <= value <= H_MAX:
        raise ValueError(f"H must lie in [0, {H_MAX:g}], got {H!r}")
    return value


#: Friction fraction at which friction_opening_factor stops growing (friction 999 times the adhesion).
PHI_CAP = 0.999


def friction_opening_factor(phi):
    """sqrt(1 + f / Gamma), f / Gamma = phi / (1 - phi): the opening scale of the area measure, in
    units of the cohesive law's delta_c, that keeps the process zone of friction plus adhesion at
    the cohesive length of adhesion alone (module docstring, "Process zone under friction"); phi is
    the friction fraction f / (f + Gamma), capped at PHI_CAP."""
    phi = min(max(float(phi), 0.0), PHI_CAP)
    return math.sqrt(1.0 + phi / (1.0 - phi))


def friction_potential_coefficient(H, Gamma, V_n, V):
    """k = Gamma H / (2 pi ln(V / V_n)) of the step potential (k/2)(A - A_n)^2 (module docstring).

    Zero for H = 0 and for the first step from the undeformed state (V_n = 0: nothing has debonded
    yet, so there is no reference rate); ValueError for a step of zero length.
    """
    if H == 0.0 or V_n <= 0.0:
        return 0.0
    log_step = abs(math.log(V / V_n))
    if log_step == 0.0:
        raise ValueError(f"a volume step of zero length (V = V_n = {V_n!r}) has no friction rate")
    return Gamma * H / (2.0 * math.pi * log_step)
