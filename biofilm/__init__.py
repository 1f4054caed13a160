"""biofilm-mechanics: command line and the small shared units/validation layer.

The science lives in the importable packages ``meshes`` (gmsh geometry), ``continuum`` (dolfinx
finite-strain model, energy function f(x), growth model eq. (14)) and ``agents`` (Numba agent-based
model). This package only holds what all of them share: the version, input validation and the CLI.
"""

__version__ = "0.1.0"
