"""Particle generation: lattices in a segment, disc and sphere, and the paper's tetrahedral pseudo-grid.

Every generator returns :class:`Particles` (SI units): positions [m], volumes [m^3] (m^2 in 2D, m in
1D), ``layer`` = distance in particle layers from the free surface (0 = outermost layer) and the
nominal spacing ``dx`` [m].

Lattices (:func:`line`, :func:`lattice_disc`, :func:`lattice_sphere`) put particles at the cell
centres ``(i + 1/2) dx`` of a square / simple cubic lattice, so the set is symmetric about every
axis; every particle has the volume ``dx^dim``.  ``layer`` is the number of face-adjacent lattice
steps to the nearest lattice site outside the body, minus one: a particle with a missing face
neighbour is layer 0.

Pseudo-grid (:func:`pseudo_grid_sphere`): Koukouvinis et al., PLoS ONE 13(9) e0204125 (2018),
section 3 ("Liquid metal droplet"): "the initial location of the particles is given by the cell
centers of a pseudo-grid.  An unstructured pseudo-grid consisting of tetrahedral cells is created
inside the liquid sphere, by defining the number of the discretization nodes on the radius and on
the quarter circle arcs."  The paper does not give the node layout; ours is described in
:func:`pseudo_grid_sphere`.  Its quarter-arc discretisation is calibrated so that the paper's
Table 1 (intervals in radius 15, 20, 25, 30 -> 25001, 66084, 119428, 220772 particles) is
reproduced within 1 % (+0.41, -0.77, -0.96, -0.46 % with the sliver merging; 0.64 % without).

Particle-independence study (paper section 3, Fig 1, Table 1): :data:`PRESETS` holds the four
target populations (coarser 25k, coarse 66k, fine 120k, finer 220k); :func:`preset_spacing` gives
the lattice ``dx`` or the pseudo-grid ``n_shells`` for each, :func:`preset_sphere` the particles.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import ndimage
from scipy.spatial import Delaunay

from .laser_load import ShellLoad, load_fraction, shell_volume  # the load of a fixed depth (numpy)

__all__ = [
    "Particles",
    "line",
    "lattice_disc",
    "lattice_sphere",
    "lattice_sphere_count",
    "count_lattice",
    "pseudo_grid_sphere",
    "pseudo_grid_arc_ratio",
    "layer_thickness",
    "PRESETS",
    "PSEUDO_GRID_SHELLS",
    "PSEUDO_GRID_MERGE",
    "PACKINGS",
    "preset_spacing",
    "preset_sphere",
    "laser_layer",
    "load_fraction",
    "shell_volume",
    "ShellLoad",
]


class Particles(NamedTuple):
    """A particle set: positions (N, dim) [m], volumes (N,) [m^dim], layer (N,) int32, spacing [m]."""

    positions: np.ndarray
    volumes: np.ndarray
    layer: np.ndarray
    spacing: float

    @property
    def n(self) -> int:
        return int(self.positions.shape[0])

    @property
    def dim(self) -> int:
        return int(self.positions.shape[1])


# --------------------------------------------------------------------------------------- lattices


def line(length: float, n: int, x0: float | None = None) -> Particles:
    """``n`` particles at the cell centres of the segment [x0, x0 + length] (default centred at 0)."""
    if n < 1 or length <= 0.0:
        raise ValueError(f"need n >= 1 and length > 0, got n={n}, length={length}")
    if x0 is None:
        x0 = -0.5 * length
    dx = length / n
    i = np.arange(n)
    pos = (x0 + (i + 0.5) * dx).reshape(-1, 1)
    layer = np.minimum(i, n - 1 - i).astype(np.int32)
    return Particles(pos, np.full(n, dx), layer, float(dx))


def _half_indices(radius: float, dx: float) -> np.ndarray:
    """Integer i with |(i + 1/2) dx| possibly <= radius, symmetric: i and -1-i both present."""
    m = int(math.ceil(radius / dx)) + 1
    return np.arange(-m, m)


def _lattice_ball(radius: float, dx: float, dim: int) -> Particles:
    if radius <= 0.0 or dx <= 0.0:
        raise ValueError(f"need radius > 0 and dx > 0, got radius={radius}, dx={dx}")
    idx = _half_indices(radius, dx)
    c = (idx + 0.5) * dx
    grids = np.meshgrid(*([c] * dim), indexing="ij")
    r2 = sum(g * g for g in grids)
    inside = r2 <= radius * radius
    # layer: taxicab distance to the nearest outside site (the grid border is outside: m >= R/dx + 1)
    dist = ndimage.distance_transform_cdt(inside, metric="taxicab")
    pos = np.stack([g[inside] for g in grids], axis=1).astype(np.float64)
    layer = (dist[inside] - 1).astype(np.int32)
    vol = np.full(pos.shape[0], dx**dim)
    return Particles(pos, vol, layer, float(dx))


def lattice_disc(radius: float, dx: float) -> Particles:
    """2D square lattice (cell centres ``(i + 1/2) dx``) clipped to the disc r <= radius at the origin."""
    return _lattice_ball(radius, dx, 2)


def lattice_sphere(radius: float, dx: float) -> Particles:
    """3D simple cubic lattice (cell centres ``(i + 1/2) dx``) clipped to the ball r <= radius."""
    return _lattice_ball(radius, dx, 3)


def count_lattice(radius: float, dx: float, dim: int = 3) -> int:
    """Number of particles of :func:`lattice_sphere` (dim 3) or :func:`lattice_disc` (dim 2), cheaply.

    Counts the column heights analytically instead of building the lattice (O(n^(2/3)) work).
    """
    idx = _half_indices(radius, dx)
    c = (idx + 0.5) * dx
    if dim == 2:
        rho2 = c * c
    elif dim == 3:
        rho2 = (c[:, None] ** 2 + c[None, :] ** 2).ravel()
    else:
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    rem = radius * radius - rho2
    rem = rem[rem >= 0.0]
    # positive half-integers k + 1/2 with ((k + 1/2) dx)^2 <= rem, fixed up at round-off ties
    k = np.floor(np.sqrt(rem) / dx + 0.5)
    k += ((k + 0.5) * dx) ** 2 <= rem
    k -= (k > 0) & (((k - 0.5) * dx) ** 2 > rem)
    return int(2 * k.sum())


def _lattice_dx_for_count(radius: float, n_target: int, dim: int = 3) -> float:
    """Lattice spacing whose particle count is closest to ``n_target`` (scan +-3 % around the estimate)."""
    unit = math.pi if dim == 2 else 4.0 / 3.0 * math.pi
    dx0 = radius * (unit / n_target) ** (1.0 / dim)
    best, best_err = dx0, math.inf
    factors = np.linspace(0.97, 1.03, 241)
    for f in factors[np.argsort(np.abs(factors - 1.0), kind="stable")]:  # ties: nearest the estimate
        dx = dx0 * float(f)
        err = abs(count_lattice(radius, dx, dim) - n_target)
        if err < best_err:
            best, best_err = dx, err
    return best


def lattice_sphere_count(radius: float, n_target: int) -> Particles:
    """:func:`lattice_sphere` with the spacing whose count is closest to ``n_target``."""
    return lattice_sphere(radius, _lattice_dx_for_count(radius, n_target, 3))


# ------------------------------------------------------------------------------------ pseudo-grid

# Calibrated ratio (quarter-arc intervals) / (radial intervals) reproducing the paper's Table 1:
# n_shells -> arc ratio; linear interpolation between, constant outside.
_ARC_RATIO_TABLE = {15: 0.815, 20: 0.865, 25: 0.83, 30: 0.865}


def pseudo_grid_arc_ratio(n_shells: int) -> float:
    """Default ratio of quarter-circle-arc intervals to radial intervals for ``n_shells``.

    Calibrated (with the default seed) so that ``n_shells`` = 15, 20, 25, 30 give the particle counts
    of the paper's Table 1 (25001, 66084, 119428, 220772) within 0.7 % (within 1 % after the sliver
    merging, :data:`PSEUDO_GRID_MERGE`); linearly interpolated between those values and constant
    outside.  The ratio is < 1, i.e. the tangential node spacing on a shell is about (pi/2) / 0.85 =
    1.85 times the radial spacing R / n_shells.
    """
    ks = sorted(_ARC_RATIO_TABLE)
    return float(np.interp(n_shells, ks, [_ARC_RATIO_TABLE[k] for k in ks]))


def _pseudo_grid_nodes(radius: float, n_shells: int, arc_ratio: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (k, 3) [m] on the centre and the shells r_k = k R / n_shells, and the shell index of each."""
    rng = np.random.default_rng(seed)
    pts = [np.zeros((1, 3))]
    shells = [0]
    for k in range(1, n_shells + 1):
        start = len(pts)
        r = k * radius / n_shells
        m = max(1, int(round(arc_ratio * k)))  # intervals on a quarter meridian of this shell
        theta = np.arange(2 * m + 1) * (0.5 * math.pi / m)
        for j, t in enumerate(theta):
            if j == 0 or j == 2 * m:  # poles
                pts.append(np.array([[0.0, 0.0, r * math.cos(t)]]))
                continue
            s = math.sin(t)
            nphi = 4 * max(1, int(round(m * s)))  # quarter latitude circle: ~m sin(theta) intervals
            phi = (np.arange(nphi) + rng.random()) * (2.0 * math.pi / nphi)
            ring = np.empty((nphi, 3))
            ring[:, 0] = r * s * np.cos(phi)
            ring[:, 1] = r * s * np.sin(phi)
            ring[:, 2] = r * math.cos(t)
            pts.append(ring)
        shells += [k] * (len(pts) - start)
    shell = np.repeat(np.array(shells, dtype=np.int32), [len(q) for q in pts])
    return np.concatenate(pts, axis=0), shell


def _merge_small(vol: np.ndarray, cent: np.ndarray, layer: np.ndarray, neighbors: np.ndarray,
                 below: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells with volume < ``below`` x mean join their largest face neighbour (chains join as one group).

    Returns the groups' volumes (sum), centroids (volume-weighted) and layers (the outermost member's).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = vol.size
    small = np.flatnonzero(vol < below * vol.mean())
    nb = neighbors[small]
    nbv = np.where(nb >= 0, vol[np.maximum(nb, 0)], -1.0)
    target = nb[np.arange(small.size), np.argmax(nbv, axis=1)]
    ok = target >= 0
    graph = coo_matrix((np.ones(int(ok.sum())), (small[ok], target[ok])), shape=(n, n))
    m, lab = connected_components(graph, directed=False)
    v = np.bincount(lab, weights=vol, minlength=m)
    c = np.stack([np.bincount(lab, weights=vol * cent[:, d], minlength=m) for d in range(cent.shape[1])], 1)
    lay = np.full(m, np.iinfo(np.int32).max, dtype=np.int32)
    np.minimum.at(lay, lab, layer)
    return v, c / v[:, None], lay


#: Pseudo-grid cells below this fraction of the mean volume join their largest face neighbour.  The
#: Delaunay tetrahedralisation of the shell nodes leaves slivers (smallest cell 0.05, 0.019, 0.015,
#: 0.007 of the mean at n_shells = 15, 20, 25, 30), which a mesher of the paper's kind avoids; the
#: 120k droplet broke at 4.1 ns on a 0.016-mean sliver (negative density).  Merging below 0.1 joins
#: 0.2-0.7 % of the cells: the counts stay within 1 % of the paper's Table 1.
PSEUDO_GRID_MERGE = 0.1


def pseudo_grid_sphere(radius: float, n_shells: int, arc_ratio: float | None = None, seed: int = 0,
                       merge_below: float = PSEUDO_GRID_MERGE) -> Particles:
    """Particles at the centroids of a tetrahedral pseudo-grid of the ball r <= radius (paper sec. 3).

    Nodes: the centre and ``n_shells`` concentric spherical shells r_k = k R / n_shells.  On shell k
    a quarter meridian has ``m_k = max(1, round(arc_ratio * k))`` intervals; nodes sit on the latitude
    circles theta_j = j pi / (2 m_k), j = 0 .. 2 m_k (both poles included), with
    ``4 round(m_k sin theta_j)`` equally spaced nodes per circle and a random azimuthal offset per
    circle (``seed``) that breaks the co-circular degeneracies of a regular layout.  The nodes are
    tetrahedralised (``scipy.spatial.Delaunay``) and each tetrahedron gives one particle at its
    centroid with its volume; a tetrahedron smaller than ``merge_below`` x the mean volume first joins
    its largest face neighbour (:data:`PSEUDO_GRID_MERGE`; 0 keeps every tetrahedron; the particle of a
    merged cell sits at its volume-weighted centroid).  ``arc_ratio`` defaults to
    :func:`pseudo_grid_arc_ratio`.

    The outer surface is the faceted convex hull of the outer shell, so the total volume is below
    4/3 pi R^3: measured 0.9922 (n_shells = 15), 0.9961 (20), 0.9974 (25), 0.9983 (30).

    ``layer`` counts radial intervals from the surface: a cell is in layer k when its outermost node
    lies on shell n_shells - k.  Layer 0 is the paper's outer shell: every cell with a node on the
    surface, i.e. the whole outermost radial interval R / n_shells, "one particle diameter thick"
    (paper section 3; measured: 1.17-1.20 mean spacings, :func:`layer_thickness`).  Cells with a face
    on the hull alone would be a third of it (their volumes are pyramids over the hull triangles).
    ``spacing`` is the equivalent lattice spacing (mean volume)^(1/3).  Delaunay takes ~3 s for
    n_shells = 30 (2 cores).
    """
    if n_shells < 1 or radius <= 0.0:
        raise ValueError(f"need n_shells >= 1 and radius > 0, got {n_shells}, {radius}")
    if arc_ratio is None:
        arc_ratio = pseudo_grid_arc_ratio(n_shells)
    nodes, shell = _pseudo_grid_nodes(1.0, n_shells, arc_ratio, seed)  # unit sphere, scaled below
    tri = Delaunay(nodes)
    t = nodes[tri.simplices]
    e1, e2, e3 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0], t[:, 3] - t[:, 0]
    vol = np.abs(np.einsum("ij,ij->i", e1, np.cross(e2, e3))) / 6.0
    layer = (n_shells - shell[tri.simplices].max(axis=1)).astype(np.int32)
    cent = t.mean(axis=1)
    if merge_below > 0.0:
        vol, cent, layer = _merge_small(vol, cent, layer, tri.neighbors, merge_below)
    keep = vol > 1e-9 * vol.mean()
    pos = cent[keep] * radius
    vol = vol[keep] * radius**3
    return Particles(pos, vol, layer[keep], float(np.cbrt(vol.mean())))


def layer_thickness(p: Particles, radius: float, layers: int = 1) -> float:
    """Mean thickness [m] of the outer ``layers``: their volume over the sphere's area 4 pi R^2 (3D)."""
    return float(p.volumes[p.layer < layers].sum()) / (4.0 * math.pi * radius**2)


# ----------------------------------------------------------------------------------------- presets

#: Target particle counts of the paper's particle-independence study (section 3, Table 1).
PRESETS: dict[str, int] = {"coarser": 25_000, "coarse": 66_000, "fine": 120_000, "finer": 220_000}

#: Paper's Table 1: intervals in the radius for each preset (pseudo-grid packing).
PSEUDO_GRID_SHELLS: dict[str, int] = {"coarser": 15, "coarse": 20, "fine": 25, "finer": 30}

PACKINGS = ("lattice", "pseudo_grid")


def preset_spacing(radius: float, name: str, packing: str = "lattice") -> float | int:
    """Lattice ``dx`` [m] (packing ``lattice``) or ``n_shells`` (``pseudo_grid``) for a preset.

    Both give a particle count within 5 % of ``PRESETS[name]`` (lattice: within 0.3 %; pseudo-grid: within 1 %).
    """
    if name not in PRESETS:
        raise KeyError(f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}")
    if packing == "lattice":
        return _lattice_dx_for_count(radius, PRESETS[name], 3)
    if packing == "pseudo_grid":
        return PSEUDO_GRID_SHELLS[name]
    raise ValueError(f"unknown packing {packing!r}; choose one of {', '.join(PACKINGS)}")


def preset_sphere(radius: float, name: str, packing: str = "lattice",
                  merge_below: float = PSEUDO_GRID_MERGE) -> Particles:
    """The particles of a preset: ``lattice_sphere`` or ``pseudo_grid_sphere`` at :func:`preset_spacing`."""
    s = preset_spacing(radius, name, packing)
    if packing == "lattice":
        return lattice_sphere(radius, float(s))
    return pseudo_grid_sphere(radius, int(s), merge_below=merge_below)


# ------------------------------------------------------------------------------------- laser layer


def laser_layer(p: Particles, layers: int = 1, z_min: float = 0.0) -> np.ndarray:
    """Mask of the particles with ``layer < layers`` and z > ``z_min`` [m] (y in 2D, x in 1D).

    The paper applies p_init to the outer shell of the upper hemisphere (z > 0).  A load of a fixed
    physical depth instead: :func:`load_fraction` (:mod:`laserdrop.scenes.laser_load`).
    """
    up = p.positions[:, p.positions.shape[1] - 1]
    return (p.layer < layers) & (up > z_min)
