"""Error norms and convergence rates of the validation cases (numpy float64)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def relative_l1(values: np.ndarray, exact: np.ndarray, scale: float | None = None) -> float:
    """Relative L1 error: sum|v - e| / sum|e|, or with ``scale`` mean|v - e| / scale."""
    v = np.asarray(values, dtype=np.float64)
    e = np.asarray(exact, dtype=np.float64)
    diff = float(np.abs(v - e).sum())
    den = float(np.abs(e).sum()) if scale is None else scale * v.size
    return diff / max(den, 1e-300)


def l1_error(
    x: np.ndarray,
    values: np.ndarray,
    exact_values: np.ndarray,
    region_mask: np.ndarray | Callable[[np.ndarray], np.ndarray] | None = None,
) -> float:
    """Relative L1 error sum|v - e| / sum|e| over the masked samples (uniform weights).

    ``region_mask`` is a boolean array, a callable of ``x`` giving one, or None (all samples).
    Raises ValueError when the mask is empty or the exact values there are all zero.
    """
    v = np.asarray(values, dtype=np.float64)
    e = np.asarray(exact_values, dtype=np.float64)
    if region_mask is None:
        mask = np.ones(v.shape[0], dtype=bool)
    elif callable(region_mask):
        mask = np.asarray(region_mask(np.asarray(x)), dtype=bool)
    else:
        mask = np.asarray(region_mask, dtype=bool)
    if not mask.any() or not np.abs(e[mask]).sum() > 0.0:
        raise ValueError("l1_error: empty region or zero exact values there")
    return relative_l1(v[mask], e[mask])


def observed_order(ns: np.ndarray, errors: np.ndarray) -> float:
    """Observed convergence order: minus the least-squares slope of log(error) against log(n).

    With ``n`` the resolution (particles per length, ~1/dx) this is the order in dx; with ``n`` the
    particle count in d dimensions multiply by d.  Positive = converging.
    """
    ln, le = np.log(np.asarray(ns, dtype=np.float64)), np.log(np.asarray(errors, dtype=np.float64))
    if ln.size < 2:
        raise ValueError("observed_order needs at least two resolutions")
    slope = np.polyfit(ln, le, 1)[0]
    return float(-slope)
