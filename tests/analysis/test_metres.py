"""The cavity measures' thresholds are metres: a constructed feature is classified the same at two
particle spacings (and a threshold of a fixed number of particle sizes would not do so)."""

from __future__ import annotations

import numpy as np
import pytest

from laserdrop.analysis import cavitation as cv
from laserdrop.analysis import hollow as hl
from laserdrop.analysis.voxels import voxel_body
from laserdrop.scenes import geometry as g

R = 4e-6  # [m]
SPACINGS = (0.5e-6, 0.25e-6)  # R / dx = 8 and 16
RHO = 7000.0  # liquid density at the cut-off [kg/m^3]


@pytest.fixture(scope="module", params=SPACINGS, ids=["dx0.5um", "dx0.25um"])
def ball(request) -> g.Particles:
    return g.lattice_sphere(R, request.param)


def _cavitation(p: g.Particles, stretched: np.ndarray, **kw) -> cv.CavitationReport:
    """Particles of ``stretched`` at twice their liquid volume (half of it void), the rest intact."""
    vol = np.where(stretched, 2.0 * p.volumes, p.volumes)
    body = voxel_body(p.positions, vol, p.spacing)
    return cv.cavitation(p.positions, vol, p.volumes * RHO, RHO, body, **kw)


def test_bulk_depth_in_metres(ball):
    """A stretched shell 1-1.75 um under the upper surface and a stretched core 3.25-4 um deep: with a
    bulk depth of 2.5 um the shell is spall and the core bulk at both spacings; 7 particle sizes (3.5
    and 1.75 um) would call the core spall at the coarse spacing, part of the shell bulk at the fine."""
    x = ball.positions
    r = np.linalg.norm(x, axis=1)
    shell = (r > 2.25e-6) & (r < 3.0e-6) & (x[:, 2] > 0.5e-6)
    core = r < 0.75e-6
    rep = _cavitation(ball, shell | core, depth=2.5e-6)
    assert rep.bulk.count == 1 and rep.spall.count == 1
    assert rep.bulk_volume == pytest.approx(ball.volumes[core].sum(), rel=1e-12)
    assert rep.spall_volume == pytest.approx(ball.volumes[shell].sum(), rel=1e-12)
    assert 1.0e-6 < rep.spall_depth < 1.75e-6
    sizes = _cavitation(ball, shell | core, depth=7.0 * ball.spacing)
    if ball.spacing > 0.3e-6:
        assert sizes.bulk_volume < ball.volumes[core].sum()  # part of the core called spall
    else:
        assert sizes.bulk_volume > ball.volumes[core].sum()  # part of the shell called bulk


def test_link_in_metres(ball):
    """Two stretched lobes across an intact wall 1 um thick: one region with a link of 1.5 um, two with
    0.5 um, at both spacings; a link of two particle sizes (1 and 0.5 um) would join them at the coarse
    spacing only."""
    x = ball.positions
    rxy = np.hypot(x[:, 0], x[:, 1])
    lobes = (rxy < 1.5e-6) & (np.abs(x[:, 2]) > 0.5e-6) & (np.abs(x[:, 2]) < 2.0e-6)
    assert not np.any(lobes & (np.abs(x[:, 2]) < 0.5e-6))
    one = _cavitation(ball, lobes, depth=0.0, link=1.5e-6)
    two = _cavitation(ball, lobes, depth=0.0, link=0.5e-6)
    assert one.bulk.count == 1 and two.bulk.count == 2
    assert one.bulk_volume == pytest.approx(two.bulk_volume, rel=1e-12)
    np.testing.assert_allclose(np.sort(two.bulk.centroids[:, 2]), [-1.25e-6, 1.25e-6], atol=0.05e-6)
    sizes = _cavitation(ball, lobes, depth=0.0, link=2.0 * ball.spacing)
    assert sizes.bulk.count == (1 if ball.spacing > 0.3e-6 else 2)


def _hollow(p: g.Particles, keep: np.ndarray, **kw) -> hl.HollowReport:
    return hl.hollow(p.positions[keep], p.volumes[keep], p.spacing, **kw)


def test_probe_in_metres(ball):
    """A central hollow of 2 um radius with a square channel 1 um wide up to the top surface: a probe of
    0.6 um (1.2 um across) does not pass the channel, one of 0.4 um does, at both spacings (the open-
    boundary rule off: only the probe decides).  A probe of 1.45 particle sizes (one size on the
    stamped voxels) would pass at the fine spacing only."""
    x = ball.positions
    channel = (x[:, 2] > 0.0) & (np.abs(x[:, 0]) < 0.5e-6) & (np.abs(x[:, 1]) < 0.5e-6)
    hole = np.linalg.norm(x, axis=1) < 2.0e-6
    keep = ~hole & ~channel
    closed = _hollow(ball, keep, depth=1.0e-6, probe=0.6e-6, max_open=1.0).hollow
    assert closed.count == 1
    cells = ball.volumes[hole].sum() + ball.volumes[channel].sum()
    assert ball.volumes[hole].sum() < closed.volume < 1.1 * cells
    assert _hollow(ball, keep, depth=1.0e-6, probe=0.4e-6, max_open=1.0).hollow.count == 0
    sizes = _hollow(ball, keep, depth=1.0e-6, probe=1.45 * ball.spacing, max_open=1.0).hollow
    assert sizes.count == (1 if ball.spacing > 0.3e-6 else 0)


def test_hollow_depth_in_metres(ball):
    """An empty ball of 1 um radius centred 1.5 um above the centre: its deepest point lies 3.5 um
    below the surface, so it is a hollow with a bulk depth of 2.75 um and a surface pocket with 4.25
    um, at both spacings."""
    keep = np.linalg.norm(ball.positions - np.array([0.0, 0.0, 1.5e-6]), axis=1) >= 1.0e-6
    deep = _hollow(ball, keep, depth=2.75e-6, probe=0.6e-6)
    assert deep.hollow.count == 1 and deep.pockets.count == 0
    assert deep.hollow.depth[0] == pytest.approx(3.5e-6, abs=0.6 * ball.spacing)
    shallow = _hollow(ball, keep, depth=4.25e-6, probe=0.6e-6)
    assert shallow.hollow.count == 0 and shallow.pockets.count == 1
    assert shallow.pockets.volume == pytest.approx(deep.hollow.volume)
