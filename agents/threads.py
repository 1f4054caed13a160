"""Thread count of the Numba force kernels (any count gives the same bits)."""

from biofilm import validate

__all__ = ["set_threads"]


def set_threads(threads):
    """Numba threads for the force kernels (1: serial); ValueError outside 1..NUMBA_NUM_THREADS."""
    import numba

    most = numba.config.NUMBA_NUM_THREADS
    threads = validate.integer("threads", threads, minimum=1)
    if threads > most:
        raise ValueError(f"threads must be <= {most} (NUMBA_NUM_THREADS), got {threads}")
    numba.set_num_threads(threads)
    return threads
