"""Cavitated liquid of the cut-off model: bulk cavitation and surface spall (numpy float64, SI units).

In the cut-off model the liquid carries no tension below p_cut: pulled further, a particle's density
falls below the liquid density at the cut-off, rho_c = rho(p_cut), and the excess of its SPH volume
over its liquid volume, void_i = w_i - m_i / rho_c, is void (vapour of negligible density).

Definitions (thresholds in metres, so that a feature is classified the same way at every resolution;
see :mod:`laserdrop.analysis.voxels` for the particle size s and the depth below the free surface):

- *cavitated particle*: void_i > ``threshold`` x w_i (default 1 %).
- *bulk cavitation*: the cavitated particles at least ``depth`` [m] below the free surface (depth of a
  particle = :meth:`~laserdrop.analysis.voxels.VoxelBody.depth` of its centre; the outermost layer of an
  intact body lies at ~0.5 s, layer k at ~(k + 1/2) s).  The laser layer flies off and pulls the liquid
  under it below p_cut (spall).  The default :data:`DEPTH` is 7 particle sizes of the droplet's ``fine``
  preset (dx = 0.817 um): 5.7 um.  Measured on the droplet with the one-particle laser layer (25k
  particles, 3-7 ns), the spall's void lay within 5 s of the surface on the lattice and within 6 s on
  the pseudo-grid (whose laser layer is thicker, 1.3 s against 0.8 s): the spall under a one-particle
  layer deepens with the particle, a spall under a load of fixed depth (``laser.depth``) does not.
  At 25k particles (s = 1.38 um) 5.7 um is shallower than that spall: measured at 3 ns, 82 um^3 of it
  (1 um load: 193 um^3) lie deeper and count as bulk, none below 9.65 um (7 s there).
- *surface spall*: the cavitated particles nearer the surface than that.
- *regions*: connected groups of either kind; two particles are linked when the gap between their
  cells is at most ``link`` [m]: |x_i - x_j| <= (s_i + s_j) / 2 + ``link``, s_i = w_i^(1/dim) the size
  of a particle from its SPH volume (a stretched particle's cell is larger).  Two cavitated regions
  separated by intact liquid up to ``link`` thick are one region, at every resolution (face
  neighbours of a lattice always link).  The default :data:`LINK` = 0.25 um is the link of one mean
  smoothing length (1.3 dx) of the ``fine`` preset in these terms, 1.3 dx - dx: a wall of one intact
  particle layer separates two lobes there (and on every preset).  Groups with fewer than
  ``min_particles`` (default 8) are no region (their void still counts in the totals: a ring of 4
  stretched particles on the axis of the symmetric lattice is not a lobe).  Volume = summed void,
  centroid void-weighted, box = member centres +- s_i / 2, depth = deepest member.

Each void is counted once: stretched particles carry it here, the particle-free hollow
(:mod:`laserdrop.analysis.hollow`) is the space outside every particle's volume.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .regions import Regions, group
from .voxels import VoxelBody

#: Default depth [m] below which cavitation counts as bulk (see the module docstring).
DEPTH = 5.7e-6

#: Default link [m]: the widest gap between two cavitated particles' cells that joins them.
LINK = 0.25e-6


class CavitationReport(NamedTuple):
    """Result of :func:`cavitation`: bulk cavitation and surface spall (void volumes [m^dim]).

    The totals include the void of groups too small to be regions (fewer than ``min_particles``).
    """

    bulk: Regions  # regions of at least min_particles, largest first
    spall: Regions
    bulk_volume: float  # total void of all bulk cavitated particles [m^dim]
    spall_volume: float  # total void of all spall particles [m^dim]
    spall_depth: float  # void-weighted mean depth of the spall particles [m] (0.0 without spall)
    cavitated: int  # number of cavitated particles (bulk and spall)


def void_volumes(volumes: np.ndarray, masses: np.ndarray, rho_liquid: float) -> np.ndarray:
    """Void of each particle, w_i - m_i / rho_liquid [m^dim] (negative when compressed)."""
    return np.asarray(volumes, dtype=np.float64) - np.asarray(masses, dtype=np.float64) / rho_liquid


def link_groups(positions: np.ndarray, size: np.ndarray, link: float) -> tuple[np.ndarray, int]:
    """Connected groups of points linked when |x_i - x_j| <= (s_i + s_j) / 2 + link (sizes s [m], link
    [m]; with a relative slack of 1e-9 so that touching lattice cells link): (labels, count)."""
    n = positions.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64), 0
    pairs = cKDTree(positions).query_pairs((1.0 + 1e-9) * (float(size.max()) + link), output_type="ndarray")
    if pairs.size:
        d = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
        pairs = pairs[d <= (1.0 + 1e-9) * (0.5 * (size[pairs[:, 0]] + size[pairs[:, 1]]) + link)]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    return labels.astype(np.int64), int(count)


def _regions(x: np.ndarray, void: np.ndarray, size: np.ndarray, depth: np.ndarray, link: float,
             min_particles: int) -> Regions:
    labels, n = link_groups(x, size, link)
    counts = np.bincount(labels, minlength=n)
    big = counts >= min_particles
    new = np.full(n, -1, dtype=np.int64)
    new[big] = np.arange(int(big.sum()))
    on = big[labels] if n else np.zeros(0, dtype=bool)
    return group(new[labels[on]], int(big.sum()), x[on], void[on], 0.5 * size[on], depth[on])


def cavitation(
    positions: np.ndarray,
    volumes: np.ndarray,
    masses: np.ndarray,
    rho_liquid: float,
    body: VoxelBody,
    depth: float = DEPTH,
    link: float = LINK,
    threshold: float = 1e-2,
    min_particles: int = 8,
    sizes: np.ndarray | None = None,
) -> CavitationReport:
    """Bulk cavitation and surface spall of a particle state (see the module docstring).

    positions (N, dim) [m], SPH volumes (N,) [m^dim], masses (N,) [kg], ``rho_liquid`` = rho(p_cut)
    [kg/m^dim]; ``body`` the voxel picture of the same particles (for the depths); ``depth`` and
    ``link`` [m]; ``sizes`` (N,) [m] the particles' sizes (default volume^(1/dim); rings of a meridional
    plane: the square root of their areas, their volumes being those of the rings).
    """
    positions = np.asarray(positions, dtype=np.float64)
    volumes = np.asarray(volumes, dtype=np.float64)
    dim = positions.shape[1]
    void = void_volumes(volumes, masses, rho_liquid)
    cav = np.flatnonzero(void > threshold * volumes)
    if cav.size == 0:
        return CavitationReport(Regions.empty(dim), Regions.empty(dim), 0.0, 0.0, 0.0, 0)
    x = positions[cav]
    d = body.depth(x)
    size = volumes[cav] ** (1.0 / dim) if sizes is None else np.asarray(sizes, dtype=np.float64)[cav]
    deep = d >= depth
    vc = void[cav]
    parts = [_regions(x[m], vc[m], size[m], d[m], link, min_particles) for m in (deep, ~deep)]
    spall = float(vc[~deep].sum())
    mean_depth = float(vc[~deep] @ d[~deep]) / spall if spall > 0.0 else 0.0
    return CavitationReport(parts[0], parts[1], float(vc[deep].sum()), spall, mean_depth, int(cav.size))
