"""One change of the agents' physics at a time on a point of studies.agent_regimes, at a modest size.

Grows the point's colony (default the delamination point: 2 % agarose, no friction) once with its
parameters and once per toggle, each an ``AgentParams`` field set to a value (``E0`` as a value
means the matrix modulus E0, e.g. ``Ec=E0`` for soft cores), and prints r_b / r_i, the debonded
radius / r_i and theta at the comparison volume ``--at`` (units r_i^3, interpolated in ln V) and
at the end. ``--drag-factor`` multiplies the ambient drag of every run (10: seven times faster on
the stiff gel, docs/agents.md "Speed"; 1: the point as it is). The finite-element reference of the
point is in docs/agents.md ("The three regimes"): at V = 19 r_i^3 r_b = 4.07 r_i, theta 13.5 deg.

    python -m benchmarks.agents_toggles [--point delamination] [--generations 9] [--seed 1]
        [--drag-factor 10] [--at 19] [--toggles gamma_cell_gel=0,sigma0=0,Ec=E0,gel_spacing=2.5]
"""

import argparse
import dataclasses
import sys
import time

import numpy as np

from agents.threads import set_threads
from studies.agent_regimes import POINTS, point_params
from studies.agents_vs_continuum import run_agents

DEFAULT_TOGGLES = "gamma_cell_gel=0,sigma0=0,Ec=E0,gel_spacing=2.5,gel_spacing=2"


def fail(message):
    """Bad input: one error line, exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def parse_toggles(text, params):
    """[(field, value)] of 'field=value,...', every field one of AgentParams; the values floats or E0,
    or for a field whose default is a string (gel_bond_law, integrator) the string."""
    toggles = []
    names = {f.name for f in dataclasses.fields(params)}
    for item in filter(None, text.split(",")):
        field, _, value = item.partition("=")
        if field not in names or not value:
            fail(f"--toggles: {item!r} is not FIELD=VALUE with an AgentParams field")
        try:
            if isinstance(getattr(params, field), str):
                number = value
            else:
                number = params.E0 if value == "E0" else float(value)
            dataclasses.replace(params, **{field: number}).validate()
        except ValueError as exc:
            fail(f"--toggles: {item!r}: {exc}")
        toggles.append((field, number))
    return toggles


def grow(params, generations, seed, at):
    """(r_b, debonded radius, theta at V = at; the same at the end; V_end; seconds)."""
    start = time.perf_counter()
    cols, _ = run_agents(params, generations, seed)
    r_i = params.r_i
    V = cols["volume_um3"] / r_i**3
    series = (cols["r_b_um"] / r_i, cols["debonded_radius_um"] / r_i, cols["theta_deg"])
    at_V = [float(np.interp(np.log(at), np.log(V), s)) for s in series]
    return at_V, [float(s[-1]) for s in series], float(V[-1]), time.perf_counter() - start


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--point", default="delamination", choices=sorted(POINTS))
    ap.add_argument("--generations", type=int, default=9)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--drag-factor", type=float, default=10.0)
    ap.add_argument("--at", type=float, default=19.0)
    ap.add_argument("--toggles", default=DEFAULT_TOGGLES)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    if not (args.drag_factor > 0 and args.at > 0 and 1 <= args.generations <= 16):
        fail("--drag-factor and --at must be positive, --generations in 1-16")
    set_threads(args.threads)
    base = point_params(args.point)
    base = dataclasses.replace(base, eta_ambient=args.drag_factor * base.eta_ambient)
    toggles = parse_toggles(args.toggles, base)
    print(f"{args.point}, {2 ** args.generations} cells, seed {args.seed}, ambient drag x "
          f"{args.drag_factor:g}\n")
    print(f"| change | r_b / r_i at V = {args.at:g} | debonded / r_i | theta (deg) | V end | r_b end "
          "| debonded end | theta end | wall s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for field, value in [(None, None)] + toggles:
        params = base if field is None else dataclasses.replace(base, **{field: value})
        at_V, end, V_end, seconds = grow(params, args.generations, args.seed, args.at)
        label = ("none" if field is None else f"{field} = {value}" if isinstance(value, str)
                 else f"{field} = {value:g}")
        print(f"| {label} | {at_V[0]:.2f} | {at_V[1]:.2f} | {at_V[2]:.1f} | {V_end:.1f} | {end[0]:.2f} "
              f"| {end[1]:.2f} | {end[2]:.1f} | {seconds:.0f} |", flush=True)


if __name__ == "__main__":
    main()
