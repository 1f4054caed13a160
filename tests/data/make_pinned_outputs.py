"""Pin the package's outputs so that a refactoring can be shown to change none of them.

``python tests/data/make_pinned_outputs.py`` (with the venv's python) writes
``pinned/<stack>.json`` beside this file: the ``--json`` results of a few CLI calls and the forces and
energies of the contact, substrate and gel kernels on fixed configurations. ``tests/test_pinned_outputs.py``
recomputes every entry and asserts bit-for-bit equality (floats are stored with ``repr`` precision, which
round-trips). Bits depend on the numerical stack (numpy, scipy, numba and Python differ between Debian 12
and 13), so each stack has its own pin, named by :func:`stack_key`; a change that is meant to alter a
result regenerates the pin of every stack (on the other release: in its chroot, ``make test-debian13``'s
root file system under ``.cache/``).
"""

import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

HERE = os.path.dirname(os.path.abspath(__file__))


def stack_key():
    """The versions that decide the bits: Python, numpy, scipy, numba."""
    import platform

    import numba
    import scipy

    return (f"python-{platform.python_version()}_numpy-{np.__version__}_scipy-{scipy.__version__}"
            f"_numba-{numba.__version__}")


PINNED = os.path.join(HERE, "pinned", stack_key() + ".json")

# name -> biofilm arguments (each run with --json); volatile keys (wall times, paths, the hash of the
# agent sources that any edit changes) are dropped before comparing, and the
# data rows of the CSV a call writes are kept beside its JSON.
CLI_CALLS = {
    "grow": ["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--out", "{tmpdir}/grow.csv"],
    "regime-map": ["regime-map", "--n-M", "6", "--n-H", "6", "--out", "{tmpdir}/map.csv", "--no-progress"],
    "predict": ["predict", "--agarose", "0.5", "--cells", "10000"],
    "energy": ["energy", "--x", "0.01", "--level", "1"],
    "agents": ["agents", "--generations", "6", "--no-progress"],
    "fit": ["fit", "{fit_data}", "--groups", "wt,mutant:0", "--starts", "2", "--out", "{tmpdir}/fit", "--no-plot"],
}
VOLATILE = {"seconds", "wall_seconds", "elapsed", "elapsed_s", "time_s", "runtime_s", "out", "files",
            "threads", "steps_per_second", "version", "commit", "kernel_sources"}
# name -> keys its --json result gained after a pin was made: compared where a pin holds them, else
# left out, so that a new key needs no re-pin of every stack while every pinned value stays checked
ADDED_SINCE_PIN = {"agents": ("continuum_parameters",)}


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def fit_data(directory):
    """The example data set of ``studies.fit_example`` (20 biofilms, seed 0) as a CSV path."""
    from studies.fit_example import make_data, write_data_csv

    path = os.path.join(directory, "fit_data.csv")
    write_data_csv(make_data(n=20, seed=0), path)
    return path


def cli_outputs(directory):
    """The stripped --json result of every call in CLI_CALLS."""
    data = fit_data(directory)
    exe = os.path.join(os.path.dirname(sys.executable), "biofilm")
    out = {}
    for name, argv in CLI_CALLS.items():
        argv = [a.format(fit_data=data, tmpdir=directory) for a in argv]
        proc = subprocess.run([exe, *argv, "--json"], capture_output=True, text=True, check=True,
                              env={**os.environ, "NUMBA_NUM_THREADS": "1"})
        out[name] = _strip(json.loads(proc.stdout))
        table = os.path.join(directory, {"grow": "grow.csv", "regime-map": "map.csv"}.get(name, "-"))
        if os.path.exists(table):
            with open(table) as fh:  # data rows only: the header comment may name versions
                out[name]["csv"] = [line.rstrip("\n") for line in fh if not line.startswith("#")]
    return out


def kernel_outputs():
    """Forces and energies of the pair kernels and of one assembled scene, as lists of floats."""
    from agents.contacts import cell_cell_pair, cell_gel_contact
    from agents.forces import assemble, pack
    from agents.params import AgentParams
    from agents.substrate import cell_glass_contact, gel_glass_bond, gel_glass_repulsion

    p = AgentParams()
    R, DC, E0, EC = p.R, p.R - p.R_c, p.E0, p.Ec
    rng = np.random.default_rng(12345)
    out = {"cell_cell": [], "cell_gel": [], "cell_glass": [], "gel_glass_bond": [], "gel_glass_repulsion": []}
    for _ in range(8):
        ci = rng.uniform(-1, 1, 3)
        cj = ci + rng.uniform(-1.2, 1.2, 3)
        ni, nj = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
        li, lj = rng.uniform(0.5, 3.0, 2)
        out["cell_cell"].append([float(v) for v in np.ravel(cell_cell_pair(ci, ni, li, cj, nj, lj, R, E0, EC, DC))])
        xk = ci + rng.uniform(-1.5, 1.5, 3)
        out["cell_gel"].append([float(v) for v in np.ravel(cell_gel_contact(ci, ni, li, xk, R, p.R_gel, E0, EC, DC,
                                                                           p.gamma_cell_gel))])
        cz = ci.copy()
        cz[2] = R * rng.uniform(0.6, 1.1)
        out["cell_glass"].append([float(v) for v in np.ravel(cell_glass_contact(cz, ni, li, R, E0, EC, DC,
                                                                               p.sigma0))])
        x = rng.uniform(-1, 1, 3)
        out["gel_glass_bond"].append([float(v) for v in np.ravel(gel_glass_bond(*x, *(x + 0.1), 7.0))])
        out["gel_glass_repulsion"].append([float(v) for v in np.ravel(gel_glass_repulsion(x[2], 0.5, 3.0))])
    out["assembled"] = _assembled_scene(p, rng, assemble, pack)
    return out


def _assembled_scene(p, rng, assemble, pack):
    """Forces, moments, gel forces, areas and energies of 40 cells among 60 bonded gel particles."""
    from agents.gel import springs_to_csr

    n, n_gel = 40, 60
    cpos = rng.uniform([-6, -6, 0.5], [6, 6, 6], size=(n, 3))
    cori = rng.normal(size=(n, 3))
    cori /= np.linalg.norm(cori, axis=1)[:, None]
    clen = rng.uniform(0.5, 3.0, n)
    gpos = rng.uniform([-6, -6, 2.0], [6, 6, 8], size=(n_gel, 3))
    d = np.linalg.norm(gpos[:, None] - gpos[None], axis=2)
    i, j = np.nonzero(np.triu(d < 4.0, 1))
    start, nbr, k, rest = springs_to_csr(n_gel, np.stack([i, j], axis=1), rng.uniform(500, 2000, len(i)),
                                         d[i, j] * rng.uniform(0.9, 1.1, len(i)))
    bonded = rng.uniform(size=n_gel) < 0.3
    anchor = gpos + rng.normal(size=gpos.shape) * 0.2
    mobile = np.arange(n_gel, dtype=np.int64)
    kp = pack(p, 1000.0)
    result = {}
    for use_lists in (False, True):
        fc, mc = np.zeros_like(cpos), np.zeros_like(cpos)
        fg, area, energies = np.zeros_like(gpos), np.zeros(n), np.zeros(5)
        assemble(cpos, cori, clen, gpos, mobile, bonded, anchor, start, nbr, k, rest, kp, use_lists,
                 fc, mc, fg, area, energies, parallel=False)
        result["lists" if use_lists else "all_pairs"] = {
            "forces": fc.ravel().tolist(), "moments": mc.ravel().tolist(), "gel": fg.ravel().tolist(),
            "areas": area.tolist(), "energies": energies.tolist()}
    return result


def compute(directory):
    return {"cli": cli_outputs(directory), "kernels": kernel_outputs()}


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        result = compute(tmp)
    os.makedirs(os.path.dirname(PINNED), exist_ok=True)
    with open(PINNED, "w") as fh:
        json.dump(result, fh, indent=1)
        fh.write("\n")
    print(f"wrote {PINNED}")
