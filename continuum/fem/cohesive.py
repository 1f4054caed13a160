"""Cohesive-zone delamination: the basal radius r_b(V) emerges from the finite-element model.

The gel, its neo-Hookean energy, the volume constraint with the pressure as multiplier and the
bordered Newton solver are those of :class:`continuum.fem.blister.Blister`; this module changes only the
base. Outside the initial defect (r > r_i) the gel is held to the glass not by a clamp but by a
traction–separation law, so the crack front is wherever the law says the interface has broken.

Units: lengths r_i, stresses mu, energies mu r_i^3. The fracture energy follows from the modulus
number M = 3 mu r_i / (2 pi Gamma) of eq. (14):  Gamma / (mu r_i) = 3 / (2 pi M).

The interface law (energy per area, traction, fracture energy, critical opening, cohesive length,
irreversibility, contact) and its derivation: :mod:`continuum.fem.cohesive_law`.

Where the interface has "opened" the biofilm fills the gap, so the pressure acts there too: the
cavity volume is V(u) = int_defect + int_interface chi, with the opened indicator chi a continuous
function of the current kappa (``opened``: :func:`continuum.fem.cohesive_law.opened_indicator`).

Under basal friction (H > 0) the biofilm covers the debonded area A that friction resists
(:mod:`continuum.fem.friction_law`), so its pressure may act on the same weight (opened "area":
chi = the energy fraction on the opening scale c delta_c of A; the default from H = FRICTION_AREA_H
or M = FRICTION_AREA_M on where there is no bulb, :func:`default_settings`). A friction-limited path
carries a cavity pressure far above the interface strength (M = 100, H = 100: p = 1.6 mu against
sigma_max = 0.32 mu at V = 5), and with the secant damage as chi (0.75 at half the critical opening)
that pressure pried the softening interface open ahead of the cavity: a film lifted by about delta_c
over 1 r_i beyond the cavity's edge, a process zone of 2.05 r_i (10.7 l_c) and r_b 11 % above
eq. (14), 118 failed solves in 4614 Newton iterations (43 s to V = 5, the 2-core Debian 12 VM,
2026-12-24). With chi on the friction area the same path has a zone of 0.11 r_i, r_b 2.8 % above
eq. (14), no failed solve in 180 iterations (3.9 s).
"""

import dataclasses
import math
import time
import warnings

import numpy as np
import ufl
import dolfinx
from mpi4py import MPI

from biofilm import validate
from continuum.fem.blister import Blister, cavity_volume
from continuum.fem.cohesive_law import (OPENED, CubicLaw, cohesive_length, critical_opening,
                                        energy_fraction, fracture_energy,
                                        interface_energy_density, opened_indicator)
from continuum.fem.friction_law import (check_friction, friction_opening_factor,
                                        friction_potential_coefficient)
from continuum.model.growth import EXPONENT_WINDOW_DECADES, secant_slope
from meshes.interface import AXIS, DEFECT, INTERFACE, interface_msh

# The law's names used by callers of this module (fracture_energy, OPENED) stay importable here.
__all__ = ["OPENED", "fracture_energy", "cohesive_length", "critical_opening", "CubicLaw",
           "CohesiveBlister", "Sample", "volume_path", "crossing_volume", "trajectory", "default_fine_radius",
           "default_settings", "warn_late_onset", "warn_unresolved_front", "warn_energy_imbalance",
           "Delamination",
           "delaminate"]

DEFAULT_SIGMA_MAX = 1.0  # units of mu; the default strength at M = SIGMA_REFERENCE_M (default_settings)
# The default strength is DEFAULT_SIGMA_MAX sqrt(SIGMA_REFERENCE_M / M), which holds the cohesive
# length l_c = E* Gamma / sigma_max^2 at its value for M = 10, sigma_max = mu (0.19 r_i at nu = 1/2),
# the path whose accuracy docs/cohesive.md measures (default_settings).
SIGMA_REFERENCE_M = 10.0
# Onset volumes V* of the energy model (continuum.model.growth.onset_volume) that split the defaults
# (default_settings). Beyond BULB_ONSET_VOLUME (M below about 2) a path leaves a cavitated bulb:
# the default pressure space is dg0 and the opened indicator "energy". Beyond LARGE_BULB_ONSET_VOLUME
# (M below about 0.06) the bulb grows past the size at which Taylor-Hood stops Newton at the defect
# edge (docs/cohesive.md) and the opened indicator is "damage" again.
BULB_ONSET_VOLUME = 1.0
LARGE_BULB_ONSET_VOLUME = 50.0
# Between the two the default strength is this fraction of DEFAULT_SIGMA_MAX sqrt(SIGMA_REFERENCE_M
# / M): l_c = 0.19 / 0.4^2 = 1.19 r_i. Measured (V = 1e3, level 0, serial, 2-core VM, 2026-12-23):
# with the full strength (l_c = 0.19 r_i) M = 0.1 stopped at V = 761.6 and M = 1 at V = 471.3
# (Newton cycling at the front, neither relax_to nor a step over crossing); at level 1 M = 0.1
# stopped earlier (V = 482.7), so finer cells do not cure it, a longer process zone does. At half
# strength M = 1 ran with no failed solve (21 s) and M = 0.1 stopped at V = 980.8; at 0.4 M = 0.1
# ran with no failed solve (24 s, r_b(1e3) 5.7 % below the energy model against 3.4 % at 0.5
# with the cycle retry, which needed 58 failed solves and two snap crossings).
BULB_STRENGTH_FACTOR = 0.4
# From this friction number H on the default pressure space is dg0 at every M (default_settings).
# Measured (M = 10, level 0, serial, 2-core VM, 2026-12-23; Taylor-Hood in brackets): H = 10 to
# V = 1e3 completes, r_b = 7.255 against eq. (14)'s 7.189, 375 failed solves, 497 s (stop at
# V = 62.5); H = 5.6 to V = 394.6 completes, 6.362 against 6.331 (stop at V = 354.7); H = 100
# completes, 3.915 against 3.785 (3.905), 109 s (82 s); H = 1 stops at V = 244.6 (165.9). At
# M = 100 both stop: H = 5.6 at V = 278.4 (260.3), H = 100 at 2.51 (6.95).
FRICTION_DG0_H = 1.0

# From this friction number on, or this modulus number on at any H > 0, on paths without a bulb
# (V* <= BULB_ONSET_VOLUME), the pressure acts on the friction area (opened "area", module
# docstring) by default. Measured over the regime diagram (to V = 394.6, 2026-12-24,
# docs/cohesive.md) with "area" at every H > 0: at M = 100 all five H complete (r_b within 1.4 % of
# eq. (14) for H <= 5.6, +6.1 % at H = 100), where the secant damage stopped H = 5.6 (a front jump at
# V = 336, or with a 3.8 r_i process zone) and H = 100; M = 10, H = 100 runs without a failed solve
# (70 with the damage to V = 1e3), and M = 100, H = 1e3 reaches V = 1e3 (the damage stops at 1.455).
# But "area" stopped M = 10, H = 5.6 (a front jump at V = 140.7 that the damage's path does not make)
# and the bulb paths of M = 0.1 at H = 0.32, 5.6 and 100 (no equilibrium past V = 20-30; "energy"
# runs them), so below M = 100 it starts at H = 10.
FRICTION_AREA_H = 10.0
FRICTION_AREA_M = 100.0

# From this Poisson ratio up to (not including) 1/2 the long cavitation path takes the dg1 pressure
# (default_settings).
DG1_NU_MIN = 0.45
# Under basal friction (H > 0) the front cannot jump: friction resists the rate of the debonded area,
# so a crossing (a snap-through crossed or a jump stepped over) that moves the broken front by more
# than a base cell and sets free more than this fraction of the work done so far is a path the step
# has lost, and it stops (ConvergenceError) instead of giving a result. Measured (M = 10, H = 100, to
# V = 1e3, Debian 12, 2026-12-23; the Debian 13 stack's round-off misses that snap): with steps of
# at most 10 % in V one relax_to crossing at V = 4.16 moved r_b from 1.163 to 1.386 with 0.7 % of the work set free, and a later one at V = 18.2 from 1.65 to 6.33
# (18.6 mu r_i^3), ending at r_b(1e3) = 6.34 against eq. (14)'s 3.78; on the default paths of the
# regime diagram the crossings under friction move the front by at most 0.025 r_i (0.4 % of the work at
# M = 10, H = 5.6) or set free nothing, and the jumps out of a cavitated bulb (up to 9 % of the work
# at M = 0.1, H = 0.32) leave r_b at r_i.
FRICTION_CROSSING_RELEASE = 5e-3
# A completed path whose softening zone grew past this many cohesive lengths l_c is not the
# sharp-front result eq. (14) describes, and delaminate warns (warn_unresolved_front). Measured
# (the finite-element regime diagram, to V = 394.6, 2026-12-23; docs/cohesive.md): the zone of
# every default path but one stays within 3.1 l_c (M = 10, H = 100: 0.58 r_i = 3.05 l_c, r_b 2.7 %
# above eq. (14); to V = 1e3 0.637 r_i = 3.33 l_c, 2026-12-24); M = 100, H = 5.6 ends at 3.8 r_i =
# 20 l_c with r_b 10.6 % above it.
PROCESS_ZONE_COHESIVE_LENGTHS = 5.0

# A completed path whose energy balance (Sample.energy_balance_error: the pressure's work against
# the stored energies, the friction dissipated and the energy set free by snap-throughs) misses by
# more than this at some output volume is not the equilibrium path it reports, and delaminate warns
# (warn_energy_imbalance). Measured on the default paths (docs/cohesive.md): at most 4.8e-3 (M = 100
# to V = 1e3), 3.5e-3 over the finite-element regime diagram, 6.7e-3 on the random-toughness paths
# with their snap-throughs counted; the bound is the 1 % the friction issue asks of every path.
ENERGY_BALANCE_TOLERANCE = 1e-2
DEFAULT_LEVEL = 0
# Base cell size at level 0: min(H_LEVEL0, l_c / CELLS_PER_COHESIVE_LENGTH), halved per level.
# Measured (M = 10, sigma_max = mu, to V = 1e3; docs/benchmarks.md): r_b of l_c / 2.5 differs from
# that of l_c / 10 by at most 5.4e-3 along the whole path (l_c / 5: 2e-4), at a quarter of the dofs
# and 0.34 of the CPU time, so level 0 is the coarse one and the finer levels are the check.
H_LEVEL0 = 0.08  # units of r_i
# Start of the pseudo-viscosity of relax_to, in units of the intact stiffness K0. Measured (M = 10,
# sigma_max = mu, level 0, from V = 1 to 1.2 on a stable path): c = K0 creeps, 126 pseudo-steps, and
# stops 0.3 % short of r_b from plain Newton; c = 0.004 K0 takes 4 pseudo-steps, 0.01 K0 5. Too small a c is caught by
# Newton failing, after which c is raised fourfold.
RELAX_VISCOSITY = 0.01
# MUMPS LDL^T of the symmetric bordered tangent (every term derives from one energy): half the
# flops of LU; with OpenBLAS 0.10 s against 0.14 s per factorisation at 22 531 dofs (M = 10,
# level 0, r_fine 30.5; 2026-12-15), same path to 1e-12.
DEFAULT_FACTORIZATION = "ldlt"
CELLS_PER_COHESIVE_LENGTH = 2.5
# The exact history maximum: its rounding (CohesiveBlister history_width) made the tangent exact
# (finite differences of the residual at a converged M = 100, H = 100 state: relative error 1.2
# with the exact maximum at every difference step, 4.6e-5 at a step of 1e-4 with width 0.01) but
# reached no further on the paths that stop (M = 0.1: V = 430 either way; M = 1 stopped at 217.7
# with 0.01) and cost
# Newton iterations (M = 10 to V = 30: 266, 304 at 0.01, 908 at 0.05; 2026-12-21).
DEFAULT_HISTORY_WIDTH = 0.0
# Volume factors of the Newton steps that try to jump past a snap-through relax_to cannot cross.
STEP_OVER_FACTORS = (1.05, 1.1, 1.25, 1.5, 2.0)
# Growth of the gel's cell size per unit distance from the fine base (meshes.interface_msh).
# Measured (M = 10, sigma_max = mu, level 0, to V = 1e3, mpirun -n 2, 2026-12-15; docs/benchmarks.md):
# 0.5 against 0.25 has 42 % fewer cells (2769 against 4746), 233 s against 401 s, r_b within
# 6.3e-3 along the path (about one base cell; the level study's l_c / 2.5 against l_c / 10 is
# 5.4e-3), energy balance 2.4e-3 against 1.1e-3; 1.0 saves only 10 % more (211 s) at 7.0e-3.
DEFAULT_GRADING = 0.5


class CohesiveBlister(Blister):
    """The volume-controlled gel of :class:`Blister` on a cohesive interface (module docstring).

    Parameters
    ----------
    M : float
        Modulus number 3 mu r_i / (2 pi Gamma).
    sigma_max : float, optional
        Interface strength in units of mu; default from M (:func:`default_settings`).
    r_fine : float
        End of the fine part of the base mesh (units of r_i); choose above the largest r_b expected.
    level : int
        Refinement level: the base cell size is min(0.08, l_c / 2.5) / 2^level.
    nu : float
        Poisson ratio (0.5 or [0.25, 0.5): continuum.fem.blister.check_nu).
    opened : {"damage", "opening", "softening", "energy", "area"}, optional
        Definition of the part of the interface on which the pressure acts; default from M
        (:func:`default_settings`; "area", the friction area, under strong friction).
    beta : float
        See :class:`CubicLaw`.
    toughness : callable, optional
        Multiplier of Gamma as a function of r (numpy array in, array out), for random toughness.
    R_out_factor : float
        The gel is truncated at R_out = R_out_factor * r_fine.
    pressure : {"continuous", "dg0", "dg1"}, optional
        Pressure space of :class:`Blister`; default from M (:func:`default_settings`: Taylor-Hood,
        dg0 where the energy model's onset V* lies beyond V = 1, M below about 2).
    h_min : float, optional
        Base cell size, overriding the level rule (for a path on which nothing breaks, where the
        process zone need not be resolved).
    grading : float
        Growth of the cell size per unit distance from the fine base, in (0, 1].
    factorization : {"lu", "ldlt"}
        MUMPS factorisation of the bordered tangent (symmetric: every term derives from one energy).
    history_width : float, optional
        Rounding of kappa = max(kappa_hist, lambda) over this fraction of delta_c, in [0, 0.1]
        (:func:`continuum.fem.cohesive_law.history_maximum`): the tangent is then the exact Hessian
        also at nodes on the loading/unloading switch. Default 0, the exact maximum (measured, below
        and docs/cohesive.md: 0.01 moves r_b of the M = 10 path to V = 30 by 2.2e-4 at 304 against 266
        Newton iterations; M = 0.1 stops at V = 430 with it as without).
    """

    # Points of the base that switch between loading and unloading make Newton's convergence
    # linear for a few iterations while the front moves; 25 lets a step finish instead of cutting back.
    max_newton_iterations = 25
    # Step control of solve_to: a step that moves the front by a cell or more takes 5-7 Newton
    # iterations, so 4 / 8 (the blister's) left the step where a cutback had put it. Measured (M =
    # 10, to V = 1e3, serial, two runs side by side on the 2-core VM, 2026-12-23): 6 / 10 took 183
    # solves and 1446 iterations (6 failed) in 87.6 s against 314, 2062 (11 failed) and 123.4 s for
    # 4 / 8; 5 / 9 1938 iterations, 8 / 12 1507 (13 failed). r_b equal to 6.6e-7 up to V = 750.
    step_grow_at_most = 6
    step_shrink_above = 10
    #: A converged step whose energy gap grows by more than this fraction of the work is a jump.
    #: Measured (level 0, grading 0.5, 2026-12-15): stable steps of the uniform M = 10 path to V = 30
    #: open at most 6.7e-4 (and close up to 1.4e-3); the two jumps of random-Gamma seed 0 (M = 1)
    #: open 6.5e-3 and 7.8e-2. With 3e-3 the sub-threshold steps of random seed 1 added up to an
    #: energy-balance error of 1.02e-2; 2e-3 gives 6.7e-3 (same final r_b and angle).
    jump_tolerance = 2e-3
    #: Steps (in ln V) down to which a step that opens such a gap is refined before it counts as a jump.
    jump_min_step = 0.01
    #: (energy, volume) tolerances of the retry of a Newton solve that cycled (:meth:`newton`);
    #: None (the default): no retry. Measured (M = 0.1, default settings, V = 45 and 75 on the way
    #: out of cavitation): the cycle comes within 3.5e-7 (energy) and 6e-6 (volume) of the strict
    #: tolerances 1e-7, 1e-10 and leaves them again, with period 5, at every step down to 1e-5 in V.
    #: With (1e-5, 1e-5) that path got from V = 92.5 to 100.9 only, and the M = 10 path to V = 1e3
    #: accepted 10 such solves and moved r_b(1e3) by 3.3e-3 (23.5498 against 23.4719), so it is off.
    cycle_tolerances = None
    #: Scalar volume corrections along the factorised tangent after an energy-converged iterate
    #: (:meth:`Blister._accept`); off. Measured (2026-12-23, Taylor-Hood, level 0): at M = 1 from
    #: V = 100 Newton cycled at the front with energy errors 1e-8 - 1e-7 (below etol) and volume
    #: errors 1e-9 - 1e-8 (above vtol = 1e-10), also from a converged state to the same V, and
    #: stopped at V = 115.0; with 3 projections it reached 133.4 (86 failed solves to there from
    #: V = 0.01 against 111). But the M = 10 path to V = 1e3, equal to 1e-6 up to V = 750, ended at
    #: r_b = 23.3828 against 23.4719 (-3.8e-3, beyond the 2e-3 its levers are held to).
    volume_projections = 0

    def __init__(self, M, sigma_max=None, r_fine=4.0, level=DEFAULT_LEVEL, nu=0.5,
                 opened=None, beta=1.0, toughness=None,
                 R_out_factor=50.0, pressure=None, h_min=None, grading=DEFAULT_GRADING,
                 factorization=DEFAULT_FACTORIZATION, comm=MPI.COMM_WORLD, H=0.0,
                 friction_opening=None, history_width=None):
        self.M = validate.positive("M", M)
        self.H = check_friction(H)
        # None: the opening scale of the area measure follows the friction force, step by step
        self.friction_opening = (None if friction_opening is None else
                                 validate.in_range("friction_opening", friction_opening, 1.0, 1e3))
        chosen = default_settings(M, sigma_max=sigma_max, pressure=pressure, opened=opened, H=self.H)
        sigma_max, pressure, opened = chosen["sigma_max"], chosen["pressure"], chosen["opened"]
        self.law = CubicLaw(fracture_energy(M), validate.positive("sigma_max", sigma_max), beta,
                            DEFAULT_HISTORY_WIDTH if history_width is None else history_width)
        self.opened = validate.choice("opened", opened, OPENED)
        self.r_fine = float(r_fine)
        if not (math.isfinite(self.r_fine) and self.r_fine > 1.0):
            raise ValueError(f"r_fine must be > 1, got {r_fine!r}")
        self.cohesive_length = cohesive_length(self.law.Gamma, self.law.sigma_max,
                                               0.5 if nu == 0.5 else nu)
        level = validate.integer("level", level, minimum=0)
        if h_min is None:
            h_min = min(H_LEVEL0, self.cohesive_length / CELLS_PER_COHESIVE_LENGTH) / 2.0**level
        self.h_min = validate.positive("h_min", h_min)
        self.grading = validate.positive("grading", grading)
        if self.grading > 1.0:
            raise ValueError(f"grading must lie in (0, 1], got {grading!r}")
        self._toughness = toughness
        self.pressure_space = pressure
        super().__init__(level=level, R_out=R_out_factor * self.r_fine, nu=nu, pressure=pressure,
                         factorization=factorization, comm=comm)
        self._forms["interface"] = dolfinx.fem.form(self._interface_energy)
        self._forms["dissipated"] = dolfinx.fem.form(self._dissipated)
        self._forms["opened_area"] = dolfinx.fem.form(self._opened_area)
        if self.H > 0.0:
            self._forms["area_gradient"] = dolfinx.fem.form(self._area_gradient)
            self.area_gradient = dolfinx.fem.petsc.create_vector(self._forms["area_gradient"])
            self._area_solve = self.K.createVecRight()
        # Friction (eq. (11) per unit of debonded area): the incremental potential of a step from
        # the reference state (V_n, A_n) is (k/2)(A - A_n)^2, k = Gamma H / (2 pi ln(V / V_n)).
        self._friction_k = 0.0
        self._friction_reference = (0.0, self.debonded_area(), 0.0)  # (V_n, A_n, force at n)
        self.area_lag_factor = 1.0
        self.front_friction = 0.0
        self.friction_dissipated = 0.0
        self.history_rounding_energy = 0.0  # _converged_history
        self.work = 0.0
        self.energy_released = 0.0  # by snap-throughs: crossed with relax_to or stepped over
        self.jumps = []  # unstable jumps Newton stepped over (_accept_step)
        self._last_dV = 0.0
        self._gap = 0.0
        self._last_VP = (0.0, 0.0, None)  # (V, P, dP/dV) of the last step; the rest state is linear
        self._accepted_front = 1.0  # r_b after the last accepted step (jumps, check_friction_crossing)
        self.cautious_steps_from = None  # V from which trajectory fell back to the blister's steps
        self.cycled = []  # Newton solves accepted at cycle_tolerances (newton)
        # Every Newton solve that failed (each one a cutback, a refinement or a recovery attempt)
        # and the iterations of all solves, failed ones included: what a path cost.
        self.newton_failures = 0
        self.newton_iterations = 0

    #: Relative volume tolerances of the cohesive Newton solves without and with basal friction
    #: (Blister.newton's vtol, 1e-10 for the f table). Without friction a volume error of 1e-8 V
    #: leaves an error of 1e-8 in the pressure's work, far below the energy balance's 1e-3, and the
    #: strict 1e-10 cost a further iteration where the volume, which depends on kappa through chi,
    #: converges more slowly than the energy. Measured (M = 10, H = 0, V to 1e3, serial,
    #: 2026-12-24): 1225 Newton iterations and 4 failed solves against 1446 and 6, r_b within 6.7e-7
    #: of the 1e-10 path at every output, energy balance 2.42e-3 at most as before; a looser energy
    #: test (etol 1e-6) changed nothing (1446 iterations), (3e-7, 1e-9) moved r_b(1e3) by 3.4e-3.
    #: Under friction 1e-8 made paths worse: of the regime diagram's default paths M = 10, H = 5.6
    #: stopped at V = 355.4 (a front jump) and M = 10, H = 0.32 at 321.7 (no equilibrium), both
    #: complete at 1e-10, and M = 100, H = 1e3 to V = 1e3 took 122 failed solves against 22 (why
    #: is not separated by a run). So friction keeps 1e-10.
    volume_tolerance = 1e-8
    friction_volume_tolerance = 1e-10

    def newton(self, V_target, etol=1e-7, vtol=None, max_iterations=12, predicted=None):
        """:meth:`Blister.newton` with the friction of a step to ``V_target`` (H > 0), and (if :attr:`cycle_tolerances` is set) one retry for a solve that
        cycles near convergence; ``vtol`` None is :attr:`volume_tolerance` (H = 0) or
        :attr:`friction_volume_tolerance` (H > 0).

        The cavity volume depends on kappa = max(kappa_hist, lambda) through chi, so its gradient
        jumps where a node of the process zone switches between loading and unloading. Newton then
        can cycle between the two sides with the energy and volume errors just above the strict
        tolerances. If some iterate of the failed solve met :attr:`cycle_tolerances`, the solve is
        repeated from the same start and accepted at the first iterate that meets them; the step is
        recorded in :attr:`cycled` (V, the iterate's errors). The energy balance, measured from the
        assembled energies, shows what such steps cost (docs/cohesive.md).
        """
        from biofilm.errors import ConvergenceError

        self._friction_k = self.friction_coefficient(V_target) if self.H > 0.0 else 0.0
        if vtol is None:
            vtol = self.friction_volume_tolerance if self.H > 0.0 else self.volume_tolerance
        try:
            iterations = self._newton_with_retry(V_target, etol, vtol, max_iterations, predicted)
        except ConvergenceError as exc:
            self.newton_failures += 1
            self.newton_iterations += len(exc.history)
            raise
        self.newton_iterations += iterations
        return iterations

    def _newton_with_retry(self, V_target, etol, vtol, max_iterations, predicted):
        from biofilm.errors import ConvergenceError

        if self.cycle_tolerances is None:
            return super().newton(V_target, etol, vtol, max_iterations, predicted)
        start = self.snapshot()
        try:
            return super().newton(V_target, etol, vtol, max_iterations, predicted)
        except ConvergenceError as exc:
            e_loose, v_loose = self.cycle_tolerances
            near = [(e, v) for e, v in exc.history if e <= e_loose and v <= v_loose]
            if not near:
                raise
            self.restore(start)
            iterations = super().newton(V_target, e_loose, v_loose, max_iterations, predicted)
            self.cycled.append({"V": V_target, "energy_error": min(e for e, _ in near),
                                "volume_error": min(v for _, v in near)})
            return iterations

    # -- Blister hooks --------------------------------------------------------------------------
    def _mesh_file(self, cells_per_quarter, geometry_order):
        return interface_msh(self.h_min, self.r_fine, self.R_out, grading=self.grading)

    def _clamped_boundaries(self):
        return ((AXIS, (0,)),)

    def _boundary_forms(self, u, R, ds):
        # The history lives on the nodes of the displacement's scalar space: the nodal opening is
        # read straight off the displacement dofs, and the nodal maximum is interpolated between.
        self.Q, self._uz_dofs = self.W.sub(0).sub(1).collapse()
        Qr, self._ur_dofs = self.W.sub(0).sub(0).collapse()
        if not np.array_equal(self.Q.tabulate_dof_coordinates(), Qr.tabulate_dof_coordinates()):
            raise RuntimeError("displacement components have different dof layouts")
        self._uz_dofs, self._ur_dofs = np.asarray(self._uz_dofs), np.asarray(self._ur_dofs)
        self.kappa = dolfinx.fem.Function(self.Q, name="kappa")
        self.gamma = dolfinx.fem.Function(self.Q, name="Gamma")
        r_nodes = self.Q.tabulate_dof_coordinates()[:, 0]
        multiplier = np.ones_like(r_nodes) if self._toughness is None else np.asarray(
            self._toughness(r_nodes), dtype=float)
        if multiplier.shape != r_nodes.shape or not np.all(np.isfinite(multiplier) & (multiplier > 0)):
            raise ValueError("toughness must return a positive finite multiplier for every r")
        self.gamma.x.array[:] = self.law.Gamma * multiplier
        fdim = self.mesh.topology.dim - 1
        base = dolfinx.fem.locate_dofs_topological(self.Q, fdim, self.facets.find(INTERFACE))
        self._base_dofs = base[base < self.Q.dofmap.index_map.size_local]  # owned, for r_b
        self._base_r = r_nodes[self._base_dofs]
        psi, dissipated, kappa = interface_energy_density(u, self.kappa, self.gamma, self.law)
        self._interface_energy = psi * 2 * math.pi * R * ds(INTERFACE)
        self._dissipated = dissipated * 2 * math.pi * R * ds(INTERFACE)
        stored = energy_fraction(u, self.kappa, self.gamma, self.law)
        # The debonded area A = pi r_i^2 + int psi / Gamma 2 pi R dR (continuum.fem.friction_law);
        # its rate is what basal friction resists.
        if self.H > 0.0:
            # the same cubic energy fraction on the opening scale c delta_c, c = sqrt(1 + f / Gamma)
            # (continuum.fem.friction_law.friction_opening_factor), updated after every step
            self.opening_scale = dolfinx.fem.Constant(self.mesh, float(self.friction_opening or 1.0))
            area_weight = energy_fraction(u, self.kappa, self.gamma * self.opening_scale, self.law)
        else:
            area_weight = stored
        # opened "area": the biofilm fills, and its pressure acts on, the debonded area friction
        # resists (module docstring)
        chi = opened_indicator(kappa, self.gamma, self.law, self.opened,
                               area_weight if self.opened == "area" else stored)
        volume = cavity_volume(u, R, ds(DEFECT)) + cavity_volume(u, R, ds(INTERFACE), chi)
        self._opened_area = area_weight * 2 * math.pi * R * ds(INTERFACE)
        # Pseudo-viscous term for crossing a snap-through (relax_to); zero along a stable path.
        self.viscosity = dolfinx.fem.Constant(self.mesh, 0.0)
        self.w_previous = dolfinx.fem.Function(self.W)
        du = u - ufl.split(self.w_previous)[0]
        damping = 0.5 * self.viscosity * ufl.inner(du, du) * 2 * math.pi * R * ds(INTERFACE)
        if self.H == 0.0:
            return self._interface_energy + damping, volume
        # Friction: the gradient of (k/2)(A - A_n)^2 is k (A - A_n) dA/dw, its Hessian
        # k dA/dw (x) dA/dw + k (A - A_n) d2A/dw2. The factor k (A - A_n) is a constant of the forms
        # set before every assembly (_assemble_residual); the rank-one part is added to the solves
        # by Sherman-Morrison (_solve_tangent), as the sparse matrix cannot hold it.
        self.friction_force = dolfinx.fem.Constant(self.mesh, 0.0)
        self._area_gradient = ufl.derivative(self._opened_area, self.w, ufl.TestFunction(self.W))
        return self._interface_energy + damping + self.friction_force * self._opened_area, volume

    # -- friction (Supplementary Notes 2, eqs. (8)-(12)) -----------------------------------------
    def _opening_value(self):
        return float(self.opening_scale.value) if self.H > 0.0 else 1.0

    def debonded_area(self):
        """A = pi r_i^2 + int_interface psi / Gamma 2 pi R dR (continuum.fem.friction_law): the debonded
        area whose rate friction resists (units r_i^2)."""
        return math.pi + self.scalar("opened_area")

    def friction_coefficient(self, V_target):
        """k of the friction potential (k/2)(A - A_n)^2 for a step from the reference volume V_n to
        ``V_target`` (:func:`friction_potential_coefficient`)."""
        V_n = self._friction_reference[0]
        return self.area_lag_factor * friction_potential_coefficient(self.H, self.law.Gamma, V_n,
                                                                     V_target)


    def _assemble_residual(self):
        if self._friction_k > 0.0:
            A_n = self._friction_reference[1]
            self.friction_force.value = self._friction_k * (self.debonded_area() - A_n)
            self._assemble_vector(self.area_gradient, self._forms["area_gradient"])
        return super()._assemble_residual()

    def _solve_tangent(self):
        reason = super()._solve_tangent()
        k = self._friction_k
        if k == 0.0 or reason < 0:
            return reason
        # (K + k q q^T)^-1 y = K^-1 y - k (q . K^-1 y) / (1 + k q . K^-1 q) K^-1 q, q = dA/dw: one
        # more triangular solve instead of a dense row in the matrix.
        q, c = self.area_gradient, self._area_solve
        self.ksp.solve(q, c)
        denominator = 1.0 + k * q.dot(c)
        for vec in (self.a, self.b):
            vec.axpy(-k * q.dot(vec) / denominator, c)
        return self.ksp.getConvergedReason()

    def _converged(self):
        if self.H > 0.0 and float(self.viscosity.value) == 0.0:
            # The friction dissipated over the step, trapezoid in the force conjugate to A (the
            # work of the pressure is a quadrature of P dV of the same order).
            V_n, A_n, force_n = self._friction_reference
            A = self.debonded_area()
            force = self._friction_k * (A - A_n)
            self.friction_dissipated += 0.5 * (force_n + force) * (A - A_n)
            self._friction_reference = (self.V, None, force)
            # per unit of the front's area pi r_b^2 (the eq. (12) force): force d A / d A_front
            self.front_friction = force / math.sqrt(self.area_lag_factor)
            if self.friction_opening is None:
                self.opening_scale.value = friction_opening_factor(
                    force / (force + self.law.Gamma) if force > 0.0 else 0.0)
        self._converged_history()
        if self.H > 0.0 and float(self.viscosity.value) == 0.0:
            # Re-measured after the history update, like the volume (the update opens more of the
            # base at fixed u).
            V_n, _, force = self._friction_reference
            A_n = self.debonded_area()
            self._friction_reference = (V_n, A_n, force)
            # A = pi r_A^2 trails the broken front r_b by the width of the area measure, so a
            # step of the front changes A by 2 pi r_A dr instead of 2 pi r_b dr: (r_b / r_A)^2 on k
            # makes the potential that of the sharp front pi r_b^2 (friction_law, "Lag").
            self.area_lag_factor = max(self.front()[0]**2 * math.pi / A_n, 1.0)

    def _converged_history(self):
        # Work done on the gel: the pressure times the change of V(u; chi) at the indicator chi
        # that held during the step. Updating the history afterwards may open more of the base,
        # which adds the gap under it to V(u; chi) at fixed u: biofilm filling the new gap, no
        # work on the gel. So the start of the next step is the volume re-measured after the update.
        V0, P0, dP0 = self._last_VP
        P = float(self.P.value)
        # dP/dV along the path, from the bordered solve (g.b). With friction the tangent is that of
        # the step's incremental problem (its friction stiffness k grows as the step shrinks), not of
        # the path, so the rule falls back to the trapezoid there.
        dP = 1.0 / self._tangent[1] if self._friction_k == 0.0 else 0.0
        dV = self.V - V0
        dP0 = dP if dP0 is None or self._friction_k > 0.0 else dP0
        # Hermite (corrected trapezoid) rule, O(dV^5) per step: the trapezoid alone left 1.5e-3 of
        # the work unaccounted at steps of 25 % (M = 10, sigma_max = mu, level 0).
        self.work += 0.5 * (P0 + P) * dV + (dP0 - dP) * dV**2 / 12.0
        ur = self.w.x.array[self._ur_dofs]
        uz = self.w.x.array[self._uz_dofs]
        lam = np.sqrt(np.maximum(uz, 0.0) ** 2 + (self.law.beta * ur) ** 2)
        rounded = self.law.history_width > 0.0
        before = self.scalar("interface") if rounded else 0.0
        np.maximum(self.kappa.x.array, lam, out=self.kappa.x.array)
        if rounded:
            # The rounded maximum exceeds the nodal one it is rebuilt from (at most 3 w / 16 in
            # kappa, where d psi / d kappa vanishes): the interface energy this adds at fixed u is
            # the rounding's bookkeeping error, second order in w, kept apart from the jump test.
            self.history_rounding_energy += self.scalar("interface") - before
        self._last_VP = (self.scalar("volume"), P, dP)
        self._last_dV = dV

    def energy_gap(self):
        """W - released - (U_e + interface energy): the work not accounted for (mu r_i^3)."""
        return (self.work - self.energy_released - self.friction_dissipated - self.scalar("energy")
                - self.scalar("interface"))

    def _accept_step(self, log_step):
        # The work of a step is a quadrature of P(V) (Hermite, exact to O(dV^5) where P is smooth),
        # so the energy gap W - released - (U_e + interface) of a stable step grows or shrinks only
        # by its error. Where the front breaks through a tough patch P(V) turns sharply within the
        # step and the quadrature misses up to 1.3 % of the work (tough edge, M = 10, a 25 % step):
        # such a step is redone at half the size. A gap that persists down to steps of
        # jump_min_step is not quadrature error but an unstable jump that Newton stepped over (its
        # equilibrium found past the jump): the energy the quasi-static model cannot hold (kinetic,
        # dissipated in the jump) is recorded as released. Inside relax_to (viscosity on) the
        # crossing is accounted for by trajectory as a whole.
        gap = self.energy_gap() + self.history_rounding_energy
        opened = gap - self._gap
        if abs(opened) > self.jump_tolerance * self.work and float(self.viscosity.value) == 0.0:
            if log_step > self.jump_min_step:
                return False
            if opened > 0.0:
                self.energy_released += opened
                r_b = self.front()[0]
                self.jumps.append({"V": self.V, "dV": self._last_dV, "energy_released": opened,
                                   "fraction_of_work": opened / self.work,
                                   "r_b_before": self._accepted_front, "r_b": r_b})
                gap -= opened
                self.check_friction_crossing(self._accepted_front, r_b, opened)
        self._gap = gap
        self._accepted_front = self.front()[0]
        return True

    def check_friction_crossing(self, r_before, r_after, released):
        """Raise ConvergenceError if, under friction, a crossing moved the front by more than a base
        cell and set free more than FRICTION_CROSSING_RELEASE of the work (the constant's comment),
        or created that much: a negative release is a crossing that does not balance (measured:
        M = 10, H = 100, sigma_max = 1.7 mu, a relax_to crossing at V = 459.2 moved r_b from 3.595 to
        3.703 and "released" -1393 mu r_i^3, an energy balance error of 0.90 on the path)."""
        from biofilm.errors import ConvergenceError

        if (self.H > 0.0 and r_after - r_before > self.h_min
                and abs(released) > FRICTION_CROSSING_RELEASE * self.work):
            what = "setting free" if released > 0 else "creating"
            raise ConvergenceError(
                f"the front jumped from r_b = {r_before:.4g} to {r_after:.4g} at V = {self.V:.6g} "
                f"{what} {100 * abs(released) / self.work:.2g} % of the work, which basal friction "
                f"(H = {self.H:g}) does not allow: the path is lost", step=None)

    def snapshot(self):
        return (super().snapshot(), self.kappa.x.array.copy(), self.work, self._last_VP, self._gap,
                self.energy_released, len(self.jumps), len(self.cycled), self._friction_reference,
                self.friction_dissipated, self._opening_value(), self.area_lag_factor,
                self.history_rounding_energy, self._accepted_front)

    def restore(self, snap):
        (base, kappa, self.work, self._last_VP, self._gap, self.energy_released, jumps, cycled,
         self._friction_reference, self.friction_dissipated, opening, self.area_lag_factor,
         self.history_rounding_energy, self._accepted_front) = snap
        if self.H > 0.0:
            self.opening_scale.value = opening
        super().restore(base)
        self.kappa.x.array[:] = kappa
        del self.jumps[jumps:]
        del self.cycled[cycled:]

    def relax_to(self, V_target, viscosity=None, max_steps=200, tol=1e-4, max_stiffening=6):
        """Cross a snap-through: reach the equilibrium at V_target by damped pseudo-time steps.

        Where the equilibrium path turns back in V (unstable crack growth under volume control)
        Newton finds no nearby equilibrium at any smaller step. Each pseudo-step here adds
        c/2 int |u - u_previous|^2 over the interface to the energy, which makes the step convex
        for c large enough (the law's steepest softening slope is K0 / 3; the gel adds its own
        stiffness), and is
        repeated from its own result; the history is updated after every pseudo-step, so damage
        grows along the relaxation as it would in time. A pseudo-step that Newton cannot solve is
        retried with c four times larger (up to ``max_stiffening`` times); after a success c
        halves back towards its start. Whenever the largest nodal change of a pseudo-step falls
        below ``tol`` times the largest displacement, an undamped Newton solve is tried from there:
        it ends the relaxation when it converges (the equilibrium), otherwise the pseudo-steps go on.

        Returns the number of pseudo-steps; raises ConvergenceError after ``max_steps``. The energy
        released by the jump is whatever the pressure's work exceeds the stored and dissipated
        energy by afterwards (reported by :func:`trajectory`, not hidden).
        """
        from biofilm.errors import ConvergenceError

        c_start = RELAX_VISCOSITY * self.law.K0 if viscosity is None else viscosity
        c, stiffenings = c_start, 0
        self._tangent = None
        next_check = tol
        try:
            for step in range(1, max_steps + 1):
                snap = self.snapshot()
                self.w_previous.x.array[:] = self.w.x.array
                self.viscosity.value = c
                try:
                    self.newton(V_target, max_iterations=self.max_newton_iterations)
                except ConvergenceError:
                    self.restore(snap)
                    stiffenings += 1
                    if stiffenings > max_stiffening:
                        raise
                    c *= 4.0
                    continue
                c = max(c_start, 0.5 * c)
                change = np.abs(self.w.x.array - self.w_previous.x.array).max()
                size = np.abs(self.w.x.array).max()
                change = self.comm.allreduce(change, op=MPI.MAX)
                size = self.comm.allreduce(size, op=MPI.MAX)
                if change > next_check * size:
                    continue
                snap = self.snapshot()
                self.viscosity.value = 0.0
                self._tangent = None
                try:
                    self.newton(V_target, max_iterations=self.max_newton_iterations)
                    return step
                except ConvergenceError:
                    self.restore(snap)
                    next_check = 0.1 * change / size  # not yet: try again once it has settled more
        finally:
            self.viscosity.value = 0.0
        raise ConvergenceError(f"relax_to: no equilibrium at V={V_target:.6g} after {max_steps} "
                               "pseudo-steps", step=None)

    # -- observables ----------------------------------------------------------------------------
    def front(self):
        """(r_b, process-zone length): the broken front and the extent of the softening zone.

        r_b is the outermost point of the base that has broken (kappa >= delta_c, where the traction
        has vanished), interpolated linearly in kappa between nodes; the process zone runs from
        r_b to the outermost point past the peak traction (kappa >= delta_c / 3). Both are 1 and 0 before anything breaks or softens.
        """
        gamma = self.gamma.x.array[self._base_dofs]
        delta_c = critical_opening(gamma, self.law.sigma_max)
        local = np.column_stack([self._base_r, self.kappa.x.array[self._base_dofs] / delta_c])
        rows = self.comm.allgather(local)
        data = np.concatenate(rows)
        data = data[np.argsort(data[:, 0], kind="stable")]
        r, k = data[:, 0], data[:, 1]
        r, unique = np.unique(r, return_index=True)
        k = k[unique]
        # Nothing broken: the front is the defect edge, r_i = 1 exactly (the edge node's coordinate
        # carries round-off: 1 + 2e-16 with OpenBLAS).
        r_b = _crossing(r, k, 1.0, 1.0)
        r_soft = _crossing(r, k, 1.0 / 3.0, 1.0)
        return r_b, max(r_soft - r_b, 0.0)

    def profile(self):
        """The deformed base (defect and interface) as rows (R, r, z, kappa / delta_c), sorted by R.

        R is the reference radius, (r, z) = (R + u_r, u_z) the deformed position of the gel's face,
        and kappa / delta_c >= 1 where the interface has broken (0 on the defect).
        """
        if not hasattr(self, "_face_dofs"):
            fdim = self.mesh.topology.dim - 1
            facets = np.concatenate([self.facets.find(DEFECT), self.facets.find(INTERFACE)])
            dofs = dolfinx.fem.locate_dofs_topological(self.Q, fdim, facets)
            self._face_dofs = dofs[dofs < self.Q.dofmap.index_map.size_local]
            self._on_defect = self.Q.tabulate_dof_coordinates()[self._face_dofs, 0] < 1.0
        dofs = self._face_dofs
        R = self.Q.tabulate_dof_coordinates()[dofs, 0]
        delta_c = critical_opening(self.gamma.x.array[dofs], self.law.sigma_max)
        k = np.where(self._on_defect, 0.0, self.kappa.x.array[dofs] / delta_c)
        local = np.column_stack([R, R + self.w.x.array[self._ur_dofs[dofs]],
                                 self.w.x.array[self._uz_dofs[dofs]], k])
        rows = np.concatenate(self.comm.allgather(local))
        rows = rows[np.argsort(rows[:, 0], kind="stable")]
        _, unique = np.unique(rows[:, 0], return_index=True)
        return rows[unique]

    def energies(self):
        """(U_e, interface energy, dissipated): the stored gel energy and the interface's shares."""
        return self.scalar("energy"), self.scalar("interface"), self.scalar("dissipated")


def crossing_volume(V, values, level):
    """The first V at which ``values`` reach ``level`` (linear in ln V between samples), or None."""
    values = np.asarray(values, dtype=float)
    above = np.nonzero(values >= level)[0]
    if above.size == 0:
        return None
    j = int(above[0])
    if j == 0:
        return float(V[0])
    t = (level - values[j - 1]) / (values[j] - values[j - 1])
    return float(math.exp(math.log(V[j - 1]) + t * (math.log(V[j]) - math.log(V[j - 1]))))


def _crossing(r, k, level, default):
    """The outermost r where k reaches ``level``, interpolated linearly to the next node; ``default``
    if no node does.

    Outermost, not the end of a run from the defect edge: a tougher ligament behind the front
    (a tough edge, random toughness) may hold while the interface beyond it has broken.
    """
    above = np.nonzero(k >= level)[0]
    if above.size == 0:
        return float(default)
    j = int(above[-1])
    if j == r.size - 1:
        return float(r[j])
    k0, k1 = k[j], k[j + 1]
    return float(r[j] + (r[j + 1] - r[j]) * (k0 - level) / (k0 - k1))


@dataclasses.dataclass
class Sample:
    """The state of the cohesive blister at one volume (units r_i, mu)."""

    V: float
    r_b: float
    process_zone: float
    p: float
    U_e: float
    interface_energy: float
    dissipated: float
    work: float
    h: float
    newton_iterations: int
    released: float = 0.0
    #: Energy dissipated by basal friction up to this volume (zero for H = 0).
    friction: float = 0.0
    #: The friction force on the debonded area at this volume, k (A - A_n) = eta (dA/dt) / (8 pi):
    #: the resistance per unit area that friction adds to the toughness (units mu r_i).
    friction_force: float = 0.0

    @property
    def theta_deg(self):
        """Contact angle of the spherical cap on the base r_b with apex height h, in degrees."""
        return math.degrees(2.0 * math.atan2(self.h, self.r_b))

    @property
    def energy_balance_error(self):
        """|W - released - friction - (U_e + interface energy)| / W: the pressure's work against what
        the system holds and friction dissipated; ``released`` is the energy set free by
        snap-throughs (zero on stable paths)."""
        return abs(self.work - self.released - self.friction - self.U_e
                   - self.interface_energy) / max(abs(self.work), 1e-300)

    def as_dict(self):
        out = dataclasses.asdict(self)
        out.update(theta_deg=self.theta_deg, energy_balance_error=self.energy_balance_error)
        return out


def volume_path(V_max, V_start=1e-2, per_decade=12):
    """Log-spaced output volumes from V_start to V_max (inclusive)."""
    V_max = validate.positive("V_max", V_max)
    V_start = min(validate.positive("V_start", V_start), V_max)
    n = max(1, int(math.ceil(per_decade * math.log10(V_max / V_start))))
    return np.geomspace(V_start, V_max, n + 1)


def trajectory(problem, volumes, max_step_ratio=1.25, progress=None, snaps=None,
               snap_cutbacks=5, relax_steps=200):
    """Walk ``problem`` (a :class:`CohesiveBlister`) through ``volumes``; a list of :class:`Sample`.

    Between output volumes the adaptive log-V stepping of :meth:`Blister.solve_to` takes as many
    steps as Newton needs (each at most ``max_step_ratio`` in V). ``progress`` is called with each
    sample. If ``snaps`` is a list, a step that still fails after ``snap_cutbacks`` cutbacks is
    treated as a snap-through: :meth:`CohesiveBlister.relax_to` (at most ``relax_steps``
    pseudo-steps) crosses it to 1.01 times the last converged volume, or, if it cannot, a plain
    Newton step jumps past it (:func:`_step_over`), and a record (V, r_b before and after, energy
    released, how it was crossed) is appended; otherwise the ConvergenceError propagates.

    With ``snaps`` a list, an output volume that the path cannot reach is tried once more from the
    last output with the blister's cautious step control (grow after at most 4, shrink after more than
    8 Newton iterations), kept for the rest of the path; the volume where that began is
    ``problem.cautious_steps_from``. Measured (2026-12-23): the cohesive step control (6 / 10) takes
    0.7x the iterations of 4 / 8 on the M = 10 path to V = 1e3; at M = 10, H = 100 with steps of at
    most 10 % in V it lost the front at V = 4.16, where the cautious steps from V = 3.16 follow
    eq. (14) (r_b(4.22) = 1.1667 against 1.1639), and at M = 100, H = 5.6 they carry the path from
    V = 94.4 to its end (where the default steps found no equilibrium past V = 115.9).
    """
    from biofilm.errors import ConvergenceError

    samples = []
    cutbacks = 10 if snaps is None else snap_cutbacks
    for V in volumes:
        start = problem.snapshot()
        crossed = len(snaps) if snaps is not None else 0
        try:
            state = _walk_to(problem, float(V), max_step_ratio, cutbacks, snaps, relax_steps)
        except ConvergenceError:
            if snaps is None or problem.cautious_steps_from is not None:
                raise
            problem.restore(start)
            del snaps[crossed:]
            problem.cautious_steps_from = problem.V
            problem.step_grow_at_most = Blister.step_grow_at_most
            problem.step_shrink_above = Blister.step_shrink_above
            problem._log_step = None
            state = _walk_to(problem, float(V), max_step_ratio, cutbacks, snaps, relax_steps)
        r_b, zone = problem.front()
        U_e, interface, dissipated = problem.energies()
        sample = Sample(V=float(V), r_b=r_b, process_zone=zone, p=state.p, U_e=U_e,
                        interface_energy=interface, dissipated=dissipated, work=problem.work,
                        h=state.h, newton_iterations=state.newton_iterations,
                        released=problem.energy_released, friction=problem.friction_dissipated,
                        friction_force=problem.front_friction)
        samples.append(sample)
        if progress is not None:
            progress(sample)
    return samples


def _walk_to(problem, V, max_step_ratio, cutbacks, snaps, relax_steps):
    """trajectory's walk to one output volume V, snap-throughs crossed (its docstring); the State."""
    from biofilm.errors import ConvergenceError

    while True:
        try:
            state, _ = problem.solve_to(float(V), max_step_ratio=max_step_ratio,
                                        max_cutbacks=cutbacks)
            return state
        except ConvergenceError as exc:
            if snaps is None or exc.step is None:
                raise
            V_from, V_to = exc.step
            # Past the last converged volume by 1 % (the failed step may have shrunk to nothing).
            V_jump = min(V_from * 1.01, float(V)) if V_to >= V_from else V_to
            r_before, _ = problem.front()
            gap_before = problem.energy_gap()
            before = problem.snapshot()
            try:
                pseudo_steps = problem.relax_to(V_jump, max_steps=relax_steps)
            except ConvergenceError:
                problem.restore(before)
                V_jump = _step_over(problem, V_from, float(V))
                pseudo_steps = 0
            problem._last_VP = (problem.scalar("volume"), float(problem.P.value), None)
            problem._log_step = None  # the cutbacks shrank it to the failed step; start afresh
            r_after, _ = problem.front()
            released = problem.energy_gap() - gap_before
            problem.energy_released += released
            problem._gap = gap_before  # the gap with the crossing's release counted
            snaps.append({"V": V_jump, "r_b_before": r_before, "r_b_after": r_after,
                          "energy_released": released, "pseudo_steps": pseudo_steps,
                          "crossed_by": "relax_to" if pseudo_steps else "step over"})
            problem.check_friction_crossing(r_before, r_after, released)
            problem._accepted_front = r_after


def _step_over(problem, V_from, V_end, factors=STEP_OVER_FACTORS):
    """Jump past a snap-through that relax_to could not cross: a plain Newton step from the last
    converged state to ``factor`` V_from, for each factor until one converges; the volume reached.

    Measured (random Gamma seed 8 of the bifurcation study, M = 1): with the steps refined towards
    the limit point (1.595), relax_to found no equilibrium at 1.01 x 1.595 and the path stopped;
    a 25 % step from before the limit point had landed on the branch past the jump.
    """
    from biofilm.errors import ConvergenceError

    for factor in factors:
        for with_predictor in (True, False):
            target = min(V_from * factor, V_end)
            snap = problem.snapshot()
            try:
                problem.newton(target, predicted=problem.predict(target) if with_predictor else None,
                               max_iterations=problem.max_newton_iterations)
                return target
            except ConvergenceError:
                problem.restore(snap)
    raise ConvergenceError(f"no equilibrium past V={V_from:.6g}: relax_to and steps over the jump "
                           f"by {factors} failed", step=None)


def default_settings(M, sigma_max=None, pressure=None, h_min=None, level=DEFAULT_LEVEL, nu=0.5,
                     opened=None, H=0.0):
    """The settings of a path at modulus number M: each one given (not None) is kept, each one left
    None is chosen from M so that every regime of eq. (14) runs. A dict with the keys sigma_max,
    pressure, h_min (h_min None: the level rule of :class:`CohesiveBlister`, whose value is returned
    when sigma_max is known) and ``defaulted``, the names chosen here.

    * sigma_max = sqrt(10 / M) mu: the strength that holds the cohesive length l_c = E* Gamma /
      sigma_max^2 at the 0.19 r_i of the measured M = 10, sigma_max = mu path (Gamma ~ 1/M), so every
      M has that path's mesh (l_c / 2.5 = 0.076 r_i at level 0), intact stiffness K0 = 79.5 mu / r_i
      and ratio of strength to the pressure at onset. At M = 100 strength mu would need cells of
      0.0076 r_i along a base of 47.5 r_i (39 000 cells against 2 800). A small M is a tough
      interface under a soft gel: the cavity pressure
      reaches the plateau 5/2 mu and beyond (3.4 mu at V = 1e3) long before the energy model's onset
      V*, so an interface of strength mu would fail by strength (and its l_c = 191 r_i at M = 0.01
      would be no crack at all) where the model says it holds. At M = 0.01 the default is 31.6 mu,
      ten times that pressure, and the base cells stay l_c / 2.5 = 0.076 r_i at level 0.
      Where 1 < V* <= 50 (M from about 0.066 to 2: paths that leave a cavitated bulb and then
      delaminate) the strength is BULB_STRENGTH_FACTOR = 0.4 of that (l_c = 1.19 r_i, base cells
      H_LEVEL0 = 0.08 r_i): with l_c = 0.19 r_i Newton cycled at the front of the lens and M = 0.1
      and 1 stopped before V = 1e3 (at any level); with the longer process zone both run to 1e3
      without a failed solve, r_b a few percent below the energy model (docs/cohesive.md).
    * pressure = dg0 where the energy model's onset V* (continuum.model.growth.onset_volume) lies
      beyond V = 1 (M below about 2: paths that leave a cavitated bulb) or where the friction
      number H is at least FRICTION_DG0_H = 1 (strongly friction-limited paths, on which Taylor-Hood
      stopped at M = 10, H = 5.6 and 10 and dg0 runs to the end), else Taylor-Hood ("continuous").
      Beyond V* = 50 (M below about 0.06) the bulb grows past the size at which
      Taylor-Hood stops Newton at the defect edge; between, Taylor-Hood Newton cycled at the crack
      front of the lens, one base node of the process zone taking corrections of 0.1 - 0.7 r_i
      (M = 1, 2026-12-23: 111 failed solves to V = 133 and a stop at V = 204 with Taylor-Hood;
      with dg0 and the volume projections on, 7 to V = 133 and past V = 237).
      A nearly incompressible gel (DG1_NU_MIN = 0.45 <= nu < 1/2) on the long cavitation path
      (V* > 50) takes dg1 instead: there
      dg0 stopped (exit 3, no equilibrium) at M = 0.01 at nu = 0.49 and 0.495 (V = 17.3 and 16.8 on
      the path to V = 30, 2026-12-24), the crack-tip cell of the defect edge stretched to ln J = 0.88
      at its centre while its mean dilatation is q / lambda; dg1 runs M = 0.01 to V = 394.6 at
      nu = 0.45, 0.49 and 0.495 without a failed solve (5 s; dg0 at nu = 0.45: 29 failed solves,
      1024 iterations), p within 0.4 % of dg0's where both complete (nu = 0.35: 3.2913 against
      3.2868; 0.45: 3.3376 against 3.3235). At nu = 1/2 dg0 stays (dg1 does not satisfy the inf-sup
      condition of the incompressible limit on triangles); on the paths that leave a bulb
      (1 < V* <= 50) dg0 and dg1 agree (M = 0.1 and 1 at nu = 0.49 to V = 394.6: r_b within 0.1 %)
      and dg0 is the faster, so it stays there. Below nu = 0.45 dg0 stays too: at nu = 0.35 both
      complete, at nu = 1/4 both stop (M = 0.01: V = 33.6 on dg0, 44.8 on dg1), and the agents'
      cavitation reference (M = 0.0155, nu = 1/4) on dg1 moved its theta by up to 0.33 deg from
      eq. (14)'s at small V, against 0.3 on dg0 (studies.agent_regimes' quick test).
    * opened = "area" (the debonded area that friction resists, module docstring) where V* <= 1
      (no bulb) and H >= FRICTION_AREA_H = 10, or H > 0 and M >= FRICTION_AREA_M = 100; else
      "energy" where 1 < V* <= 50 (M from about 0.066 to 2: Taylor-Hood paths that leave a
      cavitated bulb), else "damage". Measured with "area" wherever H > 0 (2026-12-24): on the long
      cavitation path (M = 0.01) it stopped Newton at V = 9.4 for every H of the regime diagram, as
      "energy" does there, and the other stops are those of FRICTION_AREA_H. The secant damage
      chi = s (2 - s) makes the cavity volume's gradient jump where a node switches between loading
      and unloading, and on the way out of a bulb Newton cycled there at every step size: with "damage" M = 0.1 stopped at V = 92.5 (H = 0)
      and 121 (H = 1e-3), M = 1 at V = 76 (H = 1e-3); with "energy" (C1) M = 0.1 reached V = 430
      (H = 0) and M = 1 passed V = 222 (H = 1e-3). Where the onset is early (M = 10) both run; "damage"
      stays the default there, the path the accuracy tables measure.
    """
    from continuum.model.growth import onset_volume

    M = validate.positive("M", M)
    defaulted = []
    V_star = onset_volume(M)
    bulb = BULB_ONSET_VOLUME < V_star <= LARGE_BULB_ONSET_VOLUME
    if sigma_max is None:
        sigma_max = (DEFAULT_SIGMA_MAX * math.sqrt(SIGMA_REFERENCE_M / M)
                     * (BULB_STRENGTH_FACTOR if bulb else 1.0))
        defaulted.append("sigma_max")
    sigma_max = validate.positive("sigma_max", sigma_max)
    if pressure is None:
        if V_star > LARGE_BULB_ONSET_VOLUME and DG1_NU_MIN <= nu < 0.5:
            pressure = "dg1"
        elif V_star > BULB_ONSET_VOLUME or H >= FRICTION_DG0_H:
            pressure = "dg0"
        else:
            pressure = "continuous"
        defaulted.append("pressure")
    if h_min is None:
        level = validate.integer("level", level, minimum=0)
        l_c = cohesive_length(fracture_energy(M), sigma_max, 0.5 if nu == 0.5 else nu)
        h_min = min(H_LEVEL0, l_c / CELLS_PER_COHESIVE_LENGTH) / 2.0**level
        defaulted.append("h_min")
    if opened is None:
        no_bulb = V_star <= BULB_ONSET_VOLUME
        if H > 0.0 and (H >= FRICTION_AREA_H or M >= FRICTION_AREA_M) and no_bulb:
            opened = "area"
        else:
            opened = "energy" if bulb else "damage"
        defaulted.append("opened")
    opened = validate.choice("opened", opened, OPENED)
    return {"sigma_max": sigma_max, "pressure": pressure, "h_min": h_min, "opened": opened,
            "defaulted": defaulted}


def warn_late_onset(M, V_max):
    """Warn (:class:`biofilm.validate.RangeWarning`) when the path would delaminate out of a large
    bulb: the energy model's onset V* beyond LARGE_BULB_ONSET_VOLUME and below V_max (M ~ 0.013 -
    0.066 for V_max = 1e3). No setting measured there reaches V = 1e3 (2026-12-23, 2-core VM, level
    0): M = 0.03 stops (exit 3) at V = 248.9 with the defaults, at 544.5 with opened "energy", and
    earlier with a weaker interface (strength 12.8 mu: V = 10.4; 7.3 mu: 71.8 with "damage", 16.2
    with "energy"). Returns True if it warned."""
    from continuum.model.growth import onset_volume

    V_star = onset_volume(M)
    if not LARGE_BULB_ONSET_VOLUME < V_star < V_max:
        return False
    warnings.warn(validate.RangeWarning(
        f"M = {M:g}: the energy model's onset V* = {V_star:.3g} lies between "
        f"{LARGE_BULB_ONSET_VOLUME:g} and --V-max: a large cavitated bulb that then delaminates, "
        "where the cohesive paths measured stop with exit 3 (M = 0.03 at V = 249); a --V-max below "
        "V* keeps the path on the cavitation branch that runs"), stacklevel=2)
    return True


def warn_unresolved_front(result):
    """Warn (:class:`biofilm.validate.RangeWarning`) when the softening zone of a completed path
    (:class:`Delamination`) grew past PROCESS_ZONE_COHESIVE_LENGTHS cohesive lengths at some output
    volume: there r_b is not a sharp-front result. Returns True if it warned."""
    zones = [(s.process_zone, s.V) for s in result.samples]
    zone, V = max(zones) if zones else (0.0, None)
    if zone <= PROCESS_ZONE_COHESIVE_LENGTHS * result.cohesive_length:
        return False
    warnings.warn(validate.RangeWarning(
        f"the process zone reached {zone:.3g} r_i = {zone / result.cohesive_length:.3g} cohesive "
        f"lengths (at V = {V:.4g}; more than {PROCESS_ZONE_COHESIVE_LENGTHS:g}): r_b there is not a "
        "resolved sharp-front result (M = 100, H = 5.6 on the secant damage, with a 3.8 r_i zone, "
        "ended 10.6 % above eq. (14)); "
        "a larger --sigma-max shortens the zone, though under strong friction the stronger paths "
        "measured stop early with exit 3 (M = 10, H = 100 at twice the default strength: V = 378)"),
        stacklevel=2)
    return True


def warn_energy_imbalance(result):
    """Warn (:class:`biofilm.validate.RangeWarning`) when the energy balance of a completed path
    (:class:`Delamination`) misses by more than ENERGY_BALANCE_TOLERANCE at some output volume:
    the work the pressure did is not what the gel and interface hold plus what friction and the
    crossed snap-throughs dissipated, so the path is not the quasi-static equilibrium path it
    reports. Returns True if it warned."""
    errors = [(s.energy_balance_error, s.V) for s in result.samples if s.work > 0]
    error, V = max(errors) if errors else (0.0, None)
    if error <= ENERGY_BALANCE_TOLERANCE:
        return False
    warnings.warn(validate.RangeWarning(
        f"the energy balance misses by {100 * error:.3g} % of the work at V = {V:.4g} (more than "
        f"{100 * ENERGY_BALANCE_TOLERANCE:g} %): the work done is not what the gel, the interface "
        "and friction account for, so the path there is not the equilibrium path it reports (the "
        "default paths measured stay within 0.5 %)"), stacklevel=2)
    return True


def default_fine_radius(M, V_max, sigma_max, nu=0.5, H=0.0):
    """A bound on the front's reach: 1.25 r_b of the energy model at V_max plus room for the process
    zone (2 l_c, at most r_b) and 0.5 r_i. With friction (H > 0) r_b is eq. (14)'s at the same H,
    which friction keeps below the quasi-static one (at M = 100, H = 1e3, V = 1e3: 3.8 against 37.6,
    a base 8 times shorter)."""
    from continuum.model.growth import DEFAULT_V0, integrate, quasi_static_radius

    if H > 0.0 and V_max > DEFAULT_V0:
        r_model = float(integrate(float(H), float(M), float(V_max)).r_b[-1])
    else:
        r_model = quasi_static_radius(float(V_max), float(M))
    l_c = cohesive_length(fracture_energy(M), sigma_max, nu)
    return 1.25 * r_model + min(2.0 * l_c, r_model) + 0.5


def _delaminated(sample):
    """Whether the front has left the defect edge (beyond round-off of the edge node's r = 1)."""
    return sample.r_b > 1.0 + 1e-9


@dataclasses.dataclass
class Delamination:
    """A cohesive-zone trajectory and its summary (units r_i, mu)."""

    M: float
    sigma_max: float
    nu: float
    level: int
    opened: str
    r_fine: float
    h_min: float
    grading: float
    cohesive_length: float
    dofs: int
    samples: list
    seconds: float
    mpi_ranks: int
    cpu_seconds: float = 0.0
    jumps: list = dataclasses.field(default_factory=list)
    pressure: str = "continuous"
    #: The settings left unset by the caller and the values default_settings chose for them.
    defaults: dict = dataclasses.field(default_factory=dict)
    #: Snap-throughs crossed by relax_to or a step over (trajectory's records).
    snaps: list = dataclasses.field(default_factory=list)
    #: Newton solves accepted at CohesiveBlister.cycle_tolerances.
    cycled: list = dataclasses.field(default_factory=list)
    #: Friction number H = eta g r_i^2 / (4 Gamma) of eq. (14).
    H: float = 0.0
    #: Failed Newton solves (cutbacks, refinements, recovery attempts) and all Newton iterations.
    newton_failures: int = 0
    newton_iterations: int = 0
    #: The volume from which trajectory took the blister's cautious step control (None: never).
    cautious_steps_from: float = None

    def slope(self, decades=EXPONENT_WINDOW_DECADES):
        """Secant slope d ln r_b / d ln V over the last ``decades`` decades (the whole path if shorter),
        the local exponent of continuum.model.growth.Trajectory.slope."""
        return secant_slope([s.V for s in self.samples], [s.r_b for s in self.samples], decades)

    def friction_fractions(self):
        """The friction fraction phi of continuum.model.regimes at every sample, measured in this
        model: the share of the resistance to the front taken by friction, f / (f + Gamma) with f the
        friction force per unit debonded area (Sample.friction_force) and Gamma the adhesion's
        (eq. (12) per unit area: eta pi r_b^2 (dr_b/dt) / 2 and 2 pi Gamma r_b over 2 pi r_b). Zero
        while the front is pinned."""
        Gamma = fracture_energy(self.M)
        return np.array([s.friction_force / (s.friction_force + Gamma) if _delaminated(s) else 0.0
                         for s in self.samples])

    def regime(self):
        """(regime, friction fraction) at the last sample by the rule of continuum.model.regimes:
        cavitation while the front has not left the defect edge, else friction-limited when the
        friction fraction (:meth:`friction_fractions`) is at least PHI_FRICTION, delamination below."""
        from continuum.model.regimes import CAVITATION, DELAMINATION, FRICTION_LIMITED, PHI_FRICTION

        phi = float(self.friction_fractions()[-1])
        if not _delaminated(self.samples[-1]):
            return CAVITATION, phi
        return (FRICTION_LIMITED if phi >= PHI_FRICTION else DELAMINATION), phi

    def friction_onset(self):
        """The volume at which friction takes over (the friction fraction first reaches
        PHI_FRICTION, interpolated in ln V), or None.

        When it is reached at the first sample past the onset, friction has taken over as the front
        left the defect edge, and the volume is the onset :attr:`V_star`: the friction force has
        built up while the process zone formed (it resists the growth of the debonded area, which
        the zone's opening starts), so the fraction, zero while the front is pinned, jumps there,
        and interpolating it across the jump would put the takeover anywhere in the bracket.
        Measured (M = 10, H = 100, sigma_max = mu, to V = 3): with 8, 16 and 48 outputs a decade
        the interpolation gave V = 0.861, 0.791, 0.808, the onset 0.761, 0.822, 0.815.
        """
        from continuum.model.regimes import PHI_FRICTION

        V = [s.V for s in self.samples]
        phi = self.friction_fractions()
        onset = crossing_volume(V, phi, PHI_FRICTION)
        bracket = self.onset_bracket
        if onset is not None and bracket is not None and bracket[0] < onset <= bracket[1]:
            return self.V_star
        return onset

    def model_radius(self, volumes):
        """r_b of eq. (14) at the same H and M on the shipped f table (H = 0: the quasi-static root
        of eq. (15)), at ``volumes``."""
        from continuum.model.growth import DEFAULT_V0, integrate, quasi_static_radius

        if self.H == 0.0 or max(volumes) <= DEFAULT_V0:
            return np.array([quasi_static_radius(V, self.M) for V in volumes])
        ode = integrate(self.H, self.M, max(volumes))
        return np.exp(np.interp(np.log(volumes), np.log(ode.V), np.log(ode.r_b)))

    @property
    def onset_bracket(self):
        """(V before, V after) the first output volume at which the front has left the defect."""
        for previous, sample in zip(self.samples, self.samples[1:]):
            if _delaminated(sample):
                return previous.V, sample.V
        return None

    @property
    def V_star(self):
        """Onset of delamination (None: cavitation to the end).

        r_b - 1 grows linearly with V - V* just past the onset, so V* is extrapolated back from the
        first two samples that have delaminated, and kept inside :attr:`onset_bracket` (its
        geometric mean when only one sample has delaminated).
        """
        bracket = self.onset_bracket
        if bracket is None:
            return None
        after = [s for s in self.samples if _delaminated(s)][:2]
        if len(after) < 2 or after[1].r_b <= after[0].r_b:
            return math.sqrt(bracket[0] * bracket[1])
        b, c = after
        V_star = b.V - (b.r_b - 1.0) * (c.V - b.V) / (c.r_b - b.r_b)
        return min(max(V_star, bracket[0]), bracket[1])

    def summary(self):
        """The JSON summary of ``biofilm delaminate``."""
        from continuum.model.growth import onset_volume

        last = self.samples[-1]
        errors = [s.energy_balance_error for s in self.samples if s.work > 0]
        regime, phi = self.regime()
        return {
            "H": self.H, "M": self.M, "sigma_max": self.sigma_max, "nu": self.nu, "level": self.level,
            "opened": self.opened, "pressure": self.pressure, "defaults": dict(self.defaults),
            "V": last.V, "r_b": last.r_b, "process_zone": last.process_zone,
            "largest_process_zone": max(s.process_zone for s in self.samples),
            "p": last.p, "U_e": last.U_e, "dissipated": last.dissipated, "h": last.h,
            "theta_deg": last.theta_deg, "V_star": self.V_star,
            "V_star_bracket": self.onset_bracket,
            "energy_balance_error": last.energy_balance_error,
            "max_energy_balance_error": max(errors) if errors else 0.0,
            "jumps_stepped_over": self.jumps, "snaps_crossed": self.snaps,
            "newton_cycles_accepted": len(self.cycled),
            "newton_failures": self.newton_failures, "newton_iterations": self.newton_iterations,
            "cautious_steps_from": self.cautious_steps_from,
            "energy_released": last.released, "friction_dissipated": last.friction,
            "regime": regime, "friction_fraction": phi, "V_friction": self.friction_onset(),
            "exponent": self.slope(), "exponent_window_decades": EXPONENT_WINDOW_DECADES,
            "r_b_energy_model": float(self.model_radius([last.V])[-1]),
            "V_star_energy_model": onset_volume(self.M),
            "cohesive_length": self.cohesive_length, "h_min": self.h_min, "grading": self.grading,
            "r_fine": self.r_fine,
            "front_within_fine_mesh": bool(last.r_b + last.process_zone < self.r_fine),
            "dofs": self.dofs, "samples": len(self.samples), "seconds": self.seconds,
            "cpu_seconds": self.cpu_seconds, "mpi_ranks": self.mpi_ranks,
        }

    def write_csv(self, path):
        """The trajectory as CSV (atomic), one row per output volume."""
        from biofilm.files import write_csv_atomic

        names = ["V", "r_b", "process_zone", "p", "U_e", "interface_energy", "dissipated", "work",
                 "h", "theta_deg", "energy_balance_error", "r_b_energy_model", "newton_iterations",
                 "friction_dissipated"]
        model = self.model_radius([s.V for s in self.samples])
        rows = [[s.V, s.r_b, s.process_zone, s.p, s.U_e, s.interface_energy, s.dissipated, s.work,
                 s.h, s.theta_deg, s.energy_balance_error, r_model, s.newton_iterations, s.friction]
                for s, r_model in zip(self.samples, model)]
        header = [f"# biofilm delaminate: H={self.H!r} M={self.M!r} sigma_max={self.sigma_max!r} nu={self.nu!r} "
                  f"level={self.level} opened={self.opened} cohesive law: cubic, mixed mode",
                  "# units: lengths r_i, volumes r_i^3, stresses mu, energies mu r_i^3"]
        write_csv_atomic(path, header, names, rows)


def delaminate(M, V_max, sigma_max=None, nu=0.5, level=DEFAULT_LEVEL, opened=None,
               V_start=1e-2, per_decade=8, r_fine=None, toughness=None, max_step_ratio=1.25,
               pressure=None, h_min=None, grading=DEFAULT_GRADING,
               factorization=DEFAULT_FACTORIZATION, comm=MPI.COMM_WORLD,
               progress=None, problem_out=None, cross_snaps=True, H=0.0, friction_opening=None,
               history_width=None):
    """Grow the biofilm from V_start to V_max on the cohesive interface; a :class:`Delamination`.

    Parameters
    ----------
    M : float
        Modulus number 3 mu r_i / (2 pi Gamma) (> 0).
    V_max : float
        Final volume in units of r_i^3.
    H : float
        Friction number eta g r_i^2 / (4 Gamma) of eq. (14), in [0, H_MAX]
        (:mod:`continuum.fem.friction_law`); 0: no basal friction.
    friction_opening : float, optional
        Opening scale of the debonded-area measure in units of delta_c, in [1, 1e3]; default (None)
        sqrt(1 + f / Gamma) at the friction force f of the last step
        (:func:`continuum.fem.friction_law.friction_opening_factor`).
    sigma_max, pressure, h_min : optional
        Interface strength (units of mu), pressure space, base cell size; each one left None is
        chosen from M by :func:`default_settings` (recorded in :attr:`Delamination.defaults`).
    nu, level, opened, toughness, grading, factorization, history_width
        See :class:`CohesiveBlister`.
    V_start, per_decade : float, int
        First output volume and output volumes per decade.
    r_fine : float, optional
        End of the fine base mesh; default :func:`default_fine_radius`.
    max_step_ratio : float
        Largest volume ratio of one load step.
    progress : callable, optional
        Called with each :class:`Sample`.
    problem_out : list, optional
        If given, the :class:`CohesiveBlister` is appended to it (for field output).
    cross_snaps : bool
        A step that still fails after the 10 cutbacks of :func:`trajectory` is a snap-through
        (the front jumping under volume control: at M = 0.1 where the bulb, cavitated to V ~ 45,
        starts to delaminate, Newton cycles between two sets of loading nodes down to steps of 1e-6
        in V): cross it with :meth:`CohesiveBlister.relax_to` (or a step over it), recorded in
        :attr:`Delamination.snaps` with the energy it releases. False: such a step raises
        ConvergenceError. Paths on which no step fails are the same either way.
    """
    M = validate.positive("M", M)
    H = check_friction(H)
    chosen = default_settings(M, sigma_max, pressure, h_min, level, nu, opened, H)
    sigma_max, pressure, opened = chosen["sigma_max"], chosen["pressure"], chosen["opened"]
    defaults = {name: chosen[name] for name in chosen["defaulted"]}
    V_max = validate.positive("V_max", V_max)
    warn_late_onset(M, V_max)
    if not 1.0 < max_step_ratio <= 4.0:
        raise ValueError(f"max_step_ratio must lie in (1, 4], got {max_step_ratio!r}")
    per_decade = validate.integer("per_decade", per_decade, minimum=1)
    t0, cpu0 = time.perf_counter(), time.process_time()
    if r_fine is None:
        r_fine = default_fine_radius(M, V_max, sigma_max, 0.5 if nu == 0.5 else nu, H)
    problem = CohesiveBlister(M, sigma_max, r_fine=r_fine, level=level, nu=nu, opened=opened,
                              toughness=toughness, pressure=pressure, h_min=h_min,
                              grading=grading, factorization=factorization, comm=comm, H=H,
                              friction_opening=friction_opening, history_width=history_width)
    snaps = [] if cross_snaps else None
    samples = trajectory(problem, volume_path(V_max, V_start, per_decade), max_step_ratio, progress,
                         snaps=snaps, snap_cutbacks=10)
    result = Delamination(M=M, sigma_max=sigma_max, nu=problem.nu, level=problem.level,
                          opened=opened, r_fine=problem.r_fine, h_min=problem.h_min,
                          grading=problem.grading,
                          cohesive_length=problem.cohesive_length, dofs=problem.dofs,
                          samples=samples, seconds=time.perf_counter() - t0, mpi_ranks=comm.size,
                          cpu_seconds=time.process_time() - cpu0, jumps=list(problem.jumps),
                          pressure=problem.pressure_space, defaults=defaults,
                          snaps=list(snaps or []), cycled=list(problem.cycled), H=H,
                          newton_failures=problem.newton_failures,
                          newton_iterations=problem.newton_iterations,
                          cautious_steps_from=problem.cautious_steps_from)
    warn_unresolved_front(result)
    warn_energy_imbalance(result)
    if problem_out is not None:
        problem_out.append(problem)
    return result
