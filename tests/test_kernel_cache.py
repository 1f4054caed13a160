"""The Numba kernel cache is keyed by the kernels' sources: a changed callee is never run stale."""

import os
import subprocess
import sys
import textwrap

from biofilm import kernel_cache

CALLER = textwrap.dedent("""
    import numba as nb
    from kernels.callee import value

    @nb.njit(cache=True)
    def outer():
        return value() + 0.5
""")

CALLEE = "import numba as nb\n\n@nb.njit(cache=True)\ndef value():\n    return {}\n"

RUN = textwrap.dedent("""
    import os, sys
    sys.path.insert(0, sys.argv[1])
    if sys.argv[2] == "keyed":
        from biofilm import kernel_cache
        os.environ["NUMBA_CACHE_DIR"] = kernel_cache.kernel_cache_dir(
            [os.path.join(sys.argv[1], "kernels")], environ={"NUMBA_CACHE_DIR": sys.argv[3]})
    else:
        os.environ["NUMBA_CACHE_DIR"] = sys.argv[3]
    from kernels.caller import outer
    print(outer())
""")


def _write(root, name, text):
    pkg = os.path.join(root, "kernels")
    os.makedirs(pkg, exist_ok=True)
    with open(os.path.join(pkg, name), "w") as handle:
        handle.write(text)


def _outer(root, mode, cache):
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", RUN, root, mode, cache], capture_output=True, text=True,
                         env=env, check=True, timeout=300)
    return float(out.stdout.split()[-1])


def test_a_changed_callee_recompiles_its_caller(tmp_path):
    """Numba alone keeps the caller's stale machine code (the control); the keyed folder does not."""
    for mode in ("plain", "keyed"):
        root = str(tmp_path / mode)
        cache = str(tmp_path / (mode + "-cache"))
        for name, text in (("__init__.py", ""), ("caller.py", CALLER), ("callee.py", CALLEE.format(1.0))):
            _write(root, name, text)
        assert _outer(root, mode, cache) == 1.5
        _write(root, "callee.py", CALLEE.format(2.0))     # the caller's file stays untouched
        # Numba checks the caller's own file only, so the caller from the cache still returns 1.5.
        expected = 1.5 if mode == "plain" else 2.5
        assert _outer(root, mode, cache) == expected, mode


def test_the_key_follows_every_kernel_source(tmp_path):
    pkg = tmp_path / "kernels"
    pkg.mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "b.py").write_text("y = 1\n")
    (pkg / "notes.txt").write_text("ignored\n")
    key = kernel_cache.source_key([str(pkg)])
    assert kernel_cache.source_key([str(pkg)]) == key
    (pkg / "notes.txt").write_text("changed\n")
    assert kernel_cache.source_key([str(pkg)]) == key
    (pkg / "b.py").write_text("y = 2\n")
    assert kernel_cache.source_key([str(pkg)]) != key


def test_the_package_kernels_use_the_keyed_folder():
    import numba
    from agents import forces
    from continuum.model import energy_function

    folder = kernel_cache.configure()
    assert numba.config.CACHE_DIR == folder
    kernels = [getattr(m, n) for m in (forces, energy_function) for n in dir(m)
               if isinstance(getattr(m, n), numba.core.registry.CPUDispatcher)]
    assert kernels
    for kernel in kernels:
        assert kernel._cache._cache_path.startswith(folder + os.sep), kernel
    assert kernel_cache.source_key([os.path.join(kernel_cache._root(), p)
                                    for p in kernel_cache.KERNEL_PACKAGES]) in folder


def test_a_child_process_finds_the_same_folder_and_an_unwritable_one_is_skipped(tmp_path):
    folders = [str(tmp_path)]
    first = kernel_cache.kernel_cache_dir(folders, environ={"NUMBA_CACHE_DIR": str(tmp_path / "c")})
    assert first == str(tmp_path / "c" / ("biofilm-" + kernel_cache.source_key(folders)))
    # what configure() exports is found again by a child, not nested under itself
    assert kernel_cache.kernel_cache_dir(folders, environ={"NUMBA_CACHE_DIR": first}) == first
    # a folder that cannot be written is skipped (Numba would fall back to the unkeyed __pycache__)
    blocked = tmp_path / "file"
    blocked.write_text("not a folder\n")
    chosen = kernel_cache.kernel_cache_dir(folders, environ={"NUMBA_CACHE_DIR": str(blocked)})
    assert not chosen.startswith(str(blocked)) and os.path.isdir(chosen)
    assert os.path.basename(chosen).endswith(kernel_cache.source_key(folders))
    os.rmdir(chosen)
