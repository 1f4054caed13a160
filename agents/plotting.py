"""Figure of a colony: side view (x-z) and bottom view (x-y of the cells touching the glass)."""

import numpy as np

from biofilm.files import save_figure

__all__ = ["colony_figure"]


def colony_figure(cells, params, path, gel=None, lattice=None):
    """Save a two-panel PNG of the colony; cells coloured by |n_z| (0 lying, 1 standing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    half = 0.5 * cells.length[:, None] * cells.ori
    a, b = cells.pos - half, cells.pos + half
    colour = plt.cm.viridis(np.abs(cells.ori[:, 2]))
    fig, (side, bottom) = plt.subplots(1, 2, figsize=(11, 4.5))
    width = 2.0 * params.R * 72 / 25.0  # roughly to scale on a 25-um-wide axis at 72 dpi
    order = np.argsort(cells.pos[:, 1])
    side.add_collection(LineCollection(np.stack([a[order][:, [0, 2]], b[order][:, [0, 2]]], axis=1),
                                       colors=colour[order], linewidths=width, capstyle="round"))
    z_lo = np.minimum(a[:, 2], b[:, 2])
    basal = z_lo < params.R
    bottom.add_collection(LineCollection(np.stack([a[basal][:, :2], b[basal][:, :2]], axis=1),
                                         colors=colour[basal], linewidths=width, capstyle="round"))
    if gel is not None and lattice is not None:
        near = gel.active & (np.abs(gel.pos[:, 1]) < lattice.spacing)
        side.scatter(gel.pos[near, 0], gel.pos[near, 2], s=8, c="0.6", label="gel (slice |y| < a)")
        loose = lattice.bottom & ~gel.bonded
        bottom.scatter(lattice.anchor[loose, 0], lattice.anchor[loose, 1], s=8, c="tab:red",
                       marker="x", label="debonded gel")
        side.legend(loc="upper right", fontsize=8)
        bottom.legend(loc="upper right", fontsize=8)
    extent = max(np.abs(cells.pos[:, :2]).max() + 3.0, 5.0)
    side.set_xlim(-extent, extent)
    side.set_ylim(0, max(cells.pos[:, 2].max() + 3.0, 0.5 * extent))
    side.set_aspect("equal")
    side.set_xlabel("x (um)")
    side.set_ylabel("z (um)")
    side.set_title(f"side view, N = {cells.n}")
    bottom.set_xlim(-extent, extent)
    bottom.set_ylim(-extent, extent)
    bottom.set_aspect("equal")
    bottom.set_xlabel("x (um)")
    bottom.set_ylabel("y (um)")
    bottom.set_title("bottom view (cells touching the glass)")
    fig.tight_layout()
    try:
        save_figure(fig, path, dpi=110, format="png")
    finally:
        plt.close(fig)
