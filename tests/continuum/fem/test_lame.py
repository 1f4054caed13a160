"""The dolfinx stack end to end: axisymmetric hollow sphere against the Lame solution."""

import json

import numpy as np
import pytest

from continuum.fem import lame


def test_lame_converges_at_third_order_and_meets_1e_4():
    rows, orders = lame.convergence(levels=(0, 1, 2, 3))
    errors = [r["error_L2"] for r in rows]
    print("relative L2 errors", errors, "observed orders", orders)
    assert errors[-1] < 1e-4
    # P2 displacement on curved (order-2) geometry: L2 error O(h^3)
    assert min(orders) > 2.5
    assert abs(rows[-1]["u_r_inner"] / rows[-1]["u_r_inner_exact"] - 1) < 1e-4


def test_lame_bad_input_is_a_value_error():
    with pytest.raises(ValueError, match="nu must lie in"):
        lame.solve(nu=0.5)
    with pytest.raises(ValueError, match="E must be > 0"):
        lame.solve(E=-1.0)


@pytest.mark.mpi
def test_lame_same_answer_under_mpirun_2(run_cli):
    code1, out1, err1 = run_cli("smoke", "--levels", "3", "--json")
    code2, out2, err2 = run_cli("smoke", "--levels", "3", "--json", ranks=2)
    assert code1 == 0, err1
    assert code2 == 0, err2
    serial, parallel = json.loads(out1), json.loads(out2)
    assert parallel["mpi_ranks"] == 2
    # the displacement itself agrees to 1e-10; the error norms are differences of nearly equal
    # numbers (|u_h - u| ~ 1e-6 |u|), so their relative agreement is 1e-10 / 1e-6 poorer
    np.testing.assert_allclose(parallel["u_r_inner"], serial["u_r_inner"], rtol=1e-10)
    np.testing.assert_allclose(parallel["errors"], serial["errors"], rtol=1e-6, atol=0)


def test_cli_bad_option_is_one_error_line(run_cli):
    code, out, err = run_cli("smoke", "--nu", "0.7")
    assert code == 2 and out == ""
    assert err.strip().startswith("error:") and len(err.strip().splitlines()) == 1
    code, out, err = run_cli("smoke", "--no-such-option")
    assert code == 2 and err.strip().startswith("error:") and len(err.strip().splitlines()) == 1
