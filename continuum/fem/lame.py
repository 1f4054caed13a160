"""Smoke test of the dolfinx stack: a pressurised thick-walled hollow sphere (Lame solution).

Linear elasticity in axisymmetric (r, z) coordinates on the quarter meridian section from
:mod:`meshes.hollow_sphere`, P2 displacements, compared with the exact radial displacement

    u_rho(rho) = p a^3 / (E (b^3 - a^3)) [ (1 - 2 nu) rho + (1 + nu) b^3 / (2 rho^2) ].

Exercises every piece of :mod:`continuum.fem._dolfinx`: gmsh import, vector spaces, forms, PETSc vectors
and MPI reductions. ``biofilm smoke`` runs it over several levels and prints the observed order.
"""

import time

import numpy as np
import ufl
import dolfinx
from mpi4py import MPI

from biofilm import validate
from continuum.fem import _dolfinx as dfx
from continuum.fem.mesh import load
from continuum.fem.solvers import direct_solver
from meshes.hollow_sphere import hollow_sphere_msh, AXIS, SYMMETRY, INNER

__all__ = ["lame_radial_displacement", "axisymmetric_strain", "solve", "convergence"]


def lame_radial_displacement(rho, a, b, p, E, nu):
    """Exact radial displacement of a hollow sphere under internal pressure p (Lame)."""
    return p * a**3 / (E * (b**3 - a**3)) * ((1 - 2 * nu) * rho + (1 + nu) * b**3 / (2 * rho**2))


def axisymmetric_strain(u, r):
    """Small strain in (r, z, theta) for an axisymmetric displacement (u_r, u_z)."""
    return ufl.as_tensor([[u[0].dx(0), 0.5 * (u[0].dx(1) + u[1].dx(0)), 0],
                          [0.5 * (u[0].dx(1) + u[1].dx(0)), u[1].dx(1), 0],
                          [0, 0, u[0] / r]])


def solve(level=0, a=1.0, b=2.0, p=1.0, E=1.0, nu=0.3, comm=MPI.COMM_WORLD):
    """Solve the hollow-sphere problem on one refinement level.

    Returns
    -------
    dict
        ``error_L2`` (relative L2 error of u_r), ``u_r_inner`` (u_r at (a, 0)), ``dofs``, ``seconds``.
    """
    validate.positive("E", E)
    validate.in_range("nu", nu, -1.0, 0.5, lo_open=True, hi_open=True)
    validate.integer("level", level, minimum=0)
    t0 = time.perf_counter()
    path = hollow_sphere_msh(a, b, level) if comm.rank == 0 else None
    path = comm.bcast(str(path) if path else None, root=0)
    mesh, _, facets = load(path, comm)
    V = dfx.vector_space(mesh, 2)
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    x = ufl.SpatialCoordinate(mesh)
    r = x[0]
    lmbda = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))

    def sigma(w):
        eps = axisymmetric_strain(w, r)
        return lmbda * ufl.tr(eps) * ufl.Identity(3) + 2 * mu * eps

    ds = ufl.Measure("ds", domain=mesh, subdomain_data=facets)
    n = ufl.FacetNormal(mesh)
    a_form = ufl.inner(sigma(u), axisymmetric_strain(v, r)) * 2 * np.pi * r * ufl.dx
    L_form = -p * ufl.dot(n, v) * 2 * np.pi * r * ds(INNER)

    fdim = mesh.topology.dim - 1
    bcs = []
    for tag, component in ((AXIS, 0), (SYMMETRY, 1)):
        Vc, _ = V.sub(component).collapse()
        dofs = dolfinx.fem.locate_dofs_topological((V.sub(component), Vc), fdim, facets.find(tag))
        zero = dolfinx.fem.Function(Vc)
        bcs.append(dolfinx.fem.dirichletbc(zero, dofs, V.sub(component)))

    A = dolfinx.fem.petsc.assemble_matrix(dfx.form(a_form), bcs=bcs)
    A.assemble()
    b_vec = dolfinx.fem.petsc.assemble_vector(dfx.form(L_form))
    dfx.apply_lifting(b_vec, [dfx.form(a_form)], [bcs])
    b_vec.ghostUpdate(addv=dfx.PETSc.InsertMode.ADD, mode=dfx.PETSc.ScatterMode.REVERSE)
    dolfinx.fem.petsc.set_bc(b_vec, bcs)
    uh = dolfinx.fem.Function(V)
    ksp = direct_solver(A, comm)
    ksp.solve(b_vec, dfx.petsc_vec(uh))
    uh.x.scatter_forward()

    rho = ufl.sqrt(x[0] ** 2 + x[1] ** 2)
    u_exact_r = lame_radial_displacement(rho, a, b, p, E, nu) * x[0] / rho
    dxq = ufl.dx(metadata={"quadrature_degree": 8})
    err2 = dfx.assemble_scalar(mesh, dfx.form((uh[0] - u_exact_r) ** 2 * r * dxq))
    ref2 = dfx.assemble_scalar(mesh, dfx.form(u_exact_r**2 * r * dxq))
    coords = V.tabulate_dof_coordinates()
    at_inner = np.flatnonzero(np.hypot(coords[:, 0] - a, coords[:, 1]) < 1e-12)
    local = uh.x.array[2 * at_inner[0]] if at_inner.size else -np.inf
    ksp.destroy()
    A.destroy()
    b_vec.destroy()
    return {"level": level, "error_L2": float(np.sqrt(err2 / ref2)),
            "u_r_inner": float(comm.allreduce(local, op=MPI.MAX)),
            "u_r_inner_exact": float(lame_radial_displacement(a, a, b, p, E, nu)),
            "dofs": V.dofmap.index_map.size_global * V.dofmap.index_map_bs,
            "seconds": time.perf_counter() - t0}


def convergence(levels=(0, 1, 2, 3), comm=MPI.COMM_WORLD, **kw):
    """Solve on several levels; return the per-level results and observed orders log2(e_k / e_k+1)."""
    rows = [solve(level, comm=comm, **kw) for level in levels]
    errors = [row["error_L2"] for row in rows]
    orders = [float(np.log2(e0 / e1)) for e0, e1 in zip(errors, errors[1:])]
    return rows, orders
