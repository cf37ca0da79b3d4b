"""SPH-ALE right-hand side (Vila 1999; paper eqs 4-8) with a quasi-Lagrangian transport velocity.

For particle i with neighbours j (kernel W(r, h_ij), h_ij = (h_i + h_j)/2, grad_i W_ij = |W'| n_ij,
n_ij = (x_j - x_i)/|x_j - x_i|):

    dx_i/dt       = u0_i
    dw_i/dt       = w_i sum_j w_j (u0_j - u0_i) . grad_i W_ij   [/ lam_i inside the liquid]
    d(w Phi)_i/dt = -w_i sum_j w_j 2 G_E(Phi_ij^L, Phi_ij^R) . grad_i W_ij,   Phi = (rho, rho u)

G_E . n is the flux through an interface moving with u0(x_ij) . n = (u0_i + u0_j)/2 . n of the 1D
Riemann problem along n: mass rho_E (u_E - u0).n, momentum rho_E u_E (u_E - u0).n + p_E n, with the
tangential velocity taken upwind of the mass flux.  rho_E in the mass flux is the donor (upwind)
state's density, and it is zero where either particle is at the cut-off (cavitated liquid holds void:
the particles separate, no mass crosses), so a dilute particle is never drained: only liquid (density
above rho(p_cut)) gives mass away, at a face density bounded by the two particles' densities.
Each pair flux is computed with the lower particle index as the left state, so F_ji = -F_ij holds
bitwise and mass and momentum are conserved to the round-off of the sums.  Sums are gathered per
particle (no float atomics): results do not depend on thread scheduling.

Orders: ``godunov`` (piecewise-constant states) and ``muscl`` (MUSCL-Hancock, Toro ch. 14 adapted
to particles): kernel-gradient-corrected gradients of pressure and velocity, half-step predictor
(d rho/dt = -rho div u, p = p(rho), du/dt = -grad p / rho), limited linear extrapolation of p and u
to the pair midpoint (the limiter compares the extrapolated increment with half the particle
difference), density from the EoS linearised about the particle and kept between the two particles'
densities, Riemann solve.  Reconstructing p
rather than rho keeps pow() out of the pair loop (a libm call there stops LLVM vectorising it, an
order of magnitude on cpu).
The transport velocity u0 is the half-step predicted velocity plus the shifting velocity of
:mod:`laserdrop.sph.transport` (which also says why: without it liquid under tension tears).  The
time update (positions, volumes, smoothing length, stable time step) is in
:mod:`laserdrop.sph.integrator`.

Axisymmetric (``ps.axisymmetric``, :mod:`laserdrop.sph.axisymmetric`): the kernel sums are weighted by
the particles' meridional areas, the mass and momentum fluxes by the pairs' mid-radii (times 2 pi A_i),
with the hoop source in the radial momentum and u_r / r in the volume rate and the predictor.

Mirror planes (:mod:`laserdrop.sph.mirror`): the ghosts are chosen and filled before the neighbour
list and refreshed after every pass whose results neighbours read (gradients, shifting velocity);
pairs are then ordered by the mirror's key instead of the index, so that a pair through a plane is
evaluated as the mirror image of its partner pair.
"""

import taichi as ti

from . import axisymmetric as rz
from .limiters import LIMITERS
from .riemann import RIEMANN, interface_state
from .transport import Transport

ORDERS = ("godunov", "muscl")
# two particles at one position (r = 0: seen in f32, where a 1D tube's disordered free end put two
# particles on the same float) interact with nothing: the kernel gradient is 0 there, and 1 / max(r,
# R_TINY) keeps 0 / 0 out of it; every real distance is far above it (a normal number in f32 too)
R_TINY = 1e-30


@ti.data_oriented
class SPHALE:
    """The right-hand side: wires particles, EoS, kernel, Riemann solver, limiter and neighbour list."""

    def __init__(self, particles, eos, kernel, neighbors, riemann: str = "adaptive",
                 limiter: str = "van_albada", order: str = "muscl", transport: Transport | None = None,
                 mirror=None):
        if riemann not in RIEMANN:
            raise KeyError(f"unknown Riemann solver {riemann!r}; choose one of {', '.join(RIEMANN)}")
        if limiter not in LIMITERS:
            raise KeyError(f"unknown limiter {limiter!r}; choose one of {', '.join(LIMITERS)}")
        if order not in ORDERS:
            raise KeyError(f"unknown order {order!r}; choose one of {', '.join(ORDERS)}")
        self.ps, self.eos, self.kernel, self.nl = particles, eos, kernel, neighbors
        self.riemann = RIEMANN[riemann]
        self.limiter = LIMITERS[limiter]
        self.muscl = order == "muscl"
        self.dim = particles.dim
        self.transport = transport if transport is not None else Transport(particles, eos, neighbors, 0.0, 0.0, "sph",
                                                                           False)
        self.shifting = self.transport.shifting
        self.mirror = mirror  # a laserdrop.sph.mirror.Mirror, or None
        self.mirrored = mirror is not None
        self.axisym = particles.axisymmetric

    @ti.kernel
    def primitives(self):
        """rho = m / w, u = mom / m, p(rho), c(rho); half-step values = current ones."""
        for i in range(self.ps.n):
            self.ps.derive(i, self.eos)

    @ti.kernel
    def gradients(self, dt: float):
        """Corrected gradients of p and u and the MUSCL-Hancock half-step predictor; with shifting also
        the sums of the shifting velocity (:meth:`laserdrop.sph.transport.Transport.shift_velocity`)."""
        ps, nl, tr = self.ps, self.nl, self.transport
        for i in range(ps.n):
            a = ti.Matrix.zero(float, self.dim, self.dim)
            g_p = ti.Vector.zero(float, self.dim)
            g_u = ti.Matrix.zero(float, self.dim, self.dim)
            g_c = ti.Vector.zero(float, self.dim)  # sum_j w_j grad_i W_ij = grad of the Shepard sum
            u_x = ti.Vector.zero(float, self.dim)  # sum_j w_j |W'_ij| r_ij (u_j - u_i)
            cav = tr.cavitated(ps.p[i])  # cavitated-ness summed over i and its neighbours
            xi = ps.x[i]
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                d = ps.x[j] - xi
                r = d.norm()
                # grad_i W = gw * d; r > 0 in every real case, and a coincident pair (r = 0: dw = 0) gives 0
                gw = -self.kernel.dw(r, 0.5 * (ps.h[i] + ps.h[j])) * ps.area[j] / ti.max(r, R_TINY)
                a += gw * d.outer_product(d)
                if ti.static(self.muscl):
                    g_p += gw * (ps.p[j] - ps.p[i]) * d
                    g_u += gw * (ps.u[j] - ps.u[i]).outer_product(d)
                if ti.static(self.shifting):  # sums, not min/max: a float min/max reduction stops
                    g_c += gw * d                # LLVM vectorising the loop (5x slower)
                    cav += tr.cavitated(ps.p[j])
                    if ti.static(tr.xsph > 0.0):
                        u_x += (gw * r * r) * (ps.u[j] - ps.u[i])
            if ti.static(self.muscl):
                # a is symmetric: a_kl = sum w_j (d_k d_l) |W'|/r; raw = a . grad  ->  grad = a^-1 raw
                det = a.determinant()
                if ti.abs(det) > 1e-3:  # a ~ identity for a full kernel; fall back to raw sums near voids
                    inv = a.inverse()
                    g_p = inv @ g_p
                    g_u = g_u @ inv
                ps.grad_p[i] = g_p
                ps.grad_u[i] = g_u
                rho = ps.rho[i]
                div = g_u.trace()
                if ti.static(self.axisym):  # the 3D divergence of a ring (not of a fragment: the flux pass)
                    div += (1.0 - rz.fragment(a.trace() / self.dim)) * ps.u[i][0] / ti.max(xi[0], rz.R_AXIS)
                rho_half = ti.max(rho - 0.5 * dt * rho * div, 0.5 * rho)
                ps.rho_half[i] = rho_half
                ps.p_half[i] = self.eos.pressure(rho_half)
                ps.u_half[i] = ps.u[i] - 0.5 * dt / rho * g_p
                ps.u0[i] = ps.u_half[i]  # the transport velocity without shifting
            if ti.static(self.shifting):
                tr.shift_velocity(i, a, g_c, u_x, cav)

    @ti.func
    def _reconstruct(self, half, p_a, u_a, rho_a, c_a, gp_a, gu_a, p_b, u_b, rho_b):
        """State (rho, p, c, u) of particle ``a`` extrapolated to the midpoint towards ``b`` (from the
        particles' half-step values ``p, u, rho`` and a's sound speed and gradients).

        Pressure and velocity are reconstructed (limited); density follows from the linearised EoS
        about the particle, rho = rho_a + (p - p_a) / c_a^2, so the pair loop needs no pow calls.
        """
        p = p_a
        u = u_a
        if ti.static(self.muscl):
            p += self.limiter(gp_a.dot(half), 0.5 * (p_b - p_a))
            du = gu_a @ half
            for c in ti.static(range(self.dim)):
                u[c] += self.limiter(du[c], 0.5 * (u_b[c] - u_a[c]))
        rho = rho_a + (p - p_a) / (c_a * c_a)
        # bounded by the two particles' densities: at the cut-off c_a is the Tait sound speed of dilute
        # liquid (~1 m/s), and a pressure lifted towards a liquid neighbour would give ~1e4 rho0
        rho = ti.min(ti.max(rho, ti.min(rho_a, rho_b)), ti.max(rho_a, rho_b))
        return ti.Vector([rho, p, c_a]), u

    @ti.func
    def _grads(self, i):
        """(grad p, grad u) of particle i with MUSCL, zeros for Godunov (not read)."""
        gp = ti.Vector.zero(float, self.dim)
        gu = ti.Matrix.zero(float, self.dim, self.dim)
        if ti.static(self.muscl):
            gp = self.ps.grad_p[i]
            gu = self.ps.grad_u[i]
        return gp, gu

    @ti.kernel
    def fluxes(self):
        """dw/dt, dm/dt, d(mom)/dt of every particle (gathered over its neighbour list).

        Each pair is evaluated with the lower index (with mirror planes: the lower mirror key) as the
        left state, so F_ji = -F_ij bitwise (tests/sph/test_scheme.py).  The values of i are loaded once
        per particle and those of j once per pair; each side is reconstructed towards the other and only
        the two reconstructed states are ordered (ordering the inputs instead would swap every gradient)."""
        ps, nl, eos = self.ps, self.nl, self.eos
        for i in range(ps.n):
            acc_w = 0.0
            acc_s = 0.0
            acc_l = 0.0
            acc_m = 0.0
            acc_rr = 0.0  # axisymmetric: sum_j A_j (x_j - x_i)_r (grad_i W_ij)_r, the hoop source's factor
            acc_mom = ti.Vector.zero(float, self.dim)
            x_i, h_i, p_i, pc_i = ps.x[i], ps.h[i], ps.p_half[i], ps.p[i]
            u_i, rho_i, c_i, u0_i = ps.u_half[i], ps.rho_half[i], ps.c[i], ps.u0[i]
            gp_i, gu_i = self._grads(i)
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                x_j, h_j, p_j, pc_j = ps.x[j], ps.h[j], ps.p_half[j], ps.p[j]
                u_j, rho_j, c_j, u0_j = ps.u_half[j], ps.rho_half[j], ps.c[j], ps.u0[j]
                gp_j, gu_j = self._grads(j)
                swap = j < i
                if ti.static(self.mirrored):
                    swap = self.mirror.key[j] < self.mirror.key[i]
                sgn = -1.0 if swap else 1.0
                d_ij = x_j - x_i  # with swap, d = x_i - x_j = -d_ij bitwise (so are r, e and the midpoint)
                d = ti.select(swap, -d_ij, d_ij)
                r = d.norm()
                e = d / ti.max(r, R_TINY)  # a coincident pair: e = 0 and coef = 0, no flux
                coef = -self.kernel.dw(r, 0.5 * (h_i + h_j)) * ps.area[j]  # w_j |grad W| (sums commute bitwise)
                # each side extrapolated towards the other, then ordered: a (left) is the lower index
                s_i, v_i = self._reconstruct(0.5 * d_ij, p_i, u_i, rho_i, c_i, gp_i, gu_i, p_j, u_j, rho_j)
                s_j, v_j = self._reconstruct(-0.5 * d_ij, p_j, u_j, rho_j, c_j, gp_j, gu_j, p_i, u_i, rho_i)
                s_l, s_r = ti.select(swap, s_j, s_i), ti.select(swap, s_i, s_j)
                u_l, u_r = ti.select(swap, v_j, v_i), ti.select(swap, v_i, v_j)
                rho_l, p_l, c_l = s_l[0], s_l[1], s_l[2]
                rho_r, p_r, c_r = s_r[0], s_r[1], s_r[2]
                un_l = u_l.dot(e)
                un_r = u_r.dot(e)
                # the interface moves with the transport velocity
                s = 0.5 * (u0_i + u0_j).dot(e)
                star = self.riemann(eos, rho_l, un_l, p_l, c_l, rho_r, un_r, p_r, c_r)
                st = interface_state(star, s, rho_l, un_l, p_l, rho_r, un_r, p_r)
                # mass flux with the donor (upwind) face density (positivity of rho in dilute regions)
                mf = (st[1] - s) * (rho_l if st[1] >= s else rho_r)
                # a cavitated particle holds void: no mass crosses, the particles only separate.  Tested
                # on the particles, not on the faces: the limiter lifts a cavitated particle's face
                # pressure above the cut-off towards a liquid neighbour (which drained it to negative
                # mass at the finer preset), and a face test at a cavity wall that is still liquid
                # stops its own mass flux (the -50 MPa cavity 14% too narrow at 250 ns)
                if ti.min(pc_i, pc_j) <= eos.p_floor:
                    mf = 0.0
                ut = u_r - un_r * e
                if mf >= 0.0:
                    ut = u_l - un_l * e
                flux_mom = mf * (st[1] * e + ut) + st[2] * e
                if ti.static(self.axisym):  # ring faces: the symmetric and the signed mid-radius
                    r_sym, r_sgn = rz.ring_weights(x_i, x_j)
                    acc_m += -2.0 * coef * sgn * mf * r_sym
                    fm = -2.0 * coef * sgn * flux_mom
                    own = j >= ps.n and x_j[0] == -x_i[0] and x_j[1] == x_i[1]  # i's own image across the axis
                    fm[0] *= r_sym if own else r_sgn
                    fm[1] *= r_sym
                    acc_mom += fm
                    if ti.static(self.shifting):
                        acc_s += coef * sgn * (ps.du[j] + ps.du[i]).dot(e) * r_sym
                    if not own:
                        acc_rr += coef * r * e[0] * e[0]
                else:
                    acc_m += -2.0 * coef * sgn * mf
                    acc_mom += -2.0 * coef * sgn * flux_mom
                    if ti.static(self.shifting):
                        acc_s += coef * sgn * (ps.du[j] + ps.du[i]).dot(e)
                acc_w += coef * sgn * (u_j - u_i).dot(e)
                acc_l += coef * r
            lam = acc_l / self.dim
            ps.lam[i] = lam
            if ti.static(self.axisym):
                r_i = ti.max(x_i[0], rz.R_AXIS)
                g = ps.w[i] / r_i  # 2 pi A_i
                # the hoop source 2 pi A_i p_i: with the kernel's own moment inside the liquid and next to
                # the axis (where the pressure flux carries it), exact at a free surface away from the axis
                # (where the ring's exact hoop stretch u_r / r would otherwise change its energy with no work
                # done); neither the source nor the stretch on a fragment (an unresolved torus keeps its volume)
                f = ti.max(self.transport.inside(lam), rz.near_axis(x_i[0], h_i))
                q = 1.0 - rz.fragment(lam)
                acc_mom[0] += q * p_i * ((1.0 - f) + f * acc_rr)
                ps.dw[i] = ps.w[i] * (self.transport.volume_rate(acc_w, acc_s / r_i, lam) + q * u_i[0] / r_i)
                ps.dm[i] = g * acc_m
                ps.dmom[i] = g * acc_mom
            else:
                ps.dw[i] = ps.w[i] * self.transport.volume_rate(acc_w, acc_s, lam)
                ps.dm[i] = ps.w[i] * acc_m
                ps.dmom[i] = ps.w[i] * acc_mom

    def rhs(self, dt: float) -> None:
        """All passes of one step before the update: (mirror ghosts,) neighbours, gradients (and the
        shifting sums), the transport velocity, fluxes."""
        mirror = self.mirror
        n_all = self.ps.n if mirror is None else mirror.select()
        self.nl.build(self.ps.x, self.ps.support, n_all, self.ps.n)
        self.passes(dt)

    def passes(self, dt: float) -> None:
        """The passes of :meth:`rhs` after the ghosts and the neighbour list (already built: the time
        loop builds them on the device before the step's one host read, app/simulation.py)."""
        mirror = self.mirror
        if self.muscl or self.shifting:
            self.gradients(dt)
            if mirror is not None:
                mirror.refresh()
        if self.shifting:
            self.transport.complete()
            if mirror is not None:
                mirror.refresh()
        self.fluxes()
