"""SPH interpolation onto grids (laserdrop.viz.fields): the scattered kernel sums and the
Shepard interpolation, checked against laserdrop.analysis.probes.line_probe (the kernels themselves:
tests/analysis/test_kernels_np.py)."""

from __future__ import annotations

import numpy as np
import pytest
from viz_data import R, lattice_sphere

from laserdrop.analysis.probes import line_probe
from laserdrop.viz.fields import KERNELS, Grid, kernel_sums, kernel_w, shepard


def random_particles(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-10e-6, 10e-6, (n, 3))
    vol = rng.uniform(0.5, 1.5, n) * (20e-6) ** 3 / n
    h = 1.3 * np.cbrt(vol) * rng.uniform(0.8, 1.6, n)
    return pos, vol, h


@pytest.mark.parametrize("kernel", KERNELS)
def test_shepard_on_a_grid_is_line_probe(kernel):
    """Scattered sums on a 3D block and on a plane equal line_probe's gathered sums at the nodes."""
    pos, vol, h = random_particles(3000)
    f = {"a": np.sin(pos[:, 0] * 3e5) + pos[:, 2] * 1e5, "b": pos[:, 1] * 2e5}
    block = Grid((-12e-6, -11e-6, -10.5e-6), (0.9e-6, 1.1e-6, 1.0e-6), (27, 21, 22))
    plane = Grid((0.3e-6, -18e-6, -18e-6), (1.0, 0.6e-6, 0.6e-6), (1, 61, 60))
    for grid in (block, plane):
        s, out = shepard(grid, pos, vol, h, f, kernel)
        X, Y, Z = np.meshgrid(grid.axis(0), grid.axis(1), grid.axis(2), indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
        ref = line_probe(pts, pos, vol, h, f, kernel=kernel)
        for k in f:
            a, b = out[k].ravel(), ref[k]
            assert np.array_equal(np.isnan(a), np.isnan(b))
            assert np.nanmax(np.abs(a - b)) < 1e-10 * np.nanmax(np.abs(b))
        assert np.isnan(out["a"]).any() and np.isfinite(out["a"]).any()  # the grid reaches past the particles


def test_kernel_sums_include_particles_outside_the_grid():
    """A particle outside the grid still adds to the nodes within its support (padding)."""
    h = 1e-6
    grid = Grid((0.0, 0.0, 0.0), (0.5e-6,) * 3, (5, 5, 5))
    outside = np.array([[-1.6e-6, 1e-6, 1e-6]])  # 1.6 h from the x = 0 face, support 2 h
    s = kernel_sums(grid, outside, h, np.ones((1, 1)))[..., 0]
    r = np.linalg.norm(np.stack(np.meshgrid(*(grid.axis(k) for k in range(3)), indexing="ij"), -1) - outside[0],
                       axis=-1)
    assert s[0].max() > 0.0
    assert np.allclose(s, kernel_w(r, h))


def test_shepard_reproduces_constants_and_linear_fields_inside_a_lattice():
    pos, dx = lattice_sphere(4000)
    vol = np.full(len(pos), dx**3)
    grid = Grid.box(np.full(3, -R), np.full(3, R), 0.37 * dx)
    lin = 3.0 + pos @ np.array([1e5, -2e5, 0.5e5])
    s, out = shepard(grid, pos, vol, 1.3 * dx, {"one": np.ones(len(pos)), "lin": lin})
    X = np.stack(np.meshgrid(*(grid.axis(k) for k in range(3)), indexing="ij"), -1)
    inner = np.linalg.norm(X, axis=-1) < R - 3.0 * dx
    assert np.allclose(out["one"][np.isfinite(out["one"])], 1.0, atol=1e-12)
    exact = 3.0 + X @ np.array([1e5, -2e5, 0.5e5])
    assert np.abs(out["lin"][inner] - exact[inner]).max() < 1e-3 * np.abs(exact).max()
    assert abs(np.median(s[inner]) - 1.0) < 0.02  # the kernel sum is about 1 inside the liquid
    assert np.isnan(out["lin"][np.linalg.norm(X, axis=-1) > R + 2.6 * 1.3 * dx]).all()


def test_grid_box_caps_the_node_count():
    g = Grid.box(np.zeros(3), np.full(3, 1e-4), 1e-7, max_nodes=50_000)
    assert g.size <= 50_000 and g.spacing[0] > 1e-7
    assert np.isclose(g.axis(0)[0] + g.axis(0)[-1], 1e-4)  # centred on the box
