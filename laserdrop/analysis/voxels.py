"""Voxel picture of a particle cloud: where the liquid is, what is outside, how deep a point lies.

Shared by the hollow (:mod:`laserdrop.analysis.hollow`) and the cavitation measure
(:mod:`laserdrop.analysis.cavitation`).  numpy / scipy, float64, SI units; no Taichi.

Two kinds of length.  The *thresholds* of the measures are in metres, so that the same feature is
classified the same way at every resolution: the probe radius here, the bulk depth and the cavity
link in :mod:`~laserdrop.analysis.cavitation` and :mod:`~laserdrop.analysis.hollow`.  The
*discretisation* is in units of the particle size ``size`` = s [m] (a scene passes its nominal
spacing, e.g. (mean volume)^(1/3)): the voxel edge, the liquid radius of a particle, the smallest
hollow.  Every metre threshold is measured from the particles' cell walls, half a size from their
centres, so that the discretisation's own reach (the liquid radius) is taken out of it.

- *liquid*: a voxel whose centre lies within ``radius_factor`` x s_i of some particle i, with
  s_i = w_i^(1/dim) the particle's own size from its SPH volume w_i (a stretched, cavitated particle
  claims its larger volume).  Voxel edge ``voxel_factor`` x s (default 0.5 s).
- *outside*: the empty space a probe ball of radius ``probe`` [m] reaches from the grid border
  without touching a cell wall (union of all such balls), together with every empty region it cannot
  reach whose boundary is more than ``max_open`` open to it (:func:`open_regions`).  On the voxels
  the ball moves in the space outside the liquid stamps, which reach (radius_factor - 1/2) s past
  the cell walls, so its voxel radius is (probe - (radius_factor - 1/2) s) / voxel + 1/2 (the half
  voxel: a ball of voxel radius q fits through a slot of more than 2 q - 1 empty voxels); it passes an
  opening wider than about 2 ``probe`` between cell walls at every resolution, as long as the stamps
  leave the opening empty (openings narrower than 2 (radius_factor - 1/2) s are closed by the
  stamps).  With probe 0 the outside is the plain flood fill of the empty voxels.  A broken liquid
  shell still encloses its hollow, while a porous cover (the sparse ablating layer above the spalled
  surface) does not enclose the gap under it.
- *depth* of a point: its distance to the free surface, taken at the cell walls half a particle size
  outside the outermost particle centres: distance from the centre of its voxel to the nearest
  outside voxel centre (Euclidean) minus (radius_factor - 1/2) s, floored at 0.  The outermost layer
  of an intact lattice ball has depth ~0.5 s; a particle at radius r lies at R - r within 0.9 s
  (tested: the voxel read-out and the stair steps of the lattice surface).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

#: Liquid radius of a particle in units of its size s_i = volume_i^(1/dim).  Every point of an intact
#: square / simple cubic lattice of spacing s is within sqrt(dim)/2 s (0.707 s in 2D, 0.866 s in 3D)
#: of a particle, so any factor above sqrt(dim)/2 leaves no empty voxel inside a lattice.  The
#: tetrahedral pseudo-grid needs more: its cells are not cubes and a centroid can lie far from a
#: corner of its cell.  Measured (largest empty component inside the intact pseudo-grid, raw, in
#: particle volumes, n_shells = 15 / 20 / 25): 0.63 / 0.63 / 1.75 with 1.1, 0.50 / 0.38 / 0.38 with 1.2,
#: so 1.2 with the smallest hollow of one particle volume (:data:`laserdrop.analysis.hollow.MIN_VOLUME`).
RADIUS_FACTOR = 1.2

#: Voxel edge in units of the particle size: 8 voxels = one particle volume.
VOXEL_FACTOR = 0.5

#: Probe-ball radius [m], from the cell walls (see the module docstring): openings narrower than about
#: 2 x 1.2 um between cell walls do not open a shell.  The value is a probe of one particle size (2
#: voxels in the stamped grid) on the droplet's ``fine`` preset (dx = 0.817 um, 120k particles) in
#: these terms: (2 - 1/2) voxels + (radius_factor - 1/2) dx = 1.45 dx = 1.19 um.  Measured there, the
#: emptied shell at 70 ns has such openings, a flood fill (probe 0) reads no hollow, the probe 13400 um^3.
PROBE = 1.2e-6

#: Largest open part of an enclosed region's boundary (see :func:`open_regions`).  Measured: a hollow
#: behind pinholes or gaps narrower than the probe has 0.1-0.4 % of its boundary facing the outside;
#: the gap under the sparse ablating laser layer (3-9 ns), which the probe cannot enter either,
#: 6-26 %; the grooves of a lattice surface more.  2 % lies between.
MAX_OPEN = 0.02


#: Above this many points :meth:`VoxelBody.distance` reads a distance transform instead of querying the rim.
TREE_POINTS = 20_000


class VoxelBody(NamedTuple):
    """Voxelised particle cloud (see the module docstring for the definitions)."""

    lo: np.ndarray  # (dim,) centre of voxel (0, .., 0) [m]
    voxel: float  # voxel edge [m]
    size: float  # particle size s the lengths are scaled by [m]
    radius_factor: float
    liquid: np.ndarray  # bool grid
    outside: np.ndarray  # bool grid
    rim: cKDTree  # voxel indices of the outside voxels with a face neighbour that is not outside

    def distance(self, idx) -> np.ndarray:
        """Distance [m] (float32) from the centres of voxels ``idx`` (an index tuple, as from a boolean
        mask's ``nonzero()``) to the nearest outside voxel centre; 0 for outside voxels.

        The nearest outside voxel of any voxel is a rim voxel (from any other outside voxel a step
        along the axis of the largest offset leads to an outside voxel nearer by), so this equals the
        Euclidean distance transform of ``~outside`` read at ``idx``, at the cost of a tree query per
        point instead of a transform of the whole grid (0.23 s a frame for the default droplet).  For
        more than :data:`TREE_POINTS` points the transform itself is cheaper: a point deep inside a
        near-spherical body has almost every rim voxel at nearly its own distance, and the tree visits
        most of them (measured: 14 s for 38k voxels of a central hollow against 26k rim voxels)."""
        idx = tuple(np.asarray(a).ravel() for a in idx)
        d = np.full(idx[0].size, np.inf)
        if idx[0].size > TREE_POINTS and self.rim.n > 0:
            d = ndimage.distance_transform_edt(~self.outside)[idx]
        elif self.rim.n > 0:
            d, _ = self.rim.query(np.stack(idx, axis=1).astype(np.float64), workers=-1)
        d[self.outside[idx]] = 0.0
        return (d * self.voxel).astype(np.float32)

    def index(self, points: np.ndarray) -> np.ndarray:
        """Voxel index (k, dim) of each point (clipped to the grid)."""
        idx = np.rint((np.asarray(points, dtype=np.float64) - self.lo) / self.voxel).astype(np.int64)
        return np.clip(idx, 0, np.array(self.liquid.shape) - 1)

    def centres(self, idx: np.ndarray) -> np.ndarray:
        """Centres [m] of voxels with indices ``idx`` (k, dim)."""
        return self.lo + np.asarray(idx, dtype=np.float64) * self.voxel

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Depth [m] of each point below the free surface (0 outside; see the module docstring).

        Read at the voxel holding the point: exact (Euclidean) between voxel centres, so within
        sqrt(dim)/2 voxels of the point's own depth.
        """
        points = np.asarray(points, dtype=np.float64).reshape(-1, self.liquid.ndim)
        d = self.distance(tuple(self.index(points).T)).astype(np.float64)
        return np.maximum(d - (self.radius_factor - 0.5) * self.size, 0.0)


def _stencil(k: int, dim: int, rv_max: float) -> np.ndarray:
    """Voxel offsets o (relative to floor of the particle's voxel coordinate) that can be within rv_max."""
    rng = np.arange(-k, k + 2)
    grids = np.meshgrid(*([rng] * dim), indexing="ij")
    offs = np.stack([g.ravel() for g in grids], axis=1)
    # nearest possible distance per axis for a fractional position in [0, 1): |o| if o <= 0, o-1 if o >= 1
    dmin = np.where(offs <= 0, -offs, offs - 1).astype(np.float64)
    return offs[(dmin**2).sum(axis=1) < rv_max**2]


def stamp(positions: np.ndarray, radii: np.ndarray, lo: np.ndarray, voxel: float, shape: tuple[int, ...]) -> np.ndarray:
    """Boolean grid of ``shape`` (voxel i centred at lo + i voxel): True within radii[j] of a particle j.

    Vectorised over particles, one pass per stencil offset; particles must lie inside the grid with a
    margin of their radius.
    """
    dim = positions.shape[1]
    grid = np.zeros(math.prod(shape), dtype=bool)
    strides = np.array([math.prod(shape[d + 1 :]) for d in range(dim)], dtype=np.int64)
    u = (positions - lo) / voxel  # continuous voxel index
    base = np.floor(u).astype(np.int64)
    frac = u - base
    base_flat = base @ strides
    rv = radii / voxel
    kk = np.ceil(rv).astype(np.int64)
    for k in np.unique(kk):
        sel = np.flatnonzero(kk == k)
        f, bf, r2 = frac[sel], base_flat[sel], rv[sel] ** 2
        for o in _stencil(int(k), dim, float(rv[sel].max())):
            d = o - f
            hit = np.einsum("ij,ij->i", d, d) < r2
            grid[bf[hit] + int(o @ strides)] = True
    return grid.reshape(shape)


def ball(radius: float, dim: int) -> np.ndarray:
    """Boolean structuring element: voxel offsets within ``radius`` voxels (Euclidean) of the centre."""
    k = int(math.floor(radius))
    g = np.mgrid[tuple(slice(-k, k + 1) for _ in range(dim))]
    return (g**2).sum(axis=0) <= radius * radius + 1e-9


def border_components(mask: np.ndarray) -> np.ndarray:
    """The face-connected components of ``mask`` that touch the grid border."""
    lab, n = ndimage.label(mask, structure=ndimage.generate_binary_structure(mask.ndim, 1))
    if n == 0:
        return np.zeros_like(mask)
    ends = [np.take(lab, e, axis=d).ravel() for d in range(mask.ndim) for e in (0, -1)]
    touch = np.zeros(n + 1, dtype=bool)
    touch[np.concatenate(ends)] = True
    touch[0] = False
    return touch[lab]


def reachable(empty: np.ndarray, probe: float) -> np.ndarray:
    """Voxels of ``empty`` a ball of radius ``probe`` [voxels] reaches from the border inside ``empty``.

    Morphological dilation with the :func:`ball` for balls up to 4 voxels; beyond, the same sets from
    Euclidean distance transforms (whose cost does not grow with the ball)."""
    if probe <= 0.0:
        return border_components(empty)
    if probe > 4.0:
        r2 = probe * probe + 1e-9
        centres = ndimage.distance_transform_edt(empty) ** 2 > r2  # where the whole ball fits
        return (ndimage.distance_transform_edt(~border_components(centres)) ** 2 <= r2) & empty
    b = ball(probe, empty.ndim)
    centres = ~ndimage.binary_dilation(~empty, structure=b)  # where the whole ball fits
    return ndimage.binary_dilation(border_components(centres), structure=b) & empty


def main_body(positions: np.ndarray, size: float, cell: float = 2.0) -> np.ndarray:
    """Mask of the particles of the largest connected cluster (the droplet without its far spray).

    Particles are binned into cubic cells of ``cell`` particle sizes; occupied cells touching by a face,
    an edge or a corner form clusters; the cluster holding the most particles is the main body.  Cheap
    (one binning and one labelling of a coarse grid), so that the voxel grid need not span the spray.
    """
    positions = np.asarray(positions, dtype=np.float64)
    if positions.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    idx = np.floor((positions - positions.min(axis=0)) / (cell * size)).astype(np.int64)
    shape = tuple(int(v) for v in idx.max(axis=0) + 1)
    if math.prod(shape) > 5e7:  # far outliers: keep the cells of the 1-99 % box only
        lo, hi = np.percentile(idx, 1, axis=0), np.percentile(idx, 99, axis=0)
        inside = np.all((idx >= lo) & (idx <= hi), axis=1)
        out = np.zeros(positions.shape[0], dtype=bool)
        out[np.flatnonzero(inside)[main_body(positions[inside], size, cell)]] = True
        return out
    occ = np.zeros(shape, dtype=np.int64)
    np.add.at(occ, tuple(idx.T), 1)
    lab, n = ndimage.label(occ > 0, structure=np.ones((3,) * positions.shape[1], dtype=bool))
    of = lab[tuple(idx.T)]
    return of == np.argmax(np.bincount(of, minlength=n + 1)[1:]) + 1


def open_regions(empty: np.ndarray, outside: np.ndarray, max_open: float) -> np.ndarray:
    """Empty regions not in ``outside`` whose boundary is more than ``max_open`` open to it.

    Regions are the face-connected components of ``empty & ~outside``; a voxel of one lies on its
    boundary when a face neighbour is not in the region, and is open when a face neighbour is outside.
    """
    inner = empty & ~outside
    face = ndimage.generate_binary_structure(empty.ndim, 1)
    lab, n = ndimage.label(inner, structure=face)
    if n == 0:
        return np.zeros_like(empty)
    bound = np.bincount(lab[inner & ndimage.binary_dilation(~inner, structure=face)], minlength=n + 1)
    mouth = np.bincount(lab[inner & ndimage.binary_dilation(outside, structure=face)], minlength=n + 1)
    porous = mouth > max_open * np.maximum(bound, 1)
    porous[0] = False
    return porous[lab]


def probe_voxels(probe: float, size: float, radius_factor: float = RADIUS_FACTOR,
                 voxel_factor: float = VOXEL_FACTOR) -> float:
    """Voxel radius of the probe ball of ``probe`` [m] (from the cell walls, module docstring); 0 for
    ``probe`` 0 (flood fill)."""
    if probe <= 0.0:
        return 0.0
    return max(probe - (radius_factor - 0.5) * size, 0.0) / (voxel_factor * size) + 0.5


def voxel_body(
    positions: np.ndarray,
    volumes: np.ndarray,
    size: float,
    radius_factor: float = RADIUS_FACTOR,
    voxel_factor: float = VOXEL_FACTOR,
    probe: float = PROBE,
    max_voxels: float = 2e8,
    max_open: float = MAX_OPEN,
) -> VoxelBody:
    """Voxelise a particle cloud (positions (N, dim) [m], SPH volumes (N,) [m^dim]), particle size
    ``size`` [m], probe radius ``probe`` [m].

    See the module docstring for liquid, outside and depth.  The grid spans the particles plus their
    liquid radius, the probe diameter and two voxels; a grid above ``max_voxels`` raises ValueError
    (leave far-flying particles out first).  Voxel centres lie at (k + 1/2) x voxel about the origin
    whatever the extent, so that two states of the same particles are voxelised alike (the hollow's
    volume moves by ~0.5 % with a sub-voxel shift of the grid), a set-up symmetric about a coordinate
    plane has a symmetric grid, and the voxels of the default edge (half a spacing) tile the cells of
    a lattice at (i + 1/2) dx.
    """
    positions = np.asarray(positions, dtype=np.float64)
    volumes = np.asarray(volumes, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[0] != volumes.shape[0] or positions.shape[0] == 0:
        raise ValueError("positions must be (N, dim) with N > 0 and volumes (N,)")
    dim = positions.shape[1]
    voxel = voxel_factor * size
    radii = radius_factor * volumes ** (1.0 / dim)
    pad = radii.max() + 2.0 * probe + 2.0 * voxel
    lo = (np.floor((positions.min(axis=0) - pad) / voxel) + 0.5) * voxel  # centres at (k + 1/2) voxel
    shape = tuple(int(s) for s in np.ceil((positions.max(axis=0) + pad - lo) / voxel).astype(np.int64) + 1)
    if math.prod(shape) > max_voxels:
        raise ValueError(f"voxel grid {shape} has more than max_voxels={max_voxels:.3g} voxels; leave far "
                         "particles out (bounds) or raise max_voxels")
    liquid = stamp(positions, radii, lo, voxel, shape)
    outside = reachable(~liquid, probe_voxels(probe, size, radius_factor, voxel_factor))
    if probe > 0.0:
        outside |= open_regions(~liquid, outside, max_open)
    face = ndimage.generate_binary_structure(dim, 1)
    rim = outside & ndimage.binary_dilation(~outside, structure=face)
    return VoxelBody(lo, float(voxel), float(size), float(radius_factor), liquid, outside,
                     cKDTree(np.argwhere(rim).astype(np.float64)))
