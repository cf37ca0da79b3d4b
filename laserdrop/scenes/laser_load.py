"""The laser load of a fixed physical depth: which part of each particle it covers, the state that gives.

numpy float64, SI units, no Taichi.  The paper puts the ablation pressure on "the outer shell" one
particle thick (:func:`~laserdrop.scenes.geometry.laser_layer`), so the loaded volume, its elastic
energy and its added mass shrink with the particle.  A load of depth d instead covers the outermost
part of the droplet above z_min, {r > R_in, z > z_min}, with the inner radius R_in chosen so that its
volume is that of the continuum shell {R - d < r < R, z > z_min} (:func:`shell_volume`):

- Each particle stands for a cell: a cube of side s_i centred at it (3D), or a square of side s_i in
  the meridional (r, z) plane standing for a ring (2D, sub-samples weighted by their radius).  Its
  *load fraction* f_i is the share of its cell's volume with r > R_in and z > z_min, computed by
  sub-sampling the cell on a k^dim grid (:func:`load_fraction`).
- The region is open outward: the parts of the outermost cells that stick out past r = R belong to
  the discrete body, so they are loaded too.  Clipped at r = R instead, the lattice presets would carry
  72-91 % of the shell's volume at d = 0.5-1 um (the staircase surface leaves part of the shell
  uncovered), a fraction that changes with the lattice.
- R_in is not R - d but the radius at which the loaded volume reaches the shell's volume: the union
  of lattice cells is not the ball (N dx^3 differs from 4/3 pi R^3 by -0.11 .. +0.26 % on the four
  presets), and with R_in = R - d the loaded volume of the four presets spreads over 0.99-1.02 x the
  shell's at d = 1 um.  Matched, it is the shell's to round-off, and mirror images of a particle
  (equal radius, equal z) always share their fraction.

A fully loaded particle (f = 1) gets the state of the one-layer load: the Tait density rho_L =
rho(p_load) in its cell's volume V, i.e. mass rho_L V (:func:`load_state`).  The paper does the same:
the barotropic model has no energy equation, so the ablation pressure can only come from compression,
and the load adds the mass (rho_L - rho0) V, 62 % of the loaded volume's mass at 125 GPa.  A partly
loaded particle stands for f V of compressed liquid and (1 - f) V at rest; one SPH particle has one
density, so it cannot keep its volume V, its added mass and its elastic energy all at the fraction's
share (the elastic energy per volume is convex in the density):

- ``energy`` (default): mass m = V (rho0 + f (rho_L - rho0)) (the added mass is the fraction's
  share), density rho with m e(rho) = f V rho_L e(rho_L) (the Tait elastic energy is the fraction's
  share), volume w = m / rho < V (0.81 V at the smallest, f ~ 0.2, for 125 GPa).  The deposited energy
  and the added mass are then (rho_L e_L) and (rho_L - rho0) times the shell's volume at every
  resolution.  What it does not share: the pressure integral p w, up to 1.7 f p_load V for small f
  at 125 GPa (for a weak load p ~ sqrt(f) p_load: energy ~ p^2); summed over the 1 um load at 125 GPa
  it is 1.04 (coarser) and 1.02 (fine) x p_load V_shell (measured).
- ``density``: the volume stays V, the density is the cell's mean rho0 + f (rho_L - rho0): the added
  mass is the fraction's share and, for a weak (linear) load, so is the pressure integral p V = f
  p_load V, which sets the amplitude of the resolved acoustic waves (the projection of the initial
  pressure on smooth modes); the elastic energy is only ~f^2 of the share for a weak load (2-80 % for
  f = 0.05-0.9 at 125 GPa): the energy of a layer thinner than a particle lives at wavelengths the
  particles cannot carry.  For the weak-load acoustic check against
  :mod:`laserdrop.reference.acoustic_sphere`.  At 125 GPa and 1 um it keeps 0.68 (coarser) / 0.82
  (fine) of the energy and 0.73 / 0.84 of the pressure integral: not the same problem at two
  resolutions, which is why ``energy`` is the default.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..sph.eos import Tait

#: How a partly loaded particle shares the load (see the module docstring).
PARTIAL = {"energy": "Tait elastic energy and added mass are the loaded fraction's share (the particle is "
                     "denser, its volume smaller than its cell's)",
           "density": "the cell's volume at the mean density: added mass (and, for a weak load, the pressure "
                      "integral) are the fraction's share, its elastic energy less"}


class ShellLoad(NamedTuple):
    """Result of :func:`load_fraction`: per-particle load fractions and the loaded region."""

    fraction: np.ndarray  # (N,) share of each particle's cell volume that is loaded, in [0, 1]
    inner_radius: float  # R_in [m]: the loaded region is r > R_in, z > z_min
    volume: float  # loaded volume sum_i f_i w_i [m^3]
    target: float  # volume of the continuum shell {R - d < r < R, z > z_min} [m^3]


def cap_volume(a: float, z_min: float) -> float:
    """Volume [m^3] of the part z > z_min of the ball of radius ``a`` [m] about the origin."""
    if a <= 0.0 or z_min >= a:
        return 0.0
    if z_min <= -a:
        return 4.0 / 3.0 * math.pi * a**3
    h = a - z_min
    return math.pi * h * h * (3.0 * a - h) / 3.0


def shell_volume(radius: float, depth: float, z_min: float = 0.0) -> float:
    """Volume [m^3] of the shell {radius - depth < r < radius, z > z_min}."""
    return cap_volume(radius, z_min) - cap_volume(radius - depth, z_min)


def cap_area(radius: float, z_min: float) -> float:
    """Area [m^2] of the sphere of ``radius`` above z = z_min: 2 pi R (R - z_min), clipped to [0, 4 pi R^2]."""
    return 2.0 * math.pi * radius * min(max(radius - z_min, 0.0), 2.0 * radius)


def _offsets(k: int, dim: int) -> np.ndarray:
    """Sub-sample offsets (k^dim, dim) in cell sides: centres of a k^dim grid over [-1/2, 1/2]^dim."""
    o = (np.arange(k) + 0.5) / k - 0.5
    return np.stack(np.meshgrid(*([o] * dim), indexing="ij"), axis=-1).reshape(-1, dim)


def load_fraction(positions: np.ndarray, side, radius: float, depth: float, z_min: float = 0.0,
                  weight: np.ndarray | None = None, samples: int | None = None) -> ShellLoad:
    """Share f_i of each particle's cell lying in the loaded region {r > R_in, z > z_min} (module docstring).

    positions (N, 3) [m] (x, y, z), or (N, 2) (r, z) for a meridional set whose particles stand for
    rings; ``side`` [m] the cell side (scalar or (N,)); ``radius`` R, ``depth`` 0 < d < R and
    ``z_min`` [m].  ``weight`` (N,) [m^3] the volume each particle stands for: default side^3 (3D) or
    the ring volume 2 pi r side^2 (2D).  In 2D the sub-samples of a cell are weighted by their own
    radius (a ring's volume grows with r).  ``samples`` k per axis: default clip(ceil(4 s_max / d),
    4, 12), a sub-sample at most a quarter of the depth (or 1/12 of a cell); the matched volume does
    not depend on k, the split of the load between neighbouring particles does, by about 1/k.

    R_in is found from the sorted sub-sample radii near R - d so that sum_i f_i w_i is the shell's
    volume (:func:`shell_volume`): the sub-samples beyond R_in count whole, those at R_in exactly
    (equal radii: mirror images of each other among them) all by the same share.  Raises ValueError
    when the body above z_min holds less than the shell.
    """
    x = np.asarray(positions, dtype=np.float64)
    n, dim = x.shape
    if dim not in (2, 3):
        raise ValueError(f"positions must be (N, 3) or meridional (N, 2), got {x.shape}")
    if not 0.0 < depth < radius:
        raise ValueError(f"need 0 < depth < radius, got depth={depth}, radius={radius}")
    s = np.broadcast_to(np.asarray(side, dtype=np.float64), (n,))
    if weight is None:
        weight = s**3 if dim == 3 else 2.0 * math.pi * x[:, 0] * s**2
    w = np.asarray(weight, dtype=np.float64)
    target = shell_volume(radius, depth, z_min)
    if target <= 0.0:
        raise ValueError(f"the shell of depth {depth} above z_min={z_min} is empty (radius {radius})")
    k = samples or int(np.clip(math.ceil(4.0 * float(s.max()) / depth), 4, 12))
    off = _offsets(k, dim)
    ax = np.abs(x)
    if dim == 2:  # a meridional cell may reach across the axis r = 0: its nearest point is on it
        ax[:, 0] = x[:, 0]
    r_near = np.linalg.norm(np.maximum(ax - 0.5 * s[:, None], 0.0), axis=1)  # the cell's radial extent
    r_far = np.linalg.norm(ax + 0.5 * s[:, None], axis=1)
    top = x[:, -1]
    band = 0.25 * float(s.max())
    while True:
        out = _solve(x, s, w, r_near, r_far, top, off, radius - depth, band, z_min, target)
        if out is not None:
            f, r_in = out
            return ShellLoad(f, r_in, float(f @ w), target)
        if radius - depth - band <= -radius:
            raise ValueError(f"the body above z_min={z_min} holds less than the shell's volume {target:.4g} m^3")
        band *= 2.0


def _solve(x, s, w, r_near, r_far, top, off, r_mid, band, z_min, target):
    """Fractions and R_in with R_in searched in (r_mid - band, r_mid + band); None if it lies outside.

    A sub-sample's weight is its share of the cell in units of ``unit``: 3D, one count each (unit =
    w / k^3), so that the sums are exact integers and mirror images get bitwise equal fractions; 2D,
    its radius over the cell's sum of radii (unit = w)."""
    n, dim = x.shape
    r_lo, r_hi = r_mid - band, r_mid + band
    zero = (r_far <= r_lo) | (top + 0.5 * s <= z_min)
    one = (r_near >= r_hi) & (top - 0.5 * s >= z_min)
    mixed = np.flatnonzero(~zero & ~one)
    unit = w / off.shape[0] if dim == 3 else w
    certain = np.zeros(n)  # sub-sample weight beyond the band, per mixed cell
    band_r, band_w, band_i = [], [], []
    step = max(1, 2_000_000 // off.shape[0])
    for a in range(0, mixed.size, step):
        c = mixed[a:a + step]
        y = x[c, None, :] + off[None, :, :] * s[c, None, None]
        r = np.linalg.norm(y, axis=2)
        up = y[..., -1] > z_min
        if dim == 3:
            sw = np.ones(r.shape)
        else:
            ry = np.maximum(y[..., 0], 0.0)
            sw = ry / np.maximum(ry.sum(axis=1, keepdims=True), 1e-300)
        certain[c] = np.where(up & (r >= r_hi), sw, 0.0).sum(axis=1)
        m = up & (r > r_lo) & (r < r_hi)
        band_r.append(r[m])
        band_w.append(sw[m])
        band_i.append(np.broadcast_to(c[:, None], r.shape)[m])
    base = float(w[one].sum() + certain[mixed] @ unit[mixed])
    if base > target:  # R_in lies above the band
        return None
    br, bw, bi = (np.concatenate(v) if v else np.zeros(0) for v in (band_r, band_w, band_i))
    bi = bi.astype(np.int64)
    vol = bw * unit[bi]
    order = np.argsort(-br, kind="stable")
    cum = base + np.cumsum(vol[order])
    j = int(np.searchsorted(cum, target))
    if j == cum.size:  # R_in lies below the band
        return None
    r_in = float(br[order][j])
    out, tie = br > r_in, br == r_in  # sub-samples of equal radius (mirror images among them) share alike
    share = (target - base - float(vol[out].sum())) / float(vol[tie].sum())
    cell = certain + np.bincount(bi[out], weights=bw[out], minlength=n)
    cell += share * np.bincount(bi[tie], weights=bw[tie], minlength=n)
    f = np.where(one, 1.0, 0.0)
    f[mixed] = cell[mixed] / off.shape[0] if dim == 3 else cell[mixed]
    return np.clip(f, 0.0, 1.0), r_in


def load_state(eos: Tait, pressure: float, volumes: np.ndarray, fraction: np.ndarray,
               partial: str = "energy") -> tuple[np.ndarray, np.ndarray]:
    """Density [kg/m^3] and volume [m^3] of each particle under a load of ``pressure`` [Pa] covering
    ``fraction`` of its cell volume ``volumes`` (module docstring; ``partial``: a key of :data:`PARTIAL`).

    f = 0: rest density rho0 and the cell's volume; f = 1: rho_L = rho(pressure) in the cell's volume
    (the one-layer load's state, bitwise).
    """
    v = np.asarray(volumes, dtype=np.float64)
    f = np.asarray(fraction, dtype=np.float64)
    rho0, rho_l = eos.rho0, float(eos.density(pressure))
    rho = np.full(v.shape, rho0)
    w = v.copy()
    rho[f >= 1.0] = rho_l
    part = np.flatnonzero((f > 0.0) & (f < 1.0))
    if part.size == 0:
        return rho, w
    fp = f[part]
    mean = rho0 + fp * (rho_l - rho0)  # mass per cell volume: the added mass is the fraction's share
    if partial == "density":
        rho[part] = mean
        return rho, w
    if partial != "energy":
        raise ValueError(f"partial must be one of {', '.join(PARTIAL)}, got {partial!r}")
    e = fp * rho_l * float(eos.specific_energy(rho_l)) / mean  # specific energy of the fraction's share
    lo, hi = np.full(part.size, rho0), np.full(part.size, rho_l)
    for _ in range(64):  # e(rho) rises monotonically from 0 at rho0 to e_L at rho_L
        mid = 0.5 * (lo + hi)
        below = eos.specific_energy(mid) < e
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    rho[part] = 0.5 * (lo + hi)
    w[part] = mean * v[part] / rho[part]
    return rho, w


def load_summary(eos: Tait, pressure: float, cell_volumes: np.ndarray, fraction: np.ndarray, rho: np.ndarray,
                 volumes: np.ndarray, radius: float, depth: float, z_min: float,
                 inner_radius: float | None) -> dict:
    """summary.json entries of the load (SI): what it deposits and adds, at the set-up.

    laser_energy [J]: Tait elastic energy sum_i m_i e(rho_i) of the set-up (only loaded particles hold
    any); laser_volume [m^3]: loaded volume sum_i f_i V_i; laser_thickness [m]: that over the area of
    the sphere above z_min; laser_mass [kg]: rho_L laser_volume, the loaded liquid; laser_added_mass
    [kg] and _rel: sum_i (m_i - rho0 V_i), and that over the droplet's rest mass rho0 sum_i V_i;
    laser_energy_shell [J]: rho_L e(rho_L) times the continuum shell's volume (depth > 0 only).
    """
    rho_l = float(eos.density(pressure))
    mass = rho * volumes
    vol_load = float(fraction @ cell_volumes)
    added = float(mass.sum() - eos.rho0 * cell_volumes.sum())
    out = {"laser_particles": int(np.count_nonzero(fraction > 0.0)),
           "laser_full_particles": int(np.count_nonzero(fraction >= 1.0)),
           "laser_depth": depth, "laser_inner_radius": inner_radius,
           "laser_energy": float(mass @ eos.specific_energy(rho)),
           "laser_volume": vol_load, "laser_thickness": vol_load / max(cap_area(radius, z_min), 1e-300),
           "laser_mass": rho_l * vol_load, "laser_added_mass": added,
           "laser_added_mass_rel": added / float(eos.rho0 * cell_volumes.sum()),
           "laser_energy_shell": (rho_l * float(eos.specific_energy(rho_l)) * shell_volume(radius, depth, z_min)
                                  if depth > 0.0 else None),
           "laser_impulse": None,
           "laser_impulse_note": "the load starts at rest (pressure, no velocity): its initial momentum is zero; "
                                 "the impulse the rest of the droplet receives comes from the release and is the "
                                 "timeline's momentum_z_nonlaser"}
    return out


#: Timeline columns of :func:`flow_columns`.
FLOW_COLUMNS = ("p_tait_min", "v_laser_mean", "v_nonlaser_out_max", "momentum_z_nonlaser")


def flow_columns(fields: dict, eos: Tait, inside: np.ndarray, fraction: np.ndarray | None) -> dict:
    """Timeline cells of a frame (SI) on the tension and the ablation; a frame's arrays ``fields``,
    ``inside`` the main body's particles, ``fraction`` the load fraction of each (None: unknown, the
    laser cells are left empty).

    - p_tait_min [Pa]: the most negative Tait pressure B ((rho / rho0)^n - 1), without the cut-off, over
      the main body: the tension the flow asks for.  Down to p_cut it is the liquid's lowest pressure;
      below, the particle has cavitated and the cut-off held it at p_cut: then it measures how far the
      particle was stretched (it tends to -B as the density falls), not a tension the liquid carries.
    - v_laser_mean [m/s]: the load-weighted mean speed sum_i f_i m_i |u_i| / sum_i f_i m_i of the laser
      layer (f_i its share of the load at the set-up).
    - v_nonlaser_out_max [m/s]: the largest outward radial velocity u . x / |x| of a particle the load
      does not touch (f = 0): how fast the liquid under the load ablates (spalls).  Radial, not the
      speed: the liquid the shock sets moving runs inward first (at u* = 1.15 km/s under 125 GPa), which
      is no ablation; negative when no such particle moves outward.
    - momentum_z_nonlaser [kg m/s]: z momentum of those particles, the impulse the rest of the droplet
      has received from the load (the total momentum stays zero).
    """
    out = dict.fromkeys(FLOW_COLUMNS)
    if np.any(inside):
        out["p_tait_min"] = float(eos.pressure_tait(fields["density"][inside]).min())
    if fraction is None:
        return out
    u, m, x = fields["velocity"], fields["mass"], fields["x"]
    wl = fraction * m
    if wl.sum() > 0.0:
        out["v_laser_mean"] = float(wl @ np.linalg.norm(u, axis=1) / wl.sum())
    rest = fraction <= 0.0
    if np.any(rest):
        r = np.linalg.norm(x[rest], axis=1)
        ur = np.einsum("ij,ij->i", u[rest], x[rest]) / np.maximum(r, 1e-300)
        out["v_nonlaser_out_max"] = float(ur.max())
        out["momentum_z_nonlaser"] = float(m[rest] @ u[rest, -1])
    return out
