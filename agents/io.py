"""Files of a run: atomic checkpoints, ParaView snapshots (VTU via meshio), the observables CSV.

Every file is written under a temporary name in the same directory and moved into place with
``os.replace``, so an interrupted run (even SIGKILL) leaves either the previous or the new file,
never half of one.
"""

import csv
import json
import os
import tempfile

import numpy as np

CHECKPOINT = "checkpoint.npz"
SERIES = "observables.csv"


def _atomic_path(path):
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=directory)
    os.close(fd)
    return tmp


def atomic_write_bytes(path, writer):
    """Call ``writer(fileobj)`` on a temporary file, fsync it and rename it to ``path``."""
    tmp = _atomic_path(path)
    try:
        with open(tmp, "wb") as fh:
            writer(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_checkpoint(path, arrays, meta):
    """Write arrays and a JSON-serialisable ``meta`` dict to one .npz, atomically."""
    payload = dict(arrays)
    payload["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    atomic_write_bytes(path, lambda fh: np.savez(fh, **payload))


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

    def writer(fh):
        import io as _io

        text = _io.StringIO()
        w = csv.DictWriter(text, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow(row)
        fh.write(text.getvalue().encode())

    atomic_write_bytes(path, writer)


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

    tmp = _atomic_path(path)
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
