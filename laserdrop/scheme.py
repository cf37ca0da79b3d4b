"""SPH-ALE right-hand side (Vila 1999; paper eqs 4-8) with a Lagrangian transport velocity.

For particle i with neighbours j (kernel W(r, h_ij), h_ij = (h_i + h_j)/2, grad_i W_ij = |W'| n_ij,
n_ij = (x_j - x_i)/|x_j - x_i|):

    dx_i/dt       = u0_i
    dw_i/dt       = w_i sum_j w_j (u0_j - u0_i) . grad_i W_ij
    d(w Phi)_i/dt = -w_i sum_j w_j 2 G_E(Phi_ij^L, Phi_ij^R) . grad_i W_ij,   Phi = (rho, rho u)

G_E . n is the flux through an interface moving with u0(x_ij) . n = (u0_i + u0_j)/2 . n of the 1D
Riemann problem along n: mass rho_E (u_E - u0).n, momentum rho_E u_E (u_E - u0).n + p_E n, with the
tangential velocity taken upwind of the mass flux.  rho_E in the mass flux is the donor (upwind)
state's density, and it is zero where either side is at the cut-off (cavitated liquid holds void:
the particles separate, no mass crosses), so a dilute particle is never drained below zero.
Each pair flux is computed with the lower particle index as the left state, so F_ji = -F_ij holds
bitwise and mass and momentum are conserved to the round-off of the sums.  Sums are gathered per
particle (no float atomics): results do not depend on thread scheduling.

Orders: ``godunov`` (piecewise-constant states) and ``muscl`` (MUSCL-Hancock, Toro ch. 14 adapted
to particles): kernel-gradient-corrected gradients of pressure and velocity, half-step predictor
(d rho/dt = -rho div u, p = p(rho), du/dt = -grad p / rho), limited linear extrapolation of p and u
to the pair midpoint (the limiter compares the extrapolated increment with half the particle
difference), density from the EoS linearised about the particle, Riemann solve.  Reconstructing p
rather than rho keeps pow() out of the pair loop (it stops LLVM vectorising it; DESIGN.md).
With MUSCL the transport velocity u0 is the half-step predicted velocity.
"""


import numpy as np
import taichi as ti

from .kernels import SUPPORT
from .limiters import LIMITERS
from .riemann import RIEMANN, sample

SMOOTHING = {"volume": "h = h_factor w^(1/dim), clipped to [h_min_ratio, h_max_ratio] h0",
             "fixed": "h = h0 (the set-up value) for the whole run"}
NCHUNK = 512  # chunks of the reductions (each a short serial loop: lavapipe stops loops > 65,535)


@ti.data_oriented
class SPHALE:
    """The scheme: wires particles, EoS, kernel, Riemann solver, limiter and neighbour list."""

    def __init__(self, particles, eos, kernel, neighbors, riemann: str = "acoustic",
                 limiter: str = "van_albada", order: str = "muscl", smoothing: str = "volume",
                 h_factor: float = 1.3, h_ratio: tuple[float, float] = (0.5, 1.5), cfl: float = 0.4):
        if riemann not in RIEMANN:
            raise KeyError(f"unknown Riemann solver {riemann!r}; choose one of {', '.join(RIEMANN)}")
        if limiter not in LIMITERS:
            raise KeyError(f"unknown limiter {limiter!r}; choose one of {', '.join(LIMITERS)}")
        if order not in ("godunov", "muscl"):
            raise KeyError(f"unknown order {order!r}; choose godunov or muscl")
        self.ps, self.eos, self.kernel, self.nl = particles, eos, kernel, neighbors
        self.riemann = RIEMANN[riemann]
        self.limiter = LIMITERS[limiter]
        if smoothing not in SMOOTHING:
            raise KeyError(f"unknown smoothing {smoothing!r}; choose one of {', '.join(SMOOTHING)}")
        self.muscl = order == "muscl"
        self.adapt_h = smoothing == "volume"
        self.h_factor = float(h_factor)
        self.h_min, self.h_max = float(h_ratio[0]), float(h_ratio[1])
        self.cfl_ref = float(cfl)  # the caller multiplies stable_dt() by it
        self.dim = particles.dim
        self.chunk = (particles.n + NCHUNK - 1) // NCHUNK
        self.chunk_dt = ti.field(float, shape=NCHUNK)
        self.chunk_bad = ti.field(ti.i32, shape=NCHUNK)

    # ---- per-particle passes -------------------------------------------------------------------
    @ti.func
    def _primitive(self, i):
        ps = self.ps
        rho = ps.m[i] / ps.w[i]
        ps.rho[i] = rho
        ps.u[i] = ps.mom[i] / ps.m[i]
        ps.p[i] = self.eos.pressure(rho)
        ps.c[i] = self.eos.sound_speed(rho)
        ps.rho_t[i] = rho
        ps.p_t[i] = ps.p[i]
        ps.u_t[i] = ps.u[i]

    @ti.kernel
    def primitives(self):
        """rho = m / w, u = mom / m, p(rho), c(rho); predicted values = current ones."""
        for i in range(self.ps.n):
            self._primitive(i)

    @ti.kernel
    def gradients(self, dt: float):
        """Corrected gradients of p and u, and the MUSCL-Hancock half-step predictor."""
        ps, nl = self.ps, self.nl
        for i in range(ps.n):
            a = ti.Matrix.zero(float, self.dim, self.dim)
            g_p = ti.Vector.zero(float, self.dim)
            g_u = ti.Matrix.zero(float, self.dim, self.dim)
            xi = ps.x[i]
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                d = ps.x[j] - xi
                r = d.norm()
                gw = -self.kernel.dw(r, 0.5 * (ps.h[i] + ps.h[j])) * ps.w[j] / r  # grad_i W = gw * d
                a += gw * d.outer_product(d)
                g_p += gw * (ps.p[j] - ps.p[i]) * d
                g_u += gw * (ps.u[j] - ps.u[i]).outer_product(d)
            # a is symmetric: a_kl = sum w_j (d_k d_l) |W'|/r; raw = a . grad  ->  grad = a^-1 raw
            det = a.determinant()
            if ti.abs(det) > 1e-3:  # a ~ identity for a full kernel; fall back to raw sums near voids
                inv = a.inverse()
                g_p = inv @ g_p
                g_u = g_u @ inv
            ps.grad_p[i] = g_p
            ps.grad_u[i] = g_u
            rho = ps.rho[i]
            rho_t = ti.max(rho - 0.5 * dt * rho * g_u.trace(), 0.5 * rho)
            ps.rho_t[i] = rho_t
            ps.p_t[i] = self.eos.pressure(rho_t)
            ps.u_t[i] = ps.u[i] - 0.5 * dt / rho * g_p

    @ti.func
    def _reconstruct(self, a, b, half):
        """State (rho, p, c, u) of particle ``a`` extrapolated to the midpoint towards ``b``.

        Pressure and velocity are reconstructed (limited); density follows from the linearised EoS
        about the particle, rho = rho_a + (p - p_a) / c_a^2, so the pair loop needs no pow calls.
        """
        ps = self.ps
        p = ps.p_t[a]
        u = ps.u_t[a]
        if ti.static(self.muscl):
            p += self.limiter(ps.grad_p[a].dot(half), 0.5 * (ps.p_t[b] - ps.p_t[a]))
            du = ps.grad_u[a] @ half
            for c in ti.static(range(self.dim)):
                u[c] += self.limiter(du[c], 0.5 * (ps.u_t[b][c] - ps.u_t[a][c]))
        c_a = ps.c[a]
        rho = ti.max(ps.rho_t[a] + (p - ps.p_t[a]) / (c_a * c_a), 0.5 * ps.rho_t[a])
        return ti.Vector([rho, p, c_a]), u

    @ti.kernel
    def fluxes(self):
        """dw/dt, dm/dt, d(mom)/dt of every particle (gathered over its neighbour list)."""
        ps, nl, eos = self.ps, self.nl, self.eos
        for i in range(ps.n):
            acc_w = 0.0
            acc_m = 0.0
            acc_mom = ti.Vector.zero(float, self.dim)
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                a, b, sgn = i, j, 1.0
                if j < i:
                    a, b, sgn = j, i, -1.0
                d = ps.x[b] - ps.x[a]
                r = d.norm()
                e = d / r
                coef = -self.kernel.dw(r, 0.5 * (ps.h[a] + ps.h[b])) * ps.w[j]  # w_j |grad W|
                s_l, u_l = self._reconstruct(a, b, 0.5 * d)
                s_r, u_r = self._reconstruct(b, a, -0.5 * d)
                rho_l, p_l, c_l = s_l[0], s_l[1], s_l[2]
                rho_r, p_r, c_r = s_r[0], s_r[1], s_r[2]
                un_l = u_l.dot(e)
                un_r = u_r.dot(e)
                s = 0.5 * (ps.u_t[a] + ps.u_t[b]).dot(e)
                star = self.riemann(eos, rho_l, un_l, p_l, c_l, rho_r, un_r, p_r, c_r)
                st = sample(star, s, rho_l, un_l, p_l, rho_r, un_r, p_r)
                # mass flux with the donor (upwind) density: a particle never gives away more than it
                # holds per unit volume (positivity of rho in cavitated, dilute regions)
                mf = (st[1] - s) * (rho_l if st[1] >= s else rho_r)
                if ti.min(p_l, p_r) <= eos.p_floor:
                    mf = 0.0  # a cavitated side holds void: no mass crosses, the particles only separate
                ut = u_r - un_r * e
                if mf >= 0.0:
                    ut = u_l - un_l * e
                flux_mom = mf * (st[1] * e + ut) + st[2] * e
                acc_m += -2.0 * coef * sgn * mf
                acc_mom += -2.0 * coef * sgn * flux_mom
                acc_w += coef * sgn * (ps.u_t[j] - ps.u_t[i]).dot(e)
            ps.dw[i] = ps.w[i] * acc_w
            ps.dm[i] = ps.w[i] * acc_m
            ps.dmom[i] = ps.w[i] * acc_mom

    @ti.kernel
    def update(self, dt: float):
        """Forward-Euler update of x, w, m, mom with the transport velocity; new primitives."""
        ps = self.ps
        for i in range(ps.n):
            ps.x[i] += dt * ps.u_t[i]
            ps.w[i] += dt * ps.dw[i]
            ps.m[i] += dt * ps.dm[i]
            ps.mom[i] += dt * ps.dmom[i]
            if ti.static(self.adapt_h):
                h = self.h_factor * ti.pow(ps.w[i], 1.0 / self.dim)
                h = ti.min(ti.max(h, self.h_min * ps.h0[i]), self.h_max * ps.h0[i])
                ps.h[i] = h
                ps.support[i] = SUPPORT * h
            self._primitive(i)

    @ti.kernel
    def _chunk_dt(self):
        """Per chunk: min h / (c + |u|) and the first invalid particle (NaN, rho <= 0, w <= 0)."""
        ps = self.ps
        for ch in range(NCHUNK):
            best = 1e30
            bad = -1
            for i in range(ch * self.chunk, ti.min((ch + 1) * self.chunk, ps.n)):
                v = ps.c[i] + ps.u[i].norm()
                ok = ps.rho[i] > 0.0 and ps.w[i] > 0.0 and v == v and v < 1e30 and ps.p[i] == ps.p[i]
                if not ok and bad < 0:
                    bad = i
                if ok:
                    best = ti.min(best, ps.h[i] / v)
                    # and no particle may lose more than a quarter of its volume or mass in a step
                    # (rates of the last step; CFL number applied by the caller)
                    best = ti.min(best, 0.25 / self.cfl_ref * ps.w[i] / (ti.abs(ps.dw[i]) + 1e-30 * ps.w[i]))
                    best = ti.min(best, 0.25 / self.cfl_ref * ps.m[i] / (ti.abs(ps.dm[i]) + 1e-30 * ps.m[i]))
            self.chunk_dt[ch] = best
            self.chunk_bad[ch] = bad

    def stable_dt(self) -> tuple[float, int]:
        """(min over particles of h / (c + |u|) [s], index of an invalid particle or -1).

        Also limited so that, at the caller's CFL number, no particle changes its volume or mass by
        more than a quarter in one step (rates of the last step): cavitated liquid has a tiny sound
        speed, so the acoustic CFL alone does not bound its volume change.
        """
        self._chunk_dt()
        dts = self.chunk_dt.to_numpy()
        bad = self.chunk_bad.to_numpy()
        b = bad[bad >= 0]
        return float(dts.min()), int(b[0]) if b.size else -1

    def rhs(self, dt: float) -> None:
        """All passes of one step before the update: neighbours, gradients, fluxes."""
        self.nl.build(self.ps.x, self.ps.support, self.ps.n)
        if self.muscl:
            self.gradients(dt)
        self.fluxes()

    def step(self, dt: float) -> None:
        self.rhs(dt)
        self.update(dt)


def totals(fields: dict[str, np.ndarray]) -> dict[str, float | list[float]]:
    """Total mass [kg], momentum [kg m/s] and momentum scale sum |m u| from output fields."""
    m = fields["mass"]
    mom = fields["momentum"]
    return {"mass": float(m.sum()), "momentum": [float(v) for v in mom.sum(axis=0)],
            "momentum_scale": float(np.linalg.norm(mom, axis=1).sum())}
