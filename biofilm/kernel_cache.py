"""Where Numba caches the package's compiled kernels: a folder keyed by the kernels' own sources.

Numba's ``cache=True`` checks a cached kernel against the modification time of the one file that
defines it, not against the kernels it calls in other modules. A kernel in ``agents/integrate.py``
that inlines ``agents/substrate.py`` keeps its old machine code after ``substrate.py`` changes, so an
edited (or upgraded) package could run yesterday's physics and exit 0. Keying the whole cache folder
by a hash of every source file that defines kernels makes any change to any of them start from an
empty folder; an unchanged tree finds its kernels as before.

The folder is ``$NUMBA_CACHE_DIR/biofilm-<key>`` when the user sets ``NUMBA_CACHE_DIR``, else
``biofilm/__pycache__/numba-<key>`` beside the package, each only if writable (then
``~/.cache/biofilm-mechanics/numba-<key>``, then the temporary folder). :func:`configure` sets it before Numba is imported (the
kernel packages' ``__init__`` call it first thing); only the standard library is used here. ``make
clean`` removes the folders beside the package.
"""

import hashlib
import os
import sys
import tempfile

__all__ = ["source_key", "kernel_cache_dir", "configure", "KERNEL_PACKAGES"]

# Packages, relative to the repository root, whose modules define Numba kernels.
KERNEL_PACKAGES = ("agents", os.path.join("continuum", "model"))


def _root():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def source_key(folders):
    """Hex digest of every ``*.py`` file directly in ``folders`` (names and bytes, sorted order)."""
    digest = hashlib.sha256()
    for folder in folders:
        try:
            names = sorted(n for n in os.listdir(folder) if n.endswith(".py"))
        except OSError:
            continue
        for name in names:
            path = os.path.join(folder, name)
            try:
                with open(path, "rb") as handle:
                    data = handle.read()
            except OSError:
                continue
            digest.update(os.path.basename(folder).encode() + b"/" + name.encode() + b"\0")
            digest.update(hashlib.sha256(data).digest())
    return digest.hexdigest()[:16]


def _writable(folder):
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def kernel_cache_dir(folders=None, environ=None):
    """The cache folder for the kernels defined in ``folders`` (default: the package's).

    The first writable of ``$NUMBA_CACHE_DIR/biofilm-<key>`` (when set), ``biofilm/__pycache__/
    numba-<key>``, ``~/.cache/biofilm-mechanics/numba-<key>`` and the same under the temporary
    folder: Numba, given a folder it cannot write, would fall back to the unkeyed ``__pycache__``
    beside each module, where a stale kernel can wait.
    """
    environ = os.environ if environ is None else environ
    if folders is None:
        folders = [os.path.join(_root(), p) for p in KERNEL_PACKAGES]
    key = source_key(folders)
    candidates = []
    user = environ.get("NUMBA_CACHE_DIR")
    if user:
        # configure() exports its folder, so a child process (a CLI run by a test, an MPI worker)
        # sees a keyed folder there already: the same one for the same sources.
        name = os.path.basename(os.path.normpath(user))
        if name.startswith(("biofilm-", "numba-")) and len(name.split("-", 1)[1]) == len(key):
            user = os.path.dirname(os.path.normpath(user))
        candidates.append(os.path.join(user, "biofilm-" + key))
    candidates.append(os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__",
                                   "numba-" + key))
    candidates.append(os.path.join(os.path.expanduser("~"), ".cache", "biofilm-mechanics",
                                   "numba-" + key))
    candidates.append(os.path.join(tempfile.gettempdir(), f"biofilm-mechanics-{os.getuid()}",
                                   "numba-" + key))
    for folder in candidates:
        if _writable(folder):
            return folder
    return candidates[-1]


_configured = []


def configure():
    """Point Numba's cache at :func:`kernel_cache_dir`; call before any kernel is decorated.

    The kernel packages (``agents``, ``continuum.model``) call it first thing; later calls in the
    same process keep the first folder.
    """
    if _configured:
        return _configured[0]
    folder = kernel_cache_dir()
    _configured.append(folder)
    os.environ["NUMBA_CACHE_DIR"] = folder
    config = sys.modules.get("numba.core.config")
    if config is not None:       # Numba imported first: its config has read the environment already
        config.CACHE_DIR = folder
    return folder
