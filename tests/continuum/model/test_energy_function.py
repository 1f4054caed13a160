"""EnergyFunction: interpolation, asymptotes, validation; and the shipped FEM table's physics."""

import math

import numpy as np
import pytest

from continuum.model.energy_function import DEFAULT_TABLE, EnergyFunction, load_default


def power_law_table(b=0.5, n=60):
    """Exact F = x^b (f chosen so that F = x f' - f), h = x: PCHIP in log-log must be exact."""
    x = np.logspace(-4, 3, n)
    # f = x^b / (b - 1) solves x f' - f = x^b; add c x (in the kernel of x f' - f) to make
    # f and p positive on the table
    f = x**b / (b - 1.0) + 1000.0 * x
    p = b * x ** (b - 1.0) / (b - 1.0) + 1000.0
    return EnergyFunction.from_arrays(x, f, p, x), x


@pytest.fixture(scope="module")
def fem():
    if not DEFAULT_TABLE.is_file():
        pytest.skip(f"the FEM table {DEFAULT_TABLE} is not shipped yet (made by biofilm f-table)")
    return load_default(DEFAULT_TABLE)


# ----------------------------------------------------------------------------- interpolant
def test_power_laws_are_reproduced_between_and_beyond_the_table():
    ef, x = power_law_table()
    xs = np.logspace(-3.9, 2.9, 301)
    assert np.allclose(ef.F(xs), xs**0.5, rtol=1e-12)
    assert np.allclose(ef.h(xs), xs, rtol=1e-12)
    assert np.allclose(ef.dF(xs), 0.5 * xs**-0.5, rtol=1e-9)
    big = np.array([2e3, 1e4, 1e6])
    assert ef.b_tail == pytest.approx(0.5, abs=1e-9)
    assert np.allclose(ef.F(big), big**0.5, rtol=1e-12)


def test_tail_keeps_the_identity_F_equals_x_p_minus_f():
    ef, _ = power_law_table()
    big = np.geomspace(1e3, 1e6, 20)
    assert np.allclose(big * ef.p(big) - ef.f(big), ef.F(big), rtol=1e-10)


def test_small_x_uses_the_sneddon_asymptote_continuously():
    x = np.logspace(-4, 1, 40)
    F = 0.75 * x**2 * (1 + 0.1 * x)
    f = 0.75 * x**2
    p = 1.5 * x
    ef = EnergyFunction.from_arrays(x, f, p, 1.5 * x / math.pi, F=F)
    tiny = np.array([1e-9, 1e-7, 1e-5])
    assert np.allclose(ef.F(tiny) / (0.75 * tiny**2), 1.0, atol=1e-5)
    assert np.allclose(ef.h(tiny), 1.5 * tiny / math.pi, rtol=1e-12)
    eps = 1e-9
    for name in ("f", "p", "F", "h", "dF"):
        below = getattr(ef, name)(x[0] * (1 - eps))
        at = getattr(ef, name)(x[0])
        assert below == pytest.approx(at, rel=1e-6), name


def test_vectorised_and_scalar_paths_agree():
    ef, _ = power_law_table()
    xs = np.concatenate([np.logspace(-6, 5, 200), [1e-4, 1e3]])
    F, dF = np.array([ef.F_dF_scalar(float(v)) for v in xs]).T
    assert np.allclose(F, ef.F(xs), rtol=1e-13)
    assert np.allclose(dF, ef.dF(xs), rtol=1e-12)
    assert isinstance(ef.F(0.3), float)
    assert ef.F(np.ones((2, 3))).shape == (2, 3)


def test_inverse_F():
    ef, _ = power_law_table()
    target = np.array([1e-6, 1e-3, 0.5, 10.0, 1e3])
    assert np.allclose(ef.F(ef.inverse_F(target)), target, rtol=1e-12)


def test_nonpositive_x_is_rejected():
    ef, _ = power_law_table()
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError):
            ef.F(bad)


# ----------------------------------------------------------------------------- validation
def write(tmp_path, text):
    path = tmp_path / "t.csv"
    path.write_text(text)
    return path


GOOD_ROWS = "".join(f"{x},{0.75 * x * x},{1.5 * x},{0.75 * x * x},{0.48 * x},0,fem\n"
                    for x in (1e-3, 1e-2, 1e-1, 1.0))


def test_csv_round_trip(tmp_path):
    ef = EnergyFunction.from_csv(write(tmp_path, "# made by test\nx,f,p,F,h,err_f,source\n"
                                       + GOOD_ROWS))
    assert ef.comments == ["# made by test"]
    assert ef.F(0.05) == pytest.approx(0.75 * 0.05**2, rel=1e-12)


@pytest.mark.parametrize("text, words", [
    ("x,f,p,h\n" + GOOD_ROWS, "missing column"),
    ("x,f,p,F,h,err_f,source\n" + GOOD_ROWS.replace("0.1,", "abc,", 1), "unparsable"),
    ("x,f,p,F,h,err_f,source\n" + GOOD_ROWS.replace("0.01,", "0.5,", 1), "increasing"),
    ("x,f,p,F,h,err_f,source\n" + GOOD_ROWS.replace(",0.48,", ",-0.48,", 1), "positive"),
    ("x,f,p,F,h,err_f,source\n" + GOOD_ROWS.replace("0.75,", "nan,", 1), "non-finite"),
    ("x,f,p,F,h,err_f,source\n", "no data"),
])
def test_malformed_table_is_one_line_value_error(tmp_path, text, words):
    with pytest.raises(ValueError) as err:
        EnergyFunction.from_csv(write(tmp_path, text))
    assert words in str(err.value) and "\n" not in str(err.value)


def test_missing_table_is_value_error(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        load_default(tmp_path / "absent.csv")


# ----------------------------------------------------------------------------- the FEM table
def test_fem_table_small_x_limit(fem):
    """Linear elasticity (Sneddon, incompressible bonded gel): f/x^2, F/x^2 -> 3/4, p/x -> 3/2."""
    x = fem.x_min
    assert fem.f(x) / x**2 == pytest.approx(0.75, rel=2e-3)
    assert fem.F(x) / x**2 == pytest.approx(0.75, rel=2e-3)
    assert fem.p(x) / x == pytest.approx(1.5, rel=2e-3)
    assert fem.h(x) / x == pytest.approx(1.5 / math.pi, rel=5e-3)


def test_fem_table_F_is_increasing_and_faster_than_cube_root(fem):
    """The growth model needs F increasing with local exponent > 1/3 (unique root of (15))."""
    xs = np.logspace(math.log10(fem.x_min), math.log10(fem.x_max), 400)
    b = xs * fem.dF(xs) / fem.F(xs)
    assert np.all(np.diff(fem.F(xs)) > 0)
    assert np.all(b > 1.0 / 3.0) and np.all(b < 2.05)


def test_fem_table_large_x_exponent(fem):
    """The seed: F ~ x^(1/2) for x >> 1 (dome regime): the local exponent of F on the last decade
    of the table (measured 0.5011 at x_max, 0.5035 a decade below)."""
    xs = np.geomspace(fem.x_max / 10, fem.x_max, 20)
    b = xs * fem.dF(xs) / fem.F(xs)
    assert np.all(np.abs(b - 0.5) < 5e-3)
    # the asymptote beyond x_max continues the interpolant's slope (measured 1.2e-5 apart)
    assert fem.b_tail == pytest.approx(b[-1], rel=1e-4)


def _column(ef, name):
    """A column of the table's CSV that the interpolant does not read (e.g. dp, source)."""
    import csv

    with open(ef.source) as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    return np.array([r[name] for r in rows])


def test_fem_table_dF_is_x_times_the_dp_column(fem):
    """F' = x f'' (differentiate F = x f' - f): the interpolant's F' (from the F column) against the
    table's independent dp = f'' column. Measured: median 1.4e-4, worst 5.5e-3 (at x = 1e3, where
    the FEM rows meet the asymptote rows), 4.7e-3 over the asymptote rows."""
    x = fem.x_table
    dp = _column(fem, "dp").astype(float)
    rel = np.abs(fem.dF(x) / (x * dp) - 1.0)
    assert np.median(rel) < 1e-3
    assert np.max(rel) < 1e-2


def test_fem_table_energy_is_work_of_pressure(fem):
    """U_e = integral of p dV along the loading path: f(x2) - f(x1) = integral of p dx.

    f and p are separate FEM outputs (energy and pressure multiplier), interpolated separately.
    Measured: worst relative mismatch 1.1e-5 (x = 1..2.5) over 23 consecutive intervals.
    """
    x = fem.x_table
    step = max(1, x.size // 20)
    i = np.arange(0, x.size - 1, step)
    for a, b in zip(x[i], x[np.minimum(i + step, x.size - 1)]):
        xs = np.geomspace(a, b, 2001)
        ps = fem.p(xs)
        work = float(np.sum(0.5 * (ps[1:] + ps[:-1]) * np.diff(xs)))
        df = fem.f(b) - fem.f(a)
        assert work == pytest.approx(df, rel=1e-4), (a, b)


# ----------------------------------------------------------------------------- large-x asymptote
def asymptote_table(tmp_path, p_inf=3.4, c=2.3, d=1.5):
    """A table of the exact asymptote f = p_inf x - 2 c x^(1/2) + d with the header line."""
    x = np.logspace(1, 3, 21)
    f = p_inf * x - 2 * c * np.sqrt(x) + d
    p = p_inf - c / np.sqrt(x)
    lines = [f"# asymptote f = p_inf x - 2 c x^(1/2) + d: p_inf={p_inf!r} c={c!r} d={d!r} "
             "err_p_inf=0.01 err_c=0.01 err_d=0.1", "x,f,p,F,h,err_f,source"]
    lines += [",".join(repr(float(v)) for v in (a, b, q, a * q - b, a**0.4)) + ",0.0,fem"
              for a, b, q in zip(x, f, p)]
    path = tmp_path / "asym.csv"
    path.write_text("\n".join(lines) + "\n")
    return EnergyFunction.from_csv(path)


def test_tail_uses_the_asymptote_of_the_header(tmp_path):
    ef = asymptote_table(tmp_path)
    assert ef.asymptote is not None
    big = np.geomspace(2e3, 1e7, 9)
    assert np.allclose(ef.f(big), 3.4 * big - 4.6 * np.sqrt(big) + 1.5, rtol=1e-12)
    assert np.allclose(ef.F(big), 2.3 * np.sqrt(big) - 1.5, rtol=1e-12)
    assert np.allclose(ef.p(big), 3.4 - 2.3 / np.sqrt(big), rtol=1e-12)
    assert np.allclose(ef.dF(big), 1.15 / np.sqrt(big), rtol=1e-12)
    assert np.allclose(big * ef.p(big) - ef.f(big), ef.F(big), rtol=1e-12)
    assert ef.inverse_F(float(ef.F(1e5))) == pytest.approx(1e5, rel=1e-10)
    F, dF = ef.F_dF_scalar(1e5)
    assert F == pytest.approx(float(ef.F(1e5)), rel=1e-14) and dF == pytest.approx(float(ef.dF(1e5)))


def test_tail_is_continuous_even_when_the_asymptote_misses_the_last_row(tmp_path):
    ef = asymptote_table(tmp_path)
    shifted = EnergyFunction(ef.x_table, ef.table["f"] * (1 + 1e-5), ef.table["p"] * (1 + 1e-5),
                             ef.table["F"] * (1 + 1e-5), ef.table["h"], asymptote=ef.asymptote)
    xm = shifted.x_max
    for name in ("f", "p", "F"):
        below, above = getattr(shifted, name)(xm), getattr(shifted, name)(xm * (1 + 1e-12))
        assert above == pytest.approx(below, rel=1e-9), name
    # the continuity constants stay far below the asymptote's own uncertainty
    assert abs(shifted.asymptote["k"]) < 1e-3 and abs(shifted.asymptote["e"]) < 1e-1


def test_fem_table_carries_the_large_x_asymptote(fem):
    """The shipped header has p_inf and c with uncertainties; p approaches p_inf from below."""
    a = fem.asymptote
    assert a is not None
    assert 2.5 < a["p_inf"] < 5 and a["c"] > 0
    xs = np.geomspace(1e3, 1e6, 10)
    assert np.all(np.diff(fem.p(xs)) > 0) and np.all(fem.p(xs) < a["p_inf"] + abs(a["k"]))
    assert 0.45 < fem.b_tail < 0.55


# ----------------------------------------------------------------------------- tables by nu
def test_load_default_by_nu_reads_the_table_of_that_nu():
    from continuum.model.energy_function import SHIPPED_TABLES

    assert sorted(SHIPPED_TABLES) == [0.25, 0.5]
    quarter = load_default(nu=0.25)
    assert quarter.nu == 0.25 and quarter.source == str(SHIPPED_TABLES[0.25])
    assert load_default(nu=0.5) is load_default()
    assert load_default().nu == 0.5
    # the header names the command that made the table and the asymptote the tail uses
    assert any(c.startswith("# made by: biofilm f-table --nu 0.25 ") for c in quarter.comments)
    assert quarter.asymptote is not None


@pytest.mark.parametrize("nu, words", [(0.3, "no f\\(x\\) table is shipped for nu = 0.3"),
                                       (0.49, "shipped: 0.5, 0.25"), (float("nan"), "finite"),
                                       ("0.25", "finite number"), (True, "finite number")])
def test_load_default_rejects_a_nu_without_a_shipped_table(nu, words):
    with pytest.raises(ValueError, match=words):
        load_default(nu=nu)


def test_load_default_rejects_a_table_of_another_nu():
    with pytest.raises(ValueError, match="is for nu = 0.5, asked for nu = 0.25"):
        load_default(DEFAULT_TABLE, nu=0.25)


def test_compressible_table_extends_below_x_min_from_its_own_rows():
    # below the table, q = A x^n (1 + c x) with A from the first two rows (no closed form at
    # nu = 1/4): continuous at x_min, quadratic f and F, and the compiled evaluator agrees
    ef = load_default(nu=0.25)
    x0 = ef.x_min
    for q in ("f", "p", "F", "h"):
        below = getattr(ef, q)(x0 * (1 - 1e-12))
        assert below == pytest.approx(ef.table[q][0], rel=1e-10)
    A = ef.small_x["f"][0]
    assert ef.small_x["F"][0] == pytest.approx(A, rel=1e-4)  # F = x f' - f = f for f = A x^2
    assert ef.small_x["p"][0] == pytest.approx(2 * A, rel=1e-4)
    assert ef.f(1e-7) / 1e-14 == pytest.approx(A, rel=1e-6)
    F, dF = ef.F_dF_scalar(1e-6)
    assert F == pytest.approx(ef.F(1e-6), rel=1e-14) and dF == pytest.approx(ef.dF(1e-6), rel=1e-14)
    assert dF == pytest.approx(2 * F / 1e-6, rel=1e-3)
    # the incompressible table keeps Sneddon's exact 3/4
    assert load_default().small_x["f"][0] == 0.75
