"""Numba threads of the kernels: how many, when a kernel runs threaded, and the compiled twins.

Any thread count gives the same bits: every threaded loop writes only its own slots and sums in a
fixed order (:mod:`agents.forces`, :mod:`agents.neighbours`).
"""

import types

from biofilm import validate

__all__ = ["PARALLEL_ABOVE", "named_twin", "set_threads", "use_threads"]


def set_threads(threads):
    """Numba threads for the force kernels (1: serial); ValueError outside 1..NUMBA_NUM_THREADS."""
    import numba

    most = numba.config.NUMBA_NUM_THREADS
    threads = validate.integer("threads", threads, minimum=1)
    if threads > most:
        raise ValueError(f"threads must be <= {most} (NUMBA_NUM_THREADS), got {threads}")
    numba.set_num_threads(threads)
    return threads


# Threads pay off on an idle machine from a few hundred bodies on (benchmarks/agents_scaling.py,
# 2026-12-15, 2 cores: 1000 cells 2.81 -> 1.97 ms per step, 10^4 cells 23.1 -> 18.7 ms; a resumed
# 13-generation run at 4226 cells, 400 steps: 17.3-20.0 s -> 13.1-13.3 s, the same bits), but
# stall when another job holds a core (53 ms against 4.4 ms at 4458 cells, 2026-12-12): use one
# thread (`biofilm agents --threads 1`, numba.set_num_threads(1)) on a shared machine.
PARALLEL_ABOVE = 1000


def use_threads(n_bodies):
    """Whether a scene of ``n_bodies`` cells plus mobile gel particles gets the threaded kernel:
    above ``PARALLEL_ABOVE`` and with more than one Numba thread."""
    import numba

    return n_bodies > PARALLEL_ABOVE and numba.get_num_threads() > 1


def named_twin(func, name):
    """A copy of the Python function ``func`` called ``name``, to compile a second variant of it
    (serial and threaded).

    A distinct qualified name gives each compiled variant its own entry in numba's on-disk cache
    (the cache is keyed by the Python function's name, not by the compilation flags).
    """
    code = func.__code__.replace(co_name=name)
    if hasattr(code, "co_qualname"):
        code = code.replace(co_qualname=name)
    twin = types.FunctionType(code, func.__globals__, name, func.__defaults__, func.__closure__)
    twin.__qualname__ = name
    twin.__doc__ = func.__doc__
    return twin
