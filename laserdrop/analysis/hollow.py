"""The geometric hollow: empty space enclosed by the liquid (the paper's Fig 2 at 50-70 ns, Fig 3 at 40 ns).

Definition (thresholds in metres, discretisation in particle sizes s, see
:mod:`laserdrop.analysis.voxels`): the hollow is the set of empty voxels (farther than radius_factor x
s_i from every particle i) that are not outside (not reached by the probe ball, not behind a porous
cover), split into face-connected components.  A component smaller than ``min_volume`` particle
volumes is dropped (a missing particle or two is no hollow: discretisation).  A component whose
deepest point lies at least ``depth`` [m] below the free surface is a *hollow* (bulk); the others are
*surface pockets*: gaps under a spalled surface layer and crevices of the outer surface too narrow for
the probe.  Each comes with its volume, centroid, bounding box and deepest point
(:class:`~laserdrop.analysis.regions.Regions`).

Volumes are wall-corrected (``wall_correction``): each component is widened by
(radius_factor - 1/2) x s into the liquid, so that its volume is that of the space outside the
particles' cells (cell walls half a size from the centres) rather than of the space farther than
radius_factor s from every centre.  Measured on a lattice sphere with a spherical hole of 6 spacings
radius: 1.008 x the removed cells' volume (raw 0.68); 10 spacings: 1.006 (raw 0.80); tested to 3 %.
With SPH volumes for the liquid, the hollow and the void held by stretched particles
(:func:`~laserdrop.analysis.cavitation.cavitation`) hardly overlap: together they are the droplet's void.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import ndimage

from .cavitation import DEPTH
from .regions import Regions
from .voxels import MAX_OPEN, PROBE, RADIUS_FACTOR, VOXEL_FACTOR, VoxelBody, voxel_body

#: Smallest hollow, in particle volumes s^dim (8 voxels of the default grid).
MIN_VOLUME = 1.0


class HollowReport(NamedTuple):
    """Result of :func:`hollow`: bulk hollow and surface pockets [m^dim, m]."""

    hollow: Regions  # components reaching at least ``depth`` below the free surface
    pockets: Regions  # enclosed empty components nearer the surface (spall gaps, crevices)
    voxel: float  # voxel edge [m]
    raw_volume: float  # hollow total before the wall correction [m^dim]
    body: VoxelBody  # the voxel picture it was measured on


def _widened_counts(lab: np.ndarray, ids: np.ndarray, reach: float, allowed: np.ndarray,
                    weights: np.ndarray | None = None) -> np.ndarray:
    """Voxel count (or sum of ``weights``) of each component ``ids`` of ``lab`` widened by ``reach``
    voxels (Euclidean), inside ``allowed``; a voxel is added when its centre is within ``reach + 1/2``
    of a component voxel centre."""
    r = reach + 0.5
    pad = int(math.ceil(r)) + 1
    out = np.empty(ids.size, dtype=np.float64)
    objs = ndimage.find_objects(lab)
    for n, i in enumerate(ids):
        sl = tuple(slice(max(s.start - pad, 0), min(s.stop + pad, lab.shape[d])) for d, s in enumerate(objs[i - 1]))
        sub = lab[sl] == i
        sel = sub if reach <= 0.0 else (ndimage.distance_transform_edt(~sub) <= r) & (allowed[sl] | sub)
        out[n] = float(np.count_nonzero(sel)) if weights is None else float(weights[sl][sel].sum())
    return out


def _deepest(body: VoxelBody, lab: np.ndarray, keep: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Largest depth [m] of each component ``ids`` of ``lab`` (``keep``: labels marked for them), at its
    cell walls: the distance of its raw voxels to the outside voxels, less the (radius_factor - 1/2) s
    by which the outside stays off the outer cell walls, plus as much by which the raw voxels stay off
    the component's own cell walls (the wall correction of the volume)."""
    idx = np.nonzero(keep[lab])
    dmax = np.zeros(keep.size)
    np.maximum.at(dmax, lab[idx], body.distance(idx).astype(np.float64))
    return dmax[ids]


def _centroids(lab: np.ndarray, keep: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """(nlab + 1, dim) mean voxel index (weighted by ``weights``) of every label marked in ``keep``
    (zeros for the others)."""
    flat = np.flatnonzero(keep[lab])
    lbl = lab.ravel()[flat]
    idx = np.unravel_index(flat, lab.shape)
    wt = np.ones(flat.size) if weights is None else weights.ravel()[flat]
    total = np.bincount(lbl, weights=wt, minlength=keep.size)
    total = np.where(total > 0.0, total, 1.0)
    return np.stack([np.bincount(lbl, weights=wt * i, minlength=keep.size) for i in idx], axis=1) / total[:, None]


def _regions(lab: np.ndarray, ids: np.ndarray, vols: np.ndarray, depth: np.ndarray, cents: np.ndarray,
             body: VoxelBody) -> Regions:
    """Regions of the components ``ids`` of ``lab`` with their volumes, depths and mean voxel indices."""
    dim = lab.ndim
    if ids.size == 0:
        return Regions.empty(dim)
    objs = ndimage.find_objects(lab)
    lo = np.array([[objs[i - 1][d].start for d in range(dim)] for i in ids], dtype=np.float64)
    hi = np.array([[objs[i - 1][d].stop - 1 for d in range(dim)] for i in ids], dtype=np.float64)
    half = 0.5 * body.voxel
    return Regions(vols, body.centres(cents[ids]), body.centres(lo) - half, body.centres(hi) + half, depth).sorted()


def ring_weights(body: VoxelBody, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """For a 2D picture of the whole meridional plane of a body of revolution about the line
    x_axis = 0: (mask of the voxels of the half-plane x_axis > 0, each voxel's ring volume
    2 pi |x_axis| voxel^2 [m^3], 0 on the other half)."""
    r = body.lo[axis] + np.arange(body.liquid.shape[axis]) * body.voxel
    shape = [1] * body.liquid.ndim
    shape[axis] = -1
    r = r.reshape(shape)
    half = np.broadcast_to(r > 0.0, body.liquid.shape)
    return half, np.broadcast_to(np.where(r > 0.0, 2.0 * math.pi * r * body.voxel**2, 0.0), body.liquid.shape)


def hollow_of(body: VoxelBody, depth: float = DEPTH, min_volume: float = MIN_VOLUME,
              wall_correction: bool = True, ring_axis: int | None = None) -> HollowReport:
    """The hollow of a :class:`~laserdrop.analysis.voxels.VoxelBody` (see the module docstring).

    ``depth`` [m] below the free surface; ``min_volume`` in particle volumes s^dim.  With ``ring_axis``
    the body is the 2D picture of the whole meridional plane of a body of revolution about the line
    x_ring_axis = 0 (:func:`ring_weights`): regions are taken on the half-plane x_ring_axis > 0 (a ring
    is one region, a region on the axis too) and their volumes are those of revolution [m^3];
    ``min_volume`` still counts voxels of the plane.
    """
    dim = body.liquid.ndim
    empty = ~body.liquid & ~body.outside
    weights = None
    if ring_axis is not None:
        half, weights = ring_weights(body, ring_axis)
        empty = empty & half
    lab, nlab = ndimage.label(empty, structure=ndimage.generate_binary_structure(dim, 1))
    sizes = np.bincount(lab.ravel(), minlength=nlab + 1)
    keep = sizes * body.voxel**dim >= min_volume * body.size**dim
    keep[0] = False
    ids = np.flatnonzero(keep)
    if ids.size == 0:
        return HollowReport(Regions.empty(dim), Regions.empty(dim), body.voxel, 0.0, body)
    unit = body.voxel**dim
    raw = sizes[ids].astype(np.float64) * unit
    if weights is not None:
        raw = np.bincount(lab.ravel(), weights=weights.ravel(), minlength=nlab + 1)[ids]
    vols = raw
    if wall_correction:
        reach = (body.radius_factor - 0.5) * body.size / body.voxel
        allowed = ~body.outside if ring_axis is None else ~body.outside & half
        vols = _widened_counts(lab, ids, reach, allowed, weights) * (unit if weights is None else 1.0)
    dmax = _deepest(body, lab, keep, ids)
    bulk = dmax >= depth
    cents = _centroids(lab, keep, weights)
    hollow, pockets = (_regions(lab, ids[m], vols[m], dmax[m], cents, body) for m in (bulk, ~bulk))
    return HollowReport(hollow, pockets, body.voxel, float(raw[bulk].sum()), body)


def hollow(
    positions: np.ndarray,
    volumes: np.ndarray,
    size: float,
    depth: float = DEPTH,
    min_volume: float = MIN_VOLUME,
    radius_factor: float = RADIUS_FACTOR,
    voxel_factor: float = VOXEL_FACTOR,
    probe: float = PROBE,
    wall_correction: bool = True,
    max_voxels: float = 2e8,
    max_open: float = MAX_OPEN,
) -> HollowReport:
    """Hollow of a particle cloud: positions (N, dim) [m], SPH volumes (N,) [m^dim], particle size [m],
    ``depth`` and ``probe`` [m].

    Builds the :func:`~laserdrop.analysis.voxels.voxel_body` and measures it with :func:`hollow_of`.
    """
    body = voxel_body(positions, volumes, size, radius_factor, voxel_factor, probe, max_voxels, max_open)
    return hollow_of(body, depth, min_volume, wall_correction)
