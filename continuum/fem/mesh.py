"""Load a gmsh ``.msh`` file (from :mod:`meshes`) as a dolfinx mesh with its tags.

The file is read on rank 0 and distributed by dolfinx. Meshes are kept for the life of the process,
keyed by path and communicator, so repeated solves on one mesh build it once.
"""

from mpi4py import MPI

from continuum.fem import _dolfinx as dfx
from meshes._gmsh import session

__all__ = ["load"]

_loaded = {}


def load(path, comm=MPI.COMM_WORLD, gdim=2):
    """Return (mesh, cell_tags, facet_tags) for a ``.msh`` file."""
    cache_key = (str(path), comm.py2f() if hasattr(comm, "py2f") else id(comm), gdim)
    if cache_key in _loaded:
        return _loaded[cache_key]
    if comm.rank == 0:
        with session("load") as gmsh:
            gmsh.open(str(path))
            result = dfx.model_to_mesh(gmsh.model, comm, 0, gdim=gdim)
    else:
        import gmsh

        result = dfx.model_to_mesh(gmsh.model, comm, 0, gdim=gdim)
    _loaded[cache_key] = result
    return result
