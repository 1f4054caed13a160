"""PETSc linear solvers used by the finite-element problems."""

from petsc4py import PETSc

__all__ = ["direct_solver"]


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
