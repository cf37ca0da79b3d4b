"""The slice image as smooth fields (laserdrop.viz.slice): the SPH interpolation reproduces a linear
field inside the liquid, is blank outside it and in an empty cavity, the particles can be drawn
over it, and the locked ranges and extent survive a checkpoint."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib import colormaps
from viz_data import R, fields, lattice_sphere, non_white_mask

from laserdrop.viz.slice import SliceRenderer
from laserdrop.viz.style import pressure_norm

EXT = (-30e-6, 30e-6, -30e-6, 30e-6)
P_RANGE, V_RANGE = (0.0, 2e9), (0.0, 1000.0)


@pytest.fixture(scope="module")
def sphere():
    pos, dx = lattice_sphere(8000)  # a lattice layer on x = 0, in the slab
    return pos, dx, fields(pos, dx)


def linear(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pressure 1 GPa + 20 GPa/mm * z [Pa], speed 500 m/s + 10 m/s/um * y [m/s]: inside the ranges."""
    return 1e9 + 2e13 * pos[:, 2], 500.0 + 1e7 * pos[:, 1]


def pixel(sr: SliceRenderer, y: float, z: float) -> tuple[int, int]:
    """(row, col) of the image pixel at (y, z) [m]."""
    left, top, right, bottom = sr.plot_box
    ymin, ymax, zmin, zmax = sr.extent
    return (int(round(top + (zmax - z) / (zmax - zmin) * (bottom - top))),
            int(round(left + (y - ymin) / (ymax - ymin) * (right - left))))


def test_linear_field_is_reproduced_inside_and_blank_outside(sphere):
    pos, dx, f = sphere
    p, v = linear(pos)
    sr = SliceRenderer(p_range=P_RANGE, v_range=V_RANGE, extent=EXT)
    img = sr.render_array(pos, p, v, f["volume"], 0.0, h=f["h"]).astype(int)
    g = sr.grid
    Y, Z = np.meshgrid(g.axis(1), g.axis(2))  # (nz, ny) like the images
    r = np.hypot(Y, Z)
    inner = r < R - 3.0 * dx
    exact_p, exact_v = 1e9 + 2e13 * Z, 500.0 + 1e7 * Y
    got = sr.last_fields
    assert np.abs(got["pressure"][inner] - exact_p[inner]).max() < 2e-3 * 1e9
    assert np.abs(got["speed"][inner] - exact_v[inner]).max() < 1.0
    assert np.isnan(got["pressure"][r > R + dx]).all()  # blank outside the liquid
    assert np.isfinite(got["pressure"][r < R - dx]).all()
    # the image shows those values: a pixel in each half has the colour of the exact value (pressure on
    # the symmetric-log scale of the colour bar, speed linear)
    p_norm = pressure_norm(P_RANGE[0] * 1e-9, P_RANGE[1] * 1e-9)
    for y, z, frac, cmap in [(-10e-6, 6e-6, float(p_norm((1e9 + 2e13 * 6e-6) * 1e-9)), "viridis"),
                             (9e-6, -5e-6, (500.0 + 1e7 * 9e-6 - V_RANGE[0]) / (V_RANGE[1] - V_RANGE[0]), "inferno")]:
        want = np.array(colormaps[cmap](frac)[:3]) * 255
        row, col = pixel(sr, y, z)
        assert np.abs(img[row, col] - want).max() < 12, (y, z)
    # outside the droplet the plot is white
    row, col = pixel(sr, 0.75 * EXT[1], 0.75 * EXT[3])
    assert not non_white_mask(img[row - 3 : row + 4, col - 3 : col + 4]).any()


@pytest.mark.parametrize("min_weight", [0.0, 0.5])
def test_an_empty_cavity_is_blank(sphere, min_weight):
    pos, dx, f = sphere
    hole = np.linalg.norm(pos, axis=1) > 0.5 * R
    p, v = linear(pos[hole])
    sr = SliceRenderer(p_range=P_RANGE, v_range=V_RANGE, extent=EXT, min_weight=min_weight)
    img = sr.render_array(pos[hole], p, v, f["volume"][hole], 0.0, h=f["h"][hole])
    g = sr.grid
    Y, Z = np.meshgrid(g.axis(1), g.axis(2))
    r = np.hypot(Y, Z)
    reach = 0.5 * R - (2.0 * 1.3 * dx if min_weight == 0.0 else 0.5 * dx)  # the support / the surface
    assert np.isnan(sr.last_fields["pressure"][r < reach - 0.5 * dx]).all()
    assert np.isfinite(sr.last_fields["pressure"][(r > 0.5 * R + 2 * dx) & (r < R - 2 * dx)]).all()
    row, col = pixel(sr, 0.0, 0.0)
    for c0 in (col - 12, col + 3):  # either side of the grey line at y = 0
        assert not non_white_mask(img[row - 4 : row + 5, c0 : c0 + 10]).any()


def test_lone_particles_still_show(sphere):
    """With the default min_weight (the free surface) a lone particle of the slab, e.g. ejecta, is
    drawn as a disc of its own size and value."""
    pos, dx, f = sphere
    lone = np.array([[0.2 * dx, 22e-6, 0.0]])
    pos2 = np.vstack([pos[np.linalg.norm(pos, axis=1) < 0.6 * R], lone])
    n = len(pos2)
    p, v = linear(pos2)
    sr = SliceRenderer(p_range=P_RANGE, v_range=V_RANGE, extent=EXT)
    sr.render_array(pos2, p, v, np.full(n, dx**3), 0.0, h=np.full(n, 1.3 * dx))
    g = sr.grid
    iy, iz = np.argmin(np.abs(g.axis(1) - 22e-6)), np.argmin(np.abs(g.axis(2)))
    assert sr.last_fields["speed"][iz, iy] == pytest.approx(v[-1])
    shown = np.isfinite(sr.last_fields["speed"][:, np.abs(g.axis(1) - 22e-6) < 2 * dx]).sum()
    disc = np.pi * np.cbrt(3 * dx**3 / (4 * np.pi)) ** 2 / (g.spacing[1] * g.spacing[2])
    assert 0.5 * disc < shown < 2.0 * disc


def test_particles_overlay(sphere):
    pos, dx, f = sphere
    p, v = linear(pos)
    plain = SliceRenderer(p_range=P_RANGE, v_range=V_RANGE, extent=EXT)
    dots = SliceRenderer(p_range=P_RANGE, v_range=V_RANGE, extent=EXT, particles=True)
    a = plain.render_array(pos, p, v, f["volume"], 0.0, h=f["h"]).astype(int)
    b = dots.render_array(pos, p, v, f["volume"], 0.0, h=f["h"]).astype(int)
    left, top, right, bottom = plain.plot_box
    changed = np.abs(a - b).sum(axis=2)[top:bottom, left:right] > 60
    n_slab = int(np.sum(np.abs(pos[:, 0]) <= 1e-6))
    assert n_slab > 100 and changed.sum() > 3 * n_slab  # a ring of dark pixels per particle
    row, col = pixel(plain, 0.8 * EXT[1], 0.8 * EXT[3])
    assert not changed[row - top - 3 : row - top + 4, col - left - 3 : col - left + 4].any()


def test_state_round_trip(sphere):
    pos, dx, f = sphere
    p, v = linear(pos)
    sr = SliceRenderer()
    sr.render_array(pos, p, v, f["volume"], 0.0, h=f["h"])
    st = json.loads(json.dumps(sr.state()))
    again = SliceRenderer()
    again.load_state(st)
    assert again.ranges == sr.ranges and again.extent == sr.extent
    assert np.array_equal(again.render_array(pos * 1.3, p * 2, v, f["volume"], 1e-9, h=f["h"]),
                          sr.render_array(pos * 1.3, p * 2, v, f["volume"], 1e-9, h=f["h"]))
