"""Independent checks of the shipped table's error bars.

The shipped f (P2+/P1disc, 8..20 cells, extrapolated) is compared at every FEM point with

* the exact small-x limit f = 3/4 x^2 at x = 1e-4 (up to its O(x) term, which is taken from the table's
  first two points and is 6.5e-6 of f there);
* the same family on one more mesh (8..24 cells, extrapolated): not independent, but finer;
* in the crack-tip transition x <= 2 (where the table uses 12..28 cells), the same family on 12..32
  cells, extrapolated;
* Taylor-Hood on 4..9 cells, extrapolated: another element, another pressure space;
* P2/P1disc on 16, 24, 32 cells, Richardson with the order measured from the three (clipped to
  [1.3, 2.2]); its error bar is the change when the order moves by 0.2.

A point *misses* when |table - reference| > err_f + err_reference. Uses the paths cached by
``benchmarks.f_runtime_vs_error`` (runs them if missing; ~10 minutes).

    python -m benchmarks.f_error_bar_check        (from the repository root)
"""

import numpy as np
from scipy.optimize import brentq

from benchmarks.f_runtime_vs_error import one_path
from continuum.model.energy_function import load_default
from continuum.fem.table import CELLS, NEAR_CELLS, NEAR_X_MAX, extrapolate


def dg1_richardson(paths, i):
    (a, fa), (b, fb), (c, fc) = [(n, paths[n]["f"][i]) for n in (16, 24, 32)]
    ratio = (fa - fb) / (fb - fc)

    def g(q):
        return (a**-q - b**-q) / (b**-q - c**-q) - ratio

    try:
        q = brentq(g, 0.5, 4.0)
    except ValueError:
        q = 1.8
    q = min(max(q, 1.3), 2.2)
    value = lambda order: fc + (fc - fb) / ((c / b) ** order - 1)
    return value(q), max(abs(value(q + 0.2) - value(q)), abs(value(q - 0.2) - value(q))), q


def main():
    table = load_default()
    import csv

    with open(table.source) as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    fem = [r for r in rows if r["source"] == "fem"]
    x = np.array([float(r["x"]) for r in fem])
    f = np.array([float(r["f"]) for r in fem])
    err = np.array([float(r["err_f"]) for r in fem])
    corr = f - np.array([float(r["f"]) for r in fem])  # placeholder, replaced below
    p2b = {n: one_path("P2+/P1disc", n) for n in (8, 10, 12, 16, 20, 24)}
    near = dict(p2b)
    near.update({n: one_path("P2+/P1disc", n, x_max=NEAR_X_MAX) for n in (28, 32)})
    th = {n: one_path("TH", n) for n in (4, 5, 6, 7, 8, 9)}
    dg = {n: one_path("P2/P1disc", n) for n in (16, 24, 32)}
    # the table's truncation correction (same R_out for every reference path): f - extrapolated f

    def shipped(i):
        cells = NEAR_CELLS if x[i] <= NEAR_X_MAX else CELLS
        return extrapolate(list(cells), [near[n]["f"][i] for n in cells])[0]

    corr = f - np.array([shipped(i) for i in range(x.size)])
    slope = (f[1] / x[1] ** 2 - f[0] / x[0] ** 2) / (x[1] - x[0])
    exact0 = (0.75 + slope * x[0]) * x[0] ** 2
    print(f"x = 1e-4: table f/x^2 = {f[0] / x[0]**2:.7f}, 3/4 + ({slope:+.4f}) x = "
          f"{exact0 / x[0]**2:.7f}, deviation {(f[0] - exact0) / f[0]:+.1e}, err_f/f "
          f"{err[0] / f[0]:.1e}: {'ok' if abs(f[0] - exact0) <= err[0] else 'MISS'}")
    refs = {}
    for name, paths, cells in (("P2+/P1disc 8..24", p2b, (8, 10, 12, 16, 20, 24)),
                               ("P2+/P1disc 12..32, x <= 2", near, (12, 16, 20, 24, 28, 32)),
                               ("TH 4..9", th, (4, 5, 6, 7, 8, 9))):
        vals = [extrapolate(list(cells), [paths[n]["f"][i] for n in cells])
                if all(i < len(paths[n]["f"]) for n in cells) else (np.nan, np.nan)
                for i in range(x.size)]
        refs[name] = (np.array([v for v, _ in vals]) + corr, np.array([e for _, e in vals]))
    vals = [dg1_richardson(dg, i) for i in range(x.size)]
    refs["P2/P1disc 16,24,32 Richardson"] = (np.array([v for v, _, _ in vals]) + corr,
                                             np.array([e for _, e, _ in vals]))
    print("\n| reference | points | misses | worst (table - ref)/f | at x | its err_f/f | "
          "ref err/f there |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, (ref, ref_err) in refs.items():
        dev = (f - ref) / f
        ok = np.isfinite(ref)
        miss = ok & (np.abs(f - ref) > err + ref_err)
        k = int(np.nanargmax(np.where(ok, np.abs(dev), np.nan)))
        print(f"| {name} | {ok.sum()} | {miss.sum()} | {dev[k]:+.1e} | {x[k]:.3g} | {err[k] / f[k]:.1e} | "
              f"{ref_err[k] / f[k]:.1e} |")
        if miss.any():
            print("|  misses at x = " + ", ".join(f"{xi:.3g}" for xi in x[miss]) + " | | | | | | |")
    print("\n| x | table f/x^2 | err_f/f | P2+ 8..24 | P2+ 12..32 | TH 4..9 | P2/P1disc Richardson |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for i in range(0, x.size, 5):
        print(f"| {x[i]:.3g} | {f[i] / x[i]**2:.7f} | {err[i] / f[i]:.1e} | " + " | ".join(
            f"{(f[i] - ref[i]) / f[i]:+.1e} ± {ref_err[i] / f[i]:.0e}" for ref, ref_err in refs.values()) + " |")


if __name__ == "__main__":
    main()
