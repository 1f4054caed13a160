"""Output files: every file the package writes goes through here.

A regular file is written under a hidden temporary name (``.tmp-<random>-<name>``) in its own folder
and renamed onto its target only when the write has finished and been flushed to disk, so a reader
never sees half a file and an interrupted call leaves the previous file (or none) and no temporary
file. The temporary file is created with mode ``0o666`` filtered by the process umask, so the result
has the mode ``open()`` would give a new file (0644 under the usual umask 022).

Targets that are not regular files are never renamed over:

* an existing directory is a ``ValueError`` naming the path;
* an existing device, FIFO or socket (``/dev/null``, ``/dev/stdout``, a named pipe) is written
  directly, with no temporary file and no rename;
* a symbolic link is followed: the file it points to is replaced, the link stays.

Writers: :func:`atomic_path` (for libraries that want a file name: gmsh, meshio, matplotlib) and
:func:`atomic_open` (a file object) are the core; :func:`write_csv_atomic`, :func:`write_json_atomic`,
:func:`write_npz_atomic`, :func:`save_figure` and :func:`copy_file_atomic` are built on them.
:func:`jsonable` is the one conversion of results into JSON-serialisable values.
"""

import contextlib
import csv
import io
import json
import math
import os
import secrets
import shutil
import stat

import numpy as np

__all__ = ["atomic_path", "atomic_open", "check_target", "write_csv_atomic", "write_json_atomic",
           "write_npz_atomic", "save_figure", "copy_file_atomic", "jsonable"]

TEMP_PREFIX = ".tmp-"


def check_target(path, option=None):
    """Raise ``ValueError`` if ``path`` is an existing directory; return it as a string.

    ``option`` (e.g. ``"--out"``) names the command-line flag in the message, so a command can reject
    a bad target before it computes anything.
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        where = f"{option} {path}" if option else path
        raise ValueError(f"{where} is a directory, not a file")
    return path


def _is_special(path):
    """True if ``path`` exists and is neither a regular file nor a directory (device, FIFO, socket)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def _create_temp(folder, name):
    # os.open applies the umask to 0o666, as open() does for a new file (mkstemp would force 0600).
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    while True:
        tmp = os.path.join(folder, f"{TEMP_PREFIX}{secrets.token_hex(6)}-{name}")
        try:
            os.close(os.open(tmp, flags, 0o666))
            return tmp
        except FileExistsError:
            continue


def _fsync(path):
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a file name to write; when the block succeeds, that file becomes ``path``.

    For a regular (or missing) target the name is a new empty temporary file next to it, renamed onto
    ``path`` on success and removed on any exception (``KeyboardInterrupt`` included). The temporary
    name ends with the target's own name, so a writer that picks the format from the suffix (gmsh,
    meshio, matplotlib) sees the right one. For a device or FIFO the target itself is yielded.
    Missing parent folders are created.
    """
    path = check_target(path)
    if _is_special(path):
        yield path
        return
    if os.path.islink(path):
        # A link to a regular file (a link to /dev/stdout was handled above: resolving that one
        # gives names such as /proc/self/fd/pipe:[...] that cannot be created).
        path = os.path.realpath(path)
    folder, name = os.path.split(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = _create_temp(folder, name)
    try:
        yield tmp
        _fsync(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_open(path, mode="w", **kwargs):
    """``open(path, mode, **kwargs)`` through :func:`atomic_path`; ``mode`` is ``"w"`` or ``"wb"``."""
    if mode not in ("w", "wt", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path) as target:
        with open(target, mode, **kwargs) as fh:
            yield fh


def write_csv_atomic(path, comments, names, rows):
    """Write comment lines, a header and rows to ``path``; floats as ``repr`` (round-trip exact).

    Comment lines end in ``\\n``; the header and rows are written by :mod:`csv` with its default
    ``\\r\\n`` terminator.
    """
    with atomic_open(path, "w", newline="") as fh:
        for line in comments:
            fh.write(line + "\n")
        w = csv.writer(fh)
        w.writerow(names)
        for row in rows:
            w.writerow([_fmt(v) for v in row])


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def jsonable(obj):
    """``obj`` with numpy arrays and scalars turned into Python lists and numbers, tuples into lists,
    dict keys into strings and non-finite floats (nan, inf) into ``None`` (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.ndarray, np.generic)):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json_atomic(path, obj, indent=2):
    """Write :func:`jsonable` ``(obj)`` as JSON (``indent`` spaces, final newline) to ``path``."""
    with atomic_open(path, "w") as fh:
        json.dump(jsonable(obj), fh, indent=indent, allow_nan=False)
        fh.write("\n")


def write_npz_atomic(path, **arrays):
    """``numpy.savez`` of ``arrays`` to exactly ``path`` (no ``.npz`` appended)."""
    # Built in memory: zipfile seeks back to patch offsets, which a device such as /dev/null
    # accepts but does not honour (its position stays 0), so the archive is written in one piece.
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    with atomic_open(path, "wb") as fh:
        fh.write(buffer.getbuffer())


def save_figure(fig, path, dpi=150, **kwargs):
    """``fig.savefig`` to ``path``; the format comes from the suffix of ``path`` (png without one)."""
    fmt = kwargs.pop("format", None) or os.path.splitext(os.fspath(path))[1][1:].lower() or "png"
    with atomic_path(path) as target:
        fig.savefig(target, dpi=dpi, format=fmt, **kwargs)


def copy_file_atomic(source, path):
    """Copy the contents of the file ``source`` to ``path``."""
    with open(source, "rb") as src, atomic_open(path, "wb") as dst:
        shutil.copyfileobj(src, dst)
