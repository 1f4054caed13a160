"""The rounded history maximum of the cohesive law (continuum.fem.cohesive_law.history_maximum)."""

import numpy as np
import pytest
import ufl

from continuum.fem.cohesive_law import CubicLaw, history_maximum


def kappa(kappa_hist, lam, width):
    """history_maximum evaluated on numbers (UFL evaluates an expression without arguments)."""
    return float(history_maximum(ufl.as_ufl(kappa_hist), ufl.as_ufl(lam**2), width)(()))


@pytest.mark.parametrize("kappa_hist", [0.05, 0.3, 1.0])
def test_exact_maximum_outside_the_band(kappa_hist):
    width = 0.02
    band = 2.0 * width * kappa_hist  # of the squares
    below, above = np.sqrt(kappa_hist**2 - 1.01 * band), np.sqrt(kappa_hist**2 + 1.01 * band)
    for lam in (0.0, below, above, 2.0):
        assert kappa(kappa_hist, lam, width) == pytest.approx(max(kappa_hist, lam), rel=1e-14)


@pytest.mark.parametrize("kappa_hist", [0.05, 1.0])
def test_rounding_is_above_the_maximum_by_at_most_three_sixteenths_of_the_width(kappa_hist):
    width = 0.02
    lam = np.linspace(kappa_hist - 2 * width, kappa_hist + 2 * width, 401)
    excess = np.array([kappa(kappa_hist, x, width) for x in lam]) - np.maximum(kappa_hist, lam)
    assert excess.min() >= -1e-15
    assert excess.max() <= 3.0 * width / 16.0 * (1.0 + 1e-9)
    # the bound is reached where lambda = kappa_hist, to the order of width / kappa_hist
    assert excess.max() == pytest.approx(3.0 * width / 16.0, rel=width / kappa_hist)


def test_rounding_is_twice_differentiable_across_the_band_edges():
    # kappa as a function of X = lambda^2 - kappa_hist^2: its first and second differences on
    # either side of |X| = band agree to the order of the difference step, where the exact maximum's
    # second derivative is a delta at X = 0.
    kappa_hist, width = 1.0, 0.02
    band = 2.0 * width * kappa_hist

    def of_x(x):
        return kappa(kappa_hist, np.sqrt(kappa_hist**2 + x), width) ** 2

    h = band * 1e-3
    for edge in (-band, band):
        left = [of_x(edge - h * k) for k in (2, 1, 0)]
        right = [of_x(edge + h * k) for k in (0, 1, 2)]
        slope_left, slope_right = (left[2] - left[1]) / h, (right[1] - right[0]) / h
        curv_left = (left[2] - 2 * left[1] + left[0]) / h**2
        curv_right = (right[2] - 2 * right[1] + right[0]) / h**2
        assert slope_left == pytest.approx(slope_right, abs=5e-3)
        # the curvature of kappa^2 vanishes at the edges; inside the band it peaks at 3 / (4 band)
        assert abs(curv_left) < 0.01 * 3.0 / (4.0 * band)
        assert abs(curv_right) < 0.01 * 3.0 / (4.0 * band)


def test_zero_width_is_the_exact_maximum_and_the_width_is_bounded():
    assert kappa(0.5, 0.5 + 1e-9, 0.0) == pytest.approx(0.5 + 1e-9, rel=1e-15)
    assert kappa(0.5, 0.5 - 1e-9, 0.0) == 0.5
    with pytest.raises(ValueError, match="history_width"):
        CubicLaw(1.0, 1.0, history_width=0.5)
    with pytest.raises(ValueError, match="history_width"):
        CubicLaw(1.0, 1.0, history_width=-1e-3)
