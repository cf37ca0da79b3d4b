"""Bulk cavitation and surface spall on constructed particle states whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from laserdrop.analysis import cavitation as cv
from laserdrop.analysis.voxels import voxel_body
from laserdrop.scenes import geometry as g

R = 10e-6  # [m]
DX = 0.5e-6
RHO = 7000.0  # liquid density at the cut-off [kg/m^3]
DEPTH = 7.0 * DX  # [m] bulk depth of these cases: 7 particle sizes
LINK = 0.3 * DX  # [m] cell gap that links: one smoothing length 1.3 DX between centres


@pytest.fixture(scope="module")
def ball() -> g.Particles:
    return g.lattice_sphere(R, DX)


def _state(p: g.Particles, stretch: dict[float, np.ndarray]):
    """Volumes with the masks of ``stretch`` stretched by their factor, masses of the intact liquid."""
    vol = p.volumes.copy()
    for factor, mask in stretch.items():
        vol[mask] *= factor
    return vol, p.volumes * RHO


def _measure(p: g.Particles, vol: np.ndarray, mass: np.ndarray, **kw) -> cv.CavitationReport:
    body = voxel_body(p.positions, vol, DX)
    kw = {"depth": DEPTH, "link": LINK, **kw}
    return cv.cavitation(p.positions, vol, mass, RHO, body, **kw)


def _near(p: g.Particles, centre, radius: float) -> np.ndarray:
    return np.linalg.norm(p.positions - np.asarray(centre), axis=1) < radius


def test_intact_ball_has_no_cavitation(ball):
    rep = _measure(ball, *_state(ball, {}))
    assert rep.bulk.count == rep.spall.count == rep.cavitated == 0
    assert rep.bulk_volume == rep.spall_volume == 0.0 and rep.bulk.centroids.shape == (0, 3)
    # compressed liquid holds no void either
    vol, mass = _state(ball, {0.9: np.ones(ball.n, dtype=bool)})
    assert _measure(ball, vol, mass).cavitated == 0


def test_deep_cavity_is_bulk(ball):
    c = np.array([0.0, 0.0, -2e-6])
    hole = _near(ball, c, 3e-6)
    rep = _measure(ball, *_state(ball, {1.5: hole}))
    assert rep.bulk.count == 1 and rep.spall.count == 0
    exact = 0.5 * ball.volumes[hole].sum()  # half a particle volume of void each
    assert rep.bulk_volume == pytest.approx(exact, rel=1e-12) == rep.bulk.volume
    np.testing.assert_allclose(rep.bulk.centroids[0], c, atol=1e-3 * DX)
    np.testing.assert_allclose(rep.bulk.extent[0], 6e-6, atol=1.5 * DX)  # the hole's diameter
    assert R - 1.5 * DX < rep.bulk.depth[0] < R  # its deepest particle is next to the droplet's centre


def test_spall_layer_is_not_bulk(ball):
    """A stretched shell 2-4 particle sizes under the upper surface (the laser-driven spall) is spall."""
    r = np.linalg.norm(ball.positions, axis=1)
    shell = (r > R - 4 * DX) & (r < R - 2 * DX) & (ball.positions[:, 2] > 0.0)
    rep = _measure(ball, *_state(ball, {2.0: shell}))
    assert rep.bulk.count == 0 and rep.bulk_volume == 0.0
    assert rep.spall.count == 1
    assert rep.spall_volume == pytest.approx(ball.volumes[shell].sum(), rel=1e-12)
    assert 2 * DX < rep.spall_depth < 4 * DX  # void-weighted mean depth: inside the shell
    # the hemispherical shell's centroid lies inside the body (why a centroid alone cannot tell spall)
    assert 0.3 * R < rep.spall.centroids[0, 2] < 0.7 * R
    # with a shallow limit it would count as bulk
    assert _measure(ball, *_state(ball, {2.0: shell}), depth=1.0 * DX).bulk.count == 1


def test_spall_and_bulk_together(ball):
    r = np.linalg.norm(ball.positions, axis=1)
    shell = (r > R - 3 * DX) & (ball.positions[:, 2] > 0.0)
    core = _near(ball, [0.0, 0.0, 0.0], 2.5e-6)
    rep = _measure(ball, *_state(ball, {1.5: shell, 2.0: core}))
    assert rep.bulk.count == 1 and rep.spall.count == 1
    assert rep.bulk_volume == pytest.approx(ball.volumes[core].sum(), rel=1e-12)
    assert rep.spall_volume == pytest.approx(0.5 * ball.volumes[shell].sum(), rel=1e-12)
    assert rep.cavitated == int(shell.sum() + core.sum())


def test_link_length_separates_or_joins_two_lobes(ball):
    """Two cavitated lobes with one intact particle layer (DX thick) between them: two regions with a
    link of 0.3 DX, one with a link of 1.6 DX (it reaches over the wall)."""
    z = ball.positions[:, 2]
    rxy = np.hypot(ball.positions[:, 0], ball.positions[:, 1])
    wall = np.isclose(z, 0.5 * DX)  # the lattice layer at z = +DX/2 stays intact
    upper = (rxy < 2.5e-6) & (z > DX) & (z < 4e-6)
    lower = (rxy < 2.5e-6) & (z < 0.0) & (z > -4e-6)
    assert wall.sum() > 0 and not np.any(wall & (upper | lower))
    state = _state(ball, {1.5: upper | lower})
    one = _measure(ball, *state, link=0.3 * DX)
    assert one.bulk.count == 2
    assert one.bulk.centroids[:, 2].min() < 0.0 < 0.5 * DX < one.bulk.centroids[:, 2].max()
    two = _measure(ball, *state, link=1.6 * DX)
    assert two.bulk.count == 1
    assert one.bulk_volume == pytest.approx(two.bulk_volume, rel=1e-12)


def test_small_groups_count_in_the_total_but_are_no_region(ball):
    k = np.argsort(np.linalg.norm(ball.positions, axis=1))[:4]  # 4 of the 8 particles nearest the centre
    few = np.zeros(ball.n, dtype=bool)
    few[k] = True
    vol, mass = _state(ball, {3.0: few})
    rep = _measure(ball, vol, mass)
    assert rep.bulk.count == 0
    assert rep.bulk_volume == pytest.approx(2.0 * ball.volumes[few].sum(), rel=1e-12)
    assert _measure(ball, vol, mass, min_particles=1).bulk.count >= 1


def test_threshold(ball):
    hole = _near(ball, [0.0, 0.0, 0.0], 3e-6)
    state = _state(ball, {1.005: hole})  # 0.5 % void: below the default 1 %
    assert _measure(ball, *state).cavitated == 0
    assert _measure(ball, *state, threshold=1e-3).bulk.count == 1
