"""biofilm.files (the one writer) and the CLI's mapping of typed errors onto exit statuses."""

import argparse
import importlib
import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from biofilm import files
from biofilm.errors import ConvergenceError, SolverError
from continuum.model.energy_function import DEFAULT_TABLE
from meshes.cache import cached_msh

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# biofilm.cli re-exports the function main, which hides the module of the same name.
cli_main = importlib.import_module("biofilm.cli.main")


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1], [0, 1])
    return fig


def _csv(path):
    files.write_csv_atomic(path, ["# c"], ["x"], [[1.5]])


def _json(path):
    files.write_json_atomic(path, {"x": 1.5})


def _npz(path):
    files.write_npz_atomic(path, a=np.arange(3.0))


def _png(path):
    import matplotlib.pyplot as plt

    fig = _figure()
    try:
        files.save_figure(fig, path)
    finally:
        plt.close(fig)


WRITERS = {"csv": _csv, "json": _json, "npz": _npz, "png": _png}


@pytest.fixture
def umask():
    old = os.umask(0o022)
    os.umask(old)

    def set_umask(mask):
        os.umask(mask)
        return mask

    yield set_umask
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_mode_is_what_open_gives_under_the_umask(tmp_path, umask, mask, kind):
    umask(mask)
    target = tmp_path / f"out.{kind}"
    WRITERS[kind](target)
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~mask
    # Replacing an existing file gives the same mode, and leaves only the target in the folder.
    WRITERS[kind](target)
    assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~mask
    assert os.listdir(tmp_path) == [target.name]


def test_csv_bytes_are_comments_then_csv_rows_with_repr_floats(tmp_path):
    path = tmp_path / "t.csv"
    files.write_csv_atomic(path, ["# a comment"], ["x", "name"], [[0.1, "a"], [np.float64(1e-300), 3]])
    assert path.read_bytes() == b"# a comment\nx,name\r\n0.1,a\r\n1e-300,3\r\n"


class Boom(Exception):
    pass


@pytest.mark.parametrize("interrupt", [Boom, KeyboardInterrupt])
def test_a_failing_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path, interrupt):
    path = tmp_path / "t.csv"
    path.write_text("old\n")

    def rows():
        yield [1.0]
        raise interrupt()

    with pytest.raises(interrupt):
        files.write_csv_atomic(path, ["# new"], ["x"], rows())
    with pytest.raises(interrupt):
        with files.atomic_open(tmp_path / "t.csv", "wb") as fh:
            fh.write(b"half")
            raise interrupt()
    assert path.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["t.csv"]


def test_a_failing_figure_keeps_the_old_file(tmp_path):
    import matplotlib.pyplot as plt

    path = tmp_path / "f.png"
    path.write_bytes(b"old")
    fig = _figure()
    try:
        with pytest.raises(ValueError):
            files.save_figure(fig, path, format="no-such-format")
    finally:
        plt.close(fig)
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["f.png"]


def test_a_failing_mesh_build_leaves_nothing_and_a_good_one_is_cached(tmp_path):
    def bad(path):
        assert path.endswith(".msh") and os.path.basename(path).startswith(".")
        with open(path, "w") as fh:
            fh.write("$MeshFormat half")
        raise Boom()

    with pytest.raises(Boom):
        cached_msh("test", {"a": 1}, bad, directory=tmp_path)
    assert os.listdir(tmp_path) == []
    calls = []

    def good(path):
        calls.append(path)
        with open(path, "w") as fh:
            fh.write("$MeshFormat\n")

    first = cached_msh("test", {"a": 1}, good, directory=tmp_path)
    again = cached_msh("test", {"a": 1}, good, directory=tmp_path)
    assert first == again and len(calls) == 1
    assert first.read_text() == "$MeshFormat\n" and os.listdir(tmp_path) == [first.name]


def _null_device(tmp_path):
    """A character device like /dev/null inside tmp_path (a writer that renamed over it would replace
    only this node, never the machine's /dev/null); a link to /dev/null where mknod is not permitted."""
    node = tmp_path / "null"
    try:
        os.mknod(node, 0o666 | stat.S_IFCHR, os.stat("/dev/null").st_rdev)
    except (PermissionError, OSError):
        os.symlink("/dev/null", node)
    return node


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_a_device_is_written_not_replaced(kind, tmp_path):
    node = _null_device(tmp_path)
    was_link = node.is_symlink()
    WRITERS[kind](str(node))
    assert stat.S_ISCHR(os.stat(node).st_mode)
    assert node.is_symlink() == was_link
    assert os.listdir(tmp_path) == ["null"]


def test_a_fifo_is_written_directly(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    try:
        _csv(fifo)
        data = os.read(reader, 1 << 16)
    finally:
        os.close(reader)
    assert data == b"# c\nx\r\n1.5\r\n"
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert os.listdir(tmp_path) == ["pipe"]


def test_dev_stdout_as_a_pipe_is_written_directly():
    code = ("from biofilm.files import write_csv_atomic; "
            "write_csv_atomic('/dev/stdout', ['# c'], ['x'], [[1.5]])")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, cwd=ROOT, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout == b"# c\nx\r\n1.5\r\n"


def test_a_symlink_is_followed_and_kept(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    files.write_json_atomic(link, {"a": [1, 2]})
    assert link.is_symlink() and json.loads(real.read_text()) == {"a": [1, 2]}


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_a_directory_target_is_a_value_error_naming_it(tmp_path, kind):
    target = tmp_path / "d"
    target.mkdir()
    with pytest.raises(ValueError, match=f"{target} is a directory"):
        WRITERS[kind](target)
    assert os.listdir(target) == [] and os.listdir(tmp_path) == ["d"]
    with pytest.raises(ValueError, match=f"--out {target} is a directory"):
        files.check_target(target, "--out")


def test_jsonable_numpy_and_non_finite():
    value = {1: np.array([1.0, np.nan, np.inf]), "t": (np.int64(3), np.bool_(True)),
             "x": np.float32(0.5), "m": np.arange(4).reshape(2, 2), "n": -np.inf, "s": "a"}
    got = files.jsonable(value)
    assert got == {"1": [1.0, None, None], "t": [3, True], "x": 0.5, "m": [[0, 1], [2, 3]],
                   "n": None, "s": "a"}
    assert type(got["t"][0]) is int and type(got["t"][1]) is bool and type(got["x"]) is float
    assert json.loads(json.dumps(got, allow_nan=False)) == got


def test_json_file_has_null_for_nan(tmp_path):
    path = tmp_path / "s.json"
    files.write_json_atomic(path, {"v": np.float64("nan"), "a": np.zeros(2)})
    assert path.read_text() == '{\n  "v": null,\n  "a": [\n    0.0,\n    0.0\n  ]\n}\n'


def test_npz_is_written_at_exactly_its_name(tmp_path):
    path = tmp_path / "checkpoint"
    files.write_npz_atomic(path, a=np.arange(3))
    with np.load(path) as data:
        assert data["a"].tolist() == [0, 1, 2]
    assert os.listdir(tmp_path) == ["checkpoint"]


# ------------------------------------------------------------------ the CLI's exit statuses
def _run_main(monkeypatch, capsys, error):
    class Failing:
        @staticmethod
        def run(args):
            raise error

    parser = argparse.ArgumentParser()
    parser.add_argument("command")
    parser.add_argument("--json", action="store_true")
    monkeypatch.setattr(cli_main, "build_parser", lambda only=None: (parser, {"x": Failing}))
    try:
        status = cli_main.main(["x"])
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err.splitlines()


def test_convergence_error_is_status_3_error_line_first(monkeypatch, capsys):
    exc = ConvergenceError("Newton did not converge in 5 iterations", [[1.0, np.float64(0.5)]], 7)
    status, out, lines = _run_main(monkeypatch, capsys, exc)
    assert status == 3 and out == ""
    assert lines[0] == "error: solver failed: Newton did not converge in 5 iterations"
    assert json.loads(lines[1]) == {"step": 7, "history": [[1.0, 0.5]]} and len(lines) == 2


def test_solver_error_is_one_line_status_3(monkeypatch, capsys):
    status, _, lines = _run_main(monkeypatch, capsys, SolverError("cap of 10 steps reached"))
    assert status == 3 and lines == ["error: solver failed: cap of 10 steps reached"]


def test_os_error_is_one_line_status_2(monkeypatch, capsys):
    exc = PermissionError(13, "Permission denied", "/x/out.csv")
    status, _, lines = _run_main(monkeypatch, capsys, exc)
    assert status == 2 and lines == ["error: /x/out.csv: Permission denied"]


def test_an_untyped_runtime_error_is_a_bug_and_propagates(monkeypatch, capsys):
    with pytest.raises(RuntimeError):
        _run_main(monkeypatch, capsys, RuntimeError("history-less"))


needs_table = pytest.mark.skipif(not DEFAULT_TABLE.is_file(), reason="the f(x) table is not shipped")


@needs_table
def test_grow_out_directory_is_status_2_one_error_line(tmp_path, run_cli):
    target = tmp_path / "d"
    target.mkdir()
    code, out, err = run_cli("grow", "--H", "0.1", "--M", "10", "--V-max", "10", "--out", str(target))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and str(target) in err
    assert os.listdir(target) == []


@needs_table
def test_grow_out_under_a_file_is_status_2_one_error_line(tmp_path, run_cli):
    (tmp_path / "plain").write_text("")
    code, out, err = run_cli("grow", "--H", "0.1", "--M", "10", "--V-max", "10",
                             "--out", str(tmp_path / "plain" / "t.csv"))
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err
