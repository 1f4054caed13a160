"""Files of a run: atomic checkpoints, ParaView snapshots (VTU via meshio), the observables CSV.

Every file goes through :mod:`biofilm.files`: written under a temporary name in the same directory,
flushed and moved into place with ``os.replace``, so an interrupted run (even SIGKILL) leaves either
the previous or the new file, never half of one. A checkpoint that is nonetheless damaged (truncated
by a full disk, copied in part, not a checkpoint at all) is refused with a ``ValueError`` naming it.
"""

import csv
import io
import json
import os
import re
import zipfile

import numpy as np

from biofilm.files import TEMP_PREFIX, atomic_open, atomic_path, write_npz_atomic

__all__ = ["save_checkpoint", "load_checkpoint", "run_entries", "remove_run_files", "write_series",
           "write_cells_vtu", "write_gel_vtu"]

CHECKPOINT = "checkpoint.npz"
SERIES = "observables.csv"
FIGURE = "colony.png"
SNAPSHOTS = "snapshots"
# the files a run writes in its directory (snapshots/ holds cells_<tag>.vtu and gel_<tag>.vtu)
RUN_FILES = (CHECKPOINT, SERIES, FIGURE)
_SNAPSHOT_NAME = re.compile(r"(cells|gel)_(g\d\d|final)\.vtu")
_CELL_ARRAYS = ("cell_pos", "cell_ori", "cell_length", "cell_birth_length", "cell_rate",
                "cell_generation")
_META_KEYS = ("params", "generations", "seed", "checkpoint_every", "output_interval",
              "freeze_every", "rng", "clock", "seconds", "snap_generation", "rkc")


def save_checkpoint(path, arrays, meta):
    """Write arrays and a JSON-serialisable ``meta`` dict to one .npz, atomically."""
    payload = dict(arrays)
    payload["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    write_npz_atomic(path, **payload)


def load_checkpoint(path):
    """Inverse of :func:`save_checkpoint`: (arrays dict, meta dict).

    A file that cannot be opened raises ``OSError``; one that opens but is not a whole checkpoint of
    this package (not a zip archive, a truncated member, no metadata, missing or inconsistent cell
    arrays) raises ``ValueError`` naming ``path``.
    """
    path = os.fspath(path)
    with open(path, "rb"):  # a missing or unreadable file stays an OSError
        pass
    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path}: damaged checkpoint (not a zip archive: truncated, or not a "
                         "checkpoint of biofilm agents)")
    try:
        with np.load(path) as data:
            if "meta_json" not in data.files:
                raise ValueError("no meta_json member")
            arrays = {k: data[k].copy() for k in data.files if k != "meta_json"}
            meta = json.loads(bytes(data["meta_json"]).decode())
        _check_contents(arrays, meta)
    except OSError:
        raise
    except Exception as exc:  # BadZipFile, zlib/EOF errors of a cut member, bad JSON, bad shapes
        reason = str(exc).splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: damaged checkpoint ({reason})") from None
    return arrays, meta


def _check_contents(arrays, meta):
    if not isinstance(meta, dict):
        raise ValueError("metadata is not a dict")
    missing = [k for k in _META_KEYS if k not in meta] + [k for k in _CELL_ARRAYS if k not in arrays]
    if missing:
        raise ValueError(f"missing {', '.join(missing)}")
    n = len(arrays["cell_length"])
    for k in _CELL_ARRAYS:
        shape = (n, 3) if k in ("cell_pos", "cell_ori") else (n,)
        if arrays[k].shape != shape:
            raise ValueError(f"{k} has shape {arrays[k].shape}, expected {shape}")
    if "gel_pos" in arrays and "lattice" not in meta:
        raise ValueError("gel arrays without lattice metadata")


def run_entries(out):
    """(own, foreign): the paths in ``out`` that a run writes, and every other entry.

    Own: ``checkpoint.npz``, ``observables.csv``, ``colony.png``, ``snapshots/{cells,gel}_<tag>.vtu``
    and leftover temporary files of an interrupted write (``.tmp-*``). Foreign: anything else, the
    ``snapshots`` folder included if it is not a folder.
    """
    own, foreign = [], []
    for name in sorted(os.listdir(out)):
        path = os.path.join(out, name)
        if name in RUN_FILES or name.startswith(TEMP_PREFIX):
            (own if os.path.isfile(path) or os.path.islink(path) else foreign).append(path)
        elif name == SNAPSHOTS and os.path.isdir(path) and not os.path.islink(path):
            for sub in sorted(os.listdir(path)):
                spath = os.path.join(path, sub)
                mine = _SNAPSHOT_NAME.fullmatch(sub) or sub.startswith(TEMP_PREFIX)
                (own if mine and os.path.isfile(spath) else foreign).append(spath)
        else:
            foreign.append(path)
    return own, foreign


def remove_run_files(out):
    """Delete the run files of ``out`` (:func:`run_entries`), and ``snapshots/`` once empty."""
    own, _ = run_entries(out)
    for path in own:
        os.unlink(path)
    folder = os.path.join(out, SNAPSHOTS)
    if os.path.isdir(folder) and not os.listdir(folder):
        os.rmdir(folder)


def write_series(path, rows):
    """Write the list of observable dicts as CSV, atomically."""
    if not rows:
        return
    keys = list(rows[0].keys())

    text = io.StringIO()
    w = csv.DictWriter(text, fieldnames=keys)
    w.writeheader()
    for row in rows:
        w.writerow(row)
    with atomic_open(path, "wb") as fh:
        fh.write(text.getvalue().encode())


def write_cells_vtu(path, cells, R):
    """Cells as VTK line cells (the two ends of each centre line) with radius, length, orientation."""
    import meshio

    half = 0.5 * cells.length[:, None] * cells.ori
    points = np.vstack([cells.pos - half, cells.pos + half])
    n = cells.n
    lines = np.stack([np.arange(n), np.arange(n) + n], axis=1)
    cell_data = {"length": [cells.length], "orientation": [cells.ori],
                 "generation": [cells.generation.astype(np.float64)],
                 "vertical": [np.abs(cells.ori[:, 2])]}
    point_data = {"radius": np.full(2 * n, R)}
    mesh = meshio.Mesh(points, [("line", lines)], point_data=point_data, cell_data=cell_data)
    _atomic_meshio(path, mesh)


def write_gel_vtu(path, gel, lattice):
    """Gel particles as VTK vertices with displacement, bonded and active flags."""
    import meshio

    m = gel.n
    mesh = meshio.Mesh(gel.pos, [("vertex", np.arange(m)[:, None])],
                       point_data={"displacement": gel.pos - lattice.reference,
                                   "bonded": gel.bonded.astype(np.float64),
                                   "active": gel.active.astype(np.float64),
                                   "fixed": lattice.fixed.astype(np.float64)})
    _atomic_meshio(path, mesh)


def _atomic_meshio(path, mesh):
    import meshio

    with atomic_path(path) as target:
        meshio.write(target, mesh, file_format="vtu")
