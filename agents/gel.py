"""The gel as a lattice of coarse-grained particles joined by springs (a linear-elastic solid).

Lattice: simple cubic, spacing ``a`` (``gel_spacing``), springs along the 12 cube edges and the 12 face
diagonals of every lattice cube. A cube contributes ``k/4`` to each edge spring (an edge is shared by
four cubes) and ``k/2`` to each face diagonal (shared by two), so interior springs have stiffness k
and springs on free faces half or a quarter of it. With equal edge and diagonal stiffness the lattice
has cubic elastic constants C11 = 3k/a, C12 = C44 = k/a, which is *isotropic* (2 C44 = C11 - C12)
with Lame constants lambda = mu = k/a, Poisson's ratio 1/4 and Young's modulus

    E = 5 k / (2 a),                                    (calibration, docs/agents.md)

and the cube weighting makes an affine strain an exact equilibrium of a free block, so the block has
the bulk modulus up to its faces. :func:`measure_youngs_modulus` checks this by relaxing a block under
uniaxial strain with the same force kernel the simulation uses.
"""

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from agents.geometry import point_segment
from agents.neighbours import build_cell_list as _bins

__all__ = ["spring_constant", "lattice_springs", "springs_to_csr", "spring_forces", "GelLattice",
           "expected_colony_radius", "build_gel", "measure_youngs_modulus", "near_cells"]

# Offsets (in lattice units) of the 8 corners of a unit cube, and its 12 edges and 12 face diagonals
# as pairs of corner indices.
_CORNERS = np.array([[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], dtype=np.int64)


def _cube_bonds():
    edges, diagonals = [], []
    for p in range(8):
        for q in range(p + 1, 8):
            diff = np.abs(_CORNERS[p] - _CORNERS[q]).sum()
            if diff == 1:
                edges.append((p, q))
            elif diff == 2:
                diagonals.append((p, q))
    return np.array(edges, dtype=np.int64), np.array(diagonals, dtype=np.int64)


_EDGES, _DIAGONALS = _cube_bonds()


def spring_constant(E, spacing):
    """Spring stiffness k (pN/um) giving the lattice Young's modulus E (Pa): k = 2 E a / 5."""
    return 0.4 * E * spacing


def lattice_springs(shape):
    """Springs of a simple-cubic block of ``shape = (nx, ny, nz)`` nodes (x fastest).

    Returns
    -------
    pairs : int array (K, 2)
        Node indices of each spring (i < j).
    weight : float array (K,)
        Stiffness of each spring in units of k (1 inside, 1/2 or 1/4 on faces and edges).
    """
    nx, ny, nz = shape
    ci, cj, ck = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), np.arange(nz - 1), indexing="ij")
    base = np.stack([ci.ravel(), cj.ravel(), ck.ravel()], axis=1)
    corners = base[:, None, :] + _CORNERS[None, :, :]
    ids = corners[..., 0] + nx * (corners[..., 1] + ny * corners[..., 2])
    p = np.concatenate([ids[:, _EDGES[:, 0]].ravel(), ids[:, _DIAGONALS[:, 0]].ravel()])
    q = np.concatenate([ids[:, _EDGES[:, 1]].ravel(), ids[:, _DIAGONALS[:, 1]].ravel()])
    w = np.concatenate([np.full(ids.shape[0] * len(_EDGES), 0.25),
                        np.full(ids.shape[0] * len(_DIAGONALS), 0.5)])
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    key = lo * (nx * ny * nz) + hi
    uniq, inverse = np.unique(key, return_inverse=True)
    weight = np.bincount(inverse, weights=w)
    pairs = np.stack([uniq // (nx * ny * nz), uniq % (nx * ny * nz)], axis=1)
    return pairs.astype(np.int64), weight


def springs_to_csr(n_nodes, pairs, stiffness, rest):
    """Adjacency of the spring network in CSR form, each spring listed at both ends.

    Returns
    -------
    start : int array (n_nodes + 1,)
    neighbour, k, rest_length : arrays (2K,)
    """
    both_i = np.concatenate([pairs[:, 0], pairs[:, 1]])
    both_j = np.concatenate([pairs[:, 1], pairs[:, 0]])
    both_k = np.concatenate([stiffness, stiffness])
    both_r = np.concatenate([rest, rest])
    order = np.lexsort((both_j, both_i))
    counts = np.bincount(both_i, minlength=n_nodes)
    start = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(counts, out=start[1:])
    return (start, both_j[order].astype(np.int64), both_k[order].astype(np.float64),
            both_r[order].astype(np.float64))


@nb.njit(cache=True)
def spring_forces(x, start, neighbour, k, rest, out):
    """Add the spring forces to ``out`` (M, 3) and return the spring energy.

    Each spring is evaluated from both ends (as in :func:`agents.forces.assemble`), so every
    iteration writes only its own row.
    """
    n = x.shape[0]
    energy_per = np.zeros(n)
    for i in nb.prange(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        e = 0.0
        for m in range(start[i], start[i + 1]):
            j = neighbour[m]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            stretch = dist - rest[m]
            tension = k[m] * stretch
            fx += tension * dx / dist
            fy += tension * dy / dist
            fz += tension * dz / dist
            e += 0.25 * k[m] * stretch * stretch  # half the spring energy, seen from each end
        out[i, 0] += fx
        out[i, 1] += fy
        out[i, 2] += fz
        energy_per[i] = e
    return energy_per.sum()


@dataclass
class GelLattice:
    """The particle gel of one scene (arrays indexed by particle).

    Attributes
    ----------
    reference : (M, 3) reference positions; ``fixed`` (M,) far boundary; ``bottom`` (M,) bottom layer;
    ``bonded`` (M,) bonded to the glass (initial defect of radius r_i excluded); ``anchor`` (M, 3);
    ``pairs``, ``stiffness``, ``rest`` the springs; ``k`` interior spring stiffness; ``spacing``.
    """

    reference: np.ndarray
    fixed: np.ndarray
    bottom: np.ndarray
    bonded: np.ndarray
    anchor: np.ndarray
    pairs: np.ndarray
    stiffness: np.ndarray
    rest: np.ndarray
    k: float
    spacing: float
    half_width: float
    height: float

    @property
    def n(self):
        return self.reference.shape[0]


def expected_colony_radius(n_cells, params):
    """Radius of a hemisphere holding ``n_cells`` average cells at packing 0.8 (sizes the gel box)."""
    mean_length = 1.5 * params.birth_length + 2.0 * params.R / 3.0
    volume = n_cells * (math.pi * params.R ** 2 * mean_length + 4.0 / 3.0 * math.pi * params.R ** 3)
    return (3.0 * volume / 0.8 / (2.0 * math.pi)) ** (1.0 / 3.0)


def build_gel(params, n_cells_final, cells_pos, cells_ori, cells_len):
    """Lattice gel filling a box above the colony, bonded to the glass outside r < r_i.

    The box half-width and height are ``gel_box_factor`` times :func:`expected_colony_radius` (at least
    4 lattice spacings); its side and top faces are held fixed. Particles overlapping the initial
    cells are removed, so the first cell starts in a cavity of its own size.
    """
    a = params.gel_spacing
    r_est = max(expected_colony_radius(n_cells_final, params), params.r_i)
    n_half = max(4, int(math.ceil(params.gel_box_factor * r_est / a)))
    n_up = max(4, int(math.ceil(params.gel_box_factor * r_est / a)))
    nx = ny = 2 * n_half + 1
    nz = n_up + 1
    ii, jj, kk = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    # node id = i + nx (j + ny k), matching lattice_springs
    ii = np.transpose(ii, (2, 1, 0)).ravel()
    jj = np.transpose(jj, (2, 1, 0)).ravel()
    kk = np.transpose(kk, (2, 1, 0)).ravel()
    ref = np.stack([(ii - n_half) * a, (jj - n_half) * a, params.gel_bottom_height + kk * a], axis=1)
    pairs, weight = lattice_springs((nx, ny, nz))
    fixed = (ii == 0) | (ii == nx - 1) | (jj == 0) | (jj == ny - 1) | (kk == nz - 1)
    bottom = kk == 0
    keep = ~near_cells(ref, np.arange(len(ref), dtype=np.int64), np.asarray(cells_pos, float),
                       np.asarray(cells_ori, float), np.asarray(cells_len, float),
                       params.R + params.R_gel)
    new_id = -np.ones(len(ref), dtype=np.int64)
    new_id[keep] = np.arange(keep.sum())
    good = keep[pairs[:, 0]] & keep[pairs[:, 1]]
    pairs = new_id[pairs[good]]
    weight = weight[good]
    ref = ref[keep]
    fixed = fixed[keep]
    bottom = bottom[keep]
    bonded = bottom & (np.hypot(ref[:, 0], ref[:, 1]) > params.r_i)
    anchor = ref.copy()
    k = spring_constant(params.gel_E, a)
    rest = np.linalg.norm(ref[pairs[:, 1]] - ref[pairs[:, 0]], axis=1)
    return GelLattice(reference=ref, fixed=fixed, bottom=bottom, bonded=bonded, anchor=anchor,
                      pairs=pairs, stiffness=k * weight, rest=rest, k=k, spacing=a,
                      half_width=n_half * a, height=n_up * a)


def measure_youngs_modulus(E, spacing, n=8, strain=1.0e-3):
    """Young's modulus and Poisson's ratio of a free lattice block under uniaxial strain.

    A block of ``n^3`` nodes is stretched by ``strain`` along z (bottom face held at z = 0, top face
    at z = (1 + strain) L, both free to slide in x, y; one corner pinned in x, y and a second in y to
    remove rigid motions). The remaining degrees of freedom are relaxed to equilibrium with L-BFGS
    on the spring energy computed by :func:`spring_forces`. The modulus is the top-face force over the
    face area L^2 divided by the strain.

    Returns
    -------
    E_measured, poisson : float
    """
    from scipy.optimize import minimize

    pairs, weight = lattice_springs((n, n, n))
    idx = np.arange(n ** 3)
    i, j, kk = idx % n, (idx // n) % n, idx // (n * n)
    ref = np.stack([i, j, kk], axis=1).astype(np.float64) * spacing
    k = spring_constant(E, spacing)
    rest = np.linalg.norm(ref[pairs[:, 1]] - ref[pairs[:, 0]], axis=1)
    start, nbr, kk_csr, rest_csr = springs_to_csr(len(ref), pairs, k * weight, rest)
    L = (n - 1) * spacing
    x0 = ref.copy()
    x0[:, 2] *= 1.0 + strain
    free = np.ones((len(ref), 3), dtype=bool)
    free[(kk == 0) | (kk == n - 1), 2] = False
    free[0, 0] = free[0, 1] = False
    free[n - 1, 1] = False

    def energy_and_grad(q):
        x = x0.copy()
        x[free] = q
        f = np.zeros_like(x)
        e = spring_forces(x, start, nbr, kk_csr, rest_csr, f)
        return e, -f[free]

    res = minimize(energy_and_grad, x0[free], jac=True, method="L-BFGS-B",
                   options={"maxiter": 20000, "gtol": 1e-12 * k, "ftol": 1e-16})
    x = x0.copy()
    x[free] = res.x
    f = np.zeros_like(x)
    spring_forces(x, start, nbr, kk_csr, rest_csr, f)
    top_force = -f[kk == n - 1, 2].sum()  # the grips pull with minus the spring force
    width = x[:, 0].max() - x[:, 0].min()
    return top_force / L ** 2 / strain, -(width - L) / L / strain


@nb.njit(cache=True, parallel=True)
def near_cells(gpos, candidates, cpos, cori, clen, distance):
    """Which of the ``candidates`` gel particles lie within ``distance`` of some cell centre line.

    Threaded over the candidates (11 ms per call at 4226 cells serial, every ``freeze_every``
    steps); must not be called from another cached Numba function (that crashes on loading)."""
    n = cpos.shape[0]
    lmax = 0.0
    for i in range(n):
        lmax = max(lmax, clen[i])
    h = distance + 0.5 * lmax
    origin = np.empty(3)
    shape = np.empty(3, dtype=np.int64)
    for d in range(3):
        lo = cpos[0, d]
        hi = cpos[0, d]
        for i in range(n):
            lo = min(lo, cpos[i, d])
            hi = max(hi, cpos[i, d])
        origin[d] = lo - h
        shape[d] = int(math.ceil((hi - lo + 2.0 * h) / h)) + 1
    start, order = _bins(cpos, origin, h, shape)
    # bounding box of the centre lines grown by ``distance``: a particle outside it is farther than
    # ``distance`` from every cell, so it is rejected without visiting bins (most of a large gel box
    # lies outside; the particles inside get the same test as before, so the answer is the same)
    box_lo = np.empty(3)
    box_hi = np.empty(3)
    for d in range(3):
        lo = cpos[0, d]
        hi = cpos[0, d]
        for i in range(n):
            reach = 0.5 * clen[i] * abs(cori[i, d])
            lo = min(lo, cpos[i, d] - reach)
            hi = max(hi, cpos[i, d] + reach)
        # (1e-9 um of slack against rounding in the distance below)
        box_lo[d] = lo - distance - 1.0e-9
        box_hi[d] = hi + distance + 1.0e-9
    hit = np.zeros(candidates.shape[0], dtype=np.bool_)
    for p in nb.prange(candidates.shape[0]):  # each writes only hit[p]: any thread count
        x = gpos[candidates[p]]
        if (x[0] <= box_lo[0] or x[0] >= box_hi[0] or x[1] <= box_lo[1] or x[1] >= box_hi[1]
                or x[2] <= box_lo[2] or x[2] >= box_hi[2]):
            continue
        bi = int(math.floor((x[0] - origin[0]) / h))
        bj = int(math.floor((x[1] - origin[1]) / h))
        bk = int(math.floor((x[2] - origin[2]) / h))
        for a in range(27):
            ii = bi + a % 3 - 1
            jj = bj + (a // 3) % 3 - 1
            kk = bk + a // 9 - 1
            if ii < 0 or jj < 0 or kk < 0 or ii >= shape[0] or jj >= shape[1] or kk >= shape[2]:
                continue
            b = ii + shape[0] * (jj + shape[1] * kk)
            for q in range(start[b], start[b + 1]):
                i = order[q]
                s = point_segment(x[0], x[1], x[2], cpos[i, 0], cpos[i, 1], cpos[i, 2], cori[i, 0],
                                  cori[i, 1], cori[i, 2], 0.5 * clen[i])
                dx = cpos[i, 0] + s * cori[i, 0] - x[0]
                dy = cpos[i, 1] + s * cori[i, 1] - x[1]
                dz = cpos[i, 2] + s * cori[i, 2] - x[2]
                if dx * dx + dy * dy + dz * dz < distance * distance:
                    hit[p] = True
                    break
            if hit[p]:
                break
    return hit
