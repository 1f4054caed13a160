"""Continuum model of a biofilm inflating a neo-Hookean gel bonded to glass.

Two subpackages, one direction of dependence:

``continuum.model``
    numpy/scipy/numba only: the energy function f(x) read from the shipped table, the growth law
    eq. (14), the regimes and the regime map, physical parameters in SI units, the inverse fit.
``continuum.fem``
    the only code that imports dolfinx/ufl/petsc4py: the finite-strain blister (eq. 7), the cohesive
    gel-glass interface, the Lame smoke test, solvers and the builder of the f table. It may use
    ``continuum.model`` (e.g. the quasi-static radius that sizes a mesh); the model never imports it.

Importing ``continuum`` or ``continuum.model`` never loads dolfinx.
"""

__all__ = ["model", "fem"]
