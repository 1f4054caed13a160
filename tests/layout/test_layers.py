"""The layers import in one direction only (docs/layout.md), read from the source by an AST scan.

    biofilm (base) <- meshes <- continuum.fem -> continuum.model <- biofilm (base)
    agents <- biofilm (base);   biofilm.cli imports everything, nothing imports it;
    studies and benchmarks use only the public names (``__all__``) of the packages.
"""

import ast
import importlib
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STDLIB = set(sys.stdlib_module_names)
FE_STACK = {"dolfinx", "ufl", "basix", "ffcx", "petsc4py", "slepc4py"}
NUMERIC = {"numpy", "scipy", "numba", "matplotlib", "tqdm", "mpi4py"}
OURS = {"biofilm", "continuum", "agents", "meshes", "studies", "benchmarks"}

# layer -> (the modules it is made of, what its code may import besides the standard library)
LAYERS = {
    # the sweep engine is base (nothing of the science) but may start an mpi4py.futures pool and a
    # tqdm bar; listed first so that it, not "base", is its layer
    "sweep": (("biofilm.sweep",), {"numpy", "biofilm", "mpi4py", "tqdm"}),
    "base": (("biofilm",), {"numpy", "biofilm"}),
    "meshes": (("meshes",), {"numpy", "gmsh", "biofilm", "meshes"}),
    "continuum.model": (("continuum.model",), NUMERIC | {"biofilm", "continuum.model"}),
    "continuum.fem": (("continuum.fem",), NUMERIC | FE_STACK | {"gmsh", "meshio", "biofilm", "meshes", "continuum"}),
    "agents": (("agents",), NUMERIC | {"meshio", "biofilm", "agents"}),
}


def _files(package):
    folder = os.path.join(ROOT, *package.split("."))
    for dirpath, _, names in os.walk(folder):
        for name in names:
            if name.endswith(".py"):
                path = os.path.join(dirpath, name)
                module = os.path.relpath(path, ROOT)[:-3].replace(os.sep, ".").removesuffix(".__init__")
                yield module, path


def _imports(path, module):
    """(imported module, names, line) of every import statement, relative imports resolved."""
    tree = ast.parse(open(path).read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, (), node.lineno
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".")[: len(module.split(".")) - node.level + (path.endswith("__init__.py"))]
                base = ".".join(parts + ([base] if base else []))
            yield base, tuple(a.name for a in node.names), node.lineno


def _layer_of(module):
    if module.startswith("biofilm.cli") or module == "biofilm.__main__":
        return "cli"
    for layer, (prefixes, _) in LAYERS.items():
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return layer
    return None


def _allowed(target, allowed):
    top = target.split(".")[0]
    if top in STDLIB or top == "__future__":
        return True
    if top not in OURS:
        return top in allowed
    if target.startswith("biofilm.cli") or target == "biofilm.cli":
        return False
    return any(target == a or target.startswith(a + ".") for a in allowed if a.split(".")[0] in OURS)


def violations():
    found = []
    for layer, (prefixes, allowed) in LAYERS.items():
        for prefix in prefixes:
            for module, path in _files(prefix):
                if _layer_of(module) != layer:
                    continue  # biofilm.cli lives under biofilm/ but is not the base
                for target, _, line in _imports(path, module):
                    ok = _allowed(target, allowed)
                    if layer == "continuum.fem" and target.split(".")[0] == "continuum":
                        ok = target in ("continuum",) or target.startswith(("continuum.fem", "continuum.model"))
                    if not ok:
                        found.append(f"{os.path.relpath(path, ROOT)}:{line}: {layer} imports {target}")
    return found


def test_every_layer_imports_only_the_layers_below_it():
    assert violations() == []


def test_nothing_outside_the_cli_imports_the_cli():
    bad = []
    for package in ("biofilm", "continuum", "agents", "meshes", "studies", "benchmarks"):
        for module, path in _files(package):
            if _layer_of(module) == "cli":
                continue
            for target, names, line in _imports(path, module):
                if target.startswith("biofilm.cli") or (target == "biofilm" and "cli" in names):
                    bad.append(f"{os.path.relpath(path, ROOT)}:{line}")
    assert bad == []


def test_the_scan_sees_a_violation():
    # the scan itself must be able to fail: a model module that imports dolfinx is reported
    assert not _allowed("dolfinx.fem", LAYERS["continuum.model"][1])
    assert not _allowed("continuum.fem.blister", LAYERS["continuum.model"][1])
    assert not _allowed("continuum.model.growth", LAYERS["agents"][1])
    assert not _allowed("biofilm.cli.grow", LAYERS["agents"][1])
    assert _allowed("biofilm.validate", LAYERS["agents"][1])


def _public(module):
    mod = importlib.import_module(module)
    return set(getattr(mod, "__all__", [n for n in dir(mod) if not n.startswith("_")]))


@pytest.mark.parametrize("package", ["studies", "benchmarks"])
def test_studies_and_benchmarks_use_only_public_names(package):
    bad = []
    for module, path in _files(package):
        for target, names, line in _imports(path, module):
            if target.split(".")[0] not in OURS - {"studies", "benchmarks"}:
                continue
            if any(part.startswith("_") for part in target.split(".")):
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: private module {target}")
                continue
            private = [n for n in names if n.startswith("_")]
            if private:
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: {target} {private}")
                continue
            # a name is public when its module lists it in __all__; constants (UPPER_CASE) and
            # submodules are reached by their module's name
            mod = importlib.import_module(target)
            exported = set(getattr(mod, "__all__", ()))
            unlisted = [n for n in names if n not in exported and not n.isupper()
                        and not isinstance(getattr(mod, n, None), type(os))]
            if unlisted:
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: {target} does not export {unlisted}")
    assert bad == []


def test_the_model_imports_without_dolfinx():
    # the model's promise, checked in a fresh interpreter: importing all of it loads no FE module
    import subprocess

    code = ("import sys, continuum.model, continuum.model.fit, agents.simulation; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            f"{sorted(FE_STACK | {'gmsh'})!r} or m.startswith('continuum.fem')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=ROOT).stdout.strip()
    assert out == "[]"
