"""Agent-based model of a bacterial colony growing between glass and a confining hydrogel.

Supplementary Notes 1 of Nijjer et al. (Nature Physics 19, 1936, 2023), eqs. (1)-(6): cells are
growing, dividing spherocylinders with two-layer Hertz contacts, JKR-like adhesion and friction on the
glass; the gel is a lattice of coarse-grained particles joined by springs, adhered to the glass.

Units throughout: length um, time h, force pN, hence stress pN/um^2 = Pa and energy pN um.

Modules (one concept each): :mod:`params` (parameters), :mod:`state` (arrays of the scene),
:mod:`geometry` (closest points), :mod:`contacts` (eqs. 1-6), :mod:`substrate` (glass),
:mod:`gel` (particle gel), :mod:`neighbours` (cell and Verlet lists: skin, rebuild rule, carry-over
across divisions), :mod:`forces` (assembly of forces and moments), :mod:`mobility` (drag tensors),
:mod:`dynamics` (the overdamped right-hand side f(y)), :mod:`integrate` (the adaptive steppers:
Runge-Kutta-Chebyshev, the default, and Heun-Euler), :mod:`threads` (Numba threads),
:mod:`growth` (growth and division), :mod:`observables`, :mod:`io` (checkpoints, VTU, CSV),
:mod:`plotting`, :mod:`simulation` (run loop), :mod:`continuum_map` (the parameters as the
continuum model's M, H, mu, nu, sigma_max / mu) and :mod:`blister` (the cell-free gel blister: the
particle gel inflated by a pressure over the defect); the command line is ``biofilm agents``
(:mod:`biofilm.cli.agents`).
"""

from biofilm import kernel_cache

kernel_cache.configure()     # before any kernel is compiled: the cache is keyed by the kernels' sources

from agents.params import AgentParams

__all__ = ["AgentParams"]
