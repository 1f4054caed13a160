"""Runtime against achieved error of the energy function f(x) for the element/mesh choices tried.

Every mesh is walked once through the shipped grid (71 points, x = 1e-4 ... 1e3) on square-cell meshes
(R_out = cosh(2 pi) = 267.7 r_b, 4 n cells along xi), one path per process, and its wall time recorded.
A *setting* is a set of meshes of one element family and how they are combined: a single mesh, or the
extrapolation of the shipped table (continuum.fem.table.extrapolate). For each setting:

* runtime: the serial sum of its paths and the wall time on 2 ranks (longest-first schedule of its
  paths, as ``mpirun -n 2 biofilm f-table`` does);
* achieved error at x = 1e-4 against the exact small-x limit f = 3/4 x^2 (with the O(x) term, -0.049 x
  in f/x^2, taken from the reference);
* largest deviation over all 71 points from the reference (the finest setting, P2+/P1disc on
  8..24 cells, extrapolated; 0 for itself), and the setting's own largest error bar.

Prints a Markdown table, marks the Pareto front (no other setting is both faster on 2 ranks and more
accurate), and writes out/f_runtime_vs_error.png. Takes about 10 minutes on 2 cores.

    python -m benchmarks.f_runtime_vs_error        (from the repository root)
"""

import json
import os
import subprocess
import sys

import numpy as np

from continuum.fem.table import schedule, extrapolate, default_x

FAMILIES = {"TH": "taylor-hood", "P2+/P1disc": "p2+p1disc", "P2/P1disc": "p2p1disc"}
PATHS = {"TH": (4, 5, 6, 7, 8, 9), "P2+/P1disc": (8, 10, 12, 16, 20, 24), "P2/P1disc": (16, 24, 32)}
# (label, family, cells, how): how = "single", "extrapolated" or ("richardson", order)
SETTINGS = [
    ("TH 8 cells (old default level 1)", "TH", (8,), "single"),
    ("TH 4, 8 Richardson q=2 (old shipped table, square cells)", "TH", (4, 8), ("richardson", 2.0)),
    ("TH 4..9 extrapolated", "TH", (4, 5, 6, 7, 8, 9), "extrapolated"),
    ("P2/P1disc 32 cells", "P2/P1disc", (32,), "single"),
    ("P2/P1disc 24, 32 Richardson q=1.8", "P2/P1disc", (24, 32), ("richardson", 1.8)),
    ("P2+/P1disc 16 cells", "P2+/P1disc", (16,), "single"),
    ("P2+/P1disc 24 cells", "P2+/P1disc", (24,), "single"),
    ("P2+/P1disc 8, 10, 12, 16 extrapolated", "P2+/P1disc", (8, 10, 12, 16), "extrapolated"),
    ("P2+/P1disc 8, 10, 12, 16, 20 extrapolated (shipped)", "P2+/P1disc", (8, 10, 12, 16, 20),
     "extrapolated"),
    ("P2+/P1disc 8..24 extrapolated (reference)", "P2+/P1disc", (8, 10, 12, 16, 20, 24),
     "extrapolated"),
]
REFERENCE = SETTINGS[-1][0]
CACHE = os.path.join("out", "f_runtime_vs_error")


def one_path(family, n, x_max=None):
    """Run (or reuse) one path in a fresh process; return {"seconds", "x", "f", "reached"}.

    With ``x_max`` the path stops at the last of the 71 table points <= x_max.
    """
    os.makedirs(CACHE, exist_ok=True)
    suffix = "" if x_max is None else f"-to{x_max:g}"
    path = os.path.join(CACHE, f"{FAMILIES[family]}-{n}{suffix}.json")
    xs = "np.logspace(-4, 3, 71)" + ("" if x_max is None else f"[np.logspace(-4, 3, 71) <= {x_max!r}]")
    if not os.path.exists(path) or "--fresh" in sys.argv:
        code = ("import json, sys, time; from continuum.fem.table import fem_path, ELEMENTS; "
                "from meshes.blister import square_R_out; import numpy as np; "
                f"t = time.perf_counter(); rows, fail = fem_path({xs}, 0, "
                f"R_out=square_R_out(4), cells_per_quarter={n}, xi_cells={4 * n}, "
                f"**ELEMENTS[{FAMILIES[family]!r}]); "
                "json.dump({'seconds': time.perf_counter() - t, 'x': [r['x'] for r in rows], "
                "'f': [r['f'] for r in rows], 'failure': fail and fail['reason']}, "
                f"open({path!r}, 'w'))")
        subprocess.run([sys.executable, "-c", code], check=True)
    return json.load(open(path))


def combine(how, cells, paths, xs):
    """(f, err) over xs for a setting; nan beyond the reach of any of its meshes."""
    f = np.full(xs.size, np.nan)
    err = np.full(xs.size, np.nan)
    for i, x in enumerate(xs):
        vals = []
        for n in cells:
            p = paths[n]
            if i >= len(p["f"]):
                break
            vals.append(p["f"][i])
        if len(vals) < len(cells):
            continue
        if how == "single":
            f[i], err[i] = vals[0], np.nan
        elif how == "extrapolated":
            f[i], err[i] = extrapolate(list(cells), vals)
        else:
            q = how[1]
            (a, fa), (b, fb) = zip(cells, vals)
            f[i] = fb + (fb - fa) / ((b / a) ** q - 1)
            err[i] = abs(fb - fa) / ((b / a) ** q - 1)
    return f, err


def main():
    print(f"machine load before: {os.getloadavg()}", flush=True)
    xs = default_x(1e-4, 1e3, 71)
    paths = {fam: {n: one_path(fam, n) for n in cells} for fam, cells in PATHS.items()}
    print(f"machine load after the paths: {os.getloadavg()}")
    for fam, by_n in paths.items():
        print(fam, {n: (round(p["seconds"], 1), p["x"][-1] if p["x"] else 0, p["failure"])
                    for n, p in by_n.items()})
    results = {}
    for label, fam, cells, how in SETTINGS:
        f, err = combine(how, cells, paths[fam], xs)
        seconds = {(n, 4): paths[fam][n]["seconds"] for n in cells}
        owner = schedule(list(seconds), 2)
        wall2 = max(sum(s for t, s in seconds.items() if owner[t] == k) for k in (0, 1))
        results[label] = dict(f=f, err=err, serial=sum(seconds.values()), wall2=wall2)
    ref = results[REFERENCE]["f"]
    slope = (ref[1] / xs[1] ** 2 - ref[0] / xs[0] ** 2) / (xs[1] - xs[0])  # O(x) term of f/x^2
    exact0 = (0.75 + slope * xs[0]) * xs[0] ** 2
    rows = []
    for label, r in results.items():
        e0 = abs(r["f"][0] / exact0 - 1)
        dev = np.nanmax(np.abs(r["f"] / ref - 1)) if label != REFERENCE else 0.0
        reach = xs[np.isfinite(r["f"])].max()
        bar = np.nanmax(r["err"] / r["f"]) if np.isfinite(r["err"]).any() else np.nan
        rows.append((label, r["serial"], r["wall2"], e0, dev, bar, reach))
    front = [row for row in rows if not any(o[2] < row[2] and max(o[3], o[4]) < max(row[3], row[4])
                                            for o in rows if o is not row)]
    print(f"\nO(x) term of f/x^2 from the reference: {slope:+.4f} x")
    print("| setting | serial s | 2-rank wall s | error at 1e-4 vs 3/4 x^2 | max deviation from "
          "reference | largest stated err_f/f | reached x | Pareto |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for row in rows:
        label, serial, wall2, e0, dev, bar, reach = row
        print(f"| {label} | {serial:.1f} | {wall2:.1f} | {e0:.1e} | {dev:.1e} | {bar:.1e} | {reach:g} | "
              f"{'yes' if row in front else ''} |")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for row in rows:
        label, _, wall2, e0, dev, _, _ = row
        ax.loglog(wall2, max(e0, dev, 1e-7), "o" if row in front else "x", label=label)
    ax.set_xlabel("wall time on 2 ranks of the 71-point path(s) [s]")
    ax.set_ylabel("max(error at 1e-4, max deviation from reference)")
    ax.legend(fontsize=6)
    os.makedirs("out", exist_ok=True)
    fig.tight_layout()
    fig.savefig("out/f_runtime_vs_error.png", dpi=120)


if __name__ == "__main__":
    main()
