"""``biofilm info``: the versions of the numerical stack in use and whether MPI has several ranks."""

import platform
import sys

from biofilm import __version__


def debian_release():
    """The content of /etc/debian_version, or None off Debian."""
    try:
        with open("/etc/debian_version") as fh:
            return fh.read().strip()
    except OSError:
        return None


def versions():
    """Versions of python, numpy, scipy, dolfinx, petsc4py, mpi4py, numba, gmsh (None when missing)."""
    out = {"biofilm_mechanics": __version__, "python": platform.python_version(),
           "debian": debian_release()}
    for name in ("numpy", "scipy", "dolfinx", "ufl", "basix", "petsc4py", "mpi4py", "numba", "gmsh",
                 "matplotlib"):
        try:
            mod = __import__(name)
            out[name] = getattr(mod, "__version__", None)
        except Exception:  # a broken optional import is reported, not fatal
            out[name] = None
    try:
        from petsc4py import PETSc

        out["petsc"] = ".".join(map(str, PETSc.Sys.getVersion()))
    except Exception:
        out["petsc"] = None
    return out


def configure(parser):
    """No options beyond --json."""


def run(args):
    """Collect versions and the MPI world size."""
    info = versions()
    try:
        from mpi4py import MPI

        size = MPI.COMM_WORLD.size
    except Exception:
        size = 1
    info["mpi_ranks"] = size
    info["mpi_parallel"] = size > 1
    info["executable"] = sys.executable
    return info
