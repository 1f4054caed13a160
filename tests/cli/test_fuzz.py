"""Issue 16: a property-based fuzz of the numeric options of the CLI (hypothesis).

Every call of ``biofilm grow | regime-map | predict | energy | mesh | agents`` with numbers drawn from
the floats (nan, inf, huge, tiny, negative, zero, integers beyond 2**63), typed as strings on the
command line, must end in one of

* status 0, stdout exactly one line holding one JSON object (strict JSON: no NaN or Infinity);
* status 2, stdout empty, stderr exactly one line ``error: ...``, and no file written;
* status 3, stdout empty, stderr's first line ``error: solver failed: ...`` (followed at most by the
  JSON line of a ConvergenceError), and no file written;

never a traceback and never status 1. The calls are in-process (``biofilm.cli.main.main``) with file
descriptors 1 and 2 redirected to files, as a shell would (main points fd 1 at stderr while a
subcommand runs, so capturing ``sys.stdout`` alone would not see what a user sees). Every example
runs in a fresh temporary folder as its working directory, with any ``--out`` inside it.

Problems are kept tiny (small V-max, 1-3 grid points, --level <= 1, agents up to 3 generations) and
the examples bounded and derandomized, so the file takes well under two minutes and CI is
reproducible. The options that set a problem's size are drawn from small valid values or from invalid
ones: a huge but valid size (1000 x 1000 map points) is slow, not wrong.
"""

import contextlib
import json
import os
import shutil
import sys
import tempfile

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from biofilm.cli.main import main

#: Spellings that float() accepts and that a user may type; repr() of drawn floats adds the rest.
SPECIAL = ["nan", "-nan", "NaN", "inf", "-inf", "Infinity", "-Infinity", "0", "-0", "0.0", "-1", "1",
           "1e308", "-1e308", "1.7976931348623157e308", "1e-308", "5e-324", "-5e-324", "1e999",
           "-1e999", "1e-999", "9" * 400, "1_000", "0x10"]
#: Strings int() may or may not accept (argparse says which): beyond int64, signs, floats, junk.
INT_SPECIAL = ["-1", "0", "2**10", "1.5", "1e3", "nan", "inf", str(2**63), str(2**64 + 1),
               "9" * 400, "-" + "9" * 30, "1_0", "+3", " 2", "0x1"]


#: BIOFILM_FUZZ_SCALE=10 runs ten times the examples (a longer local hunt; CI keeps 1).
SCALE = int(os.environ.get("BIOFILM_FUZZ_SCALE", "1"))


def _settings(n):
    return settings(max_examples=n * SCALE, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))


def _mostly(good, bad):
    """``good`` four times in five, else ``bad`` (one_of alone would make it one in two)."""
    return st.integers(0, 4).flatmap(lambda k: bad if k == 4 else good)


def wild():
    """Any float as the user might type it (or a special spelling)."""
    return st.one_of(st.sampled_from(SPECIAL),
                     st.floats(allow_nan=True, allow_infinity=True).map(repr),
                     st.floats(min_value=-1e3, max_value=1e3).map(repr),
                     st.integers(min_value=-10**30, max_value=10**30).map(str))


def number(lo, hi):
    """Mostly a plausible value in [lo, hi], sometimes a wild one (so that most examples have at most
    one or two wild options and reach the computation)."""
    return _mostly(st.floats(min_value=lo, max_value=hi).map(repr), wild())


def size(valid, bad=()):
    """An integer option that sets the cost: a small valid value, or an invalid one."""
    return _mostly(st.sampled_from([str(v) for v in valid]), st.sampled_from(INT_SPECIAL + list(bad)))


def options(**strategies):
    """argv tail: each option present (as --opt=value, so '-inf' stays a value) or left out."""
    return st.fixed_dictionaries({k: st.one_of(st.none(), v) for k, v in strategies.items()}).map(
        lambda d: [f"--{k}={v}" for k, v in d.items() if v is not None])


@contextlib.contextmanager
def _fds_to_files():
    """fd 1 and fd 2 (and sys.stdout/err on them) into two files; yields a reader of both."""
    out, err = tempfile.TemporaryFile(), tempfile.TemporaryFile()
    for stream in (sys.stdout, sys.stderr, sys.__stdout__, sys.__stderr__):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = os.dup(1), os.dup(2)
    streams = sys.stdout, sys.stderr
    os.dup2(out.fileno(), 1)
    os.dup2(err.fileno(), 2)
    sys.stdout, sys.stderr = sys.__stdout__, sys.__stderr__
    texts = {}
    try:
        yield texts
    finally:
        for stream in (sys.__stdout__, sys.__stderr__):
            with contextlib.suppress(Exception):
                stream.flush()
        sys.stdout, sys.stderr = streams
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        for name, f in (("out", out), ("err", err)):
            f.seek(0)
            texts[name] = f.read().decode("utf-8", "replace")
            f.close()


def _strict_json(text):
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def check_contract(argv, expect_files=(), named=True):
    """Run ``biofilm argv`` in a fresh folder; assert the contract of the module docstring.

    With ``named``, an error line must name one of the options typed (``--M-max``, not ``M
    maximum``).
    """
    folder = tempfile.mkdtemp(prefix="fuzz-")
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        with _fds_to_files() as texts:
            try:
                code = main(argv)
            except SystemExit as exc:
                code = exc.code
        left = sorted(os.listdir(folder))
    finally:
        os.chdir(cwd)
        shutil.rmtree(folder, ignore_errors=True)
    out, err = texts["out"], texts["err"]
    lines = err.splitlines()
    where = f"biofilm {' '.join(argv)}\nstatus {code}\nstdout {out!r}\nstderr {err[-2000:]!r}"
    assert code in (0, 2, 3), where
    if code == 0:
        assert out.count("\n") == 1 and out.endswith("\n"), where
        result = _strict_json(out)
        assert isinstance(result, dict), where
        assert not any(line.startswith(("Traceback", "error:")) for line in lines), where
        for name in expect_files:
            assert name in left, where
        return code, result
    assert out == "", where
    assert left == [], f"{where}\nfiles left: {left}"
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("error: "), where
        typed = {a.split("=", 1)[0] for a in argv if a.startswith("--")}
        assert not named or any(option in lines[0] for option in typed), where
    else:
        assert lines and lines[0].startswith("error: solver failed: "), where
        assert len(lines) == 1 or (len(lines) == 2 and lines[1].startswith("{")), where
    return code, lines[0]


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    """Meshes built here go to a throw-away cache, not the user's."""
    old = os.environ.get("BIOFILM_CACHE")
    os.environ["BIOFILM_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("BIOFILM_CACHE", None)
    else:
        os.environ["BIOFILM_CACHE"] = old


# ----------------------------------------------------------------------------------- grow
@_settings(60)
@given(H=number(1e-3, 1e3), M=number(1e-2, 1e3), V_max=number(1e-3, 1e3),
       rest=options(**{"V0": number(1e-9, 1e-3), "rtol": number(1e-10, 1e-4),
                       "atol": number(1e-12, 1e-4),
                       "steps-per-decade": size([1, 2, 10, 50], bad=["100001"]),
                       "method": st.sampled_from(["adaptive", "euler"])}),
       out=st.booleans())
def test_grow(H, M, V_max, rest, out):
    argv = ["grow", f"--H={H}", f"--M={M}", f"--V-max={V_max}", *rest, "--json"]
    if out:
        argv.append("--out=t.csv")
    check_contract(argv, expect_files=["t.csv"] if out else ())


# ----------------------------------------------------------------------------- regime-map
@_settings(40)
@given(rest=options(**{"M-min": number(1e-2, 1e3), "M-max": number(1e-2, 1e3),
                       "H-min": number(1e-3, 1e3), "H-max": number(1e-3, 1e3),
                       "V-f": number(1e-2, 1e3), "rtol": number(1e-10, 1e-4)}),
       n_M=size([1, 2, 3], bad=["1001"]), n_H=size([1, 2], bad=["1001"]), files=st.booleans())
def test_regime_map(rest, n_M, n_H, files):
    argv = ["regime-map", f"--n-M={n_M}", f"--n-H={n_H}", *rest, "--no-progress", "--json"]
    if files:
        argv += ["--out=map.csv", "--plot=map.png"]
    check_contract(argv, expect_files=["map.csv", "map.png"] if files else ())


# -------------------------------------------------------------------------------- predict
@_settings(60)
@given(agarose=number(0.05, 5.0),
       rest=options(eta=number(1e9, 1e14), g=number(1e-6, 1e-2), **{"r-i": number(1e-7, 1e-4)},
                    Gamma=number(1e-4, 1.0), method=st.sampled_from(["adaptive", "euler"])),
       size_opt=st.sampled_from([None, "volume", "cells"]), size_value=number(1e-18, 1e6))
def test_predict(agarose, rest, size_opt, size_value):
    argv = ["predict", f"--agarose={agarose}", *rest, "--json"]
    if size_opt:
        argv.append(f"--{size_opt}={size_value}")
    check_contract(argv)


# --------------------------------------------------------------------------------- energy
@_settings(12)
@given(x=st.one_of(st.floats(min_value=1e-4, max_value=2e-3).map(repr), wild()),
       rest=options(nu=st.one_of(st.sampled_from(["0.5", "0.3", "0.4999"]), wild()),
                    level=size([1], bad=["2000", "0"])))
def test_energy(x, rest):
    argv = ["energy", f"--x={x}", *rest, "--json"]
    if not any(a.startswith("--level=") for a in rest):
        argv.append("--level=1")
    check_contract(argv)


# ----------------------------------------------------------------------------------- mesh
@_settings(30)
@given(rest=options(**{"level": size([0, 1], bad=["40", "64", "10000"]),
                       "R-out": number(2.5, 100.0),
                       "cells-per-quarter": size([2, 3, 4], bad=["1", "100000"]),
                       "order": size([1, 2], bad=["3"])}),
       out=st.booleans())
def test_mesh(rest, out):
    if not any(a.startswith("--level=") for a in rest):
        rest = ["--level=0", *rest]
    argv = ["mesh", *rest, "--json"]
    if out:
        argv.append("--out=m.msh")
    check_contract(argv, expect_files=["m.msh"] if out else ())


# --------------------------------------------------------------------------------- agents
AGENT_PHYSICS = {"gel-stiffness": number(1e2, 1e5), "friction": number(1.0, 1e4),
                 "tolerance": number(1e-2, 1.0), "R-c": number(0.1, 0.79),
                 "E0": number(1e3, 1e5), "Ec": number(1e4, 1e6), "dt": number(1e-6, 1e-3),
                 "freeze-distance": number(-10.0, 50.0), "toughness": number(1e-3, 1.0),
                 "defect-radius": number(0.5, 50.0), "interface-strength": number(1e2, 1e6)}
AGENT_RUN = {"seed": st.one_of(st.integers(0, 2**70).map(str), wild()),
             "checkpoint-every": st.one_of(st.integers(1, 100).map(str), wild()),
             "checkpoint-seconds": st.one_of(st.floats(1e-3, 100.0).map(repr), wild()),
             "threads": size([1], bad=["1000"])}


@_settings(40)
@given(rest=options(**AGENT_PHYSICS, **AGENT_RUN),
       generations=st.one_of(st.just("0"), size([0], bad=["17", "3.5", "1e300"])),
       out=st.booleans())
def test_agents_options(rest, generations, out):
    """Every option at generation 0 (the checks and the set-up, not a long run)."""
    argv = ["agents", f"--generations={generations}", *rest, "--no-progress", "--json"]
    if out:
        argv.append("--out=run")
    check_contract(argv, expect_files=["run"] if out else (), named=False)


@_settings(8)
@given(rest=options(**AGENT_RUN), generations=st.sampled_from(["1", "2", "3"]), out=st.booleans())
def test_agents_short_runs(rest, generations, out):
    """A few generations with the default physics and drawn run options."""
    argv = ["agents", f"--generations={generations}", *rest, "--no-progress", "--json"]
    if out:
        argv.append("--out=run")
    check_contract(argv, expect_files=["run"] if out else (), named=False)
