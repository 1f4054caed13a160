"""The finite-element gel: the only package that imports dolfinx, ufl and petsc4py.

Modules: :mod:`~continuum.fem._dolfinx` (every difference between dolfinx 0.5.2 and 0.9),
:mod:`~continuum.fem.mesh` (gmsh mesh -> dolfinx), :mod:`~continuum.fem.solvers` (PETSc direct solver),
:mod:`~continuum.fem.materials` (the mixed neo-Hookean law), :mod:`~continuum.fem.lame` (Lame hollow
sphere, the stack's smoke test), :mod:`~continuum.fem.blister` (eq. (7): the gel inflated over a
delaminated disc), :mod:`~continuum.fem.cohesive_law` (the gel-glass traction–separation law),
:mod:`~continuum.fem.cohesive` (delamination on that interface: r_b emerges) and
:mod:`~continuum.fem.table` (the f(x) table with error bars).
"""

from biofilm.sweep import pool_workers as _pool_workers

if _pool_workers():
    # Under mpi4py.futures' shared pool (python -m mpi4py.futures, docs/sweeps.md) each process
    # computes alone, so PETSc's world is the process itself: PetscInitialize is collective over
    # its world, which the manager and the idle workers would never join.
    import petsc4py
    from mpi4py import MPI

    petsc4py.init(comm=MPI.COMM_SELF)

from continuum.fem import blister, cohesive, cohesive_law, lame, materials, mesh, solvers, table
from continuum.fem.blister import Blister, State, cavity_volume
from continuum.fem.cohesive import CohesiveBlister, Delamination, delaminate, trajectory, volume_path
from continuum.fem.table import build_extrapolated_table, fem_path

__all__ = ["blister", "cohesive", "cohesive_law", "lame", "materials", "mesh", "solvers", "table",
           "Blister", "State", "cavity_volume", "CohesiveBlister", "Delamination", "delaminate",
           "trajectory", "volume_path", "build_extrapolated_table", "fem_path"]
