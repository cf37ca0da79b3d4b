"""The grid and the cell scan of the neighbour search (:mod:`laserdrop.sph.neighbors`), on the device.

:func:`set_grid` (one thread, f64): the cell size and the cells per axis from the bounds at the top
of the neighbour list's tree -- cubic cells of edge ``s >= max r`` plus a rounding margin, ``dims =
ceil(extent / s) + 1``; with more than ``max_cells`` cells ``s`` grows by ``max(1.01, (cells /
max_cells)^(1/dim))`` until they fit.  The arithmetic of :func:`reference` (the host's formulas) in
the same order, so the grid is bit for bit the one the host computed before it moved to the device
(on Vulkan the growth factor's root is taken in f32: its shaders have no 64-bit pow).

:func:`scan`: the exclusive prefix sum of the particles per cell in levels -- a serial scan inside each
block of ``block`` cells (in parallel over the blocks), the same over the block sums, ..., one serial
scan of at most ``block`` sums at the top, then each level's offsets added back down.  Per backend:
blocks of 1024 on the cpu (one level for up to a million cells), of 64 on a GPU (~1e5 threads).
"""

import math

import numpy as np
import taichi as ti

from . import device

MAX_GROW = 200  # growth steps of the cell size (a few are needed)

# status words of a build (one i32 field: what the host must know)
ST_MAX_COUNT = 0  # largest neighbour count above max_neighbors (0: no overflow)
ST_WORST = 1  # lowest particle index having that count
ST_MAX_OCC = 2  # most particles in one cell
ST_CUT = 3  # number of loops cut short (lavapipe loop limiter)
ST_BAD = 4  # non-finite positions and support radii
ST_FLAGS = 5  # FLAG_RMAX | FLAG_GRID
ST_NPTS = 6  # particles in the build (with the ghosts)
ST_RMAX = 7  # largest support radius (1 or 2 words)
FLAG_RMAX = 1  # the largest support radius is not a finite non-negative number
FLAG_GRID = 2  # no cell size within MAX_GROW steps fits max_cells (not expected)
# grid words (i32 field gi): dims[3], cells, particles binned, then the block sums per scan level
G_NCELLS = 3
G_NPTS = 4
G_LEVELS = 5


def scan_levels(max_cells: int, block: int) -> list[int]:
    """Block sums per level of the scan over up to ``max_cells`` cells, down to at most ``block``."""
    sizes = [-(-max_cells // block)]
    while sizes[-1] > block:
        sizes.append(-(-sizes[-1] // block))
    return sizes


def reference(extent: np.ndarray, rmax: float, f64: bool, max_cells: int) -> tuple[float, tuple[int, ...]]:
    """The grid on the host (numpy, f64): cell size and cells per axis, as :func:`set_grid` computes it."""
    eps = 2.0**-52 if f64 else 2.0**-23
    emax = float(extent.max())
    s = rmax if rmax > 0.0 else (emax if emax > 0.0 else 1.0)
    # (x - origin) / s is rounded: the cell coordinate may be off by ~eps * (extent / s)
    s *= 1.0 + 8.0 * eps * (emax / s + 2.0)

    def dims_for(s: float) -> tuple[int, ...]:
        return tuple(int(math.ceil(e / s)) + 1 for e in extent)

    dims = dims_for(s)
    while math.prod(dims) > max_cells:
        ratio = math.prod(dims) / max_cells
        s *= max(1.01, ratio ** (1.0 / len(extent)))
        dims = dims_for(s)
    return s, dims


@ti.func
def _dims_for(ext, s, dim: ti.template()):
    """Cells per axis (f64) and their product for cell size ``s``."""
    nd = ti.Vector([ti.ceil(ext[k] / s) + 1.0 for k in ti.static(range(dim))], ti.f64)
    prod = ti.cast(1.0, ti.f64)
    for k in ti.static(range(dim)):
        prod *= nd[k]
    return nd, prod


@ti.func
def set_grid(nl: ti.template()):
    """The grid of the bounds at the top of ``nl``'s tree into ``nl._gi`` / ``nl._gf`` (one thread)."""
    d = ti.static(nl.dim)
    top = nl._part[ti.static(nl._boff[-1])]
    rmax = top[2 * d]
    device.put_float(nl._status, ST_RMAX, rmax, nl._is64)
    flags = 0
    if nl._not_finite(rmax, nl._is64) or rmax < 0.0:
        flags |= FLAG_RMAX
    one = ti.cast(1, ti.f64)  # constants built from integers: exact f64 even where float literals are f32
    ext = ti.Vector([ti.cast(top[d + k], ti.f64) - ti.cast(top[k], ti.f64) for k in ti.static(range(d))])
    emax = ext.max()
    r64 = ti.cast(rmax, ti.f64)
    s = r64 if r64 > 0.0 else (emax if emax > 0.0 else one)
    eps = ti.cast(2.0**-52 if nl._is64 else 2.0**-23, ti.f64)  # powers of 2: exact in any precision
    s *= one + 8 * eps * (emax / s + 2)
    max_cells = ti.cast(nl.max_cells, ti.f64)
    nd, prod = _dims_for(ext, s, d)
    grow = 0
    while prod > max_cells and grow < MAX_GROW and flags == 0:
        ratio = prod / max_cells
        g = ti.cast(0.0, ti.f64)
        if ti.static(nl._pow64):
            g = ti.pow(ratio, one / d)
        else:
            g = ti.cast(ti.pow(ti.cast(ratio, ti.f32), ti.cast(1, ti.f32) / d), ti.f64)
        s *= ti.max(ti.cast(101, ti.f64) / 100, g)
        nd, prod = _dims_for(ext, s, d)
        grow += 1
    if prod > max_cells:
        flags |= FLAG_GRID
    if nl._status[ST_BAD] > 0 or flags != 0:  # nothing is binned: the host raises from the status
        for k in ti.static(range(3)):
            nl._gi[k] = 1
            nl._gf[k] = 0.0
        nl._gi[G_NCELLS] = 1
        nl._gi[G_NPTS] = 0
        nl._gf[3] = 1.0
        nl._gf[4] = 1.0
    else:
        for k in ti.static(range(3)):
            if ti.static(k < d):
                nl._gi[k] = ti.cast(nd[k], ti.i32)
                nl._gf[k] = top[k]
            else:
                nl._gi[k] = 1
                nl._gf[k] = 0.0
        nl._gi[G_NCELLS] = ti.cast(prod, ti.i32)
        nl._gi[G_NPTS] = nl._status[ST_NPTS]
        nl._gf[3] = ti.cast(one / s, float)  # as the host's 1.0 / s passed as a kernel argument
        nl._gf[4] = ti.cast(s, float)
    nl._status[ST_FLAGS] = flags
    m = nl._gi[G_NCELLS]
    for lv in ti.static(range(len(nl._slev))):
        m = (m + nl._block - 1) // nl._block
        nl._gi[G_LEVELS + lv] = m


@ti.func
def scan(nl: ti.template()):
    """``nl.cell_start`` = exclusive prefix sum of the counts ``nl._fill`` over the cells, and the counts
    become the scatter cursors (called at the top level of a kernel: its loops run in parallel)."""
    blk = ti.static(nl._block)
    slev, soff = ti.static(nl._slev, nl._soff)
    top = ti.static(len(slev) - 1)
    for b in range(nl._gi[G_LEVELS]):  # serial inside blocks of cells ...
        c0 = b * blk
        run = 0
        most = 0
        for c in range(c0, ti.min(c0 + blk, nl._gi[G_NCELLS])):
            v = nl._fill[c]
            nl.cell_start[c] = run
            run += v
            most = ti.max(most, v)
        nl._scan[b] = run
        ti.atomic_max(nl._status[ST_MAX_OCC], most)
    for lv in ti.static(range(1, len(slev))):  # ... then of the block sums, level by level ...
        for b in range(nl._gi[G_LEVELS + lv]):
            run = 0
            a0 = soff[lv - 1] + b * blk
            for a in range(a0, soff[lv - 1] + ti.min((b + 1) * blk, nl._gi[G_LEVELS + lv - 1])):
                v = nl._scan[a]
                nl._scan[a] = run
                run += v
            nl._scan[soff[lv] + b] = run
    for _ in range(1):  # ... the top level (at most ``blk`` block sums) ...
        run = 0
        for a in range(soff[top], soff[top] + nl._gi[G_LEVELS + top]):
            v = nl._scan[a]
            nl._scan[a] = run
            run += v
        nl.cell_start[nl._gi[G_NCELLS]] = run
    for lv in ti.static(range(len(slev) - 2, -1, -1)):  # ... and the block offsets added back down
        for b in range(nl._gi[G_LEVELS + lv]):
            nl._scan[soff[lv] + b] += nl._scan[soff[lv + 1] + b // blk]
    for c in range(nl._gi[G_NCELLS]):
        v = nl.cell_start[c] + nl._scan[c // blk]
        nl.cell_start[c] = v
        nl._fill[c] = v
