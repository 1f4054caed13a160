"""Tabulate the energy function f(x) by finite elements, with Richardson error bars.

For each refinement level the volume is walked once along a logarithmic path through all table points
(the solution at one x is the initial guess for the next). Two levels give the discretisation error of
the finer one,

    err_f = |f_fine - f_coarse| / (2^q - 1),   q = 2,

the order q being the one measured on these meshes (docs/energy-function.md). Points the FEM cannot
reach are filled from the large-x asymptote f = p_inf x - 2 c x^(1/2) + d (so p = p_inf - c x^(-1/2),
F = c x^(1/2) - d), fitted to the last FEM points and labelled ``source=fit``; its error is estimated by
refitting without the last FEM points.

Under ``mpirun -n K`` the x points are cut into K contiguous chunks, one a rank, each solved serially
(a rank walks the volume from zero to the start of its chunk); rank 0 writes the one CSV, under a
temporary name renamed when complete.
"""

import csv
import io
import os
import sys
import tempfile
import time

import numpy as np
from mpi4py import MPI

from biofilm import validate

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


def fem_path(xs, level, nu=0.5, R_out=None, comm=MPI.COMM_SELF, progress=None, start=None):
    """Solve along the sorted x values on one level; stop at the first x the FEM cannot reach.

    With ``start``, the volume is first walked (adaptively, recording nothing) to ``start``: this is
    how a rank takes up a chunk of the table in the middle of the path.

    Returns
    -------
    rows : list of dict
        x, f, p, F, h, newton_iterations for each reached x.
    failure : dict or None
        The step, reason and residual history of the failure, if any.
    """
    from continuum.blister import Blister, ConvergenceError, DEFAULT_R_OUT

    problem = Blister(level=level, nu=nu, R_out=R_out or DEFAULT_R_OUT, comm=comm)
    rows, failure = [], None
    try:
        if start is not None:
            problem.solve_to(float(start))
        for x in np.sort(np.asarray(xs, dtype=float)):
            try:
                state, events = problem.solve_to(float(x))
            except ConvergenceError as exc:
                failure = {"x": float(x), "level": level, "reason": str(exc), "step": exc.step,
                           "history": [list(map(float, h)) for h in exc.history]}
                break
            rows.append({"x": float(x), "f": state.f, "p": state.p, "F": state.F, "h": state.h,
                         "newton_iterations": state.newton_iterations, "cutbacks": len(events)})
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


def write_csv(path, table, header_lines):
    """Write the table to ``path`` atomically (temporary file in the same directory, then rename)."""
    buffer = io.StringIO()
    for line in header_lines:
        buffer.write(f"# {line}\n")
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in table:
        writer.writerow({k: (repr(float(row[k])) if isinstance(row[k], (float, np.floating)) else row[k])
                         for k in COLUMNS})
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".csv")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(buffer.getvalue())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; the table is data for everyone
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
