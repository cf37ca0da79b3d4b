"""SPH interpolation of particle fields at probe points (numpy float64, SI units).

:func:`line_probe` is the Shepard-normalised interpolation used for the paper's Fig 1 line (along y
at x = 0, z = 8 um, t = 9 ns) of the particle-independence study and for the pressure at the centre.
No Taichi: the kernel is the numpy one of :mod:`.kernels_np`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial import cKDTree

from . import kernels_np


def line_points(start: np.ndarray, stop: np.ndarray, n: int) -> np.ndarray:
    """``n`` equally spaced probe points from ``start`` to ``stop`` (both included), shape (n, dim) [m]."""
    start, stop = np.asarray(start, dtype=np.float64), np.asarray(stop, dtype=np.float64)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return start + t * (stop - start)


def line_probe(
    points: np.ndarray,
    positions: np.ndarray,
    volumes: np.ndarray,
    h: float | np.ndarray,
    fields: Mapping[str, np.ndarray],
    kernel: str = "cubic_spline",
) -> dict[str, np.ndarray]:
    """Shepard-normalised SPH interpolation of particle fields at probe points.

    f(x) = sum_j V_j f_j W(|x - x_j|, h_j) / sum_j V_j W(|x - x_j|, h_j), support 2 h_j; ``h`` [m] is a
    scalar or per particle.  Fields are (N,) or (N, c) arrays; results are (M,) or (M, c).  NaN where
    no particle has the probe point inside its support (outside the liquid).  A Shepard sum reproduces
    a constant exactly and a linear field to the kernel's first-moment error.
    """
    positions = np.asarray(positions, dtype=np.float64)
    n, dim = positions.shape
    pts = np.asarray(points, dtype=np.float64).reshape(-1, dim)
    m = pts.shape[0]
    vol = np.asarray(volumes, dtype=np.float64)
    hj = np.broadcast_to(np.asarray(h, dtype=np.float64), (n,))
    lists = cKDTree(positions).query_ball_point(pts, r=kernels_np.SUPPORT * float(hj.max()))
    counts = np.fromiter((len(li) for li in lists), dtype=np.int64, count=m)
    rows = np.repeat(np.arange(m), counts)
    cols = np.concatenate([np.asarray(li, dtype=np.int64) for li in lists]) if rows.size else rows
    r = np.linalg.norm(pts[rows] - positions[cols], axis=1)
    w = vol[cols] * kernels_np.w(r, hj[cols], kernel, dim)
    den = np.bincount(rows, weights=w, minlength=m)
    ok = den > 0.0
    out: dict[str, np.ndarray] = {}
    for name, f in fields.items():
        f = np.asarray(f, dtype=np.float64)
        f2 = f.reshape(n, -1)
        num = np.stack([np.bincount(rows, weights=w * f2[cols, c], minlength=m) for c in range(f2.shape[1])], 1)
        res = np.full(num.shape, np.nan)
        res[ok] = num[ok] / den[ok, None]
        out[name] = res[:, 0] if f.ndim == 1 else res
    return out


def ring_probe(
    points: np.ndarray,
    positions: np.ndarray,
    area: np.ndarray,
    h: float | np.ndarray,
    fields: Mapping[str, np.ndarray],
    kernel: str = "cubic_spline",
) -> dict[str, np.ndarray]:
    """:func:`line_probe` of an axisymmetric state at 3D ``points`` (k, 3) [m].

    The rings are given as 3D points of the meridional plane y = 0 (``positions`` (N, 3): (r, 0, z))
    with their meridional ``area`` [m^2]; a point (x, y, z) is interpolated at (sqrt(x^2 + y^2), z)
    of that plane with the 2D kernel, the rings' mirror images at -r completing the kernel next to
    the axis (as the simulation's ghosts do).  ``fields`` are scalars (N,).
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    q = np.stack([np.hypot(p[:, 0], p[:, 1]), p[:, 2]], axis=1)
    x = np.asarray(positions, dtype=np.float64)
    rz = np.stack([x[:, 0], x[:, 2]], axis=1)
    hj = np.broadcast_to(np.asarray(h, dtype=np.float64), (len(x),))
    near = np.abs(rz[:, 0]) < kernels_np.SUPPORT * hj  # only rings that reach the axis need an image
    pos = np.concatenate([rz, rz[near] * np.array([-1.0, 1.0])])
    area = np.asarray(area, dtype=np.float64)
    twice = {k: np.concatenate([np.asarray(v), np.asarray(v)[near]]) for k, v in fields.items()}
    return line_probe(q, pos, np.concatenate([area, area[near]]), np.concatenate([hj, hj[near]]), twice, kernel)
