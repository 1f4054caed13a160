"""PETSc linear solvers used by the finite-element problems."""

import numpy as np
from petsc4py import PETSc

__all__ = ["direct_solver", "solve_factorised", "destroy_blocks"]


def direct_solver(A, comm, package="mumps"):
    """A KSP that applies an LU factorisation of ``A`` (MUMPS by default).

    The factorisation is redone by ``ksp.setOperators`` + ``solve`` whenever ``A`` changes; PETSc keeps
    the symbolic analysis when the nonzero pattern is unchanged, which is the case across Newton steps.
    MUMPS pivots, which the indefinite (displacement, pressure) saddle-point tangent needs.
    """
    ksp = PETSc.KSP().create(comm)
    ksp.setOperators(A)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType(package)
    if package == "mumps":
        pc.setFactorSetUpSolverType()
        F = pc.getFactorMatrix()
        F.setMumpsIcntl(14, 200)  # workspace headroom: fill-in of the mixed tangent is uneven
    ksp.setFromOptions()
    return ksp


def solve_factorised(ksp, pairs, blocks):
    """Factorise the operator of ``ksp`` (when it changed) and solve A x = b for every (b, x) of
    ``pairs``; returns the KSP's converged reason (negative: the factorisation failed).

    With MUMPS the right-hand sides go as the columns of one dense block to a single MatMatSolve of
    the factor. Measured on the two solves of a bordered Newton iteration (M = 10 cohesive blister,
    13 561 dofs, the 2-core Debian 12 VM, 2026-12-24): 2.86 ms against 2.87 + 2.47 ms for two KSP
    solves serially, 4.68 ms against 3.86 + 2.71 ms on 2 ranks (the factorisation itself 16-17 ms);
    over the whole M = 10 path to V = 1e3 on 2 ranks (1446 iterations) the 2.7 s it saves lie within
    that VM's +-10 % wall-time noise (docs/benchmarks.md). ``blocks`` (a dict) keeps the dense blocks between calls, keyed by the number of columns;
    :func:`destroy_blocks` frees them.
    """
    pc = ksp.getPC()
    if len(pairs) == 1 or pc.getFactorSolverType() != "mumps":
        for b, x in pairs:
            ksp.solve(b, x)
        return ksp.getConvergedReason()
    ksp.setUp()
    factor = pc.getFactorMatrix()
    if factor.getMumpsInfog(1) < 0:
        return PETSc.KSP.ConvergedReason.DIVERGED_PC_FAILED
    columns = len(pairs)
    if columns not in blocks:
        rows = (pairs[0][1].getLocalSize(), pairs[0][1].getSize())
        blocks[columns] = tuple(PETSc.Mat().createDense((rows, (None, columns)), comm=ksp.comm)
                                for _ in range(2))
        for block in blocks[columns]:
            block.setUp()
    rhs, solution = blocks[columns]
    values = rhs.getDenseArray()
    for j, (b, _) in enumerate(pairs):
        values[:, j] = b.getArray(readonly=True)
    rhs.assemble()
    factor.matSolve(rhs, solution)
    values = solution.getDenseArray()
    for j, (_, x) in enumerate(pairs):
        x.setArray(values[:, j])
    if not np.isfinite(values).all():
        return PETSc.KSP.ConvergedReason.DIVERGED_PC_FAILED
    return PETSc.KSP.ConvergedReason.CONVERGED_ITS


def destroy_blocks(blocks):
    """Free the dense blocks kept by :func:`solve_factorised`."""
    for pair in blocks.values():
        for block in pair:
            block.destroy()
    blocks.clear()
