"""Growth (exponential in volume) and division of cells.

A cell of cylinder length l, radius R and reserve r (below) has volume
``V = pi R^2 (l + r) + 4 pi R^3 / 3``; ``dV/dt = g V`` is ``d(l + r)/dt = g (l + r + 4R/3)``, and the
reserve turns into length as ``dr/dt = -r / septum_time``; both are integrated exactly over a step.
A cell divides when its volume is twice its birth volume, i.e. at ``l + r = 2 l_birth + 4R/3``.

Division. The two daughters get the volumes of cylinder-equivalent lengths
``(l + r - 4R/3)/2 +- eps`` (eps ~ N(0, s.d. ``length_noise``)), which conserves volume exactly, and
are placed end to end on the mother's axis *inside the mother's envelope*: the outer pole of each
daughter is where the mother's pole was, and their new poles touch at the division plane, so the
daughters' cylinders are ``(l - 2R)/2 +- eps`` long. Why: two spherocylinders with the mother's total
volume are longer than the mother by ``2R/3`` (two hemispherical caps hold ``2 pi R^3 / 3`` less
than the cylinder of length 2R they replace); placing them with their caps touching (the earlier
rule) pushed each outer pole R/3 = 0.27 um into the neighbours at once, an instant overlap of the
size of the soft layer R - R_c = 0.3 um. The newborns then relaxed ~100 times faster than the median
cell and set the time step of the whole colony (docs/benchmarks.md). A real daughter cell is formed
from the mother's envelope by constriction, and its new pole grows out over minutes; here the
volume the caps lack, ``R/3`` of cylinder length per daughter (plus half of any reserve the mother
still had), is kept as the daughter's reserve and becomes length with the relaxation time
``septum_time``, so the overlap with the neighbours builds up at the pace of growth instead of in one
step. Orientations are perturbed by a small-angle von Mises-Fisher draw of concentration kappa
(tangent components ~ N(0, 1/kappa)). Daughters get new growth rates
``g (1 + growth_noise N(0, 1))`` (clipped at g/4). All random numbers come from the run's
``numpy.random.Generator``.
"""

import numpy as np

from agents.state import Cells

__all__ = ["grown_lengths", "grow", "draw_rate", "ready_to_divide", "divide"]


def _reserve_left(cells, dt, septum_time):
    return cells.reserve * np.exp(-dt / septum_time)


def grown_lengths(cells, R, dt, septum_time):
    """The cylinder lengths after growing for ``dt``:
    l -> (l + r + 4R/3) exp(g dt) - r exp(-dt / septum_time) - 4R/3."""
    cap = 4.0 * R / 3.0
    return ((cells.length + cells.reserve + cap) * np.exp(cells.rate * dt)
            - _reserve_left(cells, dt, septum_time) - cap)


def grow(cells, R, dt, septum_time):
    """Grow every cell for ``dt`` in place, exactly (:func:`grown_lengths`)."""
    length = grown_lengths(cells, R, dt, septum_time)
    cells.reserve[:] = _reserve_left(cells, dt, septum_time)
    cells.length[:] = length


def draw_rate(rng, params, size):
    """Per-cell growth rates g (1 + noise N(0,1)), clipped below at g / 4."""
    g = params.growth_rate
    return np.maximum(g * (1.0 + params.growth_noise * rng.standard_normal(size)), 0.25 * g)


def ready_to_divide(cells, R):
    """Indices of the cells whose volume has doubled since birth."""
    return np.flatnonzero(cells.length + cells.reserve >= 2.0 * cells.birth_length + 4.0 * R / 3.0)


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
    reserve = cells.reserve.copy()
    new = {"pos": [], "ori": [], "length": [], "birth": [], "rate": [], "gen": [], "reserve": []}
    for i in which:
        eps = params.length_noise * rng.standard_normal()
        # volumes (as cylinder-equivalent lengths): the mother's, split exactly
        half = 0.5 * (cells.length[i] + cells.reserve[i] - 4.0 * R / 3.0)
        v1, v2 = half + eps, half - eps
        # shapes inside the mother's envelope (module docstring); never longer than the volume allows
        inside = 0.5 * (cells.length[i] - 2.0 * R)
        l1 = min(v1, max(inside + eps, 0.0))
        l2 = min(v2, max(inside - eps, 0.0))
        n = cells.ori[i]
        c = cells.pos[i]
        c1 = c - (0.5 * l2 + R) * n
        c2 = c + (0.5 * l1 + R) * n
        n1 = _perturb(rng, n, params.orientation_kappa)
        n2 = _perturb(rng, n, params.orientation_kappa)
        r1, r2 = draw_rate(rng, params, 2)
        pos[i], ori[i], length[i], birth[i], rate[i] = c1, n1, l1, v1, r1
        reserve[i] = v1 - l1
        gen[i] += 1
        new["pos"].append(c2)
        new["ori"].append(n2)
        new["length"].append(l2)
        new["reserve"].append(v2 - l2)
        new["birth"].append(v2)
        new["rate"].append(r2)
        new["gen"].append(cells.generation[i] + 1)
    return Cells(pos=np.vstack([pos, np.array(new["pos"])]),
                 ori=np.vstack([ori, np.array(new["ori"])]),
                 length=np.concatenate([length, new["length"]]),
                 birth_length=np.concatenate([birth, new["birth"]]),
                 rate=np.concatenate([rate, new["rate"]]),
                 generation=np.concatenate([gen, np.array(new["gen"], dtype=np.int64)]),
                 reserve=np.concatenate([reserve, new["reserve"]]))
