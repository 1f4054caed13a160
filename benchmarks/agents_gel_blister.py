"""The particle gel's blister against the finite-element blister at the lattice's nu = 1/4.

Cell-free scene of :mod:`agents.blister`: the defect radius r_i = 5 um is resolved by r_i / a lattice
spacings (a = r_i / ratio, bond stiffness k_b = 2 Gamma a^2 / u_c^2 of the agents' defaults, E =
3750 Pa, mu = E / 2.5). The finite-element reference is :class:`continuum.fem.blister.Blister` at
nu = 1/4 (level 2, R_out = 50 r_i, traction-free far boundary), with the follower pressure of eq. (7)
and with the dead vertical load of the lattice (``loading="dead"``).

The lattice box is held fixed at a half-width and height of b r_i. Its stiffening decays as b^-3
(``--part boxes`` measures it), so every lattice figure is extrapolated to b -> infinity from
b = 3 and 4: X_inf = (4^3 X_4 - 3^3 X_3) / (4^3 - 3^3).

Parts (``--part``, default ``linear,finite``):

* ``linear``: the small-strain slope s = (p / mu) / (V / r_i^3) at p = 1e-3 mu, by r_i / a and lumping
  of the load (``disc``: by area inside the disc; ``sites``: p a^2 per unbonded site);
* ``finite``: the same secant at p = 0.47 mu (where the lattice reaches V = 0.44-0.51 r_i^3), reached
  in four load steps, against the finite-element secant at the lattice's volume, both loadings
  (``disc`` lumping only), and against the finite-element gel with the lattice's own law
  (``Blister(law="lattice")``, :mod:`continuum.fem.lattice_law`) under the lattice's dead load at
  each of the four steps' volumes;
* ``boxes``: the slope against b at r_i / a = 2 and 4;
* ``debond``: the breakable interface (``GelBlister(interface="cohesive")``, the cubic law of
  continuum/fem/cohesive_law.py) under volume control against ``continuum.fem.cohesive.delaminate``
  with the same law: M = 100 (Gamma = 3 mu r_i / (200 pi) = 35.8 pN/um), sigma_max = 0.1128 mu (the
  cohesive length E* Gamma / sigma_max^2 = r_i, E* = E / (1 - nu^2) = 8 mu / 3), nu = 1/4,
  the lattice's opened indicator ``--debond-opened`` (default "softening-history": the FE's
  smoothstep at the last converged history; "broken": chi = 1 once a site has broken), the FE's
  "softening",
  lattice box b = ``--debond-box``; the onset (lattice: the first site broken, max kappa / delta_c
  = 1, interpolated in ln V; FE: the extrapolated V_star and the same first-break volume) and r_b at
  the volumes ``--debond-volumes`` (units r_i^3), by r_i / a (``--debond-ratios``);
* ``material``: the finite-strain law of the lattice against the compressible neo-Hookean of the
  finite elements at nu = 1/4: secant Young's modulus (first Piola stress over strain) under uniaxial
  stress, the lattice from :func:`agents.gel.measure_youngs_modulus` (6^3 nodes).

Each lattice row is run with the agents' bond (k_b = 2 Gamma a^2 / u_c^2) and with one 1000 times
stiffer ("clamped", the finite element's bonded face), and with the ``sites`` lumping.

    .venv/bin/python -m benchmarks.agents_gel_blister [--part linear,finite,boxes,material]
        [--ratios 1.25,2,4,8,12] [--finite-ratios 1.25,2,4,8]
        [--debond-ratios 2,3,4] [--debond-box 4] [--debond-volumes 0.6,0.8,1]
        [--debond-opened broken|softening-history|softening] [--debond-sigma 0.1128]
"""

import argparse
import math
import time

import numpy as np

from agents import AgentParams
from agents.blister import OPENED_MODES, GelBlister
from agents.forces import bond_stiffness
from agents.gel import measure_youngs_modulus
from continuum.fem.blister import Blister

R_I = 5.0
E = 3750.0
MU = E / 2.5
NU = 0.25
P_SMALL = 1.0e-3  # p / mu of the linear part
P_FINITE = 0.47  # p / mu of the finite-strain part: the lattice reaches x = 0.44-0.51 there
BOXES = (3.0, 4.0)


def box_extrapolate(values, boxes=BOXES):
    """X(b) = X_inf + C b^-3 through two boxes."""
    (b1, b2), (x1, x2) = boxes, values
    return (b2 ** 3 * x2 - b1 ** 3 * x1) / (b2 ** 3 - b1 ** 3)


#: (label, load lumping, bond stiffness factor): the agents' bond, and one 1000 times stiffer (the
#: finite element's clamp)
VARIANTS = (("disc", "disc", 1.0), ("disc, clamped", "disc", 1000.0), ("sites", "sites", 1.0))


def lattice_x(ratio, p_over_mu, box, load="disc", steps=1, bond_factor=1.0):
    """V / r_i^3 of the lattice scene at p = p_over_mu mu (reached in ``steps`` equal load steps)."""
    xs, n = lattice_curve(ratio, p_over_mu, box, load, steps, bond_factor)
    return xs[-1], n


def lattice_curve(ratio, p_over_mu, box, load="disc", steps=1, bond_factor=1.0):
    """V / r_i^3 of the lattice scene after each of ``steps`` equal load steps to p_over_mu mu."""
    k_bond = bond_factor * bond_stiffness(AgentParams(gel_spacing=R_I / ratio))
    scene = GelBlister(r_i=R_I, spacing=R_I / ratio, E=E, box_width=box, box_height=box, load=load,
                       k_bond=k_bond)
    xs = []
    for s in range(1, steps + 1):
        state = scene.relax(p_over_mu * MU * s / steps)
        if not state.converged:
            raise RuntimeError(f"lattice not relaxed: ratio {ratio}, box {box}, {state}")
        xs.append(state.V / R_I ** 3)
    return xs, scene.n


def fe_pressure(x, loading, law="neo-hookean"):
    """p / mu of the finite-element blister at V / r_i^3 = x (a float or an increasing list)."""
    problem = Blister(level=2, nu=NU, loading=loading, law=law)
    # steps of at most 10 % in V beyond 0.1 (with the default 2x steps the dead load inverts an
    # element near the crack tip on the way to x = 0.6)
    pressures = []
    for target in np.atleast_1d(x):
        if problem.V < 0.1:
            problem.solve_to(min(target, 0.1))
        state, _ = problem.solve_to(target, max_step_ratio=1.1)
        pressures.append(state.p)
    problem.destroy()
    return pressures if np.ndim(x) else pressures[0]


def part_linear(ratios):
    fe = {loading: fe_pressure(P_SMALL, loading) / P_SMALL for loading in ("follower", "dead")}
    print(f"FE slope (p/mu)/(V/r_i^3) at x = {P_SMALL:g}, nu = 1/4: follower {fe['follower']:.5f}, "
          f"dead {fe['dead']:.5f}\n")
    print("| r_i / a | load | particles (b = 3 / 4) | slope b = 3 | slope b = 4 | slope b -> inf "
          "| lattice / FE - 1 | wall s |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|")
    for ratio in ratios:
        for label, load, bond in VARIANTS:
            t = time.perf_counter()
            xs, ns = zip(*(lattice_x(ratio, P_SMALL, b, load, bond_factor=bond) for b in BOXES))
            slopes = [P_SMALL / x for x in xs]
            s_inf = box_extrapolate(slopes)
            print(f"| {ratio:g} | {label} | {ns[0]} / {ns[1]} | {slopes[0]:.5f} | {slopes[1]:.5f} | "
                  f"{s_inf:.5f} | {s_inf / fe['follower'] - 1:+.2%} | {time.perf_counter() - t:.0f} |",
                  flush=True)


FINITE_STEPS = 4


def part_finite(ratios):
    print(f"\nFinite strain: p = {P_FINITE} mu in {FINITE_STEPS} load steps\n")
    print("| r_i / a | bond | x = V / r_i^3 (b -> inf) | lattice secant | FE follower secant at x "
          "| lattice / FE - 1 | FE dead secant at x | lattice / FE dead - 1 "
          "| FE lattice law, dead | lattice / FE lattice law - 1 | largest of that over the steps "
          "| wall s |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    pressures = P_FINITE * np.arange(1, FINITE_STEPS + 1) / FINITE_STEPS
    for ratio in ratios:
        for label, load, bond in VARIANTS[:2]:
            t = time.perf_counter()
            curves = [lattice_curve(ratio, P_FINITE, b, load, FINITE_STEPS, bond)[0] for b in BOXES]
            xs = [box_extrapolate(pair) for pair in zip(*curves)]
            x = xs[-1]
            secant = P_FINITE / x
            follower, dead = (fe_pressure(x, loading) / x for loading in ("follower", "dead"))
            law = np.array(fe_pressure(xs, "dead", law="lattice")) / np.array(xs)
            errors = pressures / np.array(xs) / law - 1.0
            print(f"| {ratio:g} | {label} | {x:.4f} | {secant:.4f} | {follower:.4f} | "
                  f"{secant / follower - 1:+.2%} | {dead:.4f} | {secant / dead - 1:+.2%} | "
                  f"{law[-1]:.4f} | {errors[-1]:+.2%} | {errors[np.argmax(np.abs(errors))]:+.2%} | "
                  f"{time.perf_counter() - t:.0f} |", flush=True)


def part_boxes():
    print("\nBox: slope at p = 1e-3 mu against the box half-width and height b r_i (load disc)\n")
    print("| r_i / a | b | particles | slope | from b^-3 through the previous box: slope b -> inf |")
    print("|---:|---:|---:|---:|---:|")
    for ratio, boxes in ((2.0, (2, 3, 4, 6, 8, 12, 16)), (4.0, (2, 3, 4, 6, 8, 12))):
        previous = None
        for b in boxes:
            x, n = lattice_x(ratio, P_SMALL, float(b))
            slope = P_SMALL / x
            inf = box_extrapolate((previous[1], slope), (previous[0], b)) if previous else float("nan")
            print(f"| {ratio:g} | {b} | {n} | {slope:.5f} | {inf:.5f} |", flush=True)
            previous = (b, slope)


def neo_hookean_secant(strain):
    """Secant E of the compressible neo-Hookean (mu = 1, lambda = 1: nu = 1/4) in uniaxial stress,
    psi = (I1 - 3 - 2 ln J) / 2 + (ln J)^2 / 2, in units of E = 5/2."""
    from scipy.optimize import brentq

    stretch = 1.0 + strain

    def lateral_stress(l2):
        return l2 - 1.0 / l2 + math.log(stretch * l2 * l2) / l2

    l2 = brentq(lateral_stress, 0.2, 2.0)
    axial = stretch - 1.0 / stretch + math.log(stretch * l2 * l2) / stretch
    return axial / strain / 2.5


def part_material():
    print("\nSecant Young's modulus in uniaxial stress, in units of the small-strain E\n")
    print("| strain | lattice | neo-Hookean, nu = 1/4 |")
    print("|---:|---:|---:|")
    for strain in (1e-3, 0.1, 0.2, 0.3, -0.1, -0.2, -0.3):
        lattice = measure_youngs_modulus(E, 4.0, n=6, strain=strain)[0] / E
        print(f"| {strain:+g} | {lattice:.4f} | {neo_hookean_secant(strain):.4f} |", flush=True)


#: The debonding scene (``--part debond``): M = 3 mu r_i / (2 pi Gamma), sigma_max / mu giving the
#: cohesive length l_c = (8/3) (Gamma / (mu r_i)) / (sigma_max / mu)^2 = r_i at nu = 1/4. The onset
#: (V_star = 0.43 r_i^3) and the pressures (below 0.16 mu) stay clear of the lattice's own
#: instability under the dead load (a snap near p = 0.85 mu, V = 1-1.5 r_i^3 at r_i / a = 2, with
#: unbreakable bonds too)
DEBOND_M = 100.0
DEBOND_SIGMA = 0.1128
DEBOND_OPENED = "softening"  # the FE's; the lattice's default is its history form


def debond_parameters(sigma=DEBOND_SIGMA):
    """The lattice's E, nu, Gamma, sigma_max, r_i mapped by :func:`agents.continuum_map.continuum_of`
    (its sigma_max is that of a bond of opening u_c = 2 Gamma / sigma_max, so u_c is set from the
    cubic law's strength): (AgentParams, ContinuumParameters)."""
    from agents.continuum_map import bond_opening, continuum_of

    Gamma = 3.0 * MU * R_I / (2.0 * math.pi * DEBOND_M)
    params = AgentParams(gel_E=E, r_i=R_I, Gamma=Gamma,
                         gel_bond_opening=bond_opening(Gamma, sigma * MU))
    return params, continuum_of(params)


def first_crossing(V, values, level=1.0):
    """The V (interpolated in ln V) at which ``values`` first reach ``level``, or None."""
    for j, value in enumerate(values):
        if value >= level:
            if j == 0:
                return V[0]
            t = (level - values[j - 1]) / (value - values[j - 1])
            return math.exp(math.log(V[j - 1]) + t * (math.log(V[j]) - math.log(V[j - 1])))
    return None


def lattice_debond(ratio, box, volumes, params, max_step_ratio=1.1, opened="softening-history",
                   sigma=DEBOND_SIGMA):
    """Walk the lattice with the breakable interface through ``volumes`` (r_i^3); rows of
    (V, p / mu, max kappa / delta_c, r_b / r_i, work, stored, dissipated) and the scene."""
    scene = GelBlister(r_i=R_I, spacing=R_I / ratio, E=E, box_width=box, box_height=box,
                       interface="cohesive", Gamma=params.Gamma,
                       sigma_max=sigma * MU, opened=opened)
    rows, stopped = [], None
    for V in volumes:
        try:
            scene.advance(V * R_I ** 3, max_step_ratio=max_step_ratio, snaps=True)
        except RuntimeError:
            stopped = scene.volume() / R_I ** 3
            break
        # the volume reached: a site that breaks adds its uplift to V, which can pass the target
        rows.append((scene.volume() / R_I ** 3, scene.pressure / MU, scene.opened_fraction(),
                     scene.front() / R_I, scene.work, scene.stored_energy(),
                     scene.interface_energies()[1]))
    return rows, scene, stopped


def fe_debond(c, V_max, per_decade=32):
    """``delaminate`` with the lattice's law (follower pressure); (Delamination, first-break V):
    the first break is where the front leaves r = 1 or the edge node breaks, from the samples."""
    from continuum.fem.cohesive import delaminate

    problems = []
    result = delaminate(c.M, V_max, sigma_max=c.sigma_max_over_mu, nu=c.nu, opened=DEBOND_OPENED,
                        V_start=0.05, per_decade=per_decade, problem_out=problems)
    problems[0].destroy()
    return result


def part_debond(ratios, box, volumes, opened="softening-history", sigma=DEBOND_SIGMA):
    params, c = debond_parameters(sigma)
    V_max = max(volumes)
    print(f"\nDebonding: M = {c.M:.4g}, sigma_max = {c.sigma_max_over_mu:.4g} mu, nu = {c.nu}, "
          f"Gamma = {params.Gamma:.4g} pN/um, l_c = {8 / 3 * 3 / (2 * math.pi * c.M) / c.sigma_max_over_mu ** 2:.3f} r_i, "
          f"opened = {DEBOND_OPENED} (lattice: {opened}), lattice box b = {box:g}\n")
    t = time.perf_counter()
    fe = fe_debond(c, V_max)
    fe_V = [s.V for s in fe.samples]
    fe_rb = [s.r_b for s in fe.samples]
    print(f"FE: V_star {fe.V_star:.4f} (bracket {fe.onset_bracket}), {fe.dofs} dofs, "
          f"{time.perf_counter() - t:.0f} s", flush=True)
    grid = sorted(set(np.geomspace(0.05, V_max, 30).tolist() + list(volumes)))
    fe_first = first_crossing(fe_V, [1.0 if r > 1.0 + 1e-9 else 0.0 for r in fe_rb])
    print(f"FE first output volume with r_b > 1: {fe_first:.4f}")
    header = "| r_i / a | a (um) | l_c / a | particles | onset V (first site broken) | FE V_star | onset / FE - 1 | " + \
        " | ".join(f"r_b at V = {V:g} (FE) | err" for V in volumes) + " | balance | snaps | wall s |"
    print(header)
    print("|" + "---:|" * (header.count("|") - 1))
    for ratio in ratios:
        t = time.perf_counter()
        rows, scene, stopped = lattice_debond(ratio, box, grid, params, opened=opened, sigma=sigma)
        if stopped is not None:
            print(f"r_i / a = {ratio:g}: no converged volume step past V = {stopped:.4f} r_i^3")
        V_lat = [r[0] for r in rows]
        onset = first_crossing(V_lat, [r[2] for r in rows])
        cells = []
        for V in volumes:
            if V > V_lat[-1]:
                cells.append("stopped | ")
                continue
            # r_b at V from the states reached, linear in ln V between them
            r_lat = float(np.interp(math.log(V), np.log(V_lat), [r[3] for r in rows]))
            r_fe = float(np.interp(math.log(V), np.log(fe_V), fe_rb))
            cells.append(f"{r_lat:.3f} ({r_fe:.3f}) | {r_lat / r_fe - 1:+.1%}")
        last = rows[-1]
        balance = (last[4] - last[5]) / last[4]  # work - stored (springs, wall, interface) over work
        onset_text = "none" if onset is None else f"{onset:.3f}"
        error = "" if onset is None else f"{onset / fe.V_star - 1:+.1%}"
        l_c = 8 / 3 * 3 / (2 * math.pi * c.M) / c.sigma_max_over_mu ** 2 * R_I
        print(f"| {ratio:g} | {R_I / ratio:.3g} | {l_c * ratio / R_I:.3g} | {scene.n} | {onset_text} | "
              f"{fe.V_star:.3f} | {error} | " + " | ".join(cells) +
              f" | {balance:.1e} | {len(scene.snaps)} | {time.perf_counter() - t:.0f} |", flush=True)
        for r in rows:
            print(f"    V {r[0]:.4g} p/mu {r[1]:.4f} max s {r[2]:.3f} r_b {r[3]:.4f} "
                  f"(FE {float(np.interp(math.log(r[0]), np.log(fe_V), fe_rb)):.4f})", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", default="linear,finite")
    parser.add_argument("--ratios", default="1.25,2,4,8,12")
    parser.add_argument("--finite-ratios", default="1.25,2,4,8")
    parser.add_argument("--debond-ratios", default="2,3,4")
    parser.add_argument("--debond-box", type=float, default=4.0)
    parser.add_argument("--debond-volumes", default="0.6,0.8,1")
    parser.add_argument("--debond-sigma", type=float, default=DEBOND_SIGMA,
                        help="interface strength / mu (default 0.1128: l_c = r_i)")
    parser.add_argument("--debond-opened", default="softening-history", choices=tuple(OPENED_MODES))
    args = parser.parse_args(argv)
    parts = args.part.split(",")
    if "linear" in parts:
        part_linear([float(r) for r in args.ratios.split(",")])
    if "finite" in parts:
        part_finite([float(r) for r in args.finite_ratios.split(",")])
    if "boxes" in parts:
        part_boxes()
    if "material" in parts:
        part_material()
    if "debond" in parts:
        part_debond([float(r) for r in args.debond_ratios.split(",")], args.debond_box,
                    [float(v) for v in args.debond_volumes.split(",")], opened=args.debond_opened,
                    sigma=args.debond_sigma)


if __name__ == "__main__":
    main()
