"""Mirror symmetry planes through the origin: ghost particles stand for the mirrored body.

With planes normal to the axes ``axes`` (x = 0, y = 0, z = 0) only the particles on the kept side
(x_k > 0 for every mirror axis k) are simulated.  Each real particle near a plane gets a ghost for
every image it can be seen in: reflected across one plane, and, where two or three planes meet,
across several of them (the corner ghosts).  A ghost holds its source's state reflected: position
and every vector (velocity, momentum, half-step and transport velocities, shifting velocity,
pressure gradient) with the normal components reversed, the velocity gradient as S grad_u S
(S = diag(+-1)), every scalar (volume, mass, density, pressure, sound speed, smoothing length,
kernel moment, ring area) the same.  The axis of an axisymmetric run is such a plane (x = 0 of the
(r, z) plane, :mod:`laserdrop.sph.axisymmetric`).  Ghosts live in the slots ``n .. n + count`` of the
particle set, past the real particles that every pass loops over: they take part in the neighbour
list, the gradients, the fluxes and the transport velocity like real particles, and are never
integrated.

Which images: image T (a non-empty set of mirror axes) of particle j can be reached by a real
particle i when ``|x_i - R_T x_j| < (s_i + s_j) / 2 <= s_max`` (s: support radii, the neighbour
criterion).  With x_i,k >= 0 and x_j,k >= 0 on the kept side, ``|x_i - R_T x_j|^2 >=
sum_{k in T} (x_i,k + x_j,k)^2 >= sum_{k in T} x_j,k^2``, so ``sum_{k in T} x_j,k^2 < s_max^2``
selects every ghost that is needed (and a few that are not).

Order: :meth:`Mirror.select` gives the ghosts slots by image, then by source index (a count per
block of particles, a serial scan of the block counts, a write per block: deterministic and the same
on every backend).  :attr:`Mirror.key` orders the particles of a pair for the flux (the lower key is
the left state): 2 i for real particles, 2 src + 1 for a ghost.  The pair (i, ghost of j) is then
the exact mirror image of the pair (j, ghost of i) with the same left and right roles, so what i
loses through the plane j gains, as between two real particles; a particle's own ghost is its
right state.  The refresh (:meth:`Mirror.refresh`) runs before every pass that reads neighbour
states: the scheme calls it after the primitives (before the neighbour list), after the gradients
and after the shifting velocity is completed (:meth:`laserdrop.sph.scheme.SPHALE.rhs`).
"""


import math

import numpy as np
import taichi as ti

from .. import backend
from ..errors import PhysicsError

AXES = "xyz"
_BLOCK = 1024  # particles per block of the selection (serial loops stay far below lavapipe's 65,535)
_SERIAL_MAX = 32768


def images(m: int) -> list[int]:
    """Image codes 1 .. 2^m - 1 (bit b set: reflected across the b-th mirror axis)."""
    return list(range(1, 2**m))


def ghost_estimate(x: np.ndarray, axes: tuple[int, ...], reach: float) -> int:
    """Number of ghosts of the positions ``x`` (n, dim) [m] whose images lie within ``reach`` [m]
    (numpy; the capacity estimate of a run)."""
    total = 0
    for code in images(len(axes)):
        sel = [a for b, a in enumerate(axes) if code >> b & 1]
        total += int((np.sum(x[:, sel] ** 2, axis=1) < reach * reach).sum())
    return total


@ti.data_oriented
class Mirror:
    """Mirror ghosts of a :class:`~laserdrop.sph.particles.ParticleSet` for planes normal to ``axes``
    (indices 0..dim-1) through the origin, in its slots ``n .. capacity``."""

    def __init__(self, particles, axes: tuple[int, ...]):
        axes = tuple(sorted(set(int(a) for a in axes)))
        if not axes or any(not 0 <= a < particles.dim for a in axes):
            raise ValueError(f"mirror axes {axes} must be a non-empty subset of 0..{particles.dim - 1}")
        self.ps = particles
        self.axes = axes
        self.dim = particles.dim
        self.n_images = 2 ** len(axes) - 1
        n = particles.n
        self.capacity = particles.capacity - n  # ghost slots
        if self.capacity < 1:
            raise ValueError("the particle set has no room for ghosts (capacity == n)")
        self.block = max(_BLOCK, -(-n * self.n_images // _SERIAL_MAX))
        self.nblocks = -(-n // self.block)
        self.count = 0  # ghosts of the last selection (host copy: select(), or the step's report)
        self.src = ti.field(ti.i32, self.capacity)
        self.img = ti.field(ti.i32, self.capacity)
        self.key = ti.field(ti.i32, particles.capacity)
        self._bmax = ti.field(float, self.nblocks)
        self._bcount = ti.field(ti.i32, self.nblocks * self.n_images)
        self._out = ti.field(ti.i32, 1)  # ghosts wanted
        self._smax = ti.field(float, ())  # the largest support radius of the real particles
        self._init_keys(n)

    @ti.kernel
    def _init_keys(self, n: ti.i32):
        for i in range(n):
            self.key[i] = 2 * i

    @ti.func
    def _sign(self, code):
        """S of image ``code``: -1 on the reflected axes, +1 elsewhere."""
        s = ti.Vector.one(float, self.dim)
        for b in ti.static(range(len(self.axes))):
            if (code >> b) & 1:
                s[self.axes[b]] = -1.0
        return s

    @ti.func
    def _needs(self, i, code, s2):
        """1 if image ``code`` of particle i may lie within the largest support (squared: ``s2``)."""
        d2 = 0.0
        x = self.ps.x[i]
        for b in ti.static(range(len(self.axes))):
            if (code >> b) & 1:
                d2 += x[self.axes[b]] * x[self.axes[b]]
        return ti.cast(d2 < s2, ti.i32)

    @ti.kernel
    def _select(self, n: ti.i32, cap: ti.i32):
        blk = ti.static(self.block)
        nb = ti.static(self.nblocks)
        ni = ti.static(self.n_images)
        # 1. the largest support radius of the real particles (chunked, exact)
        for b in range(nb):
            s = 0.0
            for i in range(b * blk, ti.min((b + 1) * blk, n)):
                s = ti.max(s, self.ps.support[i])
            self._bmax[b] = s
        for _ in range(1):
            s = 0.0
            for c in range(nb):
                s = ti.max(s, self._bmax[c])
            self._smax[None] = s
        # 2. ghosts per (image, block)
        for q in range(ni * nb):
            code = q // nb + 1
            b = q % nb
            s2 = self._smax[None] * self._smax[None]
            cnt = 0
            for i in range(b * blk, ti.min((b + 1) * blk, n)):
                cnt += self._needs(i, code, s2)
            self._bcount[q] = cnt
        # 3. exclusive scan of the counts, image-major
        for _ in range(1):
            run = 0
            for q in range(ni * nb):
                v = self._bcount[q]
                self._bcount[q] = run
                run += v
            self._out[0] = run
        # 4. slots: source and image of every ghost, in block order
        for q in range(ni * nb):
            code = q // nb + 1
            b = q % nb
            s2 = self._smax[None] * self._smax[None]
            slot = self._bcount[q]
            for i in range(b * blk, ti.min((b + 1) * blk, n)):
                if self._needs(i, code, s2):
                    if slot < cap:
                        self.src[slot] = i
                        self.img[slot] = code
                    slot += 1

    @ti.kernel
    def _refresh(self, n: ti.i32):
        ps = self.ps
        for g in range(ti.min(self._out[0], self.capacity)):  # the ghosts selected on the device
            i = self.src[g]
            s = self._sign(self.img[g])
            k = n + g
            self.key[k] = 2 * i + 1
            ps.x[k] = s * ps.x[i]
            ps.mom[k] = s * ps.mom[i]
            ps.u[k] = s * ps.u[i]
            ps.u_half[k] = s * ps.u_half[i]
            ps.u0[k] = s * ps.u0[i]
            ps.du[k] = s * ps.du[i]
            ps.grad_p[k] = s * ps.grad_p[i]
            ps.grad_u[k] = (s.outer_product(s)) * ps.grad_u[i]
            ps.w[k] = ps.w[i]
            ps.m[k] = ps.m[i]
            ps.h[k] = ps.h[i]
            ps.h0[k] = ps.h0[i]
            ps.support[k] = ps.support[i]
            ps.rho[k] = ps.rho[i]
            ps.p[k] = ps.p[i]
            ps.c[k] = ps.c[i]
            ps.rho_half[k] = ps.rho_half[i]
            ps.p_half[k] = ps.p_half[i]
            ps.lam[k] = ps.lam[i]
            ps.slip[k] = ps.slip[i]
            if ti.static(ps.axisymmetric):
                ps.area[k] = ps.area[i]

    def launch(self) -> None:
        """Choose the ghosts of the current positions and fill them, without any read: the count stays
        on the device (:attr:`wanted`; the slots past the capacity are not written, the refresh and the
        neighbour list take at most :attr:`capacity`).  The step's report brings the count to the host."""
        self._select(self.ps.n, self.capacity)
        self.refresh()

    @property
    def wanted(self):
        """Device i32 field: ``wanted[0]`` is the number of ghosts the last selection asked for."""
        return self._out

    def select(self) -> int:
        """Choose the ghosts of the current positions and fill them; returns the number of particles
        with the ghosts (n + count).  One read of the count; raises :class:`GhostOverflow` when they do
        not fit."""
        self.launch()
        want = int(backend.read(self._out)[0])
        if want > self.capacity:
            raise GhostOverflow(want, self.capacity)
        self.count = want
        return self.ps.n + want

    def refresh(self) -> None:
        """Copy the current state of every ghost's source into it (reflected); the count is the device's."""
        self._refresh(self.ps.n)


class GhostOverflow(PhysicsError):
    """More ghosts are needed than the particle set has room for (the run grows it and redoes the step)."""

    def __init__(self, wanted: int, capacity: int):
        self.wanted, self.capacity = wanted, capacity
        super().__init__(f"mirror planes: {wanted} ghost particles needed, room for {capacity}")


def capacity_for(x: np.ndarray, axes: tuple[int, ...], support: float) -> int:
    """Ghost slots for a run starting from positions ``x`` [m] with the largest support radius
    ``support`` [m]: the ghosts within 1.5 times that reach, plus a margin (the run grows it when
    the liquid spreads further)."""
    return int(math.ceil(1.25 * ghost_estimate(x, axes, 1.5 * support))) + 64


def corner_codes(axes: tuple[int, ...]) -> list[tuple[int, ...]]:
    """The reflected axes of every image code (for tests and docs), e.g. [(0,), (1,), (0, 1)]."""
    return [tuple(a for b, a in enumerate(axes) if c >> b & 1) for c in images(len(axes))]


__all__ = ["AXES", "Mirror", "GhostOverflow", "capacity_for", "corner_codes", "ghost_estimate", "images"]
