"""gmsh-generated axisymmetric meshes for the continuum model, cached by their parameters.

:mod:`~meshes.blister` (the gel over a delaminated disc, graded to the crack tip by a conformal map),
:mod:`~meshes.interface` (the gel with a gel-glass interface line for the cohesive model),
:mod:`~meshes.hollow_sphere` (the Lame smoke test) and :mod:`~meshes.cache` (``.msh`` files keyed by a
hash of their parameters). gmsh is imported only when a mesh is built.
"""

from meshes.blister import blister_msh
from meshes.hollow_sphere import hollow_sphere_msh
from meshes.interface import interface_msh

__all__ = ["blister_msh", "hollow_sphere_msh", "interface_msh"]
