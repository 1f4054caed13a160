"""Files of a run: atomic checkpoints, ParaView snapshots (VTU via meshio), the observables CSV.

Every file goes through :mod:`biofilm.files`: written under a temporary name in the same directory,
flushed and moved into place with ``os.replace``, so an interrupted run (even SIGKILL) leaves either
the previous or the new file, never half of one.
"""

import csv
import io
import json

import numpy as np

from biofilm.files import atomic_open, atomic_path, write_npz_atomic

CHECKPOINT = "checkpoint.npz"
SERIES = "observables.csv"


def save_checkpoint(path, arrays, meta):
    """Write arrays and a JSON-serialisable ``meta`` dict to one .npz, atomically."""
    payload = dict(arrays)
    payload["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    write_npz_atomic(path, **payload)


def load_checkpoint(path):
    """Inverse of :func:`save_checkpoint`: (arrays dict, meta dict)."""
    with np.load(path) as data:
        arrays = {k: data[k].copy() for k in data.files if k != "meta_json"}
        meta = json.loads(bytes(data["meta_json"]).decode())
    return arrays, meta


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
