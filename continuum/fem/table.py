"""Tabulate the energy function f(x) by finite elements, with error bars.

Two methods; on each mesh the volume is walked once along a logarithmic path through all table points
(the solution at one x is the initial guess for the next).

**Extrapolated** (:func:`build_extrapolated_table`, the shipped default): P2+bubble / P1disc on five
square-cell meshes of one similar family (8 ... 20 cells a quarter; 12 ... 28 for the crack-tip
transition x <= 2), extrapolated at every x to zero cell size by least squares in 1/n, with err_disc from the spread of several extrapolation models; the
truncation at R_out corrected from a cheap mesh solved at larger R_out (err_trunc); the finest mesh's
gel-volume defect as err_incomp; the large-x asymptote f = p_inf x - 2 c x^(1/2) + d fitted over
several ranges and meshes (:func:`large_x_asymptotics`), written into the header and as
``source=asymptote`` rows beyond the FEM range. Under ``mpirun -n K`` whole paths (meshes) are spread
over the ranks, longest first (:func:`schedule`; measured faster than :mod:`biofilm.sweep`'s runner on
the same paths, see the comment above it); each path is a :func:`path_points` dict run by
:func:`run_path`, so another engine can run them (``build_extrapolated_table(run_paths=...)``).

**Richardson** (:func:`build_table`, ``--method richardson``): two refinement
levels of the default Taylor-Hood mesh,

    err_f = |f_fine - f_coarse| / (2^q - 1),   q = 2;

points the FEM cannot reach are filled from the large-x asymptote fitted to the last FEM points
(``source=fit``, error by refitting without them). Under ``mpirun -n K`` the x points are cut into K
contiguous chunks, one a rank (a rank walks the volume from zero to the start of its chunk).

Rank 0 writes the one CSV, under a temporary name renamed when complete.
"""

import csv
import io
import math
import sys
import time

import numpy as np
from mpi4py import MPI

from biofilm import validate
from biofilm.files import atomic_open

__all__ = ["default_x", "fem_path", "asymptotic_fit", "asymptote", "build_table", "write_csv",
           "extrapolation_weights", "extrapolate", "incompressibility_measure", "path_tasks", "path_points",
           "run_path", "path_cost", "schedule",
           "build_extrapolated_table", "large_x_asymptotics", "asymptote_error",
           "extend_with_asymptote", "extrapolated_header"]

COLUMNS = ["x", "f", "p", "F", "h", "err_f", "err_p", "err_F", "err_h", "f_coarse", "newton_iterations",
           "source"]
ORDER = 2  # observed convergence order of f (docs/energy-function.md)


def default_x(x_min=1e-4, x_max=1e3, n=43):
    """Log-spaced table abscissae (43 points = 6 a decade over [1e-4, 1e3])."""
    x_min = validate.positive("x-min", x_min)
    x_max = validate.positive("x-max", x_max)
    n = validate.integer("n", n, minimum=2)
    if x_max <= x_min:
        raise ValueError(f"x-max must be > x-min, got {x_max!r} <= {x_min!r}")
    return np.logspace(np.log10(x_min), np.log10(x_max), n)


def fem_path(xs, level, nu=0.5, R_out=None, comm=MPI.COMM_SELF, progress=None, start=None,
             cells_per_quarter=None, xi_cells=None, pressure="continuous", measure=None,
             bubble=False, factorization="lu"):
    """Solve along the sorted x values on one level; stop at the first x the FEM cannot reach.

    With ``start``, the volume is first walked (adaptively, recording nothing) to ``start``: this is
    how a rank takes up a chunk of the table in the middle of the path. ``cells_per_quarter``,
    ``xi_cells``, ``pressure`` and ``bubble`` select the mesh family and element (defaults: those of
    :class:`continuum.fem.blister.Blister`); ``measure(problem)``, if given, returns a dict of extra
    values recorded with each row.

    Returns
    -------
    rows : list of dict
        x, f, p, F, h, dp (= f''), newton_iterations for each reached x.
    failure : dict or None
        The step, reason and residual history of the failure, if any.
    """
    from continuum.fem.blister import Blister, DEFAULT_R_OUT, CELLS_PER_QUARTER
    from biofilm.errors import ConvergenceError

    problem = Blister(level=level, nu=nu, R_out=R_out or DEFAULT_R_OUT, comm=comm,
                      cells_per_quarter=cells_per_quarter or CELLS_PER_QUARTER, xi_cells=xi_cells,
                      pressure=pressure, bubble=bubble, factorization=factorization)
    rows, failure = [], None
    measure = measure(problem) if measure is not None else None
    try:
        if start is not None:
            problem.solve_to(float(start))
        for x in np.sort(np.asarray(xs, dtype=float)):
            try:
                state, events = problem.solve_to(float(x))
            except ConvergenceError as exc:
                failure = {"x": float(x), "level": level, "cells_per_quarter": cells_per_quarter,
                           "reason": str(exc), "step": exc.step,
                           "history": [list(map(float, h)) for h in exc.history]}
                break
            row = {"x": float(x), "f": state.f, "p": state.p, "F": state.F, "h": state.h,
                   "dp": state.dp, "newton_iterations": state.newton_iterations,
                   "cutbacks": len(events)}
            if measure is not None:
                row.update(measure())
            rows.append(row)
            if progress is not None:
                progress.update(1)
    finally:
        problem.destroy()
    return rows, failure


def asymptotic_fit(x, f, x_fit_min=10.0):
    """Least-squares fit of f = p_inf x - 2 c x^(1/2) + d to the points with x >= x_fit_min."""
    x, f = np.asarray(x), np.asarray(f)
    keep = x >= x_fit_min
    if keep.sum() < 4:
        raise ValueError("the asymptotic fit needs at least four FEM points with x >= 10")
    A = np.column_stack([x[keep], -2 * np.sqrt(x[keep]), np.ones(keep.sum())])
    (p_inf, c, d), *_ = np.linalg.lstsq(A, f[keep], rcond=None)
    return {"p_inf": float(p_inf), "c": float(c), "d": float(d)}


def asymptote(x, fit):
    """f, p, F of the large-x asymptote ``fit`` at x."""
    x = np.asarray(x, dtype=float)
    f = fit["p_inf"] * x - 2 * fit["c"] * np.sqrt(x) + fit["d"]
    p = fit["p_inf"] - fit["c"] / np.sqrt(x)
    return f, p, x * p - f


def build_table(xs, levels=(0, 1), nu=0.5, R_out=None, comm=MPI.COMM_WORLD, show_progress=True):
    """Compute the table rows (on rank 0; None elsewhere) and a summary dict.

    Each level's x points are cut into ``comm.size`` contiguous chunks; rank k solves chunk k of every
    level, serially, walking the volume from zero to the start of its chunk first.
    """
    validate.integer("levels", len(levels), minimum=2)
    xs = np.sort(np.asarray(xs, dtype=float))
    chunks = [c for c in np.array_split(xs, comm.size)]
    mine = chunks[comm.rank]
    progress = None
    if show_progress and comm.rank == 0:
        from tqdm import tqdm

        progress = tqdm(total=len(mine) * len(levels), desc="f-table", unit="pt", file=sys.stderr)
    t0 = time.perf_counter()
    results = {}
    for lv in levels:
        if len(mine):
            start = None if comm.rank == 0 else float(mine[0])
            results[lv] = fem_path(mine, lv, nu=nu, R_out=R_out, progress=progress, start=start)
        else:
            results[lv] = ([], None)
    if progress is not None:
        progress.close()
    gathered = comm.gather(results, root=0)
    if comm.rank != 0:
        return None, None
    by_level = {}
    for lv in levels:
        rows, failure = [], None
        for part in gathered:  # ranks in order = chunks in order of x
            part_rows, part_failure = part[lv]
            if failure is None:
                rows.extend(part_rows)
                failure = part_failure
        by_level[lv] = (rows, failure)
    fine, coarse = max(levels), sorted(levels)[-2]
    rows_f, fail_f = by_level[fine]
    rows_c, fail_c = by_level[coarse]
    n_fem = min(len(rows_f), len(rows_c))
    table = []
    for rf, rc in zip(rows_f[:n_fem], rows_c[:n_fem]):
        scale = 2**ORDER - 1
        table.append({"x": rf["x"], "f": rf["f"], "p": rf["p"], "F": rf["F"], "h": rf["h"],
                      "err_f": abs(rf["f"] - rc["f"]) / scale, "err_p": abs(rf["p"] - rc["p"]) / scale,
                      "err_F": abs(rf["F"] - rc["F"]) / scale,
                      "err_h": abs(rf["h"] - rc["h"]) / scale, "f_coarse": rc["f"],
                      "newton_iterations": rf["newton_iterations"], "source": "fem"})
    summary = {"levels": list(levels), "nu": nu, "fem_points": n_fem, "points": len(xs),
               "x_fem_max": table[-1]["x"] if table else None, "seconds": time.perf_counter() - t0,
               "failures": [f for f in (fail_f, fail_c) if f], "mpi_ranks": comm.size}
    if n_fem < len(xs):
        _extend_with_fit(table, xs[n_fem:], summary)
    return table, summary


def _extend_with_fit(table, x_missing, summary):
    x = np.array([r["x"] for r in table])
    f = np.array([r["f"] for r in table])
    h = np.array([r["h"] for r in table])
    if x.size == 0 or x.max() < 100:
        raise ValueError(f"the FEM reached only x = {x.max() if x.size else 0:g} (< 100); "
                         f"see failures: {summary['failures'][:1]}")
    fit = asymptotic_fit(x, f)
    held_out = asymptotic_fit(x[:-3], f[:-3])
    log_h = np.polyfit(np.log(x[x >= 10]), np.log(h[x >= 10]), 1)
    fa, pa, Fa = asymptote(x_missing, fit)
    fb, _, _ = asymptote(x_missing, held_out)
    for xi, fi, pi, Fi, fbi in zip(x_missing, fa, pa, Fa, fb):
        table.append({"x": float(xi), "f": float(fi), "p": float(pi), "F": float(Fi),
                      "h": float(np.exp(np.polyval(log_h, np.log(xi)))),
                      "err_f": float(abs(fi - fbi)), "err_p": np.nan, "err_F": np.nan, "err_h": np.nan,
                      "f_coarse": np.nan, "newton_iterations": 0, "source": "fit"})
    summary["asymptotic_fit"] = fit


def write_csv(path, table, header_lines, columns=None):
    """Write the table to ``path`` atomically (:func:`biofilm.files.atomic_open`)."""
    COLUMNS_ = columns or COLUMNS
    buffer = io.StringIO()
    for line in header_lines:
        buffer.write(f"# {line}\n")
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS_, lineterminator="\n")
    writer.writeheader()
    for row in table:
        writer.writerow({k: (repr(float(row[k])) if isinstance(row[k], (float, np.floating)) else row[k])
                         for k in COLUMNS_})
    with atomic_open(path, "w") as fh:
        fh.write(buffer.getvalue())


# ------------------------------------------------------------------------------------------------
# Extrapolated table (the shipped default): several Taylor-Hood meshes of one similar family
# ------------------------------------------------------------------------------------------------
#: Element pair and cells a quarter (eta in [0, pi/2]) of the meshes whose values are extrapolated to
#: zero cell size (docs/benchmarks.md: the Pareto front). P2 enriched with the cubic bubble and a
#: discontinuous P1 pressure is stable on these meshes (8 ... 24 cells) to x = 1000; Taylor-Hood stops
#: at the crack-tip instability beyond 9 cells. Five meshes are what 2 cores finish in 2.2 minutes.
ELEMENT = "p2+p1disc"
CELLS = (8, 10, 12, 16, 20)
#: Meshes of the crack-tip transition x <= NEAR_X_MAX, where 8 and 10 cells are not yet in the
#: asymptotic range: the spread of the models on CELLS reached 2.2e-4 ... 3.2e-4 of f at x = 0.2 ... 0.5,
#: on NEAR_CELLS it is <= 1.8e-4 (at most 2.9e-5 from the extrapolation of 12 ... 32 cells). Their
#: paths stop at NEAR_X_MAX, where the two sets agree to 3e-5 of f; the 24- and 28-cell paths to x = 2
#: cost ~45 s of one core, a quarter of what they would cost to x = 1000.
NEAR_CELLS = (12, 16, 20, 24, 28)
NEAR_X_MAX = 2.0
#: Cells a quarter of the (cheap) mesh that estimates the truncation correction.
TRUNCATION_CELLS = 4
#: R_out = cosh(QUARTERS pi / 2) with QUARTERS * n cells along xi: square cells for every n, so the
#: meshes are similar near the tip (R_out = 267.7 r_b for 4).
QUARTERS = 4
#: A cheap mesh is also solved at every QUARTERS up to this one to correct the truncation.
TRUNCATION_QUARTERS = (6,)
#: Least-squares models f(n) = f0 + sum_k a_k n^-k: (powers, which meshes); the first is the value,
#: the others bound its error (their largest deviation is err_disc).
MODELS = (((2, 3), slice(None)), ((2, 3), slice(1, None)), ((2, 3), slice(2, None)),
          ((2, 3, 4), slice(None)), ((2,), slice(-2, None)))
PER_DECADE = 10
#: Factorisation of the table's paths: MUMPS LDL^T of the symmetric tangent, 28 % faster than LU.
FACTORIZATION = "ldlt"
#: Element pairs a table can use: Blister keyword arguments.
ELEMENTS = {"taylor-hood": {"pressure": "continuous", "bubble": False},
            "p2+p1disc": {"pressure": "dg1", "bubble": True},
            "p2p1disc": {"pressure": "dg1", "bubble": False}}
#: Three-mesh windows f = f0 + a n^-2, added to the models where the finest mesh is not in the
#: asymptotic range (its iso_gap, see :func:`incompressibility_measure`, exceeds ISO_GAP_LIMIT of f).
WINDOWS = 3
ISO_GAP_LIMIT = 2e-3
QUANTITIES = ("f", "p", "F", "h", "dp")
EXTRAPOLATED_COLUMNS = ["x", "f", "p", "F", "h", "dp", "err_f", "err_disc", "err_trunc", "err_incomp",
                        "err_p", "err_F", "err_h", "f_mesh", "newton_iterations", "source"]


def extrapolation_weights(cells, powers):
    """Weights w with f0 = w . f(cells) for the least-squares fit f = f0 + sum_k a_k n^-k."""
    h = 1.0 / np.asarray(cells, dtype=float)
    A = np.column_stack([np.ones_like(h)] + [h**q for q in powers])
    if A.shape[0] < A.shape[1]:
        return None
    return np.linalg.pinv(A)[0]


def extrapolate(cells, values, windows=False):
    """(value, spread) of the zero-cell-size limit from values on meshes ``cells`` (one x).

    The value is the first of :data:`MODELS`; the spread is the largest deviation of the others that
    have enough meshes (with ``windows``, also of the fits f0 + a n^-2 through every :data:`WINDOWS`
    consecutive meshes). Returns (nan, nan) with fewer than four meshes.
    """
    cells, values = list(cells), np.asarray(values, dtype=float)
    if len(cells) < 4:
        return math.nan, math.nan
    models = list(MODELS)
    if windows:
        models += [((2,), slice(k, k + WINDOWS)) for k in range(len(cells) - WINDOWS + 1)]
    estimates = []
    for powers, pick in models:
        sub = cells[pick]
        w = extrapolation_weights(sub, powers)
        if w is not None and len(sub) > len(powers):
            estimates.append(float(w @ values[pick]))
    return estimates[0], max(abs(e - estimates[0]) for e in estimates[1:])


def incompressibility_measure(problem):
    """A function returning {"dV_gel", "iso_gap"} for the problem's current solution.

    ``dV_gel`` = int (J - 1) 2 pi R dA, the net volume the discrete gel gains although the material is
    incompressible. The far boundary is traction-free, so the gel makes room for the cavity volume V by
    moving that boundary out by V - dV_gel instead of V: the deformation is, to first order, that of a
    cavity of volume V - dV_gel, and the energy is off by about p dV_gel (this is ``err_incomp``).
    (Taylor-Hood's continuous pressure contains the constants, so int ln J = 0 and dV_gel is of second
    order in the local violation.)

    ``iso_gap`` = int [W - W_iso] 2 pi R dA, W = mu/2 (I1 - 3 - 2 ln J) (the energy the table uses) and
    W_iso = mu/2 (J^(-2/3) I1 - 3): two stored energies that agree on every isochoric deformation. It
    measures the local violation of J = 1 weighted by the strain; it is a diagnostic of the tip
    (it reaches the size of U itself on the finest meshes for x in 0.3 ... 0.8, where those meshes
    approach the crack-tip instability), not an error bar. Written as
    -mu/2 [(I1 - 3) e + 3 (e - a)], a = -2/3 ln J, e = exp(a) - 1, with a series for small a so that
    nothing of size 1 is subtracted.
    """
    import ufl
    from continuum.fem import _dolfinx as dfx
    from continuum.fem.materials import displacement_gradient, invariants

    u, _ = ufl.split(problem.w)
    R = ufl.SpatialCoordinate(problem.mesh)[0]
    H = displacement_gradient(u, R)
    I1_minus_3, lnJ = invariants(H)
    trH = ufl.tr(H)
    J_minus_1 = trH + 0.5 * (trH**2 - ufl.tr(H * H)) + ufl.det(H)
    a = -2.0 / 3.0 * lnJ
    series = a * a / 2 + a**3 / 6 + a**4 / 24  # exp(a) - 1 - a
    g = ufl.conditional(ufl.lt(abs(a), 1e-3), series, ufl.exp(a) - 1 - a)
    density = -0.5 * (I1_minus_3 * (a + g) + 3 * g)
    dx = ufl.dx(metadata={"quadrature_degree": 4})
    forms = {"iso_gap": dfx.form(density * 2 * math.pi * R * dx),
             "dV_gel": dfx.form(J_minus_1 * 2 * math.pi * R * dx)}
    return lambda: {k: dfx.assemble_scalar(problem.mesh, form) for k, form in forms.items()}


def path_tasks(cells=CELLS, quarters=QUARTERS, truncation=TRUNCATION_QUARTERS,
               truncation_cells=TRUNCATION_CELLS, near_cells=()):
    """The volume paths of an extrapolated table: (cells a quarter, quarters along xi)."""
    tasks = [(n, quarters) for n in sorted(set(cells) | set(near_cells))]
    tasks += [(truncation_cells, m) for m in range(quarters, max(truncation) + 1)
              if (truncation_cells, m) not in tasks]
    return tasks


def path_points(xs, tasks, short, quarters=QUARTERS, near_x_max=NEAR_X_MAX, nu=0.5, element=ELEMENT):
    """One JSON-serialisable dict per path of ``tasks`` (the input of :func:`run_path`), longest first.

    ``short`` are the paths that stop at ``near_x_max``; ``xs`` the sorted table abscissae.
    """
    xs = [float(x) for x in np.sort(np.asarray(xs, dtype=float))]
    cost = {t: path_cost(t, short) for t in tasks}
    return [{"n": int(n), "m": int(m), "xs": [x for x in xs if x <= near_x_max] if (n, m) in short else xs,
             "measure": m == quarters, "nu": float(nu), "element": element}
            for n, m in sorted(tasks, key=lambda t: -cost[t])]


def run_path(point, progress=None):
    """Walk one mesh's path (a dict of :func:`path_points`); {n, m, rows, failure, seconds}.

    Module-level and with a JSON-serialisable argument and result, so any engine can run it (a rank of
    :func:`build_extrapolated_table`, a worker of :func:`biofilm.sweep.run_sweep`).
    """
    from meshes.blister import square_R_out

    t0 = time.perf_counter()
    n, m = int(point["n"]), int(point["m"])
    rows, failure = fem_path(point["xs"], 0, nu=point["nu"], R_out=square_R_out(m), cells_per_quarter=n,
                             xi_cells=m * n, progress=progress,
                             measure=incompressibility_measure if point["measure"] else None,
                             factorization=FACTORIZATION, **ELEMENTS[point["element"]])
    return {"n": n, "m": m, "rows": rows, "failure": failure, "seconds": time.perf_counter() - t0}


#: Cost of a path that stops at NEAR_X_MAX relative to a whole one (20 cells: 8.7 s of 40 s).
NEAR_PATH_COST = 0.22


def path_cost(task, short=()):
    """Estimated cost of a path (n cells a quarter, m quarters): n^2.2 m (see :func:`schedule`)."""
    return task[0] ** 2.2 * task[1] * (NEAR_PATH_COST if task in short else 1.0)


# The schedule against biofilm.sweep's runner on the same paths (issue 17): `python -m
# benchmarks.f_table_engines` (the default table's 10 paths; this schedule under `mpirun -n 2` against
# run_sweep under `mpirun -n 3 python -m mpi4py.futures`, 2 workers + the manager, end to end, rows byte
# for byte equal), machine C (2-core AMD EPYC VM shared with other jobs), 2026-12-17:
#   mpirun's default binding, 2 samples, load 8.1-9.6: this schedule 156.4 s, 156.3 s; runner 255.2 s, 255.3 s
#   3rd sample, default binding, load 1.9-3.2 (one other job on a core): 117.3 s against 211.4 s
#   both bound to cores (--bind core), load 5.6-8.4: 150.0 s against 163.7 s
#   neither bound (--bind none), load 7.9 falling to 3.9: 181.7 s against 155.8 s
# Kept: as launched (`mpirun -n 2 biofilm f-table` against `mpirun -n 3 python -m mpi4py.futures ...`) it is
# faster. It knows the costs up front and its longest-first split is within 1 % of half the estimated total (so a
# dynamic queue has nothing to balance), it has no manager process, and mpirun binds its 2 ranks to the
# 2 cores, whereas 3 ranks on 2 cores run unbound (oversubscribed); with the same binding the two are
# within the noise of the shared machine.
def schedule(tasks, size, short=()):
    """Longest-first assignment of the paths to ``size`` ranks (``short``: paths to NEAR_X_MAX).

    Cost of a path ~ n^2.2 m: measured path times on P2+/P1disc (8 ... 20 cells a quarter, m = 4)
    grow like n^2.1 (dofs like n^2 m, plus more Newton iterations on finer meshes).
    """
    loads, owner = [0.0] * size, {}
    cost = {t: path_cost(t, short) for t in tasks}
    for task in sorted(tasks, key=lambda t: -cost[t]):
        k = int(np.argmin(loads))
        owner[task] = k
        loads[k] += cost[task]
    return owner


def build_extrapolated_table(xs, cells=CELLS, quarters=QUARTERS, truncation=TRUNCATION_QUARTERS,
                             nu=0.5, comm=MPI.COMM_WORLD, show_progress=True, element=None,
                             truncation_cells=TRUNCATION_CELLS, near_cells=None,
                             near_x_max=NEAR_X_MAX, run_paths=None):
    """Rows (on rank 0; None elsewhere) and a summary of the extrapolated table.

    Every mesh of ``cells`` is walked once through all x (one path, serial, on one rank; the paths are
    spread over the ranks longest first); the meshes of ``near_cells`` that are not in ``cells`` only
    up to ``near_x_max``, and x <= near_x_max is extrapolated from ``near_cells`` (empty: from
    ``cells`` everywhere; None: :data:`NEAR_CELLS` with the default ``cells``, else empty). At each x: f, p, F, h, dp are extrapolated to zero cell size
    (:func:`extrapolate`; err_disc is the spread of the models); the truncation at R_out is corrected
    by the ``truncation_cells`` mesh's difference between ``quarters`` and ``max(truncation)`` quarters
    (solved at every quarter in between; err_trunc is the geometric remainder beyond the largest, see
    :func:`_truncation`); err_incomp is p |dV_gel| of the finest mesh
    (:func:`incompressibility_measure`); at nu < 1/2 the gel is compressible, err_incomp is 0 and
    the windows of :func:`extrapolate` are not used. err_f is their root sum of squares.

    ``run_paths``, if given, is a function that computes a list of :func:`path_points` (each by
    :func:`run_path`, in any order and on any engine) and returns their results; then ``comm`` is not
    used and the table is returned on the calling process.
    """
    from meshes.blister import square_R_out

    element = element or ELEMENT
    if element not in ELEMENTS:
        raise ValueError(f"element must be one of {', '.join(ELEMENTS)}, got {element!r}")
    xs = np.sort(np.asarray(xs, dtype=float))
    cells = tuple(sorted(int(n) for n in cells))
    if len(cells) < 4:
        raise ValueError(f"the extrapolation needs at least four meshes, got cells {cells}")
    if near_cells is None:
        near_cells = NEAR_CELLS if cells == tuple(sorted(CELLS)) else ()
    near_cells = tuple(sorted(int(n) for n in near_cells))
    if near_cells and len(near_cells) < 4:
        raise ValueError(f"the extrapolation needs at least four meshes, got near cells {near_cells}")
    near_x_max = validate.finite("near-x-max", near_x_max) if near_cells else -math.inf
    tasks = path_tasks(cells, quarters, truncation, truncation_cells, near_cells)
    short = {(n, quarters) for n in near_cells if n not in cells}
    points = path_points(xs, tasks, short, quarters, near_x_max, nu, element)
    t0 = time.perf_counter()
    if run_paths is not None:
        # another engine (e.g. biofilm.sweep, benchmarks/f_table_engines.py) runs the same points
        paths = {(r["n"], r["m"]): (r["rows"], r["failure"], r["seconds"])
                 for r in run_paths(points)}
    else:
        owner = schedule(tasks, comm.size, short)
        mine = [p for p in points if owner[(p["n"], p["m"])] == comm.rank]
        progress = None
        if show_progress and comm.rank == 0:
            from tqdm import tqdm

            progress = tqdm(total=sum(len(p["xs"]) for p in mine), desc="f-table", unit="pt",
                            file=sys.stderr)
        results = {}
        for p in mine:
            r = run_path(p, progress=progress)
            results[(r["n"], r["m"])] = (r["rows"], r["failure"], r["seconds"])
        if progress is not None:
            progress.close()
        gathered = comm.gather(results, root=0)
        if comm.rank != 0:
            return None, None
        paths = {}
        for part in gathered:
            paths.update(part)
    by_x = {key: {r["x"]: r for r in rows} for key, (rows, _, _) in paths.items()}
    radii = list(range(quarters, max(truncation) + 1))
    table = []
    for x in xs:
        family = near_cells if x <= near_x_max else cells
        have = [n for n in family if x in by_x[(n, quarters)]]
        if len(have) < 4 or len(have) < len(family) - 1 or have[-1] != family[-1]:
            break  # more than one mesh or the finest missing: no extrapolated FEM value from here on
        row = {"x": float(x), "source": "fem"}
        finest = by_x[(have[-1], quarters)][x]
        # iso_gap and dV_gel measure J != 1: a defect of the incompressible gel, the physics of a
        # compressible one (nu < 1/2), where neither is an error
        incompressible = nu == 0.5
        windows = incompressible and abs(finest["iso_gap"]) > ISO_GAP_LIMIT * abs(finest["f"])
        for q in QUANTITIES:
            row[q], row["spread_" + q] = extrapolate(have, [by_x[(n, quarters)][x][q] for n in have],
                                                     windows)
            corr, rest = _truncation(by_x, truncation_cells, quarters, radii, x, q)
            row[q] += corr
            row["trunc_" + q] = rest
            row["corr_" + q] = corr
        row["err_disc"] = row["spread_f"]
        row["err_trunc"] = row["trunc_f"]
        row["iso_gap"] = finest["iso_gap"]
        row["dV_gel"] = finest["dV_gel"]
        # energy of the finest mesh's gel-volume defect: a bound for what of it the extrapolation leaves
        row["err_incomp"] = abs(finest["p"] * finest["dV_gel"]) if incompressible else 0.0
        row["err_f"] = math.sqrt(row["err_disc"]**2 + row["err_trunc"]**2 + row["err_incomp"]**2)
        for q in ("p", "F", "h"):
            row["err_" + q] = row["spread_" + q] + row["trunc_" + q]
        row["f_mesh"] = finest["f"]
        row["newton_iterations"] = finest["newton_iterations"]
        table.append(row)
    failures = [dict(f, quarters=key[1]) for key, (_, f, _) in paths.items() if f]
    summary = {"method": "extrapolated", "element": element, "cells": list(cells),
               "near_cells": list(near_cells), "near_x_max": near_x_max if near_cells else None,
               "truncation_cells": truncation_cells, "quarters": quarters,
               "R_out": square_R_out(quarters), "truncation_quarters": list(truncation), "nu": nu,
               "fem_points": len(table), "points": len(xs),
               "x_fem_max": table[-1]["x"] if table else None, "seconds": time.perf_counter() - t0,
               "path_seconds": {f"{n}x{m}": round(s, 2) for (n, m), (_, _, s) in paths.items()},
               "failures": failures, "mpi_ranks": comm.size}
    if table:
        summary["max_rel_err_f_fem"] = max(r["err_f"] / r["f"] for r in table)
        summary["asymptotics"] = large_x_asymptotics(table, paths, cells, quarters)
    if len(table) < len(xs):
        _extend_with_fit(table, xs[len(table):], summary)
    return table, summary


def _truncation(by_x, n, quarters, radii, x, q):
    """(correction, remaining error) of the truncation at R_out for quantity q at x.

    ``radii`` are the quarters >= ``quarters`` solved on the ``n``-cell mesh, sorted. The correction
    takes q from R_out = cosh(quarters pi/2) to the largest radius; the remaining error is the
    geometric remainder beyond it, with the ratio of the last two differences (or the last difference
    itself when only two radii are there).
    """
    have = [m for m in radii if x in by_x.get((n, m), {})]
    if len(have) < 2 or have[0] != quarters:
        return 0.0, math.nan
    v = [by_x[(n, m)][x][q] for m in have]
    corr = v[-1] - v[0]
    last = abs(v[-1] - v[-2])
    if len(v) < 3 or v[-2] == v[-3]:
        return corr, last
    ratio = last / abs(v[-2] - v[-3])
    return corr, (last * ratio / (1 - ratio) if ratio < 0.5 else last)


#: Fit ranges [x_lo, x_max of the table] of the large-x asymptote f = p_inf x - 2 c x^(1/2) + d.
ASYMPTOTIC_RANGES = (10.0, 30.0, 100.0)


def large_x_asymptotics(table, paths=None, cells=(), quarters=QUARTERS):
    """Fits of f = p_inf x - 2 c x^(1/2) + d over several ranges and data sets, with uncertainties.

    Data sets: the extrapolated table and, when ``paths`` are given, the three finest meshes on their
    own (with the table's truncation correction). The central fit is the extrapolated table over
    [30, x_max]; each parameter's uncertainty is the largest deviation of any other fit. The
    extrapolation error of f beyond the table is the largest deviation of the fitted forms there
    (:func:`asymptote_error`).
    """
    x = np.array([r["x"] for r in table])
    datasets = {"extrapolated": np.array([r["f"] for r in table])}
    if paths:
        correction = np.array([r.get("corr_f", 0.0) for r in table])  # truncation at R_out
        for n in cells[-3:]:
            rows = {r["x"]: r for r in paths[(n, quarters)][0]}
            if all(xi in rows for xi in x):
                datasets[f"{n} cells"] = np.array([rows[xi]["f"] for xi in x]) + correction
    fits = []
    for name, f in datasets.items():
        for lo in ASYMPTOTIC_RANGES:
            if (x >= lo).sum() >= 4:
                fit = asymptotic_fit(x, f, x_fit_min=lo)
                fit.update(data=name, x_lo=lo, x_hi=float(x.max()))
                fits.append(fit)
    if not fits:
        return None
    central = next((f for f in fits if f["data"] == "extrapolated" and f["x_lo"] == 30.0), fits[0])
    result = {k: central[k] for k in ("p_inf", "c", "d")}
    for k in ("p_inf", "c", "d"):
        result["err_" + k] = max(abs(f[k] - central[k]) for f in fits)
    result["fits"] = fits
    result["x_fem_max"] = float(x.max())
    return result


def asymptote_error(x, asymptotics):
    """Extrapolation error of the central asymptote at x: largest deviation of the other fits."""
    x = np.asarray(x, dtype=float)
    central, _, _ = asymptote(x, asymptotics)
    return np.max([np.abs(asymptote(x, f)[0] - central) for f in asymptotics["fits"]], axis=0)


def extend_with_asymptote(table, asymptotics, x_to, per_decade=PER_DECADE):
    """Append rows (source=asymptote) of the central large-x fit from beyond the table to ``x_to``.

    err_f there is the spread of the fits (:func:`asymptote_error`) plus the relative error of the
    last FEM row carried along; h continues the power law of the last decade.
    """
    last = table[-1]
    x0 = last["x"]
    k = max(1, int(round(per_decade * math.log10(x_to / x0))))
    xs = x0 * 10 ** (np.arange(1, k + 1) / per_decade)
    f, p, F = asymptote(xs, asymptotics)
    fem = [r for r in table if r["source"] == "fem" and r["x"] >= x0 / 10]
    slope_h = np.polyfit(np.log([r["x"] for r in fem]), np.log([r["h"] for r in fem]), 1)[0]
    spread = asymptote_error(xs, asymptotics)
    rel_f = last["err_f"] / last["f"]
    for xi, fi, pi_, Fi, si in zip(xs, f, p, F, spread):
        table.append({"x": float(xi), "f": float(fi), "p": float(pi_), "F": float(Fi),
                      "h": float(last["h"] * (xi / x0) ** slope_h), "dp": 0.5 * asymptotics["c"] * xi**-1.5,
                      "err_f": float(si + rel_f * fi), "err_disc": math.nan, "err_trunc": math.nan,
                      "err_incomp": math.nan, "err_p": math.nan, "err_F": math.nan, "err_h": math.nan,
                      "f_mesh": math.nan, "newton_iterations": 0, "source": "asymptote"})


def extrapolated_header(summary, nu, command):
    """The ``#`` lines of an extrapolated table: what each column is, the asymptote, the command."""
    cells = ",".join(map(str, summary["cells"]))
    lines = [
        f"f(x) = U_e / (mu r_b^3) of the volume-controlled neo-Hookean blister (eq. 7), nu = {nu}",
        "p = f'(x) (pressure / mu), F = x f' - f, h = apex height / r_b, dp = f''(x)",
        f"source=fem: {summary['element']} on square-cell meshes with {cells} cells a quarter, "
        f"R_out = cosh({summary['quarters']} pi/2) = {summary['R_out']:.2f} r_b, extrapolated to zero "
        "cell size and corrected for the truncation"
        + (f"; x <= {summary['near_x_max']:g} from {','.join(map(str, summary['near_cells']))} cells"
           if summary.get("near_cells") else ""),
        "err_disc = spread of the extrapolation models; err_trunc = remainder of the truncation "
        "correction; "
        + ("err_incomp = p |int (J - 1) dV| of the finest mesh" if nu == 0.5 else
           "err_incomp = 0 (a compressible gel: J != 1 is its physics, not an error)")
        + "; err_f = their root sum of squares; f_mesh = f on the finest mesh",
    ]
    asym = summary.get("asymptotics")
    if asym:
        ranges = ", ".join(f"{lo:g}" for lo in ASYMPTOTIC_RANGES)
        lines.append(
            f"asymptote f = p_inf x - 2 c x^(1/2) + d: p_inf={asym['p_inf']!r} c={asym['c']!r} "
            f"d={asym['d']!r} err_p_inf={asym['err_p_inf']!r} err_c={asym['err_c']!r} "
            f"err_d={asym['err_d']!r} (fits over x >= {ranges} to {asym['x_fem_max']:g} of the "
            "extrapolated table and of the three finest meshes; source=asymptote rows use it)")
    lines.append(f"made by: {command}")
    return lines
