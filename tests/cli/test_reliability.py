"""Issue 16: never a wrong answer with exit 0, never a traceback, never half a set of files.

Each test runs the command (or the API) as a user would and checks the contract: bad input and
unusable paths are one ``error:`` line with status 2 before any computation, a solver cap is status 3,
inputs outside the calibrated or tabulated range warn (stderr and the JSON's ``"warnings"``), stdout
carries the JSON only, and a command's files appear together or not at all.
"""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from biofilm import files
from biofilm.validate import RangeWarning
from continuum.model import fit, growth, parameters, regimes

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

DATA = ("agarose_percent,volume_um3,theta_deg,group\n0.2,20000,60,wt\n0.5,20000,40,wt\n"
        "1.0,20000,25,wt\n2.0,20000,15,wt\n0.3,20000,70,mu\n1.5,20000,20,mu\n")


def _one_error(code, out, err, status=2):
    lines = err.splitlines()
    assert code == status and out == "" and len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def _unwritable_folder(tmp_path):
    """A folder in which no file can be created: chmod 555 as a user; /sys as root (sysfs)."""
    if os.geteuid() != 0:
        d = tmp_path / "ro"
        d.mkdir()
        d.chmod(0o555)
        return str(d)
    try:
        open("/sys/.biofilm-probe", "w").close()
    except OSError:
        return "/sys"
    os.unlink("/sys/.biofilm-probe")
    pytest.skip("no read-only folder available to root here")


# ------------------------------------------------------------------ 1. tolerances and step caps
@pytest.mark.parametrize("argv, option", [
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--rtol", "10"], "--rtol"),
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--rtol", "1e-18"], "--rtol"),
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--atol", "1"], "--atol"),
    (["regime-map", "--n-M", "3", "--n-H", "3", "--rtol", "1e-18"], "--rtol"),
    (["regime-map", "--n-M", "3", "--n-H", "3", "--rtol", "10"], "--rtol"),
])
def test_tolerance_outside_its_range_is_one_error_line(run_cli, argv, option):
    line = _one_error(*run_cli(*argv, "--json"))
    bounds = {"--rtol": growth.RTOL_RANGE, "--atol": growth.ATOL_RANGE}[option]
    assert line.startswith(f"error: {option} must lie in [{bounds[0]}, {bounds[1]}], got ")


def test_tolerances_are_bounded_in_the_api():
    with pytest.raises(ValueError, match="rtol must lie in"):
        growth.integrate(0.1, 10.0, 1e3, rtol=10.0)
    with pytest.raises(ValueError, match="rtol must lie in"):
        regimes.regime_map([1.0], [1.0], 1e3, rtol=1e-18)


def test_regime_map_step_cap_is_status_3_one_line(run_cli):
    code, out, err = run_cli("regime-map", "--n-M", "1", "--n-H", "1", "--M-min", "1e3",
                             "--M-max", "1e3", "--H-min", "1e-12", "--H-max", "1e-12",
                             "--V-f", "1e30", "--rtol", "1e-12", "--no-progress", "--json")
    line = _one_error(code, out, err, status=3)
    assert line.startswith("error: solver failed: regime-map integrator stopped after")


def test_lsoda_failure_is_status_3_and_its_fortran_text_stays_off_stdout(run_cli):
    code, out, err = run_cli("grow", "--H", "1e-12", "--M", "1e3", "--V-max", "1e30",
                             "--rtol", "1e-12", "--atol", "1e-14", "--json")
    assert code == 3 and out == ""
    assert "error: solver failed: eq. (14)" in err and "Traceback" not in err


# ------------------------------------------------------------------ 2. outside the calibrated range
def test_predict_agarose_outside_the_rheology_warns(run_cli):
    code, out, err = run_cli("predict", "--agarose", "5", "--json")
    assert code == 0, err
    warned = [line for line in err.splitlines() if line.startswith("warning: ")]
    assert len(warned) == 1 and "agarose" in warned[0] and "[0.1, 3]" in warned[0]
    assert json.loads(out)["warnings"] == [warned[0][len("warning: "):]]


def test_grow_beyond_the_f_table_warns(run_cli):
    # M = 1e-3: the pinned branch runs to V* = F^-1(1000) ~ 2e5 > x_max = 1e5
    code, out, err = run_cli("grow", "--H", "0.1", "--M", "1e-3", "--V-max", "1e6", "--json")
    assert code == 0, err
    result = json.loads(out)
    assert len(result["warnings"]) == 1 and "x_max" in result["warnings"][0]
    assert f"warning: {result['warnings'][0]}" in err.splitlines()


def test_regime_map_beyond_the_f_table_warns(run_cli):
    code, out, err = run_cli("regime-map", "--n-M", "3", "--n-H", "3", "--V-f", "1e8",
                             "--no-progress", "--json")
    assert code == 0, err
    (text,) = json.loads(out)["warnings"]
    assert "beyond the f table" in text and f"warning: {text}" in err


def test_inside_the_ranges_there_is_no_warnings_key(run_cli):
    code, out, err = run_cli("predict", "--agarose", "0.5", "--json")
    assert code == 0 and "warnings" not in json.loads(out) and "warning:" not in err


def test_fit_data_outside_the_rheology_warns(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text(DATA.replace("2.0,20000,15", "5.0,20000,15"))
    with pytest.warns(RangeWarning, match=r"1 row\(s\) with agarose outside .*row 5: 5 %"):
        fit.read_csv(path)


def test_api_predict_warns_outside_the_rheology():
    with pytest.warns(RangeWarning, match="agarose percent = 0.05"):
        parameters.predict(0.05, cells=1e3)


# ------------------------------------------------------------------ 3. output paths before computing
def test_grow_out_in_an_unwritable_folder_is_rejected_naming_the_option(run_cli, tmp_path):
    folder = _unwritable_folder(tmp_path)
    line = _one_error(*run_cli("grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--out",
                               os.path.join(folder, "sub", "t.csv")))
    assert line.startswith(f"error: --out {folder}") and "cannot create files" in line


def test_grow_out_onto_a_directory_names_the_option(run_cli, tmp_path):
    line = _one_error(*run_cli("grow", "--H", "0.1", "--M", "10", "--V-max", "1000",
                               "--out", str(tmp_path)))
    assert line == f"error: --out {tmp_path} is a directory, not a file"


def test_regime_map_plot_unwritable_writes_no_csv(run_cli, tmp_path):
    folder = _unwritable_folder(tmp_path)
    csv_path = tmp_path / "m.csv"
    line = _one_error(*run_cli("regime-map", "--n-M", "3", "--n-H", "3", "--no-progress",
                               "--out", str(csv_path), "--plot", os.path.join(folder, "m.png")))
    assert line.startswith("error: --plot ") and not csv_path.exists()


def test_out_under_a_regular_file_is_rejected(run_cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = _one_error(*run_cli("regime-map", "--n-M", "3", "--n-H", "3", "--no-progress",
                               "--out", str(blocker / "m.csv")))
    assert line == f"error: --out {blocker / 'm.csv'}: {blocker} is not a folder"


def test_fit_out_with_a_directory_in_place_of_a_file_fails_before_fitting(run_cli, tmp_path):
    data = tmp_path / "d.csv"
    data.write_text(DATA)
    out = tmp_path / "fit"
    (out / "fit.csv").mkdir(parents=True)
    line = _one_error(*run_cli("fit", str(data), "--out", str(out), "--no-plot", "--json"))
    assert line == f"error: --out {out / 'fit.csv'} is a directory, not a file"
    assert os.listdir(out) == ["fit.csv"]


def test_run_out_dir_unwritable_is_rejected_before_computing(run_cli, tmp_path):
    folder = _unwritable_folder(tmp_path)
    line = _one_error(*run_cli("run", "--n", "2", "--n-agarose", "2", "--out-dir",
                               os.path.join(folder, "out")))
    assert line.startswith(f"error: --out-dir {folder}")


def test_check_folder_and_check_target_in_the_api(tmp_path):
    assert files.check_target(tmp_path / "new" / "deeper" / "f.csv") == str(
        tmp_path / "new" / "deeper" / "f.csv")
    assert not (tmp_path / "new").exists()  # checking creates nothing
    assert os.listdir(tmp_path) == []
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        files.check_folder(tmp_path / "f", "--out")


# ------------------------------------------------------------------ 4. all of a call's files or none
def test_transaction_renames_all_or_removes_all(tmp_path):
    with files.transaction():
        files.write_json_atomic(tmp_path / "a.json", {"a": 1})
        assert os.listdir(tmp_path) != ["a.json"]  # still under its temporary name
        files.write_csv_atomic(tmp_path / "b.csv", [], ["x"], [[1.0]])
    assert sorted(os.listdir(tmp_path)) == ["a.json", "b.csv"]

    target = tmp_path / "run"
    with pytest.raises(OSError):
        with files.transaction():
            files.make_folder(target / "sub")
            files.write_json_atomic(target / "sub" / "a.json", {"a": 2})
            files.write_json_atomic(target / "sub" / "b.json", {"b": 2})
            raise OSError("a later write failed")
    assert not target.exists()
    assert sorted(os.listdir(tmp_path)) == ["a.json", "b.csv"]
    assert json.loads((tmp_path / "a.json").read_text()) == {"a": 1}


def test_nested_transaction_joins_the_outer_one(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with files.transaction():
            with files.transaction():
                files.write_json_atomic(tmp_path / "a.json", {})
            files.write_json_atomic(tmp_path / "b.json", {})
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


_FAILING_PLOT = textwrap.dedent("""
    import sys
    import importlib
    main = importlib.import_module("biofilm.cli.main")
    {patch}
    sys.exit(main.main(sys.argv[1:]))
""")


def _run_with_patch(patch, *argv):
    code = _FAILING_PLOT.format(patch=textwrap.dedent(patch))
    proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    return proc.returncode, proc.stdout, proc.stderr


def test_regime_map_csv_is_not_left_behind_when_the_figure_fails(tmp_path):
    csv_path, png = tmp_path / "m.csv", tmp_path / "m.png"
    code, out, err = _run_with_patch("""
        from continuum.model import regime_map
        def plot(self, path, **kw):
            raise OSError(28, "No space left on device", path)
        regime_map.RegimeMap.plot = plot
    """, "regime-map", "--n-M", "3", "--n-H", "3", "--no-progress", "--out", str(csv_path),
        "--plot", str(png))
    _one_error(code, out, err)
    assert os.listdir(tmp_path) == []


def test_run_leaves_none_of_its_files_when_the_last_one_fails(tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = _run_with_patch("""
        from continuum.model import agarose
        def plot_contact_angle(sweep, path):
            raise OSError(28, "No space left on device", path)
        agarose.plot_contact_angle = plot_contact_angle
    """, "run", "--n", "2", "--n-agarose", "2", "--out-dir", str(out_dir), "--json")
    assert code == 2 and out == "" and "Traceback" not in err, err
    assert err.splitlines()[-1].startswith("error: ")  # after the map's progress bar
    assert not out_dir.exists()


# ------------------------------------------------------------------ 5. very large inputs
@pytest.mark.parametrize("argv, message", [
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1e308"], "--V-max must be <= 1e+30"),
    (["grow", "--H", "0.1", "--M", "1e308", "--V-max", "1000"], "--M must be <= 1e+12"),
    (["grow", "--H", "1e308", "--M", "10", "--V-max", "1000"], "--H must be <= 1e+12"),
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--method", "euler",
      "--steps-per-decade", "1000000000"], "--steps-per-decade must be <= 100000"),
    (["grow", "--H", "0.1", "--M", "10", "--V-max", "1000", "--V0", "1e-308"],
     "--V0 must be >= 1e-12"),
    (["grow", "--H", "0.1", "--M", "1e-308", "--V-max", "1000"], "--M must be >= 1e-12"),
    (["regime-map", "--M-min", "1e-308"], "--M-min must be >= 1e-12"),
    (["fit", "data.csv", "--starts", "100000000"], "--starts must be <= 1000"),
    (["fit", "data.csv", "--g", "1e308"], "--g must lie in [1e-07, 0.01]"),
    (["fit", "data.csv", "--cell-volume-um3", "1e300"], "--cell-volume-um3 must lie in"),
    (["fit", "data.csv", "--agarose-intercept", "300"],
     "--agarose-slope 2.7 and --agarose-intercept 300.0 give mu = 10^292 Pa"),
    (["mesh", "--cells-per-quarter", "9" * 400],
     "--cells-per-quarter must be at most 422 (R_out = 50"),
    (["regime-map", "--V-f", "1e308"], "--V-f must be <= 1e+30"),
    (["regime-map", "--M-max", "1e308"], "--M-max must be <= 1e+12"),
    (["regime-map", "--n-H", "100000"], "--n-H must be <= 1000"),
    (["predict", "--agarose", "0.5", "--cells", "1e308"], "volume / r_i^3 must be <= 1e+30"),
    (["predict", "--agarose", "0.5", "--r-i", "1e-308"], "the inputs give H, M or V / r_i^3 beyond"),
    (["predict", "--agarose", "0.5", "--r-i", "1e308"], "the inputs give H, M or V / r_i^3 beyond"),
    (["predict", "--agarose", "0.5", "--Gamma", "1e308"], "M = 3 mu r_i / (2 pi Gamma) must be > 0"),
    (["predict", "--agarose", "1e-300"], "agarose percent = 1e-300 gives mu = 0"),
])
def test_huge_inputs_are_one_error_line_naming_the_option(run_cli, argv, message):
    line = _one_error(*run_cli(*argv, "--json"))
    assert line.startswith(f"error: {message}"), line


def test_api_huge_inputs_raise_value_error_not_overflow():
    with pytest.raises(ValueError, match="V_max must be <= 1e"):
        growth.integrate(0.1, 10.0, 1e308)
    with pytest.raises(ValueError, match="M must be <= 1e"):
        growth.integrate(0.1, 1e308, 1e3)
    with pytest.raises(ValueError, match="M values must be <="):
        regimes.regime_map([1e308], [1.0], 1e3)


# ------------------------------------------------------------------ 6. stdout is the JSON only
def test_output_of_compiled_code_on_fd_1_does_not_reach_stdout():
    code, out, err = _run_with_patch("""
        import ctypes, os
        class Noisy:
            @staticmethod
            def configure(parser):
                pass
            @staticmethod
            def run(args):
                os.write(1, b" lsoda--  too much accuracy\\x00\\x00\\n")
                ctypes.CDLL(None).printf(b"from C\\n")
                print("from python")
                return {"value": 1.5}
        main.SUBCOMMANDS["noisy"] = ("json", "a command that prints")
        real = main.build_parser
        def build_parser(only=None):
            parser, modules = real(only=None)
            if only == "noisy":
                modules["noisy"] = Noisy
            return parser, modules
        main.build_parser = build_parser
    """, "noisy", "--json")
    assert code == 0, err
    assert out == '{"value": 1.5}\n'
    assert "too much accuracy" in err and "from C" in err and "from python" in err


# ------------------------------------------------------------------ 7. a spreadsheet's CSV
def test_fit_reads_a_csv_with_a_byte_order_mark(tmp_path, run_cli):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + DATA.encode())
    data = fit.read_csv(path)
    assert data.n == 6 and sorted(data.groups) == ["mu", "wt"]
    code, out, err = run_cli("fit", str(path), "--starts", "1", "--no-plot", "--out",
                             str(tmp_path / "fit"), "--json")
    assert code == 0, err
    assert sorted(os.listdir(tmp_path / "fit")) == ["fit.csv", "fit.json"]


# ------------------------------------------------------------------ 8. MPI: one error line
@pytest.mark.mpi
def test_bad_input_under_mpirun_is_one_error_line(run_cli):
    code, out, err = run_cli("regime-map", "--n-M", "0", ranks=2, timeout=120)
    assert code != 0 and out == ""
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert errors == ["error: --n-M must be >= 1, got 0"]


def test_a_closed_stdout_pipe_is_one_error_line_not_a_traceback():
    proc = subprocess.Popen([sys.executable, "-m", "biofilm", "predict", "--agarose", "0.5",
                             "--json"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # closed long before the prediction is printed
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 2
    assert err.splitlines() == ["error: stdout: the reader closed the pipe"], err


@pytest.mark.parametrize("option, value", [("--gel-stiffness", "0"), ("--friction", "-1"),
                                           ("--generations", "17"), ("--seed", "-2"), ("--E0", "nan")])
def test_agents_errors_name_the_option_as_typed(run_cli, tmp_path, option, value):
    code, out, err = run_cli("agents", f"{option}={value}", "--no-progress", "--json", cwd=tmp_path)
    assert code == 2 and out == ""
    assert err.startswith(f"error: {option} ") and err.count("\n") == 1, err
    assert os.listdir(tmp_path) == []


def test_a_range_warning_that_foretold_a_solver_stop_is_said_before_the_error(capsys):
    # A computation that warned (a range where paths are measured to stop) and then stopped: the
    # warning must not be lost with the result; main says it before the one error line, status 3.
    import importlib
    import types
    import warnings

    from biofilm.errors import ConvergenceError

    cli_main = importlib.import_module("biofilm.cli.main")  # the module, not the entry point

    def run(args):
        warnings.warn(RangeWarning("outside the measured range"))
        warnings.warn(RangeWarning("outside the measured range"))  # said once
        raise ConvergenceError("no equilibrium past V=1")

    with pytest.raises(ConvergenceError) as caught:
        cli_main._run_recording(types.SimpleNamespace(run=run), types.SimpleNamespace(json=True))
    assert caught.value.range_warnings == ["outside the measured range"]


def test_late_onset_out_of_a_large_bulb_warns_before_computing():
    # M = 0.03: the energy model's onset V* = 213 lies past the large-bulb bound (50) and below
    # V_max = 1e3, the range where the cohesive paths measured stop; below V* (cavitation) and at
    # M = 0.1 or 0.01 (V* = 24, 1.8e3) they run, so nothing is said there.
    from continuum.fem.cohesive import warn_late_onset

    with pytest.warns(RangeWarning, match="V\\* = 213"):
        assert warn_late_onset(0.03, 1e3)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        assert not warn_late_onset(0.03, 200.0)
        assert not warn_late_onset(0.1, 1e3)
        assert not warn_late_onset(0.01, 1e3)


def test_an_energy_balance_beyond_one_percent_warns():
    # The work of the pressure must equal the stored energies plus what friction and the crossed
    # snap-throughs dissipated (docs/cohesive.md); a completed path that misses by more than
    # ENERGY_BALANCE_TOLERANCE at some volume warns, the measured paths (<= 4.8e-3) pass in silence.
    import types
    import warnings

    from continuum.fem.cohesive import ENERGY_BALANCE_TOLERANCE, Sample, warn_energy_imbalance

    def path(errors, work=2.0):
        samples = [Sample(V=10.0 ** k, r_b=1.0, p=1.0, U_e=work * (1 - e), interface_energy=0.0,
                          dissipated=0.0, process_zone=0.0, work=work, h=1.0, newton_iterations=1)
                   for k, e in enumerate(errors)]
        return types.SimpleNamespace(samples=samples)

    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        assert not warn_energy_imbalance(path([0.0, 4.8e-3, 2e-3]))
        assert not warn_energy_imbalance(path([0.0, ENERGY_BALANCE_TOLERANCE * 0.99]))
        assert not warn_energy_imbalance(path([0.5], work=0.0))  # nothing done yet: no balance
    with pytest.warns(RangeWarning, match="misses by 1.5 % of the work at V = 10 "):
        assert warn_energy_imbalance(path([0.0, 1.5e-2, 2e-3]))
    with pytest.warns(RangeWarning, match="at V = 100 "):
        assert warn_energy_imbalance(path([0.0, 1.5e-2, -3e-2]))


def test_a_process_zone_of_many_cohesive_lengths_warns():
    # The sharp-front limit of eq. (14) needs a softening zone of the order of the cohesive length:
    # a path whose zone grew past PROCESS_ZONE_COHESIVE_LENGTHS l_c at some volume is said to be
    # unresolved there (M = 100, H = 5.6 of the FE diagram: 20 l_c, r_b 10.6 % above eq. (14));
    # the diagram's other zones, up to 3.05 l_c, pass in silence.
    import types
    import warnings

    from continuum.fem.cohesive import PROCESS_ZONE_COHESIVE_LENGTHS, warn_unresolved_front

    def path(zones, l_c=0.19):
        samples = [types.SimpleNamespace(V=10.0 ** k, process_zone=z) for k, z in enumerate(zones)]
        return types.SimpleNamespace(samples=samples, cohesive_length=l_c)

    with warnings.catch_warnings():
        warnings.simplefilter("error", RangeWarning)
        assert not warn_unresolved_front(path([0.0, 0.3, 0.58]))
        assert not warn_unresolved_front(path([0.0, 0.46], l_c=1.19))
    with pytest.warns(RangeWarning, match="at V = 10;"):
        assert warn_unresolved_front(path([0.0, 3.8, 0.5]))
    edge = PROCESS_ZONE_COHESIVE_LENGTHS * 0.19
    with pytest.warns(RangeWarning, match="20 cohesive"):
        assert warn_unresolved_front(path([0.0, edge, 3.8]))
