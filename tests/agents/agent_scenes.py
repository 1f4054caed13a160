"""Random scenes shared by the agents' tests."""

import numpy as np


def random_gel_scene(rng, n_cells=60, n_gel=80):
    """Random cells (centres, unit orientations, lengths) among gel particles joined by random springs
    to their close neighbours, a third of them bonded near their anchors."""
    cpos = rng.uniform([-5, -5, 0.5], [5, 5, 4], size=(n_cells, 3))
    cori = rng.normal(size=(n_cells, 3))
    cori /= np.linalg.norm(cori, axis=1)[:, None]
    clen = rng.uniform(1.0, 3.0, n_cells)
    gpos = rng.uniform([-6, -6, 2.0], [6, 6, 8], size=(n_gel, 3))
    # a random spring network among close gel particles
    d = np.linalg.norm(gpos[:, None] - gpos[None], axis=2)
    i, j = np.nonzero(np.triu(d < 4.0, 1))
    pairs = np.stack([i, j], axis=1)
    rest = d[i, j] * rng.uniform(0.9, 1.1, len(i))
    stiff = rng.uniform(500, 2000, len(i))
    bonded = rng.uniform(size=n_gel) < 0.3
    anchor = gpos + rng.normal(size=gpos.shape) * 0.2
    return cpos, cori, clen, gpos, pairs, rest, stiff, bonded, anchor
