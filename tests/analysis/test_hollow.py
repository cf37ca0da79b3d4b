"""The particle-free hollow on constructed particle sets whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from laserdrop.analysis import hollow as hl
from laserdrop.scenes import geometry as g

R = 25e-6  # [m]
DX = R / 20.0


@pytest.fixture(scope="module")
def sphere() -> g.Particles:
    return g.lattice_sphere(R, DX)


def _outside_ball(p: g.Particles, centre, radius: float) -> np.ndarray:
    return np.linalg.norm(p.positions - np.asarray(centre), axis=1) >= radius


def _cells(p: g.Particles, keep: np.ndarray) -> float:
    """Volume of the removed lattice cells [m^3]."""
    return float(p.volumes[~keep].sum())


DEPTH = 7.0 * DX  # [m] bulk depth of these cases: 7 particle sizes
PROBE = 1.45 * DX  # [m] from the cell walls: a ball of one particle size (2 voxels) on the stamped grid


def _hollow(x, v, **kw) -> hl.HollowReport:
    return hl.hollow(x, v, DX, **{"depth": DEPTH, "probe": PROBE, **kw})


def test_solid_bodies_have_no_hollow(sphere):
    rep = _hollow(sphere.positions, sphere.volumes)
    assert rep.hollow.count == 0 and rep.hollow.volume == 0.0 and rep.pockets.count == 0
    assert rep.hollow.centroids.shape == (0, 3) and rep.voxel == pytest.approx(0.5 * DX)
    pg = g.pseudo_grid_sphere(R, 12)
    assert hl.hollow(pg.positions, pg.volumes, pg.spacing, depth=DEPTH, probe=1.45 * pg.spacing).hollow.count == 0
    rng = np.random.default_rng(1)  # the liquid radius has margin: a jittered lattice stays solid
    x = sphere.positions + rng.uniform(-0.2, 0.2, sphere.positions.shape) * DX
    rep = _hollow(x, sphere.volumes)
    assert rep.hollow.count == 0 and rep.pockets.count == 0
    keep = np.ones(sphere.n, dtype=bool)  # one missing particle is below the smallest hollow
    keep[np.argmin(np.linalg.norm(sphere.positions, axis=1))] = False
    assert _hollow(sphere.positions[keep], sphere.volumes[keep]).hollow.count == 0


def test_spherical_hole(sphere):
    c, rh = np.array([0.0, 0.0, -0.3 * R]), 0.3 * R
    keep = _outside_ball(sphere, c, rh)
    rep = _hollow(sphere.positions[keep], sphere.volumes[keep])
    h = rep.hollow
    assert h.count == 1 and rep.pockets.count == 0
    assert h.volume == pytest.approx(_cells(sphere, keep), rel=0.03)  # wall-corrected: the missing cells
    assert rep.raw_volume < 0.8 * h.volume  # the raw voxels lie 1.1 s from the centres
    np.testing.assert_allclose(h.centroids[0], c, atol=0.3 * DX)
    np.testing.assert_allclose(h.extent[0], 2 * rh, atol=2.0 * DX)
    # deepest point: the top of the hole's wall at the droplet's centre, R below the surface
    assert h.depth[0] == pytest.approx(R, abs=0.6 * DX)
    raw = _hollow(sphere.positions[keep], sphere.volumes[keep], wall_correction=False)
    assert raw.hollow.volume == pytest.approx(rep.raw_volume)


def test_two_holes_largest_first(sphere):
    c1, c2 = np.array([0.0, 0.0, 0.4 * R]), np.array([0.0, 0.0, -0.4 * R])
    keep = _outside_ball(sphere, c1, 0.25 * R) & _outside_ball(sphere, c2, 0.2 * R)
    h = _hollow(sphere.positions[keep], sphere.volumes[keep]).hollow
    assert h.count == 2 and h.volumes[0] > h.volumes[1]
    np.testing.assert_allclose(h.centroids[0], c1, atol=0.3 * DX)
    np.testing.assert_allclose(h.centroids[1], c2, atol=0.3 * DX)
    assert h.volume == pytest.approx(_cells(sphere, keep), rel=0.03)


@pytest.mark.slow
def test_emptied_into_a_shell_with_stray_particles(sphere):
    """The late droplet: a thick liquid shell around a large empty core with a few particles left in it."""
    x, v = sphere.positions, sphere.volumes
    core = ~_outside_ball(sphere, [0.0, 0.0, 0.0], 0.6 * R)
    rng = np.random.default_rng(3)
    stray = rng.choice(np.flatnonzero(core & ~_outside_ball(sphere, [0, 0, 0], 0.4 * R)), 6, replace=False)
    keep = ~core
    keep[stray] = True
    empty = _hollow(x[~core], v[~core]).hollow
    rep = _hollow(x[keep], v[keep])
    assert rep.hollow.count == 1  # stray particles do not split the hollow
    assert empty.volume == pytest.approx(_cells(sphere, ~core), rel=0.03)
    # each stray particle takes about its own cell out of the hollow
    assert empty.volume - rep.hollow.volume == pytest.approx(v[stray].sum(), rel=0.5)
    # a stray particle stretched 8x claims its SPH volume: the hollow shrinks by about 8 cells
    v2 = v.copy()
    v2[stray[0]] *= 8.0
    big = _hollow(x[keep], v2[keep]).hollow
    assert big.count == 1 and rep.hollow.volume - big.volume > 4 * v[stray[0]]


def _pinhole_shell(sphere: g.Particles, radius: float) -> np.ndarray:
    """Keep-mask of a sphere with a central hole of 0.5 R and a channel of ``radius`` [m] up the +z axis."""
    x = sphere.positions
    channel = (x[:, 2] > 0.0) & (np.hypot(x[:, 0], x[:, 1]) < radius)
    return _outside_ball(sphere, [0.0, 0.0, 0.0], 0.5 * R) & ~channel


@pytest.mark.slow
def test_pinhole_in_the_shell(sphere):
    x, v = sphere.positions, sphere.volumes
    closed = _outside_ball(sphere, [0.0, 0.0, 0.0], 0.5 * R)
    ref = _hollow(x[closed], v[closed]).hollow.volume
    assert ref == pytest.approx(_cells(sphere, closed), rel=0.03)
    # a channel one cell wide (the 4 lattice columns around the axis): the probe of one
    # particle size does not pass it, the hollow behind it stays
    pin = _pinhole_shell(sphere, 1.0 * DX)
    rep = _hollow(x[pin], v[pin])
    assert rep.hollow.count == 1
    assert rep.hollow.volume == pytest.approx(ref, rel=0.05)
    # ... while a flood fill (probe 0) leaks through it
    assert _hollow(x[pin], v[pin], probe=0.0).hollow.count == 0
    # a wide opening (6 cells across) is open for the probe too
    wide = _pinhole_shell(sphere, 3.0 * DX)
    assert _hollow(x[wide], v[wide]).hollow.count == 0


def test_porous_cover_encloses_nothing(sphere):
    """The ablating laser layer: lifted 2 spacings off the surface and thinned to every 2nd column in x
    and y.  The probe cannot pass its holes, but so much of the gap's boundary is open that the gap is
    outside, not a hollow or pocket (with the open-boundary rule off it would be a pocket)."""
    x, v = sphere.positions.copy(), sphere.volumes
    r = np.linalg.norm(x, axis=1)
    top = (sphere.layer == 0) & (x[:, 2] > 0.3 * R)
    idx = np.rint(x / DX - 0.5).astype(int)
    x[top] *= (1.0 + 2.0 * DX / r[top])[:, None]
    keep = ~top | (top & (idx[:, 0] % 2 == 0) & (idx[:, 1] % 2 == 0))
    rep = _hollow(x[keep], v[keep])
    assert rep.hollow.count == 0 and rep.pockets.count == 0
    assert _hollow(x[keep], v[keep], max_open=1.0).pockets.volume > 5e3 * 1e-18


def test_gap_under_a_surface_layer_is_a_pocket(sphere):
    """Spall: the layer under the top surface torn off leaves a thin enclosed gap near the surface."""
    x, v = sphere.positions, sphere.volumes
    r = np.linalg.norm(x, axis=1)
    gap = (r > R - 3.2 * DX) & (r < R - 1.2 * DX) & (x[:, 2] > 0.5 * R)
    rep = _hollow(x[~gap], v[~gap])
    assert rep.hollow.count == 0
    assert rep.pockets.count >= 1
    assert rep.pockets.volume == pytest.approx(v[gap].sum(), rel=0.25)
    assert np.all(rep.pockets.depth < 5.0 * DX)
    # the same gap counts as hollow when any depth will do
    assert _hollow(x[~gap], v[~gap], depth=0.0).hollow.count >= 1


def test_open_notch_is_no_hollow(sphere):
    keep = _outside_ball(sphere, [0.0, 0.0, R], 0.35 * R)
    rep = _hollow(sphere.positions[keep], sphere.volumes[keep])
    assert rep.hollow.count == 0 and rep.pockets.count == 0


def test_disc_with_hole():
    d = g.lattice_disc(R, R / 40.0)
    c, rh = np.array([0.2 * R, -0.3 * R]), 0.3 * R
    keep = _outside_ball(d, c, rh)
    rep = hl.hollow(d.positions[keep], d.volumes[keep], d.spacing, depth=7.0 * d.spacing, probe=1.45 * d.spacing)
    assert rep.hollow.count == 1 and rep.hollow.centroids.shape == (1, 2)
    assert rep.hollow.volume == pytest.approx(math.pi * rh**2, rel=0.05)
    np.testing.assert_allclose(rep.hollow.centroids[0], c, atol=0.3 * d.spacing)


def test_options(sphere):
    keep = _outside_ball(sphere, [0.0, 0.0, 0.0], 0.3 * R)
    x, v = sphere.positions[keep], sphere.volumes[keep]
    assert _hollow(x, v, min_volume=1e6).hollow.count == 0
    far = np.vstack([x, [[50.0 * R, 0.0, 0.0]]])
    with pytest.raises(ValueError, match="max_voxels"):
        _hollow(far, np.append(v, v[0]), max_voxels=1e7)
    with pytest.raises(ValueError):
        _hollow(x[:0], v[:0])
