"""``biofilm agents``: grow a colony from one cell and print a JSON summary.

Example: ``biofilm agents --generations 10 --seed 1 --out out/agents --json``. A progress bar goes to
stderr; ``--resume`` continues from ``OUT/checkpoint.npz``. Bad parameters raise ValueError before
anything is written (the top-level CLI prints ``error: ...`` and exits with status 2).

Options whose default is ``None`` here are the ones a resumed run checks against its checkpoint: only
an option the user typed counts, and one that differs from the run's value is refused (a resumed run
keeps its seed and physics; ``--generations`` may only grow).

The summary holds the run's parameters mapped onto the continuum model's (``continuum_parameters``:
M, H, mu, nu, sigma_max / mu, u_c / r_i; :mod:`agents.continuum_map`), to place the run on the
regime map.
"""

import math
import os
import sys

from biofilm import validate

from agents.continuum_map import bond_opening, continuum_of, interface_strength
from agents.params import GEL_BOND_LAWS, N_PER_M, AgentParams
from agents.threads import set_threads

DEFAULT_GENERATIONS = 10
DEFAULT_SEED = 0
DEFAULT_CHECKPOINT_EVERY = 2000
DEFAULT_CHECKPOINT_SECONDS = 60.0
# (AgentParams field, option) of the physical and numerical parameters stored in a checkpoint
PHYSICS = (("gel_E", "--gel-stiffness"), ("eta", "--friction"), ("tolerance", "--tolerance"),
           ("R_c", "--R-c"), ("E0", "--E0"), ("Ec", "--Ec"), ("dt_initial", "--dt"),
           ("gel_freeze_distance", "--freeze-distance"))
# options that set a field in other units or through another field: the gel-glass interface
INTERFACE = (("Gamma", "--toughness"), ("r_i", "--defect-radius"),
             ("gel_bond_opening", "--interface-strength"))


def configure(parser):
    """Add the options of the ``agents`` subcommand."""
    d = AgentParams()
    parser.add_argument("--generations", type=float, default=None,
                        help=f"stop at 2**G cells (integer, 0-16; default {DEFAULT_GENERATIONS}); "
                             "with --resume a larger G extends the run")
    parser.add_argument("--seed", type=float, default=None,
                        help=f"random seed (integer >= 0; default {DEFAULT_SEED})")
    parser.add_argument("--gel-stiffness", dest="gel_E", type=float, default=None,
                        help=f"Young's modulus E of the particle gel in Pa (default {d.gel_E:g})")
    parser.add_argument("--friction", dest="eta", type=float, default=None,
                        help=f"cell-glass friction eta in pN h/um^3 (default {d.eta:g}; "
                             "1 pN h/um^3 = 3.6e9 Pa s/m)")
    parser.add_argument("--toughness", type=float, default=None,
                        help="gel-glass adhesion energy Gamma in N/m (default "
                             f"{d.Gamma / N_PER_M:g}; 1 N/m = 1e6 pN/um)")
    parser.add_argument("--defect-radius", dest="defect_radius", type=float, default=None,
                        help=f"radius r_i of the initial gel-glass defect in um (default {d.r_i:g})")
    default_strength = interface_strength(d.Gamma, d.gel_bond_opening)
    parser.add_argument("--interface-strength", dest="interface_strength", type=float, default=None,
                        help="peak traction of a gel-glass bond in Pa: the bond opening at break "
                             "becomes u_c = 2 Gamma / strength (--bond-law spring) or 16 Gamma / "
                             "(9 strength) (cubic) (default: u_c = "
                             f"{d.gel_bond_opening:g} um, {default_strength:g} Pa with the default "
                             "Gamma)")
    parser.add_argument("--bond-law", dest="gel_bond_law", choices=GEL_BOND_LAWS, default=None,
                        help="gel-glass bond: spring (linear to its break at u_c; default) or cubic "
                             "(the finite-element interface's cohesive law, peak at u_c / 3)")
    parser.add_argument("--no-gel", action="store_true", help="no confining gel")
    parser.add_argument("--out", default=None,
                        help="output directory (default: write nothing); a new run needs it empty "
                             "or absent")
    parser.add_argument("--overwrite", action="store_true",
                        help="start a new run in an OUT that holds an earlier run's files: they are "
                             "deleted first (refused if OUT holds any other file)")
    parser.add_argument("--resume", action="store_true",
                        help="continue from OUT/checkpoint.npz (a finished run: changes nothing); "
                             "seed and physics options, if given, must equal the run's")
    parser.add_argument("--checkpoint-every", type=float, default=None,
                        help="accepted steps between checkpoints (integer, 1-1e9; default "
                             f"{DEFAULT_CHECKPOINT_EVERY})")
    parser.add_argument("--checkpoint-seconds", type=float, default=None,
                        help="also checkpoint after this many seconds of wall time since the last "
                             f"one (0 < S <= 86400; default {DEFAULT_CHECKPOINT_SECONDS:g}): a kill "
                             "loses at most this much work")
    parser.add_argument("--tolerance", type=float, default=None,
                        help=f"local error tolerance per step in um (default {d.tolerance:g})")
    parser.add_argument("--R-c", dest="R_c", type=float, default=None,
                        help=f"rigid core radius in um (default {d.R_c:g}, < R = {d.R:g})")
    parser.add_argument("--E0", type=float, default=None,
                        help=f"matrix contact stiffness, Pa (default {d.E0:g})")
    parser.add_argument("--Ec", type=float, default=None,
                        help=f"core contact stiffness, Pa (default {d.Ec:g})")
    parser.add_argument("--dt", dest="dt_initial", type=float, default=None,
                        help=f"initial step in h (default {d.dt_initial:g})")
    parser.add_argument("--freeze-distance", dest="gel_freeze_distance", type=float,
                        default=None,
                        help="gel particles farther than this from every cell stay frozen (um; "
                             f"<= 0: never freeze; default {d.gel_freeze_distance:g})")
    parser.add_argument("--threads", type=float, default=None,
                        help="threads of the force kernel (default: NUMBA_NUM_THREADS, all cores); "
                             "1 on a machine shared with other jobs; any count gives the same bits")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _interface_values(args, values):
    """Gamma, r_i and gel_bond_opening of ``values`` replaced by the interface options the user gave
    (checked in the units they were typed in: a field's message would show pN/um)."""
    toughness = getattr(args, "toughness", None)
    if toughness is not None:
        validate.positive("--toughness", toughness)
        # the field is in pN/um, 1e6 times the number typed: it must stay finite
        largest = sys.float_info.max / N_PER_M
        values["Gamma"] = validate.at_most("--toughness", toughness, largest) * N_PER_M
    radius = getattr(args, "defect_radius", None)
    if radius is not None:
        values["r_i"] = validate.positive("--defect-radius", radius)
    law = getattr(args, "gel_bond_law", None)
    if law is not None:
        values["gel_bond_law"] = law
    strength = getattr(args, "interface_strength", None)
    if strength is not None:
        opening = bond_opening(values["Gamma"], validate.positive("--interface-strength", strength),
                               values["gel_bond_law"])
        if not (math.isfinite(opening) and opening > 0.0):
            raise ValueError(f"--interface-strength {strength!r} Pa gives a bond opening u_c = "
                             f"{opening!r} um with Gamma = {values['Gamma']:g} pN/um: "
                             "it must be a positive finite length")
        values["gel_bond_opening"] = opening


def _params(args, base=None):
    """AgentParams from ``base`` (default: the defaults) with the options the user gave."""
    values = (base or AgentParams()).to_dict()
    for name, _ in PHYSICS:
        value = getattr(args, name, None)
        if value is not None:
            values[name] = value
    _interface_values(args, values)
    if base is None:
        values["gel"] = not args.no_gel
    return AgentParams(**values).validate()


def continuum_parameters(params):
    """The run's parameters as the continuum model's (:func:`agents.continuum_map.continuum_of`):
    M, H, mu (Pa), nu, sigma_max / mu, u_c / r_i and the bond law. The gel's groups are None without a gel, and
    all are None when Gamma or r_i is 0 (eq. (14) divides by Gamma; r_i is its length unit)."""
    keys = ("M", "H", "mu_Pa", "nu", "sigma_max_over_mu", "critical_opening_over_r_i")
    if params.Gamma <= 0.0 or params.r_i <= 0.0:
        return dict(dict.fromkeys(keys), bond_law=params.gel_bond_law)
    c = continuum_of(params)
    out = dict(zip(keys, (c.M, c.H, c.mu, c.nu, c.sigma_max_over_mu, c.critical_opening_over_r_i)))
    if not params.gel:
        out.update(dict.fromkeys(k for k in keys if k != "H"))
    out["bond_law"] = params.gel_bond_law
    return out


def _given(args, name, default):
    value = getattr(args, name, None)
    return default if value is None else value


def _refuse_conflicts(args, sim, params):
    """ValueError for a seed or physics option the user gave that differs from the checkpoint's."""
    where = os.path.join(args.out, "checkpoint.npz")
    clash = []
    if args.seed is not None and validate.integer("seed", args.seed, minimum=0) != sim.seed:
        clash.append(f"--seed {args.seed:g} (run: {sim.seed})")
    for name, flag in PHYSICS:
        if getattr(args, name, None) is not None and getattr(params, name) != getattr(sim.params, name):
            clash.append(f"{flag} {getattr(params, name):g} (run: {getattr(sim.params, name):g})")
    # the interface options in the units they are typed in
    run = sim.params
    typed = {"Gamma": (args.toughness, run.Gamma / N_PER_M), "r_i": (args.defect_radius, run.r_i),
             "gel_bond_opening": (args.interface_strength,
                                  interface_strength(run.Gamma, run.gel_bond_opening,
                                                     run.gel_bond_law))}
    for name, flag in INTERFACE:
        value, was = typed[name]
        if value is not None and getattr(params, name) != getattr(run, name):
            clash.append(f"{flag} {value:g} (run: {was:g})")
    if getattr(args, "gel_bond_law", None) is not None and args.gel_bond_law != run.gel_bond_law:
        clash.append(f"--bond-law {args.gel_bond_law} (run: {run.gel_bond_law})")
    if args.no_gel and sim.params.gel:
        clash.append("--no-gel (run: with gel)")
    if clash:
        raise ValueError(f"--resume: {'; '.join(clash)}: a resumed run keeps the parameters of "
                         f"{where} (leave the option out, or start a new run)")


def _check_new_run_dir(out, overwrite):
    """ValueError unless ``out`` is absent, empty, or (with ``overwrite``) holds only run files."""
    from agents import io

    if not os.path.lexists(out):
        return
    if not os.path.isdir(out):
        raise ValueError(f"--out {out} exists and is not a folder")
    own, foreign = io.run_entries(out)
    if foreign:
        what = "holds files that are not a run's" if own else "is not empty"
        raise ValueError(f"--out {out} {what} (e.g. {foreign[0]}); choose an empty or new folder")
    if own and not overwrite:
        raise ValueError(f"--out {out} holds a run (e.g. {own[0]}): --resume to continue it, "
                         "--overwrite to replace it")


# what a ValueError of the API calls a value -> the option the user typed it as
OPTION_OF = dict(PHYSICS, **{"generations": "--generations", "seed": "--seed",
                             "checkpoint-every": "--checkpoint-every",
                             "checkpoint-seconds": "--checkpoint-seconds", "threads": "--threads"})


def run(args):
    """Validate everything first, then run (or resume) and return the summary dict; an error names
    the option as typed (``--gel-stiffness``, not the field ``gel_E``)."""
    try:
        summary = _run(args)
    except ValueError as exc:
        message = str(exc)
        for field, flag in OPTION_OF.items():
            if message.startswith(field + " "):
                raise ValueError(flag + message[len(field):]) from None
        raise
    return summary


def _summary_with_continuum(sim):
    # mapped before the run, so that nothing can fail between the run and its summary
    mapped = continuum_parameters(sim.params)
    summary = sim.run()
    summary["continuum_parameters"] = mapped
    return summary


def _run(args):
    from agents.simulation import (Simulation, check_checkpoint_every, check_checkpoint_seconds,
                                   check_generations)

    generations = check_generations(_given(args, "generations", DEFAULT_GENERATIONS))
    seed = validate.integer("seed", _given(args, "seed", DEFAULT_SEED), minimum=0)
    every = check_checkpoint_every(_given(args, "checkpoint_every", DEFAULT_CHECKPOINT_EVERY))
    seconds = check_checkpoint_seconds(_given(args, "checkpoint_seconds",
                                              DEFAULT_CHECKPOINT_SECONDS))
    if args.threads is not None:
        set_threads(args.threads)
    if args.resume:
        if not args.out:
            raise ValueError("--resume needs --out DIR")
        if args.overwrite:
            raise ValueError("--resume and --overwrite exclude each other")
        # how often to checkpoint is the process's choice, not the run's: given, it replaces the
        # checkpoint's value
        sim = Simulation.resume(args.out, progress=not args.no_progress,
                                checkpoint_every=None if args.checkpoint_every is None else every,
                                checkpoint_seconds=None if args.checkpoint_seconds is None else seconds)
        _refuse_conflicts(args, sim, _params(args, base=sim.params))
        if args.generations is not None:
            sim.extend_to(generations)
        return _summary_with_continuum(sim)
    params = _params(args)
    if args.out:
        _check_new_run_dir(args.out, args.overwrite)
    sim = Simulation(params, generations=generations, seed=seed, out=args.out,
                     checkpoint_every=every, checkpoint_seconds=seconds,
                     progress=not args.no_progress)
    if args.out:
        from agents import io

        if os.path.isdir(args.out):
            io.remove_run_files(args.out)
        os.makedirs(args.out, exist_ok=True)
    return _summary_with_continuum(sim)
