"""The only module that knows which dolfinx version is installed.

Debian 12 ships dolfinx 0.5.2 (UFL 2022.2), Debian 13 ships 0.9.0 (UFL 2024.2). Everything that differs
between them is wrapped here; the rest of the package calls these functions and never branches on
versions. The differences: 0.5.2 builds elements with UFL (``ufl.FiniteElement``, ``VectorElement``,
``MixedElement``, ``EnrichedElement``), names spaces ``FunctionSpace``, wraps dofs as ``u.vector`` and
takes ``jit_params`` / ``form_compiler_params`` and ``apply_lifting(scale=)``; 0.9 builds them with
``basix.ufl``, names them ``functionspace``, wraps dofs as ``u.x.petsc_vec`` and takes ``jit_options``
/ ``form_compiler_options`` and ``apply_lifting(alpha=)``; 0.10's gmshio returns a ``MeshData``.
"""

import logging
import os

import ufl
import dolfinx
import dolfinx.fem
import dolfinx.fem.petsc  # 0.9 needs the explicit import; harmless on 0.5.2
import dolfinx.io
import dolfinx.io.gmshio
import dolfinx.mesh
from petsc4py import PETSc

# FFCx compiles forms with cffi, which raises distutils' verbosity to INFO for the build; setuptools'
# distutils logs through the ROOT logger (setuptools/_distutils/_log.py: logging.getLogger()), and
# FFCx's logging.basicConfig() gives the root a stderr handler, so every compiler command line would
# reach stderr. The filter drops only records below WARNING logged from the build tools' own files;
# a program's own root-logger messages pass (tests/continuum/fem/test_dolfinx_logging.py).
_BUILD_TOOLS = frozenset({"setuptools", "distutils", "_distutils", "cffi"})


def _not_build_tool_chatter(record):
    """False for an INFO/DEBUG record logged from setuptools, distutils or cffi source files."""
    if record.levelno >= logging.WARNING:
        return True
    return _BUILD_TOOLS.isdisjoint(os.path.normpath(record.pathname).split(os.sep))


logging.getLogger().addFilter(_not_build_tool_chatter)

VERSION = tuple(int(p) for p in dolfinx.__version__.split(".")[:2])
LEGACY = VERSION < (0, 7)  # 0.5.x: UFL elements, VectorFunctionSpace, u.vector, *_params


def element(mesh, family, degree, shape=None, discontinuous=False):
    """A UFL element on ``mesh``'s cell: scalar when ``shape`` is None, blocked otherwise."""
    if LEGACY:
        fam = {"Lagrange": "CG", "P": "CG"}.get(family, family)
        if discontinuous:
            fam = "DG"
        if shape is None:
            return ufl.FiniteElement(fam, mesh.ufl_cell(), degree)
        return ufl.VectorElement(fam, mesh.ufl_cell(), degree, dim=shape[0])
    import basix.ufl

    return basix.ufl.element(family, mesh.basix_cell(), degree, shape=shape,
                             discontinuous=discontinuous)


def enriched_vector_element(mesh, degree, bubble_degree, dim):
    """Vector Lagrange element of ``degree`` enriched with the cell bubble of ``bubble_degree``."""
    if LEGACY:
        cell = mesh.ufl_cell()
        scalar = ufl.EnrichedElement(ufl.FiniteElement("CG", cell, degree),
                                     ufl.FiniteElement("Bubble", cell, bubble_degree))
        return ufl.VectorElement(scalar, dim=dim)
    import basix.ufl

    cell = mesh.basix_cell()
    scalar = basix.ufl.enriched_element([basix.ufl.element("Lagrange", cell, degree),
                                         basix.ufl.element("Bubble", cell, bubble_degree)])
    return basix.ufl.blocked_element(scalar, shape=(dim,))


def mixed_element(elements):
    """A mixed element of the given sub-elements (e.g. Taylor-Hood)."""
    if LEGACY:
        return ufl.MixedElement(elements)
    import basix.ufl

    return basix.ufl.mixed_element(elements)


def function_space(mesh, elem):
    """A function space for an element made by :func:`element` or :func:`mixed_element`."""
    if LEGACY:
        return dolfinx.fem.FunctionSpace(mesh, elem)
    return dolfinx.fem.functionspace(mesh, elem)


def vector_space(mesh, degree, family="Lagrange"):
    """A vector Lagrange space of dimension gdim."""
    return function_space(mesh, element(mesh, family, degree, shape=(mesh.geometry.dim,)))


def scalar_space(mesh, degree, family="Lagrange", discontinuous=False):
    """A scalar Lagrange (or DG) space."""
    return function_space(mesh, element(mesh, family, degree, discontinuous=discontinuous))


def petsc_vec(u):
    """The PETSc vector that wraps a Function's degrees of freedom."""
    return u.vector if LEGACY else u.x.petsc_vec


def form(expr, jit_options=None, form_compiler_options=None):
    """Compile a UFL form (the option keyword names differ between versions)."""
    kw = {}
    if LEGACY:
        if jit_options:
            kw["jit_params"] = jit_options
        if form_compiler_options:
            kw["form_compiler_params"] = form_compiler_options
    else:
        if jit_options:
            kw["jit_options"] = jit_options
        if form_compiler_options:
            kw["form_compiler_options"] = form_compiler_options
    return dolfinx.fem.form(expr, **kw)


def model_to_mesh(model, comm, rank=0, gdim=2):
    """(mesh, cell_tags, facet_tags) from the current gmsh model, built on ``rank``."""
    result = dolfinx.io.gmshio.model_to_mesh(model, comm, rank, gdim=gdim)
    if isinstance(result, tuple):
        return result[0], result[1], result[2]
    return result.mesh, result.cell_tags, result.facet_tags  # 0.10 MeshData


def apply_lifting(b, a, bcs, x0=None, scale=1.0):
    """b -= scale * A (g - x0) on Dirichlet rows (``scale`` was renamed ``alpha`` in 0.9)."""
    x0 = [] if x0 is None else x0
    if LEGACY:
        dolfinx.fem.petsc.apply_lifting(b, a, bcs=bcs, x0=x0, scale=scale)
    else:
        dolfinx.fem.petsc.apply_lifting(b, a, bcs=bcs, x0=x0, alpha=scale)


def cell_name(mesh):
    """The mesh's cell name ('triangle', ...)."""
    return mesh.topology.cell_name() if not LEGACY else mesh.ufl_cell().cellname()


def write_fields(path, mesh, functions, t=0.0):
    """Write Functions to a VTK (.pvd) file readable by ParaView.

    Every function is first interpolated onto a Lagrange space of the mesh's geometry degree, the form
    VTK needs. (XDMF is not used: writing a field on the isoparametric blister mesh makes dolfinx
    pull points back through the tip cell, whose geometric Jacobian vanishes at the tip, and 0.5.2
    stops with "Newton method failed to converge for non-affine geometry".)
    """
    degree = mesh.geometry.cmap.degree
    out = []
    for name, u in functions.items():
        shape = u.ufl_shape
        V = function_space(mesh, element(mesh, "Lagrange", degree, shape=shape if shape else None))
        w = dolfinx.fem.Function(V, name=name)
        w.interpolate(u)
        out.append(w)
    with dolfinx.io.VTKFile(mesh.comm, str(path), "w") as vtk:
        vtk.write_function(out, t)


def assemble_scalar(mesh, compiled_form):
    """Assemble a scalar form and sum over ranks (assemble_scalar is rank-local on every version)."""
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(compiled_form))


ScalarType = PETSc.ScalarType
__all__ = ["VERSION", "LEGACY", "element", "mixed_element", "function_space", "vector_space",
           "scalar_space", "petsc_vec", "form", "model_to_mesh", "apply_lifting", "cell_name",
           "write_fields", "assemble_scalar", "ScalarType"]
