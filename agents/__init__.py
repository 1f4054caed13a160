"""Numba agent-based model of a growing colony under a confining gel (stands alone)."""
