"""The SPH smoothing kernels as numpy functions (float64, no Taichi), for post-processing.

The line probe (:mod:`.probes`), the smooth slice and the cavity iso-surface
(:mod:`laserdrop.viz.fields`) interpolate particle fields with the kernel the run used; this module is
the one numpy copy they share, so that reading a run never starts Taichi.  The solver's kernels are
the ``ti.func`` versions in :mod:`laserdrop.sph.kernels` (support 2h, the same normalisations;
``tests/analysis/test_kernels_np.py`` checks that the two agree to round-off).

* cubic spline (Monaghan & Lattanzio 1985), M4 B-spline;
* Wendland C2 (Wendland 1995; normalisations from Dehnen & Aly 2012): 1D (1 - q/2)^3 (1.5 q + 1),
  2D and 3D (1 - q/2)^4 (2 q + 1).
"""

from __future__ import annotations

import math

import numpy as np

SUPPORT = 2.0  # kernel support radius in units of h
_SIGMA = {
    "cubic_spline": {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi},
    "wendland_c2": {1: 5.0 / 8.0, 2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)},
}
KERNELS = tuple(_SIGMA)


def _check(kernel: str, dim: int) -> float:
    if kernel not in _SIGMA:
        raise KeyError(f"unknown kernel {kernel!r}; choose one of {', '.join(KERNELS)}")
    if dim not in (1, 2, 3):
        raise ValueError(f"dim={dim} is not allowed; choose 1, 2 or 3")
    return _SIGMA[kernel][dim]


def w(r: np.ndarray, h: np.ndarray | float, kernel: str = "wendland_c2", dim: int = 3) -> np.ndarray:
    """Kernel W(r, h) [1/m^dim] at distances ``r`` [m] for smoothing lengths ``h`` [m]; 0 for r >= 2h."""
    sigma = _check(kernel, dim)
    h = np.asarray(h, dtype=np.float64)
    q = np.asarray(r, dtype=np.float64) / h
    if kernel == "wendland_c2":
        s = np.clip(1.0 - 0.5 * q, 0.0, None)
        f = s * s * s * (1.5 * q + 1.0) if dim == 1 else s * s * s * s * (2.0 * q + 1.0)
    else:
        t = np.clip(2.0 - q, 0.0, None)
        f = np.where(q < 1.0, 1.0 - 1.5 * q * q + 0.75 * q * q * q, 0.25 * t * t * t)
    return sigma * f / h**dim


def dw(r: np.ndarray, h: np.ndarray | float, kernel: str = "wendland_c2", dim: int = 3) -> np.ndarray:
    """dW/dr [1/m^(dim+1)] (<= 0) at distances ``r`` [m] for smoothing lengths ``h`` [m]; 0 for r >= 2h."""
    sigma = _check(kernel, dim)
    h = np.asarray(h, dtype=np.float64)
    q = np.asarray(r, dtype=np.float64) / h
    if kernel == "wendland_c2":
        s = np.clip(1.0 - 0.5 * q, 0.0, None)
        f = -3.0 * q * s * s if dim == 1 else -5.0 * q * s * s * s
    else:
        t = np.clip(2.0 - q, 0.0, None)
        f = np.where(q < 1.0, -3.0 * q + 2.25 * q * q, -0.75 * t * t)
    return sigma * f / h ** (dim + 1)
