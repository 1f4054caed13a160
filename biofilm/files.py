"""Output files: every file the package writes goes through here.

A file is written to a temporary name in its own folder and renamed onto its target, so a reader never
sees half a file and an interrupted call leaves the previous file (or none).
"""

import csv
import os
import tempfile

import numpy as np

__all__ = ["write_csv_atomic", "save_figure"]


def write_csv_atomic(path, comments, names, rows):
    """Write comment lines, a header and rows to ``path`` through a temporary file in its folder."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".csv", dir=folder)
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            for line in comments:
                fh.write(line + "\n")
            w = csv.writer(fh)
            w.writerow(names)
            for row in rows:
                w.writerow([_fmt(v) for v in row])
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def save_figure(fig, path):
    """Save a matplotlib figure atomically (temporary name in the same folder, then os.replace)."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    suffix = os.path.splitext(path)[1] or ".png"
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=150)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
