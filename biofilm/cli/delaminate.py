"""``biofilm delaminate``: a cohesive-zone delamination trajectory r_b(V) from the finite-element model."""

import os
import shutil
import sys

from mpi4py import MPI

from biofilm.files import check_folder, check_target, transaction, write_csv_atomic

from continuum.fem.cohesive import DEFAULT_GRADING, DEFAULT_LEVEL, DEFAULT_SIGMA_MAX, OPENED, delaminate
from continuum.fem.friction_law import H_MAX, check_friction


def configure(parser):
    """Options of ``biofilm delaminate``."""
    parser.add_argument("--M", type=float, required=True,
                        help="modulus number 3 mu r_i / (2 pi Gamma)")
    parser.add_argument("--H", type=float, default=0.0,
                        help=f"friction number eta g r_i^2 / (4 Gamma) of eq. (14), in [0, {H_MAX:g}] "
                             "(default 0: no basal friction)")
    parser.add_argument("--V-max", type=float, default=1e3, help="final volume / r_i^3 (default 1e3)")
    parser.add_argument("--sigma-max", type=float, default=None,
                        help=f"interface strength / mu (default {DEFAULT_SIGMA_MAX:g} sqrt(10/M): "
                             "the cohesive length of M = 10 at strength mu, 0.19 r_i; 0.4 of that "
                             "where the path leaves a bulb, M ~ 0.066-2: l_c = 1.19 r_i)")
    parser.add_argument("--nu", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    parser.add_argument("--level", type=int, default=DEFAULT_LEVEL,
                        help=f"mesh level: base cells min(0.08, l_c/2.5) / 2^level (default {DEFAULT_LEVEL})")
    parser.add_argument("--opened", choices=OPENED, default=None,
                        help="where the pressure acts on the interface (default area, the debonded "
                             "area friction resists, where the energy model's onset V* <= 1 and "
                             "H >= 10, or H > 0 and M >= 100; else energy where V* lies in (1, 50], "
                             "i.e. M ~ 0.066-2, else damage)")
    parser.add_argument("--pressure", choices=("continuous", "dg0", "dg1"), default=None,
                        help="pressure space: continuous (Taylor-Hood), dg0 or dg1 (default dg0 where "
                             "the energy model's onset V* lies beyond 1, i.e. M < ~2, or H >= 1, "
                             "dg1 where V* > 50 and 0.45 <= nu < 0.5, else continuous)")
    parser.add_argument("--h-min", type=float, default=None,
                        help="base cell size / r_i, overriding --level (paths on which nothing breaks); "
                             "the values chosen for unset options are in the JSON under \"defaults\"")
    parser.add_argument("--grading", type=float, default=DEFAULT_GRADING,
                        help="growth of the gel's cell size per unit distance from the fine base, "
                             f"in (0, 1] (default {DEFAULT_GRADING})")
    parser.add_argument("--V-start", type=float, default=1e-2, help="first output volume (default 1e-2)")
    parser.add_argument("--per-decade", type=int, default=8, help="output volumes per decade (default 8)")
    parser.add_argument("--out", default=None, help="write the trajectory CSV here (atomic)")
    parser.add_argument("--profile", metavar="CSV", default=None,
                        help="write the deformed base at V-max (R, r, z, kappa/delta_c) to CSV")
    parser.add_argument("--save-fields", metavar="DIR", default=None,
                        help="write the final displacement and history to DIR/delamination.pvd")


def run(args):
    """Run :func:`continuum.fem.cohesive.delaminate` from parsed arguments."""
    try:
        check_friction(args.H)
    except ValueError as exc:
        raise ValueError(f"--{exc}") from None
    for name in ("out", "profile"):
        value = getattr(args, name)
        if value is not None and not value.endswith(".csv"):
            raise ValueError(f"--{name} must name a .csv file, got {value!r}")
        if value is not None:
            check_target(value, f"--{name}")
    if args.save_fields is not None:
        check_folder(args.save_fields, "--save-fields")
    comm = getattr(args, "comm", None) or MPI.COMM_WORLD  # a sweep gives each task COMM_SELF
    bar = None
    if comm.rank == 0 and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(desc="delaminate", unit="V", file=sys.stderr)
    problems = []

    def progress(sample):
        if bar is not None:
            bar.set_postfix(V=f"{sample.V:.3g}", r_b=f"{sample.r_b:.3f}")
            bar.update()

    try:
        result = delaminate(args.M, args.V_max, args.sigma_max, args.nu, args.level, args.opened,
                            V_start=args.V_start, per_decade=args.per_decade,
                            pressure=args.pressure, h_min=args.h_min, grading=args.grading,
                            comm=comm, H=args.H,
                            progress=progress,
                            problem_out=problems if (args.save_fields or args.profile) else None)
    finally:
        if bar is not None:
            bar.close()
    # All of the call's files or none: the fields (written collectively by every rank) go to a hidden
    # sibling folder first; the CSVs are written in one transaction on rank 0, and only when that
    # succeeds are the field files moved into --save-fields.
    staged = None
    if args.save_fields:
        from continuum.fem import _dolfinx as dfx

        problem = problems[0]
        target = os.path.abspath(args.save_fields)
        staged = comm.bcast(os.path.join(os.path.dirname(target), f".tmp-fields-{os.getpid()}-"
                                         + os.path.basename(target)) if comm.rank == 0 else None)
        u = problem.w.sub(0).collapse()
        u.name = "displacement"
        dfx.write_fields(os.path.join(staged, "delamination.pvd"), problem.mesh,
                         {"displacement": u, "kappa": problem.kappa})
    rows = problems[0].profile() if args.profile else None
    failure = None
    if comm.rank == 0:
        try:
            with transaction():
                if args.out:
                    result.write_csv(args.out)
                if args.profile:
                    write_csv_atomic(args.profile, [f"# biofilm delaminate: deformed base at V={args.V_max!r}; "
                                                    "units r_i"], ["R", "r", "z", "kappa_over_delta_c"], rows)
                if staged is not None:
                    _publish_folder(staged, args.save_fields)
        except BaseException as exc:
            failure = exc
        finally:
            if staged is not None:
                shutil.rmtree(staged, ignore_errors=True)
    failed = comm.bcast(failure is not None)
    if failure is not None:
        raise failure
    if failed:
        raise OSError("rank 0 could not write the output files")
    summary = result.summary()
    if args.out:
        summary["csv"] = args.out
    if args.profile:
        summary["profile"] = args.profile
    return summary


def _publish_folder(staged, target):
    """Move the files of ``staged`` into ``target`` (created if missing), replacing only regular files."""
    os.makedirs(target, exist_ok=True)
    for name in sorted(os.listdir(staged)):
        dest = os.path.join(target, name)
        if os.path.lexists(dest) and not os.path.isfile(dest):
            raise ValueError(f"--save-fields: {dest} exists and is not a regular file")
    for name in sorted(os.listdir(staged)):
        os.replace(os.path.join(staged, name), os.path.join(target, name))
