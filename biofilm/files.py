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

Checking before computing: :func:`check_target` (a file) and :func:`check_folder` (an output folder)
raise ``ValueError`` naming the option when a target cannot be written (a directory where a file is
wanted, a parent that is not a folder or cannot be created, a folder in which no file can be
created), so a command rejects a bad path before it computes anything.

All of a call's files or none: inside ``with transaction():`` every file written through this module
stays under its temporary name; when the block ends without an exception all of them are renamed
onto their targets, and when it raises, all are removed (with the folders the block created), so a
later write that fails leaves none of the earlier files behind. The writers need no change: they
join the innermost open transaction by themselves (a nested ``transaction()`` joins the outer one).
A command adopts it by wrapping all of its writes in one block, e.g.::

    with transaction():
        write_csv_atomic(out_csv, ...)
        save_figure(fig, out_png)

Devices (written directly) are outside it. The renames at the end are the only step that can still
fail half-way (a target turned into a directory meanwhile); then the remaining temporary files are
removed and the error propagates.

Writers: :func:`atomic_path` (for libraries that want a file name: gmsh, meshio, matplotlib) and
:func:`atomic_open` (a file object) are the core; :func:`write_csv_atomic`, :func:`write_json_atomic`,
:func:`write_npz_atomic`, :func:`save_figure` and :func:`copy_file_atomic` are built on them.
:func:`jsonable` is the one conversion of results into JSON-serialisable values.
"""

import contextlib
import contextvars
import csv
import io
import json
import math
import os
import secrets
import shutil
import stat

import numpy as np

__all__ = ["atomic_path", "atomic_open", "check_target", "check_folder", "transaction", "make_folder",
           "write_csv_atomic", "write_json_atomic", "write_npz_atomic", "save_figure",
           "copy_file_atomic", "jsonable"]

TEMP_PREFIX = ".tmp-"


def _where(path, option):
    return f"{option} {path}" if option else path


def check_target(path, option=None, *, writable=True):
    """Raise ``ValueError`` unless ``path`` can be written as a file; return it as a string.

    Refused: an existing directory; a path whose nearest existing ancestor is not a directory or is
    a directory in which no file can be created (read-only, no permission; probed by creating and
    removing a hidden file, which also catches read-only file systems as root); a device that is not
    writable. ``option`` (e.g. ``"--out"``) names the command-line flag in the message, so a command
    can reject a bad target before it computes anything. ``writable=False`` checks only that the
    target is not a directory (what every writer checks itself).
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        raise ValueError(f"{_where(path, option)} is a directory, not a file")
    if not writable:
        return path
    if _is_special(path):
        if not os.access(path, os.W_OK):
            raise ValueError(f"{_where(path, option)}: not writable")
        return path
    real = os.path.realpath(path) if os.path.islink(path) else path
    _check_parent(os.path.dirname(os.path.abspath(real)), _where(path, option))
    return path


def check_folder(path, option=None):
    """Raise ``ValueError`` unless ``path`` is, or can be created as, a folder to write files in."""
    path = os.fspath(path)
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{_where(path, option)} exists and is not a folder")
    _check_parent(os.path.abspath(path), _where(path, option))
    return path


def _check_parent(folder, where):
    """The nearest existing ancestor of ``folder`` (itself included) must take a new file."""
    probe = folder
    while not os.path.lexists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        raise ValueError(f"{where}: {probe} is not a folder")
    try:
        os.unlink(_create_temp(probe, "probe"))
    except OSError as exc:
        raise ValueError(f"{where}: cannot create files in {probe}: "
                         f"{exc.strerror or exc}") from None


class _Transaction:
    """Temporary files awaiting their rename, and folders created, by one :func:`transaction`."""

    def __init__(self):
        self.pending = []  # (temporary name, target)
        self.folders = []  # folders created inside the transaction, outermost first

    def commit(self):
        try:
            while self.pending:
                tmp, path = self.pending[0]
                os.replace(tmp, path)
                self.pending.pop(0)
        finally:
            self.abort()

    def abort(self):
        for tmp, _ in self.pending:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        self.pending = []
        for folder in reversed(self.folders):
            with contextlib.suppress(OSError):
                os.rmdir(folder)  # only if still empty
        self.folders = []


_CURRENT = contextvars.ContextVar("biofilm_files_transaction", default=None)


@contextlib.contextmanager
def transaction():
    """All files written through this module inside the block appear together, or none does.

    See the module docstring. Yields nothing useful; nested blocks join the outermost one.
    """
    if _CURRENT.get() is not None:
        yield
        return
    tr = _Transaction()
    token = _CURRENT.set(tr)
    try:
        yield
    except BaseException:
        _CURRENT.reset(token)
        tr.abort()
        raise
    _CURRENT.reset(token)
    tr.folders = []  # a folder that received files stays; commit's abort() must not touch them
    tr.commit()


def _makedirs(folder):
    """os.makedirs(folder, exist_ok=True), remembering in an open transaction what it created."""
    tr = _CURRENT.get()
    if tr is None:
        os.makedirs(folder, exist_ok=True)
        return
    missing = []
    probe = folder
    while not os.path.lexists(probe):
        missing.append(probe)
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    os.makedirs(folder, exist_ok=True)
    tr.folders.extend(reversed(missing))


def make_folder(path):
    """Create the folder ``path`` (and its parents); inside a :func:`transaction` an abort removes
    the folders it created, if they are still empty."""
    _makedirs(os.fspath(path))
    return os.fspath(path)


def _is_special(path):
    """True if ``path`` exists and is neither a regular file nor a directory (device, FIFO, socket)."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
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
    path = check_target(path, writable=False)
    if _is_special(path):
        yield path
        return
    if os.path.islink(path):
        # A link to a regular file (a link to /dev/stdout was handled above: resolving that one
        # gives names such as /proc/self/fd/pipe:[...] that cannot be created).
        path = os.path.realpath(path)
    folder, name = os.path.split(os.path.abspath(path))
    _makedirs(folder)
    tmp = _create_temp(folder, name)
    try:
        yield tmp
        _fsync(tmp)
        tr = _CURRENT.get()
        if tr is None:
            os.replace(tmp, path)
        else:
            tr.pending.append((tmp, path))  # renamed when the transaction commits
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
