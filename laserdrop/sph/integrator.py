"""Time update of the SPH-ALE state and the stable time step.

Forward Euler with the transport velocity u0 (the half-step predicted velocity with MUSCL-Hancock,
which makes the update second order in time for the fluxes, plus the shifting velocity):

    x += dt u0,   w += dt dw/dt,   m += dt dm/dt,   mom += dt dmom/dt,   then the primitives
    (a void-wall particle's volume clipped to m / rho(p_cut), see transport.py).

Smoothing length (``smoothing``): ``volume`` h = h_factor w^(1/dim), clipped to [h_min_ratio,
h_max_ratio] h0 (keeps h/dx fixed as particles compress or stretch; axisymmetric: w is the ring's
meridional area); ``fixed`` h = h0.

Stable step: dt = min over particles of cfl h / (c + |u - u0|), the ALE Courant condition: the
particles move with the transport velocity u0, so waves cross them at (u - u0) +- c, and the step does
not depend on the frame (a droplet flying at 500 m/s takes the steps of one at rest).  |u - u0| is
the slip of the last step (its u0 against the velocity it ended with; 0 at the start).  With c + |u|
the ablated layer of the droplet (about 1600 m/s) would set the whole droplet's step.
And no particle may change its volume or mass by more than a quarter in one step (rates of the last
step): cavitated liquid has a tiny sound speed, so the acoustic CFL alone does not bound its volume
change.  The same pass finds the first invalid particle (NaN, infinite, rho <= 0 or w <= 0) for
the watchdog (:mod:`laserdrop.sph.checks`).

The step's report (:meth:`Integrator.stable_dt`): one kernel reduces the stable step (min), the total
energy (sum), the pair count (sum of the neighbour counts) by a tree (:mod:`laserdrop.sph.device`:
deterministic, leaves and blocks sized per backend), finds the first invalid particle (integer
``atomic_min``) and copies the neighbour list's status and the mirror's ghost count beside them, into
one small i32 field that the host reads once per step.
"""

import numpy as np
import taichi as ti

from .. import backend
from . import axisymmetric as rz
from . import device
from .kernels import SUPPORT

SMOOTHING = {"volume": "h = h_factor w^(1/dim), clipped to [h_min_ratio, h_max_ratio] h0",
             "fixed": "h = h0 (the set-up value) for the whole run"}
MAX_CHANGE = 0.25  # largest relative change of a particle's volume or mass in one step
_I32_MAX = 2**31 - 1
# words of the report: first invalid particle, ghosts wanted, then the neighbour status, then dt, energy, pairs
R_BAD = 0
R_GHOSTS = 1
R_NL = 2


@ti.data_oriented
class Integrator:
    """Forward-Euler update, CFL time step and step report of one particle set (``neighbors`` and
    ``mirror``, if given, put their status into the report)."""

    def __init__(self, particles, eos, cfl: float, smoothing: str = "volume", h_factor: float = 1.3,
                 h_ratio: tuple[float, float] = (0.5, 1.5), transport=None, neighbors=None, mirror=None):
        if smoothing not in SMOOTHING:
            raise KeyError(f"unknown smoothing {smoothing!r}; choose one of {', '.join(SMOOTHING)}")
        self.ps, self.eos, self.transport = particles, eos, transport
        self.nl, self.mirror = neighbors, mirror
        self.has_nl, self.has_mirror = neighbors is not None, mirror is not None
        self.clip = transport is not None and transport.clip
        self.cfl = float(cfl)
        self.adapt_h = smoothing == "volume"
        self.h_factor = float(h_factor)
        self.h_min, self.h_max = float(h_ratio[0]), float(h_ratio[1])
        self.dim = particles.dim
        tun = device.tuning()
        self.leaf, self.block = min(tun.leaf, device.SERIAL_MAX), min(tun.block, device.SERIAL_MAX)
        self.levels = device.levels(particles.n, self.leaf, self.block)
        self.offsets = device.offsets(self.levels)
        self._part = ti.Vector.field(3, float, shape=sum(self.levels))  # tree of (dt, energy, pairs)
        self._bad = ti.field(ti.i32, shape=())
        self.is64 = self._part.dtype == ti.f64
        self.nst = self.nl.status.shape[0] if self.nl is not None else 0
        fw = device.words(self.is64)
        self.r_dt = R_NL + self.nst
        self.r_energy, self.r_pairs = self.r_dt + fw, self.r_dt + 2 * fw
        self.report = ti.field(ti.i32, shape=self.r_dt + 3 * fw)
        self.last: dict = {}  # host copy of the last report, decoded
        # specific elastic energy e(rho) = int p / rho^2 drho without pow (sph/eos.py: F(rho) - F(rho0)),
        # from p and rho: F = (p_Tait + B) / ((n - 1) rho) + B / rho; below the cut-off the liquid stretches at p_cut
        n, B = eos.model.n, eos.model.B
        self.e_f0 = n * B / ((n - 1.0) * eos.model.rho0)
        self.rho_floor = float(eos.model.density(eos.p_floor)) if eos.p_floor > -B else 0.0
        self.e_floor = ((eos.p_floor + B) / ((n - 1.0) * self.rho_floor) + B / self.rho_floor - self.e_f0
                        if self.rho_floor > 0.0 else 0.0)

    @ti.kernel
    def update(self, dt: float):
        """x, w, m, mom forward by ``dt`` [s] with the transport velocity; new h and primitives."""
        ps = self.ps
        for i in range(ps.n):
            ps.x[i] += dt * ps.u0[i]
            ps.w[i] += dt * ps.dw[i]
            ps.m[i] += dt * ps.dm[i]
            if ti.static(self.clip):
                self.transport.clip_void_wall(i)
            ps.mom[i] += dt * ps.dmom[i]
            if ti.static(ps.axisymmetric):
                if ps.x[i][0] < 0.0:  # a ring that crosses the axis is its own image coming back: reflected
                    ps.x[i][0] = -ps.x[i][0]
                    ps.mom[i][0] = -ps.mom[i][0]
                    ps.u0[i][0] = -ps.u0[i][0]
            ps.slip[i] = (ps.u0[i] - ps.mom[i] / ps.m[i]).norm()  # before derive() resets u0
            if ti.static(self.adapt_h):
                vol = ps.w[i]
                if ti.static(ps.axisymmetric):
                    vol = rz.area(ps.w[i], ps.x[i])
                h = self.h_factor * ti.pow(vol, 1.0 / self.dim)
                h = ti.min(ti.max(h, self.h_min * ps.h0[i]), self.h_max * ps.h0[i])
                ps.h[i] = h
                ps.support[i] = SUPPORT * h
            ps.derive(i, self.eos)

    @ti.func
    def _energy(self, i):
        """Kinetic plus elastic energy of particle i [J] (see Tait.specific_energy)."""
        ps = self.ps
        rho, p = ps.rho[i], ps.p[i]
        n, B = self.eos.n, self.eos.B
        e = (p + B) / ((n - 1.0) * rho) + B / rho - self.e_f0
        if p <= self.eos.p_floor and self.rho_floor > 0.0:
            e = self.e_floor + self.eos.p_floor * (1.0 / self.rho_floor - 1.0 / rho)
        return ps.m[i] * (0.5 * ps.u[i].norm_sqr() + e)

    @ti.kernel
    def _report(self):
        """Per leaf: the stable step, the first invalid particle (NaN, rho <= 0, w <= 0), the energy, the
        neighbour count; then up the tree; then the report words."""
        ps = self.ps
        leaf, blk = ti.static(self.leaf, self.block)
        lev, off = ti.static(self.levels, self.offsets)
        for _ in range(1):
            self._bad[None] = _I32_MAX
        for ch in range(lev[0]):
            best = 1e30
            bad = -1
            energy = 0.0
            pairs = 0
            for i in range(ch * leaf, ti.min((ch + 1) * leaf, ps.n)):
                v = ps.c[i] + ps.slip[i]
                ok = ps.rho[i] > 0.0 and ps.w[i] > 0.0 and v == v and v < 1e30 and ps.p[i] == ps.p[i]
                if not ok and bad < 0:
                    bad = i
                if ok:
                    energy += self._energy(i)
                    best = ti.min(best, self.cfl * ps.h[i] / v)
                    best = ti.min(best, MAX_CHANGE * ps.w[i] / (ti.abs(ps.dw[i]) + 1e-30 * ps.w[i]))
                    best = ti.min(best, MAX_CHANGE * ps.m[i] / (ti.abs(ps.dm[i]) + 1e-30 * ps.m[i]))
                if ti.static(self.has_nl):
                    pairs += self.nl.count[i]
            self._part[ch] = ti.Vector([best, energy, ti.cast(pairs, float)])
            if bad >= 0:
                ti.atomic_min(self._bad[None], bad)
        for lv in ti.static(range(1, len(lev))):
            for b in range(lev[lv]):
                a0 = off[lv - 1] + b * blk
                acc = self._part[a0]
                for a in range(a0 + 1, off[lv - 1] + ti.min((b + 1) * blk, lev[lv - 1])):
                    u = self._part[a]
                    acc = ti.Vector([ti.min(acc[0], u[0]), acc[1] + u[1], acc[2] + u[2]])
                self._part[off[lv] + b] = acc
        for _ in range(1):
            top = self._part[ti.static(off[-1])]
            bad = self._bad[None]
            self.report[R_BAD] = -1 if bad == _I32_MAX else bad
            self.report[R_GHOSTS] = 0
            if ti.static(self.has_mirror):
                self.report[R_GHOSTS] = self.mirror.wanted[0]
            for k in ti.static(range(self.nst)):
                self.report[R_NL + k] = self.nl.status[k]
            device.put_float(self.report, self.r_dt, top[0], self.is64)
            device.put_float(self.report, self.r_energy, top[1], self.is64)
            device.put_float(self.report, self.r_pairs, top[2], self.is64)

    def stable_dt(self) -> tuple[float, int]:
        """(stable time step [s], index of the first invalid particle or -1): the step's report, read in
        one host read; the rest of it (energy, pairs, neighbour status, ghosts wanted) in :attr:`last`."""
        self._report()
        rec = backend.read(self.report)
        self.last = {"dt": device.get_float(rec, self.r_dt, self.is64), "bad": int(rec[R_BAD]),
                     "energy": device.get_float(rec, self.r_energy, self.is64),
                     "pairs": int(round(device.get_float(rec, self.r_pairs, self.is64))),
                     "ghosts": int(rec[R_GHOSTS]), "neighbors": np.array(rec[R_NL:R_NL + self.nst])}
        return self.last["dt"], self.last["bad"]

    def energy(self) -> float:
        """Total kinetic plus elastic energy [J] of the state of the last :meth:`stable_dt` call."""
        return self.last["energy"]
