"""The observables r_b, height and theta (agents.observables) on constructed colonies with known shapes:
spherical caps of cells and a flat monolayer.

The cap is given by its base radius a (of the centre lines on the glass, as r_b is defined) and its
height H (of the highest cell surface, as the height is defined); its contact angle follows from the
sphere through the base circle and the apex, cos(theta) = 1 - H / rho with rho = (a^2 + H^2) / (2 H),
not from the observables' own formula. The cells sit on a packed lattice, so the outermost basal end
lies within one lattice step dx of the base circle along the lattice row through the centre: the
test allows r_b in [a - dx, a], and theta in the range the cap geometry gives over those radii.
"""

import math

import numpy as np
import pytest

from agents.observables import measure
from agents.params import AgentParams
from agents.state import Cells

P = AgentParams()
LENGTH = 1.0
# touching neighbours: end caps along a row, flanks between rows and layers
DX = LENGTH + 2.0 * P.R
DY = 2.0 * P.R
DZ = 2.0 * P.R
DELTA = 4.0 * P.sigma0 / (15.0 * P.E0)  # adhesive equilibrium overlap of a flat cell
Z_BASAL = P.R - DELTA
# colonies are built about the origin and moved here: r_b is measured from the basal centroid
OFFSET = np.array([7.3, -4.1, 0.0])


def cap_angle(base_radius, height):
    """Contact angle (deg) of the spherical cap of this base radius and apex height."""
    rho = (base_radius ** 2 + height ** 2) / (2.0 * height)
    return math.degrees(math.acos(1.0 - height / rho))


def as_cells(pos, ori, length):
    k = len(pos)
    return Cells(pos=np.asarray(pos, float) + OFFSET, ori=np.asarray(ori, float),
                 length=np.asarray(length, float), birth_length=np.full(k, LENGTH), rate=np.zeros(k),
                 generation=np.zeros(k, dtype=np.int64))


def lattice(extent, step):
    """Coordinates k step, k = -K..K, symmetric about 0 (so is every colony built from them)."""
    count = int(extent // step) + 1
    return step * np.arange(-count, count + 1)


def cap_colony(base_radius, height):
    """Flat cells of length LENGTH on a touching lattice, layer k at Z_BASAL + k DZ, along x in even
    layers and along y in odd ones, kept where the whole centre line lies in the cap whose base circle
    (radius ``base_radius``, at Z_BASAL) and apex (``height`` - R, so the top surface is at
    ``height``) bound the centre lines; plus one upright cell whose top end is the apex."""
    apex = height - P.R
    rise = apex - Z_BASAL
    rho = (base_radius ** 2 + rise ** 2) / (2.0 * rise)
    centre = np.array([0.0, 0.0, apex - rho])
    reach = max(base_radius, rho)
    pos, ori = [], []
    for k, z in enumerate(np.arange(Z_BASAL, apex + 1e-12, DZ)):
        along, across = np.meshgrid(lattice(reach, DX), lattice(reach, DY), indexing="ij")
        if k % 2 == 0:
            axis = np.array([1.0, 0.0, 0.0])
            c = np.stack([along.ravel(), across.ravel(), np.full(along.size, z)], axis=1)
        else:
            axis = np.array([0.0, 1.0, 0.0])
            c = np.stack([across.ravel(), along.ravel(), np.full(along.size, z)], axis=1)
        inside = np.ones(len(c), dtype=bool)
        for end in (c + 0.5 * LENGTH * axis, c - 0.5 * LENGTH * axis):
            inside &= np.linalg.norm(end - centre, axis=1) <= rho
            inside &= end[:, 2] >= Z_BASAL - 1e-12
        pos.append(c[inside])
        ori.append(np.tile(axis, (inside.sum(), 1)))
    pos.append([[0.0, 0.0, apex - 0.5 * LENGTH]])
    ori.append([[0.0, 0.0, 1.0]])
    pos, ori = np.concatenate(pos), np.concatenate(ori)
    return as_cells(pos, ori, np.full(len(pos), LENGTH))


def monolayer(base_radius):
    """One layer of flat cells along x at the adhesive equilibrium height, whole centre lines inside
    the disc."""
    gx, gy = np.meshgrid(lattice(base_radius, DX), lattice(base_radius, DY), indexing="ij")
    c = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, Z_BASAL)], axis=1)
    inside = np.hypot(np.abs(c[:, 0]) + 0.5 * LENGTH, c[:, 1]) <= base_radius
    c = c[inside]
    return as_cells(c, np.tile([1.0, 0.0, 0.0], (len(c), 1)), np.full(len(c), LENGTH))


@pytest.mark.parametrize("base_radius, theta_deg", [(16.3, 60.0), (12.7, 130.0)],
                         ids=["lens 60 deg", "dome 130 deg"])
def test_spherical_cap_of_cells_gives_its_base_radius_height_and_contact_angle(base_radius, theta_deg):
    height = base_radius * math.tan(math.radians(theta_deg) / 2.0)
    assert cap_angle(base_radius, height) == pytest.approx(theta_deg)
    cells = cap_colony(base_radius, height)
    assert cells.n > 500
    obs = measure(cells, P)
    # the upright apex cell is the highest surface: exact
    assert obs["height_um"] == pytest.approx(height, rel=1e-12)
    assert base_radius - DX <= obs["r_b_um"] <= base_radius + 1e-12
    # theta rises as the base narrows at a fixed height
    assert cap_angle(base_radius, height) - 1e-9 <= obs["theta_deg"] <= (
        cap_angle(base_radius - DX, height) + 1e-9)
    # and it is the angle of the cap through the measured base circle and apex
    assert obs["theta_deg"] == pytest.approx(cap_angle(obs["r_b_um"], obs["height_um"]), rel=1e-12)


def test_flat_monolayer_is_one_cell_high_with_a_small_contact_angle():
    base_radius = 20.4
    cells = monolayer(base_radius)
    assert cells.n > 200
    obs = measure(cells, P)
    # every cell lies flat at its adhesive equilibrium: the top is one diameter less the overlap
    assert obs["height_um"] == pytest.approx(2.0 * P.R - DELTA, rel=1e-12)
    assert base_radius - DX <= obs["r_b_um"] <= base_radius + 1e-12
    height = 2.0 * P.R - DELTA
    assert cap_angle(base_radius, height) - 1e-9 <= obs["theta_deg"] <= (
        cap_angle(base_radius - DX, height) + 1e-9)
    assert obs["theta_deg"] == pytest.approx(cap_angle(obs["r_b_um"], obs["height_um"]), rel=1e-12)
    assert obs["theta_deg"] < 11.0
    assert obs["vertical_fraction"] == 0.0
    # all along x: perfect nematic order
    assert obs["nematic_order"] == pytest.approx(1.0, rel=1e-12)


def test_cell_leaving_the_glass_counts_up_to_where_its_centre_line_lifts_off():
    # a monolayer plus two cells leaning outwards from beyond its rim (a pair symmetric about the
    # centre, so the basal centroid stays at the origin): each touches the glass from its lower end
    # up to where its centre line is R above the glass, at a horizontal distance DELTA / tan(alpha)
    # from the lower end
    base_radius, alpha, foot = 10.2, math.radians(30.0), 12.0
    flat = monolayer(base_radius)
    n = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    lower = np.array([foot, 0.0, Z_BASAL])
    lean = 2.0
    right = lower + 0.5 * lean * n
    left = right * [-1.0, 1.0, 1.0]
    pos = np.concatenate([flat.pos - OFFSET, [right, left]])
    ori = np.concatenate([flat.ori, [n, n * [-1.0, 1.0, 1.0]]])
    length = np.concatenate([flat.length, [lean, lean]])
    obs = measure(as_cells(pos, ori, length), P)
    assert obs["r_b_um"] == pytest.approx(foot + DELTA / math.tan(alpha), rel=1e-12)
    # (without the crossing point, the upper end would count: r_b = foot + lean cos(alpha))
    assert obs["height_um"] == pytest.approx(Z_BASAL + lean * n[2] + P.R, rel=1e-12)
