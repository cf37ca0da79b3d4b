"""The geometric hollow: empty space enclosed by the liquid (the paper's Fig 2 at 50-70 ns, Fig 3 at 40 ns).

Definition (lengths in units of the particle size s, see :mod:`laserdrop.analysis.voxels`): the
hollow is the set of empty voxels (farther than radius_factor x s_i from every particle i) that are
not outside (not reached by the probe ball, not behind a porous cover), split into face-connected
components.  A component smaller than
``min_volume`` particle volumes is dropped (a missing particle or two is no hollow).  A component whose
deepest point lies at least ``depth`` x s below the free surface is a *hollow* (bulk); the others are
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
from .voxels import MAX_OPEN, PROBE_FACTOR, RADIUS_FACTOR, VOXEL_FACTOR, VoxelBody, voxel_body

#: Smallest hollow, in particle volumes s^dim (8 voxels of the default grid).
MIN_VOLUME = 1.0


class HollowReport(NamedTuple):
    """Result of :func:`hollow`: bulk hollow and surface pockets [m^dim, m]."""

    hollow: Regions  # components reaching at least ``depth`` below the free surface
    pockets: Regions  # enclosed empty components nearer the surface (spall gaps, crevices)
    voxel: float  # voxel edge [m]
    raw_volume: float  # hollow total before the wall correction [m^dim]
    body: VoxelBody  # the voxel picture it was measured on


def _widened_counts(lab: np.ndarray, ids: np.ndarray, reach: float, allowed: np.ndarray) -> np.ndarray:
    """Voxel count of each component ``ids`` of ``lab`` widened by ``reach`` voxels (Euclidean), inside
    ``allowed``; a voxel is added when its centre is within ``reach + 1/2`` of a component voxel centre."""
    r = reach + 0.5
    pad = int(math.ceil(r)) + 1
    out = np.empty(ids.size, dtype=np.int64)
    objs = ndimage.find_objects(lab)
    for n, i in enumerate(ids):
        sl = tuple(slice(max(s.start - pad, 0), min(s.stop + pad, lab.shape[d])) for d, s in enumerate(objs[i - 1]))
        sub = lab[sl] == i
        if reach <= 0.0:
            out[n] = int(sub.sum())
            continue
        near = ndimage.distance_transform_edt(~sub) <= r
        out[n] = int(np.count_nonzero(near & (allowed[sl] | sub)))
    return out


def _deepest(body: VoxelBody, lab: np.ndarray, keep: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Largest depth [m] of each component ``ids`` of ``lab`` (``keep``: labels marked for them)."""
    idx = np.nonzero(keep[lab])
    dmax = np.zeros(keep.size)
    np.maximum.at(dmax, lab[idx], body.distance(idx).astype(np.float64))
    return np.maximum(dmax[ids] - (body.radius_factor - 0.5) * body.size, 0.0)


def _centroids(lab: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """(nlab + 1, dim) mean voxel index of every label marked in ``keep`` (zeros for the others)."""
    flat = np.flatnonzero(keep[lab])
    lbl = lab.ravel()[flat]
    idx = np.unravel_index(flat, lab.shape)
    count = np.maximum(np.bincount(lbl, minlength=keep.size), 1)
    return np.stack([np.bincount(lbl, weights=i, minlength=keep.size) for i in idx], axis=1) / count[:, None]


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


def hollow_of(body: VoxelBody, depth: float = DEPTH, min_volume: float = MIN_VOLUME,
              wall_correction: bool = True) -> HollowReport:
    """The hollow of a :class:`~laserdrop.analysis.voxels.VoxelBody` (see the module docstring).

    ``depth`` and ``min_volume`` are in particle sizes s and particle volumes s^dim.
    """
    dim = body.liquid.ndim
    lab, nlab = ndimage.label(~body.liquid & ~body.outside, structure=ndimage.generate_binary_structure(dim, 1))
    sizes = np.bincount(lab.ravel(), minlength=nlab + 1)
    keep = sizes * body.voxel**dim >= min_volume * body.size**dim
    keep[0] = False
    ids = np.flatnonzero(keep)
    if ids.size == 0:
        return HollowReport(Regions.empty(dim), Regions.empty(dim), body.voxel, 0.0, body)
    raw = sizes[ids].astype(np.float64) * body.voxel**dim
    vols = raw
    if wall_correction:
        reach = (body.radius_factor - 0.5) * body.size / body.voxel
        vols = _widened_counts(lab, ids, reach, ~body.outside) * body.voxel**dim
    dmax = _deepest(body, lab, keep, ids)
    bulk = dmax >= depth * body.size
    cents = _centroids(lab, keep)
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
    probe_factor: float = PROBE_FACTOR,
    wall_correction: bool = True,
    max_voxels: float = 2e8,
    max_open: float = MAX_OPEN,
) -> HollowReport:
    """Hollow of a particle cloud: positions (N, dim) [m], SPH volumes (N,) [m^dim], particle size [m].

    Builds the :func:`~laserdrop.analysis.voxels.voxel_body` and measures it with :func:`hollow_of`.
    """
    body = voxel_body(positions, volumes, size, radius_factor, voxel_factor, probe_factor, max_voxels, max_open)
    return hollow_of(body, depth, min_volume, wall_correction)
