"""Cell-list neighbour search: own counting sort, own multi-level prefix scan, fixed-width neighbour list.

Pair criterion (symmetric in i and j): ``i != j`` and ``|x_i - x_j| < (r_i + r_j) / 2`` with ``r_i``
the support radius of particle i.

One kernel (``_run``) of consecutive top-level loops, which Taichi runs in order, all on the device;
nothing comes back to the host unless asked (:meth:`NeighborList.build` reads the status once,
:meth:`NeighborList.launch` leaves it on the device for the step's report, integrator.py):

1. *Point count*: ``n`` plus the mirror ghosts wanted (a device field, clipped to their slots).
2. *Bounds*: bounding box, largest support radius and number of non-finite values, by a tree
   (:mod:`laserdrop.sph.device`: serial leaves, then blocks of partial results; exact in any order).
3. *Grid* (one thread, f64, :func:`laserdrop.sph.cells.set_grid`): uniform cubic cells of edge
   ``s >= max r`` (plus a rounding margin), ``dims = ceil(extent / s) + 1`` per axis; with more than
   ``max_cells`` cells (particles flown far away) ``s`` grows until they fit: memory stays bounded,
   crowded cells only cost time.  A non-finite value leaves an empty grid and a flag: no list.
4. *Counting sort*: particles per cell (integer ``atomic_add``); exclusive prefix scan over the cells
   in levels (:func:`laserdrop.sph.cells.scan`); scatter the indices to their cell
   slots (integer ``atomic_add`` on a cursor: arbitrary order inside a cell); put each cell in
   ascending index order (each particle's rank = number of smaller indices in its cell) and copy
   positions and radii into cell order.
5. *List*: per particle, a runtime loop over the ``3**(dim-1)`` rows of neighbouring cells (the three
   cells of a row along x are contiguous in cell order).  Each row is scanned in chunks of 32 slots:
   a branch-free loop of fixed length (LLVM vectorises it) sets one bit per slot in range, then the
   set bits are appended in ascending order.  An append inside the scan loop would stop
   vectorisation: 3x slower on cpu.  The order of each list is fixed -- by cell (rows in a fixed
   order), then ascending index inside a cell -- and identical on every backend and layout.
   Overflow beyond ``max_neighbors`` is clipped and recorded with integer atomics in the rare branch
   only; the host raises :class:`PhysicsError` from the status.

The table ``nbr[i, k]`` has k fastest on the cpu and i fastest on a GPU (``layout``, chosen per
backend): the index and the contents are the same.  Every serial loop of fixed purpose stays far below
65,535 iterations.  Mesa lavapipe stops loops silently: its limiter is shared by all loops (nested and
consecutive) of one shader invocation and by the invocations it runs in lockstep as SIMD lanes.  Where
the trip counts depend on the data (a crowded cell) a probe loop at the end of the thread tells whether
the limiter ran out; the status then raises :class:`BackendError` instead of returning a wrong list.
"""

import numpy as np
import taichi as ti

from .. import backend
from ..errors import BackendError, PhysicsError
from . import cells, device
from .cells import G_LEVELS, G_NCELLS, G_NPTS, ST_BAD, ST_CUT, ST_MAX_COUNT, ST_MAX_OCC, ST_NPTS, ST_RMAX, ST_WORST

_LANES = 32  # slots tested together in the list loop (one bit each in an i32)
_I32_MAX = 2**31 - 1


@ti.data_oriented
class NeighborList:
    """Fixed-width neighbour list of up to ``capacity`` particles, rebuilt by :meth:`build` / :meth:`launch`.

    Fields: ``count[i]`` number of neighbours of i (i itself excluded), ``nbr[i, k]`` for
    ``k < count[i]`` their indices; ``sorted_index`` the particle indices in cell order, ``cell_of``
    the cell of each particle, ``cell_start`` the offsets of the cells in ``sorted_index``.
    ``cell_size``, ``origin`` and ``dims`` describe the grid of the last build (read on demand).
    ``layout``: memory order of ``nbr`` ("ij": k fastest, "ji": i fastest; default: the backend's).
    """

    def __init__(self, dim: int, capacity: int, max_neighbors: int, max_cells: int | None = None,
                 rows: int | None = None, layout: str | None = None):
        if dim not in (1, 2, 3):
            raise ValueError(f"dim={dim} is not allowed; choose 1, 2 or 3")
        if capacity < 1 or max_neighbors < 1:
            raise ValueError("capacity and max_neighbors must be positive")
        if max_cells is None:
            max_cells = max(4 * capacity, 4096)
        if not 1 <= max_cells < _I32_MAX // 2:
            raise ValueError(f"max_cells={max_cells} is out of range")
        rows = capacity if rows is None else int(rows)
        if not 1 <= rows <= capacity:
            raise ValueError(f"rows={rows} is outside 1..capacity={capacity}")
        tun = device.tuning()
        layout = tun.nbr_order if layout is None else layout
        if layout not in ("ij", "ji"):
            raise ValueError(f"layout={layout!r} is not allowed; choose 'ij' (k fastest) or 'ji' (i fastest)")
        self.dim = dim
        self.capacity = capacity
        self.rows = rows  # particles that get a list (the first ones; the rest are only found as neighbours)
        self.max_neighbors = max_neighbors
        self.max_cells = max_cells
        self.layout = layout
        self.n = 0  # particles with a list in the last build
        self._n_points: int | None = 0  # particles in the last build (None: on the device only)
        # tree and scan sizes: every serial loop <= SERIAL_MAX iterations
        self._leaf = min(tun.leaf, device.SERIAL_MAX)
        self._block = min(tun.block, device.SERIAL_MAX)
        self._blev = device.levels(capacity, self._leaf, self._block)
        self._boff = device.offsets(self._blev)
        self._slev = cells.scan_levels(max_cells, self._block)
        self._soff = device.offsets(self._slev)
        self._pow64 = backend.current().arch != "vulkan"  # Vulkan shaders have no 64-bit pow

        self.count = ti.field(ti.i32, rows)
        self.nbr = ti.field(ti.i32, (rows, max_neighbors), order=layout)
        self.cell_of = ti.field(ti.i32, capacity)
        self.sorted_index = ti.field(ti.i32, capacity)
        self.cell_start = ti.field(ti.i32, max_cells + 1)
        self._unsorted = ti.field(ti.i32, capacity)
        self._slot = ti.field(ti.i32, capacity)  # position of particle i in sorted_index
        # cell-ordered copies of positions and radii, padded for the fixed-width chunks
        self._xs = ti.Vector.field(dim, float, capacity + _LANES, layout=ti.Layout.SOA)
        self._rs = ti.field(float, capacity + _LANES)
        self._is64 = self._rs.dtype == ti.f64
        self._fill = ti.field(ti.i32, max_cells)  # counts per cell, then scatter cursors
        self._scan = ti.field(ti.i32, sum(self._slev))  # block sums of every scan level
        self._part = ti.Vector.field(2 * dim + 1, float, sum(self._blev))  # bounds tree: lo, hi, max r
        self._gf = ti.field(float, 5)  # origin[3], 1 / s, s
        self._gi = ti.field(ti.i32, G_LEVELS + len(self._slev))
        self._status = ti.field(ti.i32, ST_RMAX + device.words(self._is64))
        self._zero = ti.field(ti.i32, 1)  # no ghosts

    # ------------------------------------------------------------------ host side

    def build(self, x, support, n: int, n_list: int | None = None) -> None:
        """Rebuild the list among the first ``n`` particles of ``x`` (positions) and ``support`` (radii);
        the first ``n_list`` of them (default: all ``n``) get their lists, the rest (mirror ghosts) are
        only found as neighbours.  One read of the status; raises as :meth:`check`."""
        if not 0 <= n <= self.capacity:
            raise ValueError(f"n={n} is outside 0..capacity={self.capacity}")
        n_list = n if n_list is None else int(n_list)
        if not 0 <= n_list <= min(n, self.rows):
            raise ValueError(f"n_list={n_list} is outside 0..min(n={n}, rows={self.rows})")
        self.n, self._n_points = n_list, n
        if n == 0:
            return
        self._run(x, support, n, self._zero, 0, n_list, 2)
        self.check(backend.read(self._status))

    def launch(self, x, support, n: int, n_list: int, extra=None, extra_cap: int = 0) -> None:
        """Rebuild the list without any read: among the first ``n`` particles plus ``min(extra[0],
        extra_cap)`` after them (``extra``: a device i32 field, the mirror's ghost count); the first
        ``n_list`` get their lists.  The status stays on the device (:attr:`status`, :meth:`check`)."""
        if not 1 <= n_list <= min(n, self.rows) or n + extra_cap > self.capacity:
            raise ValueError(f"n={n}, n_list={n_list}, extra_cap={extra_cap} do not fit capacity={self.capacity}")
        self.n, self._n_points = n_list, None
        self._run(x, support, n, self._zero if extra is None else extra, extra_cap if extra is not None else 0,
                  n_list, 2)

    @property
    def status(self):
        """The i32 status field of the last build (words ``ST_*``); :meth:`check` reads a host copy."""
        return self._status

    def check(self, st: np.ndarray) -> None:
        """Raise what the host copy ``st`` of the status says went wrong (messages of the old host checks)."""
        if st[ST_BAD]:
            raise PhysicsError(f"neighbour search: {int(st[ST_BAD])} positions or support radii are NaN or infinite")
        if st[cells.ST_FLAGS] & cells.FLAG_RMAX:
            rmax = device.get_float(st, ST_RMAX, self._is64)
            raise PhysicsError(f"neighbour search: support radius {rmax} is not a finite non-negative number")
        if st[cells.ST_FLAGS] & cells.FLAG_GRID:
            raise PhysicsError(f"neighbour search: no cell size fits max_cells={self.max_cells}")
        if st[ST_CUT]:
            raise BackendError(
                f"neighbour search: {int(st[ST_CUT])} loops were cut short by the shader loop limit "
                f"(a cell holds {int(st[ST_MAX_OCC])} particles); the particles are too crowded "
                f"for this backend: use arch='cpu', or raise max_cells if the cell budget made the cells large")
        if st[ST_MAX_COUNT] > self.max_neighbors:
            raise PhysicsError(
                f"particle {int(st[ST_WORST])} has {int(st[ST_MAX_COUNT])} neighbours, more than "
                f"max_neighbors={self.max_neighbors}: raise scheme.max_neighbors")

    @property
    def n_points(self) -> int:
        """Particles in the last build (with the ghosts)."""
        if self._n_points is None:
            self._n_points = int(backend.read(self._status)[ST_NPTS])
        return self._n_points

    @property
    def dims(self) -> tuple[int, ...]:
        return tuple(int(v) for v in backend.read(self._gi)[: self.dim])

    @property
    def cell_size(self) -> float:
        return float(backend.read(self._gf)[4])

    @property
    def origin(self) -> np.ndarray:
        return backend.read(self._gf)[: self.dim].astype(np.float64)

    def pairs(self) -> int:
        """Total number of (i, j) entries of the list (sum of ``count``)."""
        return int(backend.read(self.count)[: self.n].astype(np.int64).sum())

    def order(self) -> np.ndarray:
        """Particle indices in cell order (ascending inside a cell): a permutation of ``range(n_points)``."""
        return backend.read(self.sorted_index)[: self.n_points]

    # ------------------------------------------------------------------ kernels

    @ti.func
    def _not_finite(self, v, is64: ti.template()):
        """1 if the float ``v`` is NaN or infinite (exponent bits: immune to fast-math)."""
        bad = 0
        if ti.static(is64):
            bad = ti.cast(((ti.bit_cast(v, ti.i64) >> 52) & 0x7FF) == 0x7FF, ti.i32)
        else:
            bad = ti.cast(((ti.bit_cast(v, ti.i32) >> 23) & 0xFF) == 0xFF, ti.i32)
        return bad

    @ti.func
    def _loop_cut(self, probe):
        """True if the shader loop limiter (lavapipe) has run out for this thread.

        Its budget is shared by all loops of the invocation and of the SIMD lanes run with it; once
        spent, every loop stops after one iteration.  ``probe`` is 2, a runtime value, so that no
        compiler can fold this loop away.
        """
        k = 0
        for _ in range(probe):
            k += 1
        return k != probe

    @ti.func
    def _cell_coords(self, p, org, inv_s, nd):
        c = ti.Vector.zero(ti.i32, self.dim)
        for k in ti.static(range(self.dim)):
            c[k] = ti.min(ti.max(ti.cast(ti.floor((p[k] - org[k]) * inv_s), ti.i32), 0), nd[k] - 1)
        return c

    @ti.kernel
    def _run(self, x: ti.template(), support: ti.template(), n: ti.i32, extra: ti.template(), extra_cap: ti.i32,
             n_list: ti.i32, probe: ti.i32):
        d = ti.static(self.dim)
        leaf, blk = ti.static(self._leaf, self._block)
        maxnb = ti.static(self.max_neighbors)
        w = ti.static(_LANES)
        nrows = ti.static(3 ** (d - 1))
        blev, boff = ti.static(self._blev, self._boff)
        # 1. point count; reset the status
        for _ in range(1):
            self._status[ST_NPTS] = n + ti.min(ti.max(extra[0], 0), extra_cap)
            self._status[ST_MAX_COUNT] = 0
            self._status[ST_WORST] = _I32_MAX
            self._status[ST_MAX_OCC] = 0
            self._status[ST_CUT] = 0
            self._status[ST_BAD] = 0
        # 2. bounds: serial leaves (an empty one repeats particle 0: min and max do not change) ...
        for c in range(blev[0]):
            npts = self._status[ST_NPTS]
            i0 = c * leaf
            j = i0 if i0 < npts else 0
            lo = x[j]
            hi = x[j]
            rmax = support[j]
            bad = 0
            for i in range(i0, ti.min(i0 + leaf, npts)):
                p = x[i]
                for k in ti.static(range(d)):
                    bad += self._not_finite(p[k], x.dtype == ti.f64)
                    lo[k] = ti.min(lo[k], p[k])
                    hi[k] = ti.max(hi[k], p[k])
                bad += self._not_finite(support[i], support.dtype == ti.f64)
                rmax = ti.max(rmax, support[i])
            self._part[c] = ti.Vector([lo[k] for k in ti.static(range(d))] + [hi[k] for k in ti.static(range(d))]
                                      + [rmax])
            if bad > 0:
                ti.atomic_add(self._status[ST_BAD], bad)
        # ... then blocks of partial results up the tree
        for lv in ti.static(range(1, len(blev))):
            for b in range(blev[lv]):
                a0 = boff[lv - 1] + b * blk
                v = self._part[a0]
                for a in range(a0 + 1, boff[lv - 1] + ti.min((b + 1) * blk, blev[lv - 1])):
                    u = self._part[a]
                    for k in ti.static(range(d)):
                        v[k] = ti.min(v[k], u[k])
                    for k in ti.static(range(d, 2 * d + 1)):
                        v[k] = ti.max(v[k], u[k])
                self._part[boff[lv] + b] = v
        # 3. the grid
        for _ in range(1):
            cells.set_grid(self)
        # 4. counting sort: reset, count ...
        for c in range(self._gi[G_NCELLS]):
            self._fill[c] = 0
        for i in range(self._gi[G_NPTS]):
            org = ti.Vector([self._gf[k] for k in ti.static(range(d))])
            nd = ti.Vector([self._gi[k] for k in ti.static(range(d))])
            cc = self._cell_coords(x[i], org, self._gf[3], nd)
            lin = cc[d - 1]
            for k in ti.static(range(d - 2, -1, -1)):
                lin = lin * nd[k] + cc[k]
            self.cell_of[i] = lin
            ti.atomic_add(self._fill[lin], 1)
        cells.scan(self)  # ... exclusive scan of the counts; the counts become scatter cursors ...
        # ... scatter (arbitrary order inside a cell) ...
        for i in range(self._gi[G_NPTS]):
            slot = ti.atomic_add(self._fill[self.cell_of[i]], 1)
            self._unsorted[slot] = i
        # ... ascending order inside each cell (rank = number of smaller indices in the cell); cell-ordered
        #     copies of positions and radii for the list loop.  A static range: one particle per shader
        #     invocation (a runtime range is a grid-stride loop on Vulkan, which spends lavapipe's budget)
        for i in range(self.capacity):
            if i < self._gi[G_NPTS]:
                c = self.cell_of[i]
                a = self.cell_start[c]
                e = self.cell_start[c + 1]
                rank = 0
                for k in range(a, e):
                    rank += ti.cast(self._unsorted[k] < i, ti.i32)
                t = a + rank
                self.sorted_index[t] = i
                self._slot[i] = t
                self._xs[t] = x[i]
                self._rs[t] = support[i]
                if self._loop_cut(probe):
                    ti.atomic_add(self._status[ST_CUT], 1)
        # 5. neighbour list: rows of 3 cells along x (contiguous in cell order), in a fixed order;
        #    each row in chunks of ``w`` slots: a branch-free (vectorisable) test sets one bit per
        #    slot in range, then the set bits are appended in ascending slot order
        for i in range(n_list):
            cnt = 0
            if self._gi[G_NPTS] > 0:
                org = ti.Vector([self._gf[k] for k in ti.static(range(d))])
                nd = ti.Vector([self._gi[k] for k in ti.static(range(d))])
                si = self._slot[i]
                p = self._xs[si]
                ri = self._rs[si]
                cc = self._cell_coords(x[i], org, self._gf[3], nd)
                xlo = ti.max(cc[0] - 1, 0)
                xhi = ti.min(cc[0] + 1, nd[0] - 1)
                for q in range(nrows):
                    inside = True
                    lin = 0
                    stride = 1
                    for k in ti.static(range(1, d)):
                        stride *= nd[k - 1]
                        ck = cc[k] + (q // 3 ** (k - 1)) % 3 - 1
                        if ck < 0 or ck >= nd[k]:
                            inside = False
                        lin += ck * stride
                    if inside:
                        a = self.cell_start[lin + xlo]
                        e = self.cell_start[lin + xhi + 1]
                        for chunk in range((e - a + w - 1) // w):
                            t0 = a + chunk * w
                            bits = 0
                            for u in range(w):  # reads up to w - 1 slots past e: _xs is padded
                                dx = p - self._xs[t0 + u]
                                rc = 0.5 * (ri + self._rs[t0 + u])
                                bits |= ti.cast(dx.dot(dx) < rc * rc and t0 + u < e, ti.i32) << u
                            if t0 <= si < t0 + w:
                                bits &= ~(1 << (si - t0))
                            while bits != 0:
                                low = bits & (-bits)
                                bits ^= low
                                if cnt < maxnb:
                                    self.nbr[i, cnt] = self.sorted_index[t0 + _bit_index(low)]
                                cnt += 1
            self.count[i] = cnt
            if cnt > maxnb:
                ti.atomic_max(self._status[ST_MAX_COUNT], cnt)
            if self._loop_cut(probe):
                ti.atomic_add(self._status[ST_CUT], 1)
        # 6. clip the counts; the lowest index among the worst particles
        for i in range(n_list):
            cnt = self.count[i]
            if cnt > maxnb:
                self.count[i] = maxnb
                if cnt == self._status[ST_MAX_COUNT]:
                    ti.atomic_min(self._status[ST_WORST], i)


@ti.func
def _bit_index(low):
    """Position of the single set bit of the i32 ``low`` (exact: float exponent of a power of 2)."""
    return ((ti.bit_cast(ti.cast(low, ti.f32), ti.i32) >> 23) & 0xFF) - 127
