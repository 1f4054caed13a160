"""Meshes cached on disk by their parameters.

A mesh is a gmsh ``.msh`` file whose name is a hash of the generator's name and parameters, in
``$BIOFILM_CACHE`` (default ``~/.cache/biofilm-mechanics``)/meshes. Files are written through
:func:`biofilm.files.atomic_path` (a hidden temporary name, renamed when complete, removed on failure),
so an interrupted build leaves neither a half-written mesh nor a temporary file behind.
"""

import hashlib
import json
import os
import pathlib

from biofilm.files import atomic_path

__all__ = ["cache_dir", "key", "cached_msh"]


def cache_dir():
    """The directory that holds cached meshes (created on demand)."""
    root = os.environ.get("BIOFILM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache",
                                                           "biofilm-mechanics")
    path = pathlib.Path(root) / "meshes"
    path.mkdir(parents=True, exist_ok=True)
    return path


def key(kind, params):
    """A short stable hash of a generator name and its parameters."""
    text = json.dumps({"kind": kind, "params": params}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def cached_msh(kind, params, build, directory=None):
    """Return the path of the ``.msh`` for (kind, params), calling ``build(path)`` if it is missing.

    ``build`` receives a temporary path ending in the target's name (so gmsh sees ``.msh``); the file
    is renamed into place only when ``build`` returns.
    """
    directory = pathlib.Path(directory) if directory else cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    target = directory / f"{kind}-{key(kind, params)}.msh"
    if target.exists():
        return target
    with atomic_path(target) as tmp:
        build(tmp)
    return target
