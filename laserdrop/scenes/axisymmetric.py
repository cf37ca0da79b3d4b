"""Axisymmetric (r, z) set-ups and outputs on the host side (numpy).

``domain.geometry = "axisymmetric"`` models a body of revolution about z by the particles of its
meridional half-plane r > 0, each a ring (:mod:`laserdrop.sph.axisymmetric`).  Here:

* :func:`half_disc` -- the square lattice (cell centres (i + 1/2) dx) of the disc r^2 + z^2 <= R^2,
  the half r > 0 kept, each particle with its ring volume 2 pi r dx^2; ``layer`` counted on the
  whole disc, so that the axis is not a surface;
* :func:`embed` -- a state of the (r, z) particles as 3D fields of the meridional plane y = 0
  (positions (r, 0, z), velocity (u_r, 0, u_z)): what the VTU frames hold, so that ParaView and every
  reader see the meridional plane; the momentum of the body (the ring momenta have no net radial
  part) is ``momentum_body`` = (0, 0, M u_z);
* :func:`revolve` -- rings to 3D particles (each ring cut into ~2 pi r / dx pieces of equal volume),
  for the optional revolved VTU frames and the 3D views.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.regions import Regions
from .geometry import Particles, lattice_disc

TWO_PI = 2.0 * math.pi


def is_axisymmetric(cfg: dict[str, Any]) -> bool:
    return cfg.get("domain", {}).get("geometry", "cartesian") == "axisymmetric"


def half_disc(radius: float, dx: float) -> Particles:
    """The lattice of the meridional half-disc r > 0 of a ball of ``radius`` [m]: positions (r, z),
    ring volumes 2 pi r dx^2 [m^3], layers counted on the whole disc (the axis is inside)."""
    g = lattice_disc(radius, dx)
    keep = g.positions[:, 0] > 0.0
    pos = g.positions[keep]
    return Particles(pos, TWO_PI * pos[:, 0] * dx * dx, g.layer[keep], g.spacing)


def ring_area(volume: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Meridional area [m^2] of rings of ``volume`` [m^3] at radius ``r`` [m]."""
    return np.asarray(volume) / (TWO_PI * np.maximum(np.abs(np.asarray(r)), 1e-300))


def embed(fields: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """(r, z) fields as 3D fields of the plane y = 0 (points (r, 0, z), vectors (v_r, 0, v_z)); scalars
    unchanged; ``momentum_body`` the rings' momentum in 3D (no net radial part)."""
    out: dict[str, np.ndarray] = {}
    for k, v in fields.items():
        v = np.asarray(v)
        if v.ndim == 2 and v.shape[1] == 2:
            e = np.zeros((v.shape[0], 3), dtype=v.dtype)
            e[:, 0], e[:, 2] = v[:, 0], v[:, 1]
            out[k] = e
        else:
            out[k] = v
    if "momentum" in fields:
        mb = np.zeros((len(fields["momentum"]), 3))
        mb[:, 2] = np.asarray(fields["momentum"])[:, 1]
        out["momentum_body"] = mb
    return out


def revolve(fields: dict[str, np.ndarray], spacing: float, max_points: int = 5_000_000) -> dict[str, np.ndarray]:
    """Embedded (3D, y = 0) ring fields revolved about z: ring i becomes k_i = max(1, round(2 pi r_i /
    spacing)) particles at equal angles, each with 1/k_i of its volume and mass; vectors rotated.
    Raises ValueError above ``max_points``."""
    x = fields["x"]
    r = np.abs(x[:, 0])
    k = np.maximum(1, np.rint(TWO_PI * r / spacing)).astype(np.int64)
    total = int(k.sum())
    if total > max_points:
        raise ValueError(f"revolving gives {total} particles, more than {max_points}")
    idx = np.repeat(np.arange(len(r)), k)
    start = np.cumsum(k) - k
    j = np.arange(total) - np.repeat(start, k)
    phi = TWO_PI * (j + 0.5 * (np.repeat(np.arange(len(r)), k) % 2)) / np.repeat(k, k)
    c, s = np.cos(phi), np.sin(phi)
    share = 1.0 / np.repeat(k, k)
    out: dict[str, np.ndarray] = {}
    for name, v in fields.items():
        v = np.asarray(v)[idx]
        if v.ndim == 2 and v.shape[1] == 3 and name != "momentum_body":  # a vector of the plane y = 0
            v = np.stack([v[:, 0] * c - v[:, 1] * s, v[:, 0] * s + v[:, 1] * c, v[:, 2]], axis=1)
        if name in EXTENSIVE:
            v = v * (share[:, None] if v.ndim == 2 else share)
        out[name] = v
    return out


EXTENSIVE = ("volume", "mass", "momentum", "momentum_body")  # split between a ring's pieces


def regions_3d(reg: Regions) -> Regions:
    """Regions measured on the meridional half-plane (r, z) as regions of the body of revolution: the
    centroid of a ring lies on the axis, (0, 0, z_c); the box spans +-r_max in x and y."""
    if reg.count == 0:
        return Regions.empty(3)
    k = reg.count
    cents = np.zeros((k, 3))
    cents[:, 2] = reg.centroids[:, 1]
    r_hi = np.maximum(np.abs(reg.hi[:, 0]), np.abs(reg.lo[:, 0]))
    lo = np.stack([-r_hi, -r_hi, reg.lo[:, 1]], axis=1)
    hi = np.stack([r_hi, r_hi, reg.hi[:, 1]], axis=1)
    return Regions(reg.volumes, cents, lo, hi, reg.depth)


#: views drawn in a meridional plane (the rings mirrored into the y-z plane); the others see the
#: rings revolved into 3D
PLANE_VIEWS = ("slice", "plot2d", "profile", "radial_profile")


def meridional(fields: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Embedded ring fields (points (r, 0, z)) as the whole meridional plane x = 0: each ring at (0, r, z)
    and (0, -r, z), vectors likewise, ``volume`` its meridional area (the weight of a plane's kernel
    sums); other arrays repeated."""
    out: dict[str, np.ndarray] = {}
    for name, v in fields.items():
        v = np.asarray(v)
        if v.ndim == 2 and v.shape[1] == 3 and name != "momentum_body":
            a = np.stack([np.zeros(len(v)), v[:, 0], v[:, 2]], axis=1)
            out[name] = np.concatenate([a, a * np.array([1.0, -1.0, 1.0])])
        else:
            out[name] = np.concatenate([v, v])
    if "area" in fields:
        out["volume"] = np.concatenate([fields["area"], fields["area"]])
    return out


def view_fields(view: str, fields: dict[str, np.ndarray], spacing: float, max_points: int = 400_000,
                ) -> dict[str, np.ndarray]:
    """The fields a view of an axisymmetric run draws: the meridional plane for :data:`PLANE_VIEWS`,
    the rings revolved (at most about ``max_points`` pieces) for the 3D views."""
    if view in PLANE_VIEWS:
        return meridional(fields)
    circumference = float((TWO_PI * np.abs(fields["x"][:, 0])).sum())
    return revolve(fields, max(spacing, circumference / max_points), max_points=4 * max_points)
