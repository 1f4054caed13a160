"""Growth (exponential in volume) and division of cells.

A spherocylinder of cylinder length l and radius R has volume ``V = pi R^2 l + 4 pi R^3 / 3``;
``dV/dt = g V`` is ``dl/dt = g (l + 4R/3)``, integrated exactly over a step. A cell divides when its
volume is twice its birth volume, i.e. at ``l = 2 l_birth + 4R/3``, into two daughters placed end to
end along the mother's axis (caps touching), with lengths ``(l - 4R/3)/2 +- eps`` (eps ~ N(0, s.d.
``length_noise``)), which conserves volume exactly, and with orientations perturbed by a small-angle
von Mises-Fisher draw of concentration kappa (tangent components ~ N(0, 1/kappa)). Daughters get new
growth rates ``g (1 + growth_noise N(0, 1))`` (clipped at g/4). All random numbers come from the
run's ``numpy.random.Generator``.
"""

import numpy as np

from agents.state import Cells


def grown_lengths(cells, R, dt):
    """The cylinder lengths after growing for ``dt``: l -> (l + 4R/3) exp(g dt) - 4R/3."""
    cap = 4.0 * R / 3.0
    return (cells.length + cap) * np.exp(cells.rate * dt) - cap


def grow(cells, R, dt):
    """Grow every cell for ``dt`` in place, exactly (:func:`grown_lengths`)."""
    cells.length[:] = grown_lengths(cells, R, dt)


def draw_rate(rng, params, size):
    """Per-cell growth rates g (1 + noise N(0,1)), clipped below at g / 4."""
    g = params.growth_rate
    return np.maximum(g * (1.0 + params.growth_noise * rng.standard_normal(size)), 0.25 * g)


def ready_to_divide(cells, R):
    """Indices of the cells whose volume has doubled since birth."""
    return np.flatnonzero(cells.length >= 2.0 * cells.birth_length + 4.0 * R / 3.0)


def _perturb(rng, n, kappa):
    # Two unit vectors perpendicular to n, then a Gaussian tangent kick of s.d. 1/sqrt(kappa).
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    kick = rng.standard_normal(2) / np.sqrt(kappa)
    out = n + kick[0] * e1 + kick[1] * e2
    return out / np.linalg.norm(out)


def divide(cells, which, rng, params):
    """Divide the cells ``which`` (in increasing index order); return the new :class:`Cells`.

    Daughter 1 takes the mother's row, daughter 2 is appended, so the order is reproducible.
    """
    if len(which) == 0:
        return cells
    R = params.R
    pos = cells.pos.copy()
    ori = cells.ori.copy()
    length = cells.length.copy()
    birth = cells.birth_length.copy()
    rate = cells.rate.copy()
    gen = cells.generation.copy()
    new = {"pos": [], "ori": [], "length": [], "birth": [], "rate": [], "gen": []}
    for i in which:
        half = 0.5 * (cells.length[i] - 4.0 * R / 3.0)
        eps = params.length_noise * rng.standard_normal()
        l1, l2 = half + eps, half - eps
        n = cells.ori[i]
        c = cells.pos[i]
        c1 = c - (0.5 * l2 + R) * n
        c2 = c + (0.5 * l1 + R) * n
        n1 = _perturb(rng, n, params.orientation_kappa)
        n2 = _perturb(rng, n, params.orientation_kappa)
        r1, r2 = draw_rate(rng, params, 2)
        pos[i], ori[i], length[i], birth[i], rate[i] = c1, n1, l1, l1, r1
        gen[i] += 1
        new["pos"].append(c2)
        new["ori"].append(n2)
        new["length"].append(l2)
        new["birth"].append(l2)
        new["rate"].append(r2)
        new["gen"].append(cells.generation[i] + 1)
    return Cells(pos=np.vstack([pos, np.array(new["pos"])]),
                 ori=np.vstack([ori, np.array(new["ori"])]),
                 length=np.concatenate([length, new["length"]]),
                 birth_length=np.concatenate([birth, new["birth"]]),
                 rate=np.concatenate([rate, new["rate"]]),
                 generation=np.concatenate([gen, np.array(new["gen"], dtype=np.int64)]))
