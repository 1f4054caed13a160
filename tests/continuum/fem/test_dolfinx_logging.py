"""continuum.fem._dolfinx silences the form compiler's build log, and nothing else of the root logger."""

import logging
import os
import subprocess
import sys

import setuptools._distutils

from continuum.fem import _dolfinx  # importing continuum.fem installs the filter under test

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


class _Collect(logging.Handler):
    def __init__(self):
        super().__init__(level=logging.DEBUG)
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def test_root_logger_info_of_a_program_still_reaches_its_handler():
    root = logging.getLogger()
    handler, level = _Collect(), root.level
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    try:
        logging.info("a program's own message")
        root.info("and another")
    finally:
        root.removeHandler(handler)
        root.setLevel(level)
    assert handler.messages == ["a program's own message", "and another"]


def test_build_tool_info_records_are_dropped_and_their_warnings_kept():
    build_file = os.path.join(os.path.dirname(setuptools._distutils.__file__), "spawn.py")
    root = logging.getLogger()
    assert _dolfinx._not_build_tool_chatter in root.filters
    info = logging.LogRecord("root", logging.INFO, build_file, 1, "gcc -c form.c", None, None)
    warning = logging.LogRecord("root", logging.WARNING, build_file, 1, "gcc warned", None, None)
    assert not root.filter(info)
    assert root.filter(warning)


def test_compiling_a_new_form_prints_no_compiler_command_lines(tmp_path):
    # A fresh FFCx cache forces cffi to build the form; that build logs its gcc command lines at INFO
    # on the root logger, which has a stderr handler (FFCx calls logging.basicConfig()).
    script = (
        "import sys, ufl, dolfinx.mesh\n"
        "from mpi4py import MPI\n"
        "from continuum.fem import _dolfinx as dx\n"
        "mesh = dolfinx.mesh.create_unit_square(MPI.COMM_SELF, 2, 2)\n"
        "V = dx.scalar_space(mesh, 1)\n"
        "u, v = ufl.TrialFunction(V), ufl.TestFunction(V)\n"
        "dx.form(2.5 * u * v * ufl.dx, jit_options={'cache_dir': sys.argv[1]})\n")
    proc = subprocess.run([sys.executable, "-c", script, str(tmp_path / "cache")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert any((tmp_path / "cache").iterdir())  # the form was compiled, not found in a cache
    assert "gcc" not in proc.stderr and "build_ext" not in proc.stderr, proc.stderr
