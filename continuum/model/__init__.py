"""The reduced continuum model: numpy, scipy and numba only (never dolfinx).

Modules: :mod:`~continuum.model.energy_function` (f(x) and its derivatives from the shipped FEM table,
and the one compiled evaluator of F), :mod:`~continuum.model.growth` (eq. (14) for r_b(V)),
:mod:`~continuum.model.regimes` (the three regimes), :mod:`~continuum.model.regime_map` (the regime
map over (M, H)), :mod:`~continuum.model.parameters` (SI units -> M, H),
:mod:`~continuum.model.agarose` (contact angle against agarose for the two strains) and
:mod:`~continuum.model.fit` (the inverse problem). Imports run one way: regimes <- growth <-
regime_map. The names below are re-exported; everything else is reached through its module.
"""

from biofilm import kernel_cache

kernel_cache.configure()     # before any kernel is compiled: the cache is keyed by the kernels' sources

from continuum.model import agarose, energy_function, fit, growth, parameters, regime_map, regimes
from continuum.model.energy_function import EnergyFunction, load_default
from continuum.model.fit import Dataset, FitResult, make_dataset, read_csv
from continuum.model.growth import Trajectory, contact_angle, integrate, onset_volume, quasi_static_radius
from continuum.model.parameters import PhysicalParameters, predict
from continuum.model.regime_map import RegimeMap
from continuum.model.regimes import classify

__all__ = ["agarose", "energy_function", "fit", "growth", "parameters", "regime_map", "regimes",
           "EnergyFunction", "load_default", "Dataset", "FitResult", "make_dataset", "read_csv",
           "Trajectory", "contact_angle", "integrate", "onset_volume", "quasi_static_radius",
           "PhysicalParameters", "predict", "RegimeMap", "classify"]
