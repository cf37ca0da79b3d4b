"""SPH interpolation of particle fields onto regular grids (numpy float64, SI units; no Taichi).

The smooth slice (a plane of nodes) and the cavity iso-surface (a 3D block of nodes) need kernel
sums at many grid nodes.  Instead of a neighbour search per node, every particle scatters its
weights onto the nodes inside its support (a fixed stencil of node offsets), and the sums are
gathered with ``np.bincount``.

The kernel is the run's (``cubic_spline`` or ``wendland_c2``, support 2h), from
:mod:`laserdrop.analysis.kernels_np`, the numpy copy of the solver's kernels.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..analysis import kernels_np
from ..analysis.kernels_np import KERNELS, SUPPORT

__all__ = ["KERNELS", "SUPPORT", "Grid", "kernel_sums", "kernel_w", "shepard"]


def kernel_w(r: np.ndarray, h: np.ndarray | float, kernel: str = "wendland_c2") -> np.ndarray:
    """3D kernel W(r, h) [1/m^3] for distances ``r`` [m] and smoothing lengths ``h`` [m]; 0 for r >= 2h."""
    return kernels_np.w(r, h, kernel, 3)


@dataclass(frozen=True)
class Grid:
    """Regular grid of nodes ``origin + index * spacing`` [m], ``shape`` nodes per axis (x, y, z).

    An axis with one node is a plane (e.g. the slice x = 0): its spacing is not used.
    """

    origin: tuple[float, float, float]
    spacing: tuple[float, float, float]
    shape: tuple[int, int, int]

    @classmethod
    def box(cls, lo: np.ndarray, hi: np.ndarray, spacing: float, max_nodes: int = 4_000_000) -> Grid:
        """Nodes covering the box ``lo``..``hi`` [m] with about ``spacing`` [m] (coarser if over ``max_nodes``)."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        span = np.maximum(hi - lo, 0.0)
        d = float(spacing)
        n = np.floor(span / d).astype(int) + 1
        while int(np.prod(n)) > max_nodes:
            d *= 1.25
            n = np.floor(span / d).astype(int) + 1
        centre = 0.5 * (lo + hi) - 0.5 * (n - 1) * d
        return cls(tuple(float(c) for c in centre), (d, d, d), tuple(int(k) for k in n))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def axis(self, k: int) -> np.ndarray:
        """Node coordinates along axis ``k`` [m]."""
        return self.origin[k] + self.spacing[k] * np.arange(self.shape[k])


def kernel_sums(
    grid: Grid,
    positions: np.ndarray,
    h: np.ndarray | float,
    weights: np.ndarray,
    kernel: str = "wendland_c2",
) -> np.ndarray:
    """sum_j weights_j W(|x_g - x_j|, h_j) at every node g, shape ``grid.shape + (k,)``.

    ``positions`` (N, 3) [m]; ``h`` [m] scalar or (N,); ``weights`` (N, k) (e.g. V_j, m_j, V_j f_j).
    Exact kernel sums: every particle visits the block of nodes that holds its support 2 h_j (the
    particles grouped by block size), on a grid padded by twice the largest block.
    """
    pos = np.asarray(positions, dtype=np.float64)
    n = pos.shape[0]
    hj = np.broadcast_to(np.asarray(h, dtype=np.float64), (n,))
    wts = np.asarray(weights, dtype=np.float64).reshape(n, -1)
    o, d, shape = np.asarray(grid.origin), np.asarray(grid.spacing), np.asarray(grid.shape)
    flat = shape == 1
    ok = np.isfinite(pos).all(axis=1) & (hj > 0) & np.isfinite(hj)
    reach = SUPPORT * np.where(ok, hj, 0.0)
    dmin = float(d[~flat].min()) if (~flat).any() else 1.0
    # nodes within 2 h_j of a particle: from its lower node c - size to c + 1 + size on the finest axis
    size = np.floor(reach / dmin).astype(np.int64)
    half_max = np.where(flat, 0, np.floor(reach.max(initial=0.0) / d) + 1).astype(np.int64)
    c = np.where(flat, 0, np.floor((np.where(ok[:, None], pos, 0.0) - o) / d)).astype(np.int64)
    ok &= np.all((c >= -half_max) & (c <= shape - 1 + half_max), axis=1)
    ok &= np.all(~flat | (np.abs(pos - o) < reach[:, None]), axis=1)
    pad = 2 * half_max  # nearest node up to a block outside the grid, its block up to a block beyond
    padded = shape + 2 * pad
    out = np.zeros((int(np.prod(padded)), wts.shape[1]))
    strides = np.array([padded[1] * padded[2], padded[2], 1], dtype=np.int64)
    for k in np.unique(size[ok]):
        j = np.flatnonzero(ok & (size == k))
        lo = np.where(flat, 0, np.floor(reach[j].max() / d)).astype(np.int64)
        steps = [np.zeros(1, np.int64) if f else np.arange(-m, m + 2) for m, f in zip(lo, flat)]
        _scatter(out, steps, strides, (o, d), c[j], pad, pos[j], hj[j], wts[j], kernel)
    out = out.reshape(*padded, wts.shape[1])
    return out[pad[0] : pad[0] + shape[0], pad[1] : pad[1] + shape[1], pad[2] : pad[2] + shape[2]].copy()


def _scatter(out, steps, strides, grid_od, c, pad, pos, hj, wts, kernel, chunk: int = 1_000_000) -> None:
    """Add to ``out`` (the padded grid, flat) the kernel sums of particles that share the node block
    ``steps`` (offsets per axis from their lower node ``c``)."""
    o, d = grid_od
    cpad = c + pad
    block = (steps[0][:, None, None] * strides[0] + steps[1][None, :, None] * strides[1]
             + steps[2][None, None, :] * strides[2]).ravel()
    per = max(1, chunk // block.size)
    for a in range(0, pos.shape[0], per):
        s = slice(a, a + per)
        sq = [(o[ax] + (c[s, ax, None] + steps[ax][None, :]) * d[ax] - pos[s, ax, None]) ** 2 for ax in range(3)]
        r2 = (sq[0][:, :, None, None] + sq[1][:, None, :, None] + sq[2][:, None, None, :]).reshape(len(sq[0]), -1)
        rows, cols = np.nonzero(r2 < (SUPPORT * hj[s, None]) ** 2)
        w = kernel_w(np.sqrt(r2[rows, cols]), hj[s][rows], kernel)
        lin = (cpad[s] @ strides)[rows] + block[cols]
        for col in range(out.shape[1]):
            out[:, col] += np.bincount(lin, weights=w * wts[s, col][rows], minlength=out.shape[0])


def shepard(
    grid: Grid,
    positions: np.ndarray,
    volumes: np.ndarray,
    h: np.ndarray | float,
    fields: Mapping[str, np.ndarray],
    kernel: str = "wendland_c2",
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Shepard-normalised interpolation on the grid: f(x) = sum_j V_j f_j W / sum_j V_j W.

    Returns the kernel sum S = sum_j V_j W (dimensionless; about 1 inside the liquid, 0 where no
    particle's support reaches) and each scalar field (NaN where S = 0), arrays of ``grid.shape``.
    The same interpolation as :func:`laserdrop.analysis.probes.line_probe`.
    """
    vol = np.asarray(volumes, dtype=np.float64)
    names = list(fields)
    cols = [vol] + [vol * np.asarray(fields[k], dtype=np.float64) for k in names]
    sums = kernel_sums(grid, positions, h, np.stack(cols, axis=1), kernel)
    s = sums[..., 0]
    out = {}
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, name in enumerate(names):
            out[name] = np.where(s > 0.0, sums[..., k + 1] / s, np.nan)
    return s, out
