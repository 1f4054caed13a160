"""Where a cohesive-zone Newton iteration goes (``[mpirun -n 2] python -m benchmarks.cohesive_profile``).

Times the assembly, factorisation and bookkeeping methods of :class:`continuum.fem.blister.Blister` on
the M = 10, sigma_max = mu path to V = 30 (the fine base reaching r = 30.5, as for V = 1e3), and a
plain mass matrix on the same mixed space (the cost of inserting 15 x 15 entries a cell).
"""

import argparse
import collections
import functools
import math
import time

import dolfinx
import dolfinx.fem.petsc
import ufl
from mpi4py import MPI

from continuum.fem.blister import Blister
from continuum.fem.cohesive import DEFAULT_GRADING, CohesiveBlister, trajectory, volume_path

TIMED = ("_assemble_tangent", "_solve_tangent", "_assemble_vector", "scalar", "newton")


def timed(totals, counts, name, method):
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return method(self, *args, **kwargs)
        finally:
            totals[name] += time.perf_counter() - t0
            counts[name] += 1
    return wrapper


def mass_matrix_ms(problem, repeats=10):
    u, v = ufl.TrialFunction(problem.W), ufl.TestFunction(problem.W)
    r = ufl.SpatialCoordinate(problem.mesh)[0]
    form = dolfinx.fem.form(ufl.inner(u, v) * 2 * math.pi * r
                            * ufl.dx(metadata={"quadrature_degree": 4}))
    t0 = time.perf_counter()
    for _ in range(repeats):
        problem.K.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(problem.K, form, bcs=problem.bcs)
        problem.K.assemble()
    return 1e3 * (time.perf_counter() - t0) / repeats


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--V-max", type=float, default=30.0)
    parser.add_argument("--grading", type=float, default=DEFAULT_GRADING)
    args = parser.parse_args(argv)
    totals, counts = collections.defaultdict(float), collections.Counter()
    originals = {name: getattr(Blister, name) for name in TIMED}
    for name, method in originals.items():
        setattr(Blister, name, timed(totals, counts, name, method))
    try:
        problem = CohesiveBlister(10.0, r_fine=30.4546617458802, grading=args.grading)
        t0 = time.perf_counter()
        samples = trajectory(problem, [v for v in volume_path(1000.0, 1e-2, 8) if v <= args.V_max])
        seconds = time.perf_counter() - t0
    finally:
        for name, method in originals.items():
            setattr(Blister, name, method)
    mass = mass_matrix_ms(problem)
    comm = MPI.COMM_WORLD
    if comm.rank == 0:
        cells = problem.mesh.topology.index_map(2).size_global
        print(f"ranks {comm.size}, grading {args.grading}, cells {cells}, dofs {problem.dofs}, "
              f"path to V = {samples[-1].V:.4g}: {seconds:.1f} s, {problem.factorizations} "
              f"factorisations, r_b = {samples[-1].r_b:.10f}")
        for name in TIMED:
            if counts[name]:
                print(f"  {name:18s} {totals[name]:8.2f} s {counts[name]:6d} calls "
                      f"{1e3 * totals[name] / counts[name]:8.2f} ms each")
        print(f"  mass matrix on the same space: {mass:.1f} ms")


if __name__ == "__main__":
    main()
