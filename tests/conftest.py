import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def biofilm_command(*args, ranks=1):
    """The argv that runs the ``biofilm`` CLI of this interpreter, under mpirun when ranks > 1."""
    cmd = [sys.executable, "-m", "biofilm", *map(str, args)]
    if ranks > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            pytest.skip("mpirun not installed")
        cmd = [mpirun, "-n", str(ranks), *cmd]
    return cmd


@pytest.fixture
def run_cli(request):
    """Run the CLI; return (returncode, stdout, stderr). Under mpirun only in a test marked ``mpi``."""

    def _run(*args, ranks=1, cwd=None, timeout=1200):
        if ranks > 1 and request.node.get_closest_marker("mpi") is None:
            pytest.fail("a test that spawns mpirun must be marked @pytest.mark.mpi")
        env = dict(os.environ)
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
        proc = subprocess.run(biofilm_command(*args, ranks=ranks), capture_output=True, text=True,
                              cwd=cwd or ROOT, env=env, timeout=timeout)
        return proc.returncode, proc.stdout, proc.stderr

    return _run
