"""Typed errors of the package, in a module light enough for the command line to import first.

The CLI maps them onto exit statuses: ``ValueError`` (bad input) -> 2, :class:`SolverError` and its
subclasses (a computation that stopped at a cap or did not converge) -> 3.
"""

__all__ = ["SolverError", "ConvergenceError"]


class SolverError(RuntimeError):
    """A computation stopped before a valid result (cap reached, no convergence); never a result."""


class ConvergenceError(SolverError):
    """Newton failed at a volume step even after cutback; carries the step and residual history."""

    def __init__(self, message, history=None, step=None):
        super().__init__(message)
        self.history = history or []
        self.step = step
