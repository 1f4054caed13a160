"""``biofilm energy``: the elastic energy f(x) at one x, with an error bar that says what it covers.

f, p, F, h are those of the Taylor-Hood mesh of ``--level`` (R_out = 50 r_b, the default of
:class:`continuum.fem.blister.Blister`). err_f is the root sum of squares of

* err_disc, the discretisation error: the larger of the two-level Richardson estimate
  |f_L - f_(L-1)| / (2^2 - 1) and the spread |R(3/4 n, n) - R(n/2, n)| of the Richardson
  extrapolations from the two coarser meshes (n/2 and 3/4 n cells a quarter). Where f_L - f_(L-1)
  changes sign (x ~ 0.9 on level 1) the first alone falls to zero; the second does not;
* err_trunc, the truncation at R_out = 50: the coarse mesh is solved again at a larger R_out on a mesh
  that coincides with it cell for cell where they overlap, and the difference is extended by the
  R_out^-3 decay of docs/energy-function.md.

Every mesh walks the volume from 0 to x = 1e-2 in one step and from there along log V to x (one step
from 0 to x >= 0.3 does not converge on level 1). x is refused outside [1e-4, 1e3], the FEM range of
the shipped table, and --level above the largest whose mesh stays below MAX_SOLVE_CELLS cells.
"""

import math
import os
import time

from mpi4py import MPI

from biofilm import validate
from biofilm.errors import SolverError
from continuum.fem.blister import Blister, check_nu, CELLS_PER_QUARTER, DEFAULT_LEVEL, DEFAULT_R_OUT, NU_MIN
from continuum.fem.table import ORDER
from meshes.blister import cell_count, cells_along, check_size

#: The x range of the shipped table's FEM rows; outside it the command refuses (exit 2).
X_MIN, X_MAX = 1e-4, 1e3
#: Every mesh steps from V = 0 straight to min(x, START_X) (how x = 1e-2 was always computed), then
#: along log V to x.
START_X = 1e-2
#: Largest mesh that ``biofilm energy`` solves: level 5 (96000 cells, 434518 unknowns) takes 1.6 GB and
#: 30 s for one point at x = 1e-3 serially (2026-12-17); level 6 would be four times both.
MAX_SOLVE_CELLS = 100_000
#: Cells a quarter of the middle mesh at level L - 1: 6 * 2^(L-1) = 3/4 of the finest mesh.
MID_CELLS = 6
#: The truncation mesh has this many times the coarse mesh's cells along xi (same cell widths), which
#: puts its far boundary at R_out = cosh(1.25 acosh 50) = 158 r_b on level 1.
TRUNCATION_XI_FACTOR = 1.25
ERR_F_METHOD = ("err_f = sqrt(err_disc^2 + err_trunc^2) for the mesh of --level (Taylor-Hood, R_out 50): "
                "err_disc = max(|f_L - f_(L-1)| / 3, spread of the Richardson extrapolations from "
                "3/4 and 1/2 the cells), err_trunc = R_out^-3 extension of the change of f with R_out "
                "on the coarse mesh")


def max_level():
    """The largest --level whose mesh has at most :data:`MAX_SOLVE_CELLS` cells."""
    level = 1
    while cell_count(level + 1, DEFAULT_R_OUT, CELLS_PER_QUARTER) <= MAX_SOLVE_CELLS:
        level += 1
    return level


def check_x(x, name="x"):
    """x > 0 inside [X_MIN, X_MAX] (ValueError otherwise); ``name`` names it in the message."""
    x = validate.positive(name, x)
    if not X_MIN * (1 - 1e-12) <= x <= X_MAX * (1 + 1e-12):  # the table's own ends, to rounding
        raise ValueError(f"{name} must lie in [{X_MIN:g}, {X_MAX:g}] (the FEM range of the shipped table; "
                         f"beyond it use continuum.model.energy_function), got {x!r}")
    return x


def check_level(level, name="level"):
    """An integer level in [1, :func:`max_level`] (ValueError otherwise), checked before any meshing."""
    level = validate.integer(name, level, minimum=1)
    check_size(level, DEFAULT_R_OUT, CELLS_PER_QUARTER, max_cells=MAX_SOLVE_CELLS, name=name)
    return level


def _meshes(level):
    """Blister keyword arguments of the four meshes, finest first."""
    n_coarse = CELLS_PER_QUARTER * 2 ** (level - 1)
    xi_coarse = cells_along(DEFAULT_R_OUT, n_coarse)
    xi_far = round(TRUNCATION_XI_FACTOR * xi_coarse)
    R_far = math.cosh(math.acosh(DEFAULT_R_OUT) * xi_far / xi_coarse)
    return {"fine": {"level": level},
            "coarse": {"level": level - 1},
            "mid": {"level": level - 1, "cells_per_quarter": MID_CELLS},
            "far": {"level": 0, "cells_per_quarter": n_coarse, "xi_cells": xi_far, "R_out": R_far}}


def _walk(problem, xs):
    """Solve at each sorted x along 0 -> min(x_0, START_X) -> x_0 -> x_1 ...; (State, iterations) each."""
    out, iterations = [], 0
    if xs[0] > START_X:
        state, _ = problem.solve_to(START_X)
        iterations += state.newton_iterations
    for x in xs:
        state, _ = problem.solve_to(x)
        out.append((state, iterations + state.newton_iterations))
        iterations = 0
    return out


def _schedule(meshes, size):
    """Rank of each mesh: longest path first onto the least loaded rank (cost ~ cells a path)."""
    cost = {name: cell_count(kw["level"], kw.get("R_out", DEFAULT_R_OUT),
                             kw.get("cells_per_quarter", CELLS_PER_QUARTER), kw.get("xi_cells"))
            for name, kw in meshes.items()}
    loads, owner = [0] * size, {}
    for name in sorted(meshes, key=lambda k: -cost[k]):
        rank = loads.index(min(loads))
        owner[name] = rank
        loads[rank] += cost[name]
    return owner


def _solve(name, kwargs, xs, nu, save_fields):
    """f, p, F, h and Newton iterations at each x on one mesh, on this rank alone (COMM_SELF)."""
    problem = Blister(nu=nu, comm=MPI.COMM_SELF, **kwargs)
    try:
        walked = _walk(problem, xs)
        if name == "fine" and save_fields:
            from continuum.fem import _dolfinx as dfx

            os.makedirs(save_fields, exist_ok=True)
            u = problem.w.sub(0).collapse()
            q = problem.w.sub(1).collapse()
            u.name, q.name = "displacement", "pressure"
            dfx.write_fields(os.path.join(save_fields, "blister.pvd"), problem.mesh,
                             {"displacement": u, "pressure": q})
    finally:
        problem.destroy()
    return [{"f": s.f, "p": s.p, "F": s.F, "h": s.h, "newton_iterations": it} for s, it in walked]


def energy(x, nu=0.5, level=DEFAULT_LEVEL, save_fields=None, comm=MPI.COMM_WORLD):
    """f, p, F, h at x on ``level`` with err_f (module docstring); optionally write the fields.

    Parameters
    ----------
    x : float
        Dimensionless volume V / r_b^3, in [1e-4, 1e3].
    nu : float
        Poisson ratio (0.5 or [0.25, 0.5), :func:`continuum.fem.blister.check_nu`).
    level : int
        Refinement level, 1 ... :func:`max_level` (level - 1 and two other meshes are solved too,
        for the error bar).
    save_fields : str or None
        Directory for ``blister.pvd`` (displacement and pressure at x, ParaView-readable VTK).

    Raises ValueError for bad input (before anything is computed) and SolverError when a mesh does
    not reach x or the error bar comes out zero or not finite.
    """
    return energy_path([x], nu, level, save_fields, comm)[0]


def energy_path(xs, nu=0.5, level=DEFAULT_LEVEL, save_fields=None, comm=MPI.COMM_WORLD):
    """:func:`energy` at each of the x values (sorted), every mesh walked once through all of them.

    ``save_fields`` writes the fields at the largest x. Returns one dict per x, in increasing x.
    """
    xs = sorted(check_x(x) for x in xs)
    if not xs:
        raise ValueError("energy_path needs at least one x")
    nu = check_nu(nu)
    level = check_level(level)
    t0 = time.perf_counter()
    meshes = _meshes(level)
    owner = _schedule(meshes, comm.size)
    local, failure = {}, None
    for name, kwargs in meshes.items():
        if owner[name] != comm.rank:
            continue
        try:
            local[name] = _solve(name, kwargs, xs, nu, save_fields)
        except SolverError as exc:  # reported on every rank below (the others wait in allgather)
            failure = f"{name} mesh ({kwargs}): {exc}"
            break
    gathered = comm.allgather((local, failure))
    failures = [fail for _, fail in gathered if fail]
    if failures:
        raise SolverError(failures[0])
    paths = {}
    for part, _ in gathered:
        paths.update(part)
    seconds = time.perf_counter() - t0
    return [_result(x, {name: paths[name][i] for name in meshes}, meshes, nu, level, seconds,
                    comm.size) for i, x in enumerate(xs)]


def _result(x, states, meshes, nu, level, seconds, ranks):
    """The JSON result at x from the four meshes' states (err_f as in the module docstring)."""
    f = {name: states[name]["f"] for name in meshes}
    fine = states["fine"]
    n = CELLS_PER_QUARTER * 2**level
    richardson = abs(f["fine"] - f["coarse"]) / (2**ORDER - 1)
    ratio_mid = (n / (MID_CELLS * 2 ** (level - 1)))**ORDER - 1
    extrapolated = (f["fine"] + (f["fine"] - f["coarse"]) / (2**ORDER - 1),
                    f["fine"] + (f["fine"] - f["mid"]) / ratio_mid)
    err_disc = max(richardson, abs(extrapolated[1] - extrapolated[0]))
    R_far = meshes["far"]["R_out"]
    err_trunc = abs(f["far"] - f["coarse"]) / (1 - (DEFAULT_R_OUT / R_far)**3)
    err_f = math.sqrt(err_disc**2 + err_trunc**2)
    if not all(math.isfinite(v) for v in f.values()) or not (math.isfinite(err_f) and err_f > 0):
        raise SolverError(f"degenerate result at x = {x:g}, level {level}: f on the four meshes "
                          f"{[f[k] for k in meshes]}, err_f = {err_f!r} (an error bar must be > 0)")
    return {"x": x, "f": fine["f"], "p": fine["p"], "F": fine["F"], "h": fine["h"], "err_f": err_f,
            "err_disc": err_disc, "err_trunc": err_trunc, "err_f_method": ERR_F_METHOD,
            "nu": nu, "level": level, "cells_per_quarter": n, "R_out": DEFAULT_R_OUT,
            "newton_iterations": fine["newton_iterations"], "seconds": seconds, "mpi_ranks": ranks}


def configure(parser):
    """Options of ``biofilm energy``."""
    parser.add_argument("--x", type=float, required=True,
                        help=f"dimensionless volume V / r_b^3, in [{X_MIN:g}, {X_MAX:g}]")
    parser.add_argument("--nu", type=float, default=0.5, help="Poisson ratio (default 0.5)")
    parser.add_argument("--level", type=int, default=DEFAULT_LEVEL,
                        help=f"refinement level 1 ... {max_level()} (default {DEFAULT_LEVEL})")
    parser.add_argument("--save-fields", metavar="DIR", default=None,
                        help="write displacement and pressure to DIR/blister.pvd (ParaView)")


def run(args):
    """Run :func:`energy` from parsed arguments (every input checked before anything is solved)."""
    check_x(args.x, name="--x")
    if validate.finite("--nu", args.nu) != 0.5 and not NU_MIN <= args.nu < 0.5:  # check_nu's rule
        raise ValueError(f"--nu must be 0.5 or lie in [{NU_MIN:g}, 0.5), got {args.nu!r}")
    check_nu(args.nu)
    check_level(args.level, name="--level")
    if args.save_fields is not None and os.path.exists(args.save_fields) \
            and not os.path.isdir(args.save_fields):
        raise ValueError(f"--save-fields {args.save_fields} exists and is not a directory")
    return energy(args.x, args.nu, args.level, args.save_fields,
                  comm=getattr(args, "comm", None) or MPI.COMM_WORLD)  # a sweep passes COMM_SELF
