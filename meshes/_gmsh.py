"""A gmsh session on one MPI rank, quiet and always finalised."""

import contextlib


@contextlib.contextmanager
def session(name):
    """Initialise gmsh, start a model called ``name``, and finalise on exit (also on error)."""
    import gmsh

    gmsh.initialize(readConfigFiles=False)  # ignore the user's gmsh option files
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()
