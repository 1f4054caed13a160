"""State of a scene: plain dataclasses of flat arrays (cells, gel) and the run's bookkeeping."""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Cells", "Gel", "Clock"]


@dataclass
class Cells:
    """Growing spherocylinders (N rows).

    Attributes
    ----------
    pos : (N, 3) centres (um); ``ori`` (N, 3) unit orientations; ``length`` (N,) cylindrical length
    (um); ``birth_length`` (N,) cylinder-equivalent length ``length + reserve`` at birth (a cell
    divides when its volume doubles); ``rate`` (N,) volume growth rate (1/h); ``generation`` (N,)
    divisions since the founder; ``reserve`` (N,) volume not yet taken up into the cell's shape,
    as a cylinder length (um): a newborn's share of the mother's volume that its new pole lacks
    (:mod:`agents.growth`); zeros if not given.
    """

    pos: np.ndarray
    ori: np.ndarray
    length: np.ndarray
    birth_length: np.ndarray
    rate: np.ndarray
    generation: np.ndarray
    reserve: np.ndarray = None

    def __post_init__(self):
        if self.reserve is None:
            self.reserve = np.zeros(self.length.shape[0])

    @property
    def n(self):
        return self.pos.shape[0]

    @classmethod
    def founder(cls, params, rate):
        """One cell lying along x on the glass at the origin, at its adhesive equilibrium height
        ``R - 4 sigma0 / (15 E0)`` (where the glass line energy of :mod:`agents.substrate` is stationary)."""
        z = params.R - min(4.0 * params.sigma0 / (15.0 * params.E0), 0.5 * (params.R - params.R_c))
        return cls(pos=np.array([[0.0, 0.0, z]]), ori=np.array([[1.0, 0.0, 0.0]]),
                   length=np.array([params.birth_length]),
                   birth_length=np.array([params.birth_length]), rate=np.array([rate]),
                   generation=np.zeros(1, dtype=np.int64))

    def volumes(self, R):
        """Volume of each cell (um^3): its spherocylinder plus its reserve."""
        return np.pi * R * R * (self.length + self.reserve) + 4.0 / 3.0 * np.pi * R ** 3


@dataclass
class Gel:
    """Mutable part of the particle gel (the lattice itself is :class:`agents.gel.GelLattice`).

    Attributes
    ----------
    pos : (M, 3) positions; ``active`` (M,) bool, particle released from its frozen state;
    ``bonded`` (M,) bool, particle still bonded to the glass.
    """

    pos: np.ndarray
    active: np.ndarray
    bonded: np.ndarray

    @property
    def n(self):
        return self.pos.shape[0]


@dataclass
class Clock:
    """Time, step size and counters of a run."""

    t: float = 0.0
    dt: float = 1.0e-4
    steps: int = 0
    rejected: int = 0
    force_evaluations: int = 0
    next_output: float = 0.0
    series: list = field(default_factory=list)
