"""The volume-controlled axisymmetric blister (eq. 7): a biofilm of volume V inflates the gel.

Lengths are in units of the basal radius r_b and stresses in units of the shear modulus mu, so the
solution at prescribed V is the solution at x = V / r_b^3 and

    f(x) = U_e / (mu r_b^3),   p / mu = dU_e/dV = f'(x),   F(x) = x f'(x) - f(x),   h = u_z(0, 0) / r_b.

Weak form (Lagrangian of the gel with the cavity pressure P as multiplier of the volume constraint)

    L(u, q, P) = int psi(F, q) 2 pi R dA  -  P (V(u) - V_target),
    V(u)       = int_{delaminated face} 2 pi (R + u_r) u_z (1 + du_r/dR) dR,

where V(u) is the volume between the deformed face and the glass (divergence theorem; exact also when
the face overhangs). dV/du is the follower pressure load on the deformed face, and its second variation
is the load stiffness, so the tangent is the exact Hessian of L. Newton's method is bordered: with the
tangent K and g = dV/dw, each iteration solves K a = -G and K b = g with one factorisation and sets
dP = (V_target - V - g.a) / (g.b), dw = a + dP b. The pressure is thus an unknown and the problem stays
well posed on a pressure plateau, where a pressure-controlled solve would not.
"""

import dataclasses
import math

import numpy as np
import ufl
import dolfinx
from mpi4py import MPI
from petsc4py import PETSc

from biofilm import validate
from biofilm.errors import ConvergenceError
from continuum.fem import _dolfinx as dfx
from continuum.fem.lattice_law import LATTICE_NU, lattice_energy
from continuum.fem.materials import (displacement_gradient, invariants, lame_lambda,
                                     neo_hookean_mixed)
from continuum.fem.mesh import load
from continuum.fem.solvers import direct_solver
from meshes.blister import blister_msh, AXIS, BONDED, DELAMINATED

__all__ = ["State", "Blister", "cavity_volume", "check_nu", "NU_MIN"]

DEFAULT_LEVEL = 1
DEFAULT_R_OUT = 50.0
# Level 0 has 4 cells along the quarter eta in [0, pi/2]; level 1 (8 cells, 1.9 s to x = 1000) is the
# default. Finer isoparametric meshes resolve a tip instability of the incompressible fold at the crack
# tip (12 cells: Newton fails near x = 0.45; 16 cells: near x = 0.2), see docs/energy-function.md.
CELLS_PER_QUARTER = 4


@dataclasses.dataclass
class State:
    """The converged solution at one volume (in units of r_b^3, mu)."""

    x: float
    f: float
    p: float
    h: float
    newton_iterations: int
    dp: float = math.nan  # dp/dx = f''(x) from the bordered tangent, 1 / (g . K^-1 g)

    @property
    def F(self):
        """F = x f'(x) - f(x) (eq. 14)."""
        return self.x * self.p - self.f


class Blister:
    """Incompressible (or compressible) neo-Hookean gel half-space inflated at prescribed volume.

    Parameters
    ----------
    level : int
        Mesh refinement level of :func:`meshes.blister.blister_msh` (each level halves cell sizes).
    R_out : float
        Truncation radius of the gel in units of r_b; the far boundary is traction-free.
    nu : float
        Poisson ratio; 0.5 (default) is exactly incompressible, otherwise in [0.25, 0.5)
        (:func:`check_nu`).
    degree : int
        Polynomial degree of the displacement; the pressure field is continuous of degree - 1.
    quadrature_degree : int
        Quadrature degree of the cell integrals.
    cells_per_quarter, geometry_order : int
        Mesh family (see :func:`meshes.blister.blister_msh`).
    xi_cells : int, optional
        Cells along xi at level 0 (default: nearest to square cells; see
        :func:`meshes.blister.blister_msh`).
    bubble : bool
        Enrich the displacement with the cubic cell bubble (with ``pressure="dg1"``: the stable
        P2+ / P1disc pair of Crouzeix and Raviart).
    factorization : {"lu", "ldlt"}
        MUMPS LU (default) or symmetric-indefinite LDL^T of the tangent, which is symmetric (the
        Hessian of the Lagrangian, Dirichlet rows and columns eliminated): LDL^T takes about 30 %
        less time a path (docs/benchmarks.md).
    pressure : {"continuous", "dg0", "dg1"}
        Pressure space: continuous P(degree-1) (Taylor-Hood, default, most accurate per dof) or
        discontinuous P0 / P1. The discontinuous P1 pressure does not show the crack-tip instability
        of Taylor-Hood on fine meshes (it reaches x = 1000 at 32 cells a quarter) but converges from
        above, more slowly (docs/energy-function.md).
    comm : MPI communicator
    loading : {"follower", "dead"}
        "follower" (default): P is the pressure on the deformed face and V the volume of eq. (7)
        (:func:`cavity_volume`). "dead": P is a vertical force per reference area of the face and V
        its work conjugate, the linear volume int 2 pi R u_z dR (the load of the particle gel's
        blister, :mod:`agents.blister`); the two agree as x -> 0.
    law : {"neo-hookean", "lattice"}
        The gel's stored energy: the neo-Hookean solid (default) or the Cauchy–Born law of the
        agents' spring lattice (:mod:`continuum.fem.lattice_law`, nu = 1/4 only), in units of the
        lattice's shear modulus.
    """

    max_newton_iterations = 12  # per volume step in solve_to, before a cutback

    def __init__(self, level=DEFAULT_LEVEL, R_out=DEFAULT_R_OUT, nu=0.5, degree=2,
                 quadrature_degree=4, cells_per_quarter=CELLS_PER_QUARTER, geometry_order=2,
                 pressure="continuous", comm=MPI.COMM_WORLD, xi_cells=None, bubble=False,
                 factorization="lu", loading="follower", law="neo-hookean"):
        self.xi_cells = xi_cells
        self.law_name = validate.choice("law", law, ("neo-hookean", "lattice"))
        if law == "lattice" and nu != LATTICE_NU:
            raise ValueError(f"the lattice law has nu = {LATTICE_NU:g}; got nu = {nu!r}")
        self.loading = validate.choice("loading", loading, ("follower", "dead"))
        self.nu = check_nu(nu)
        self.level = validate.integer("level", level, minimum=0)
        self.R_out = validate.positive("R_out", R_out)
        self.comm = comm
        validate.choice("pressure", pressure, ("continuous", "dg0", "dg1"))
        path = self._mesh_file(cells_per_quarter, geometry_order) if comm.rank == 0 else None
        path = comm.bcast(str(path) if path is not None else None, root=0)
        self.mesh, _, self.facets = load(path, comm)
        mesh = self.mesh
        P2 = (dfx.enriched_vector_element(mesh, degree, 3, 2) if bubble else
              dfx.element(mesh, "Lagrange", degree, shape=(2,)))
        P1 = (dfx.element(mesh, "Lagrange", degree - 1) if pressure == "continuous" else
              dfx.element(mesh, "DG", int(pressure[-1]), discontinuous=True))
        self.W = dfx.function_space(mesh, dfx.mixed_element([P2, P1]))
        self.w = dolfinx.fem.Function(self.W)
        u, q = ufl.split(self.w)
        self.P = dolfinx.fem.Constant(mesh, PETSc.ScalarType(0.0))
        R = ufl.SpatialCoordinate(mesh)[0]
        inv_lambda = 0.0 if self.nu == 0.5 else 1.0 / lame_lambda(1.0, self.nu)

        H = displacement_gradient(u, R)
        guard = None
        if self.law_name == "lattice":
            # the pressure field is not a multiplier of this law: q^2 / 2 pins it at q = 0
            psi = lattice_energy(H, mu=1.0) - 0.5 * q**2
            # springs stay finite through an inverted element; ln J does not, and the energy's
            # finiteness is what newton() checks for inversion (1e-300 ln J adds nothing else)
            guard = 1e-300 * invariants(H)[1]
        else:
            psi = neo_hookean_mixed(H, q, mu=1.0, inv_lambda=inv_lambda)
        dx = ufl.dx(metadata={"quadrature_degree": quadrature_degree})
        ds = ufl.Measure("ds", domain=mesh, subdomain_data=self.facets,
                         metadata={"quadrature_degree": quadrature_degree})
        Pi = psi * 2 * math.pi * R * dx
        energy = Pi if guard is None else Pi + guard * 2 * math.pi * R * dx
        interface, volume = self._boundary_forms(u, R, ds)
        lagrangian = Pi - self.P * volume if interface is None else Pi + interface - self.P * volume
        dw, w_ = ufl.TrialFunction(self.W), ufl.TestFunction(self.W)
        G = ufl.derivative(lagrangian, self.w, w_)
        self._forms = {
            "energy": dfx.form(energy),
            "volume": dfx.form(volume),
            "G": dfx.form(G),
            "K": dfx.form(ufl.derivative(G, self.w, dw)),
            "g": dfx.form(ufl.derivative(volume, self.w, w_)),
        }

        fdim = mesh.topology.dim - 1
        self.bcs = []
        for tag, components in self._clamped_boundaries():
            for c in components:
                sub = self.W.sub(0).sub(c)
                Vc, _ = sub.collapse()
                dofs = dolfinx.fem.locate_dofs_topological((sub, Vc), fdim, self.facets.find(tag))
                self.bcs.append(dolfinx.fem.dirichletbc(dolfinx.fem.Function(Vc), dofs, sub))

        self.K = dolfinx.fem.petsc.create_matrix(self._forms["K"])
        self.G = dolfinx.fem.petsc.create_vector(self._forms["G"])
        self.g = dolfinx.fem.petsc.create_vector(self._forms["g"])
        self.a = self.K.createVecRight()
        self.b = self.K.createVecRight()
        validate.choice("factorization", factorization, ("lu", "ldlt"))
        self.ksp = direct_solver(self.K, comm)
        if factorization == "ldlt":
            self.K.setOption(PETSc.Mat.Option.SYMMETRIC, True)
            pc = self.ksp.getPC()
            pc.setType("cholesky")
            pc.setFactorSolverType("mumps")
            pc.setFactorSetUpSolverType()
            pc.getFactorMatrix().setMumpsIcntl(14, 200)
        self._apex = self._apex_dof()
        self.factorizations = 0  # for benchmarks: the cost of a path is about one per iteration
        self.V = 0.0
        self._tangent = None  # (b, g.b) at the last converged state, for the predictor
        self._log_step = None  # the adaptive step in ln V, kept from one solve_to call to the next
        self.dofs = self.W.dofmap.index_map.size_global * self.W.dofmap.index_map_bs

    # -- the parts a subclass may change (continuum.fem.cohesive) ----------------------------------
    def _mesh_file(self, cells_per_quarter, geometry_order):
        """Path of the ``.msh`` file (called on rank 0 only)."""
        return blister_msh(self.level, self.R_out, cells_per_quarter, geometry_order,
                           xi_cells=self.xi_cells)

    def _boundary_forms(self, u, R, ds):
        """(interface energy or None, cavity volume V(u)) as UFL forms.

        Here the base outside the disc is clamped, so there is no interface energy, and the biofilm
        fills the space between the glass and the delaminated face.
        """
        if self.loading == "dead":
            return None, 2 * math.pi * R * u[1] * ds(DELAMINATED)
        return None, cavity_volume(u, R, ds(DELAMINATED))

    def _clamped_boundaries(self):
        """(facet tag, clamped displacement components) pairs: bonded base and symmetry axis."""
        return ((BONDED, (0, 1)), (AXIS, (0,)))

    def _converged(self):
        """Called once per converged volume step (a history-dependent subclass updates it here)."""

    def _accept_step(self, log_step):
        """Whether solve_to keeps a converged step of ``log_step`` in ln V (False: halve it and redo)."""
        return True

    # -- assembly -------------------------------------------------------------------------------
    def _assemble_vector(self, vec, form):
        with vec.localForm() as local:
            local.set(0.0)
        dolfinx.fem.petsc.assemble_vector(vec, form)
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        dolfinx.fem.petsc.set_bc(vec, self.bcs)

    def _assemble_residual(self):
        """Assemble the residual G and the volume gradient g at the current state; the volume V(u)."""
        self._assemble_vector(self.G, self._forms["G"])
        self._assemble_vector(self.g, self._forms["g"])
        return self.scalar("volume")

    def _assemble_tangent(self):
        self.K.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(self.K, self._forms["K"], bcs=self.bcs)
        self.K.assemble()

    def scalar(self, name):
        """Assemble one of the scalar forms ('energy', 'volume') over all ranks."""
        return dfx.assemble_scalar(self.mesh, self._forms[name])

    def _apex_dof(self):
        sub = self.W.sub(0).sub(1)
        Vc, _ = sub.collapse()
        dofs = dolfinx.fem.locate_dofs_geometrical(
            (sub, Vc), lambda X: np.logical_and(np.abs(X[0]) < 1e-12, np.abs(X[1]) < 1e-12))
        return dofs[0]

    def apex_height(self):
        """u_z at (r, z) = (0, 0), the apex of the cavity (in units of r_b)."""
        local = self.w.x.array[self._apex[0]] if len(self._apex) else -np.inf
        return float(self.comm.allreduce(local, op=MPI.MAX))

    def _update(self, vec, scale=1.0):
        wvec = dfx.petsc_vec(self.w)
        wvec.axpy(scale, vec)
        wvec.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)

    # -- solution -------------------------------------------------------------------------------
    def snapshot(self):
        """A copy of the current solution (for restoring after a failed step)."""
        return self.w.x.array.copy(), float(self.P.value), self.V, self._tangent

    def restore(self, snap):
        """Restore a :meth:`snapshot`."""
        array, P, V, tangent = snap
        self.w.x.array[:] = array
        self.P.value = P
        self.V = V
        self._tangent = tangent

    def newton(self, V_target, etol=1e-7, vtol=1e-10, max_iterations=12, predicted=None):
        """Bordered Newton at prescribed volume; returns the iteration count or raises ConvergenceError.

        Converged when the volume error is below ``vtol`` V_target and the energy norm of the Newton
        correction, |dw . G|, is below ``etol`` times the pressure work P V (the error it leaves in f is
        of second order in the correction). A residual-norm test would not do: its round-off floor
        grows with the conditioning of the tangent, from 1e-9 P |g| at small x on the level-1 mesh to
        1e-6 at x = 0.26 on level 2, where the corrections are already at round-off. ``predicted`` is
        the (vector, dP) step already applied by :meth:`predict`; it is backtracked like a Newton step
        if it inverts an element.
        """
        history = []
        step, step_P = predicted if predicted is not None else (None, 0.0)
        damping = 1.0
        for iteration in range(max_iterations + 1):
            volume = self._assemble_residual()
            # ln J is undefined for an inverted element; its derivative 1/J is not, so the energy, not
            # the residual, is what detects inversion.
            residual = self.G.norm() + 0.0 * self.scalar("energy")
            while not (np.isfinite(residual) and np.isfinite(volume)):
                # An element turned inside out (J <= 0, ln J undefined): halve the last step back.
                # (dolfinx's NewtonSolver cannot be used: it has no bordered volume constraint.)
                if step is None or damping < 2.0**-10:
                    raise ConvergenceError("non-finite residual: an element inverted (J <= 0)", history)
                damping *= 0.5
                self._update(step, -damping)
                self.P.value = float(self.P.value) - damping * step_P
                volume = self._assemble_residual()
                residual = self.G.norm() + 0.0 * self.scalar("energy")
            self._assemble_tangent()
            self.G.scale(-1.0)
            reason = self._solve_tangent()
            if reason < 0:
                raise ConvergenceError(f"linear solver failed (KSP reason {reason})", history)
            gb = self.g.dot(self.b)
            dP = (V_target - volume - self.g.dot(self.a)) / gb
            self.a.axpy(dP, self.b)
            energy_error = abs(self.a.dot(self.G)) / max(abs(float(self.P.value) * V_target), 1e-300)
            volume_error = abs(volume - V_target) / V_target
            history.append((energy_error, volume_error))
            self._update(self.a)
            self.P.value = float(self.P.value) + dP
            # Converged when this correction was small and the corrected state meets the volume
            # (checked after the update: one scalar assembly, where waiting for the next iteration
            # would cost a factorisation), unless the correction inverted an element (then the next
            # iteration backtracks it like any other step).
            # (With the dead load the volume is linear in u, so the first correction from an
            # equilibrium, where G = 0 and the energy test is void, always meets it: at least one
            # more iteration then measures the nonlinearity.)
            first_of_dead = iteration == 0 and self.loading == "dead"
            if energy_error <= etol and not first_of_dead and self._accept(
                    V_target, vtol, volume_error, energy_error <= self.early_accept * etol, gb):
                self.V = V_target
                self._tangent = (self.b.copy(), gb)
                self._converged()
                return iteration + 1
            step, step_P, damping = self.a, dP, 1.0
        raise ConvergenceError(f"Newton did not converge in {max_iterations} iterations", history)

    def _solve_tangent(self):
        """Factorise K and solve K a = -G (G already negated) and K b = g; the KSP's converged reason.

        Measured and not taken (M = 10 cohesive path, V = 422-750, serial, 2026-12-15): the last
        factorisation as preconditioner of GMRES on the current tangent, refactored when GMRES
        needed more than 10 iterations, cut the factorisations from 685 to 249 but cost 6955 GMRES
        iterations (MUMPS's triangular solves, 11-17 ms each against 0.10 s a factorisation), 299 s
        against 170 s, same r_b to 1e-10. Nor a modified Newton (M = 10 to V = 1e3, serial, 2026-12-23):
        the factorised tangent kept for the next iterate of a solve while the energy error fell tenfold
        an iterate, else that correction redone with a fresh one, took 105 s (2015 iterations, 16
        failed solves) against 88 s (1446, 6) with a fresh tangent each iterate.
        """
        self.ksp.setOperators(self.K)
        self.ksp.solve(self.G, self.a)
        self.ksp.solve(self.g, self.b)
        self.factorizations += 1
        return self.ksp.getConvergedReason()

    #: Shortest step in ln V that solve_to attempts. Without it a path that approaches a limit point
    #: creeps: each step converges a little shorter than the last and restarts the cutback count,
    #: until the step reaches the round-off of V. Measured (M = 10, H = 1, the area measure on the
    #: fixed scale 2 delta_c, level 0; 2026-12-25): from V = 109.674 the steps converged at 3e-5,
    #: 8e-6, ... 1e-9 in ln V toward V = 109.682128, failed solves in between (1-2 s each), and the
    #: path made no output for 14 min. On the stand-in of tests/continuum/fem/test_step_control.py
    #: the floor ends such a creep after 69 solves instead of 178. ConvergenceError carries the
    #: step, which trajectories treat as a snap-through (crossed, or the path stops with exit 3).
    min_log_step = 1e-7

    #: Step control of solve_to: grow the log-V step by half after at most this many iterations,
    #: shrink it to 0.7 after more than ``step_shrink_above``.
    step_grow_at_most = 4
    step_shrink_above = 8

    #: A correction below this fraction of etol may end Newton on the volume after it (see _accept):
    #: 1 (default) saves a factorisation at most volume steps (a 71-point path on the 20-cell mesh of
    #: the f table: 332 -> 271 factorisations); 0 waits for the next iteration as before.
    early_accept = 1.0

    #: Scalar corrections of the volume along b = K^-1 g that :meth:`_accept` may add after a tiny
    #: correction whose volume still misses vtol (0: none, the f table's solver).
    volume_projections = 0

    def _accept(self, V_target, vtol, volume_error, tiny, gb):
        """Whether the corrected state is finite and has the volume V_target to ``vtol``.

        ``volume_error`` is that of the state before the correction: when it already met vtol, the
        (smaller, second-order) error after it does too. Otherwise, when the correction was ``tiny``
        (below ``early_accept`` etol), the volume after it is checked: one scalar assembly instead of
        another factorisation. If it still misses vtol, up to :attr:`volume_projections` steps
        s (b, 1), s = (V_target - V) / (g.b), move the state along the constrained tangent of the
        factorised system onto the volume: K b = g, so such a step changes the residual
        G = dPi - P g only at second order in s and leaves the energy test met.
        """
        if not np.isfinite(self.scalar("energy")):
            return False
        if volume_error <= vtol:
            return True
        if not tiny:
            return False
        for projection in range(self.volume_projections + 1):
            volume = self.scalar("volume")
            if abs(volume - V_target) <= vtol * V_target:
                return bool(projection == 0 or np.isfinite(self.scalar("energy")))
            if projection == self.volume_projections:
                return False
            s = (V_target - volume) / gb
            self._update(self.b, s)
            self.P.value = float(self.P.value) + s
        return False

    def predict(self, V_target):
        """Tangent predictor: move along dw/dV = b / (g.b) from the last converged state."""
        if self._tangent is None:
            return None
        b, gb = self._tangent
        dV = V_target - self.V
        step = b.copy()
        step.scale(dV / gb)
        self._update(step)
        self.P.value = float(self.P.value) + dV / gb
        return step, dV / gb

    def state(self, iterations):
        """The :class:`State` at the current (converged) solution."""
        dp = 1.0 / self._tangent[1] if self._tangent is not None else math.nan
        return State(x=self.V, f=self.scalar("energy"), p=float(self.P.value), h=self.apex_height(),
                     newton_iterations=iterations, dp=dp)

    def solve_to(self, V_target, max_step_ratio=2.0, max_cutbacks=10, log=None):
        """Walk the volume from its current value to ``V_target`` along a logarithmic path.

        The step (in log V) adapts: it grows by half after a step that converged in at most four
        Newton iterations, shrinks after a slow one, and is halved when Newton fails (cutback). After
        ``max_cutbacks`` consecutive failures, or when the step falls below :attr:`min_log_step`,
        ConvergenceError is raised with the step and the residual history. Returns the State at
        V_target and the list of cutback events.
        """
        V_target = validate.positive("x", V_target)
        events = []
        total_iterations = 0
        log_cap = math.log(max_step_ratio)
        while self.V != V_target:
            V0 = self.V
            log_step = min(self._log_step or log_cap, log_cap)
            for cutbacks in range(max_cutbacks + 1):
                if V0 <= 0.0:
                    V_next = V_target * 0.5**cutbacks  # first step from the undeformed, nearly linear
                else:
                    ratio = math.exp(log_step)
                    V_next = min(V_target, V0 * ratio) if V_target > V0 else max(V_target, V0 / ratio)
                    if V_next == V0:
                        # the step has shrunk below the round-off of V: no step left to take (and
                        # none that the friction of a growth step could be measured on)
                        last = events[-1] if events else {}
                        raise ConvergenceError(
                            f"the volume step from V={V0:.6g} toward V={V_target:.6g} shrank below "
                            f"round-off", last.get("history", []), step=(V0, V_next))
                    if log_step < self.min_log_step:
                        # Steps that succeed ever shorter each restart the cutback count, so a path
                        # creeping up to a limit point would go on to the round-off of V (see
                        # min_log_step): the path does not go on past V0 by stepping.
                        last = events[-1] if events else {}
                        raise ConvergenceError(
                            f"the volume step from V={V0:.6g} toward V={V_target:.6g} shrank below "
                            f"{self.min_log_step:g} in ln V (a limit point of the path)",
                            last.get("history", []), step=(V0, V_next))
                snap = self.snapshot()
                try:
                    predicted = self.predict(V_next)
                    iterations = self.newton(V_next, predicted=predicted,
                                             max_iterations=self.max_newton_iterations)
                except ConvergenceError as exc:
                    self.restore(snap)
                    events.append({"event": "cutback", "from": V0, "to": V_next, "reason": str(exc),
                                   "history": exc.history})
                    if log:
                        log(f"cutback at V={V_next:.4g}: {exc}")
                    log_step *= 0.5
                    continue
                if not self._accept_step(log_step if V0 > 0.0 else math.inf):
                    self.restore(snap)
                    events.append({"event": "refine", "from": V0, "to": V_next})
                    log_step *= 0.5
                    continue
                total_iterations += iterations
                if iterations <= self.step_grow_at_most:
                    log_step *= 1.5
                elif iterations > self.step_shrink_above:
                    log_step *= 0.7
                self._log_step = log_step
                break
            else:
                last = events[-1]
                # a converged step refused by _accept_step (a refinement) has no Newton history
                reason = last.get("reason", "the converged step was refused (_accept_step)")
                raise ConvergenceError(
                    f"no convergence from V={V0:.6g} toward V={V_target:.6g} after {max_cutbacks} "
                    f"cutbacks: {reason}", last.get("history", []), step=(V0, V_next))
        return self.state(total_iterations), events

    def destroy(self):
        """Free the PETSc objects."""
        for obj in (self.ksp, self.K, self.G, self.g, self.a, self.b):
            obj.destroy()


def cavity_volume(u, R, ds_face, weight=None):
    """V(u) = int 2 pi (R + u_r) u_z (1 + du_r/dR) dR over the face the biofilm fills.

    The volume between the deformed face and the glass z = 0, by the divergence theorem (exact also
    when the face overhangs); ``weight`` (0..1) restricts it to the opened part of an interface.
    """
    integrand = 2 * math.pi * (R + u[0]) * u[1] * (1 + u[0].dx(0))
    return (integrand if weight is None else weight * integrand) * ds_face


#: Lowest Poisson ratio accepted: the particle gel's 1/4 (agents.gel), the lowest one measured
#: (docs/energy-function.md, stress test). The mixed form itself needs only lambda > 0, i.e. nu > 0.
NU_MIN = 0.25


def check_nu(nu):
    """The Poisson ratio must be 1/2 (incompressible) or lie in [NU_MIN, 0.5) = [0.25, 0.5)."""
    v = validate.finite("nu", nu)
    if v != 0.5 and not NU_MIN <= v < 0.5:
        raise ValueError(f"nu must be 0.5 or lie in [{NU_MIN:g}, 0.5), got {nu!r}")
    return v
