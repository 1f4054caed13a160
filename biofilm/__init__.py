"""biofilm-mechanics: the base layer and the command line.

The science lives in the packages ``meshes`` (gmsh geometry), ``continuum`` (``continuum.model``: the
energy function f(x), growth eq. (14), regimes, fit; ``continuum.fem``: the dolfinx finite-strain model)
and ``agents`` (Numba agent-based model). This package holds what all of them share: input validation
(:mod:`biofilm.validate`), the one atomic file writer (:mod:`biofilm.files`), typed errors
(:mod:`biofilm.errors`), the Numba cache folder keyed by the kernels' sources
(:mod:`biofilm.kernel_cache`), the sweep engine (:mod:`biofilm.sweep`) and the command line
(:mod:`biofilm.cli`).
"""

import os

__version__ = "0.1.0"

# Numba's coloured error messages start colorama, whose exit handler writes ESC[0m to stdout when it
# is a terminal, as every rank's stdout under mpirun is (mpi4py.futures workers included): set before
# anything imports numba, so stdout carries the JSON and nothing else.
os.environ.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")
