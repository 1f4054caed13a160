"""Blister.solve_to's step control on a path that folds: it ends with an error, never creeps."""

import math

import pytest

from biofilm.errors import ConvergenceError
from continuum.fem.blister import Blister

V_FOLD = 109.682128   # the limit point of the measured creep (min_log_step's comment)


class FoldingPath(Blister):
    """A stand-in for the FE problem near a fold: a solve converges (in 3 iterations) only for a step
    that covers at most half of the way left to V_FOLD, as Newton's basin shrinks toward a limit
    point; the measured creep had the same pattern of failed and ever shorter converged steps."""

    def __init__(self, V):
        self.V, self._log_step, self.solves = V, None, 0

    def snapshot(self):
        return self.V

    def restore(self, snap):
        self.V = snap

    def predict(self, V_target):
        return None

    def newton(self, V_target, predicted=None, max_iterations=12):
        self.solves += 1
        if V_target - self.V > 0.5 * (V_FOLD - self.V):
            raise ConvergenceError("no equilibrium here", [(1.0, 1.0)])
        self.V = V_target
        return 3

    def _accept_step(self, log_step):
        return True

    def state(self, iterations):
        return self.V


def test_a_path_up_to_a_limit_point_stops_with_the_step_instead_of_creeping():
    path = FoldingPath(100.0)
    with pytest.raises(ConvergenceError, match="limit point") as info:
        path.solve_to(120.0, max_step_ratio=1.25)
    V0, V_next = info.value.step
    # it stopped right below the fold, and after a bounded number of solves (each success restarts
    # the cutback count, so without the floor the steps shrink to round-off: 178 solves)
    assert V0 < V_FOLD and math.log(V_FOLD / V0) < 10 * path.min_log_step
    assert path.solves < 100, path.solves


def test_the_floor_leaves_a_path_without_a_fold_alone():
    path = FoldingPath(1.0)
    state, _ = path.solve_to(50.0, max_step_ratio=1.25)
    assert state == 50.0
