"""Time update of the SPH-ALE state and the stable time step.

Forward Euler with the transport velocity u0 (the half-step predicted velocity with MUSCL-Hancock,
which makes the update second order in time for the fluxes, plus the shifting velocity):

    x += dt u0,   w += dt dw/dt,   m += dt dm/dt,   mom += dt dmom/dt,   then the primitives
    (a void-wall particle's volume clipped to m / rho(p_cut), see transport.py).

Smoothing length (``smoothing``): ``volume`` h = h_factor w^(1/dim), clipped to [h_min_ratio,
h_max_ratio] h0 (keeps h/dx fixed as particles compress or stretch); ``fixed`` h = h0.

Stable step: dt = min over particles of cfl h / (c + |u - u0|), the ALE Courant condition: the
particles move with the transport velocity u0, so waves cross them at (u - u0) +- c, and the step does
not depend on the frame (a droplet flying at 500 m/s takes the steps of one at rest).  |u - u0| is
the slip of the last step (its u0 against the velocity it ended with; 0 at the start).  With c + |u|
the 1600 m/s ablated layer set the droplet's step: the default droplet took 398 steps to 70 ns, with
c + |u - u0| it takes 324 (without frames; README, Speed).
And no particle may change its volume or mass by more than a quarter in one step (rates of the last
step): cavitated liquid has a tiny sound speed, so the acoustic CFL alone does not bound its volume
change.  The same pass finds the first invalid particle (NaN, infinite, rho <= 0 or w <= 0) for
the watchdog (:mod:`laserdrop.sph.checks`).
"""

import taichi as ti

from .kernels import SUPPORT

SMOOTHING = {"volume": "h = h_factor w^(1/dim), clipped to [h_min_ratio, h_max_ratio] h0",
             "fixed": "h = h0 (the set-up value) for the whole run"}
NCHUNK = 512  # chunks of the reductions (each a short serial loop: lavapipe stops loops > 65,535)
MAX_CHANGE = 0.25  # largest relative change of a particle's volume or mass in one step


@ti.data_oriented
class Integrator:
    """Forward-Euler update and CFL time step of one particle set."""

    def __init__(self, particles, eos, cfl: float, smoothing: str = "volume", h_factor: float = 1.3,
                 h_ratio: tuple[float, float] = (0.5, 1.5), transport=None):
        if smoothing not in SMOOTHING:
            raise KeyError(f"unknown smoothing {smoothing!r}; choose one of {', '.join(SMOOTHING)}")
        self.ps, self.eos, self.transport = particles, eos, transport
        self.clip = transport is not None and transport.clip
        self.cfl = float(cfl)
        self.adapt_h = smoothing == "volume"
        self.h_factor = float(h_factor)
        self.h_min, self.h_max = float(h_ratio[0]), float(h_ratio[1])
        self.dim = particles.dim
        self.chunk = (particles.n + NCHUNK - 1) // NCHUNK
        self.chunk_dt = ti.field(float, shape=NCHUNK)
        self.chunk_bad = ti.field(ti.i32, shape=NCHUNK)
        self.chunk_energy = ti.field(float, shape=NCHUNK)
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
            ps.slip[i] = (ps.u0[i] - ps.mom[i] / ps.m[i]).norm()  # before derive() resets u0
            if ti.static(self.adapt_h):
                h = self.h_factor * ti.pow(ps.w[i], 1.0 / self.dim)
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
    def _chunk_dt(self):
        """Per chunk: the stable step, the first invalid particle (NaN, rho <= 0, w <= 0), the energy."""
        ps = self.ps
        for ch in range(NCHUNK):
            best = 1e30
            bad = -1
            energy = 0.0
            for i in range(ch * self.chunk, ti.min((ch + 1) * self.chunk, ps.n)):
                v = ps.c[i] + ps.slip[i]
                ok = ps.rho[i] > 0.0 and ps.w[i] > 0.0 and v == v and v < 1e30 and ps.p[i] == ps.p[i]
                if not ok and bad < 0:
                    bad = i
                if ok:
                    energy += self._energy(i)
                    best = ti.min(best, self.cfl * ps.h[i] / v)
                    best = ti.min(best, MAX_CHANGE * ps.w[i] / (ti.abs(ps.dw[i]) + 1e-30 * ps.w[i]))
                    best = ti.min(best, MAX_CHANGE * ps.m[i] / (ti.abs(ps.dm[i]) + 1e-30 * ps.m[i]))
            self.chunk_dt[ch] = best
            self.chunk_bad[ch] = bad
            self.chunk_energy[ch] = energy

    def energy(self) -> float:
        """Total kinetic plus elastic energy [J] of the state of the last :meth:`stable_dt` call."""
        return float(self.chunk_energy.to_numpy().astype("float64").sum())

    def stable_dt(self) -> tuple[float, int]:
        """(stable time step [s], index of the first invalid particle or -1); also sums the energy."""
        self._chunk_dt()
        dts = self.chunk_dt.to_numpy()
        bad = self.chunk_bad.to_numpy()
        b = bad[bad >= 0]
        return float(dts.min()), int(b[0]) if b.size else -1
