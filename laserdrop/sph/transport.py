"""The quasi-Lagrangian transport velocity and the volume terms that keep torn liquid honest.

Why (measured on the +-50 m/s two-rarefaction tube at p_cut = -1.9 GPa): with the Lagrangian
transport velocity u0 = u the pressure flux of a uniform p is -2 w_i p sum_j w_j grad_i W_ij, not zero
next to a gap (the zeroth-order kernel error); under tension (p < 0) it pulls the particles on both
sides of a gap away from it (-1.67e7 against the Riemann dissipation's +1.32e7 at 50 ns), and the
mass flux of the Riemann solver, which moves mass into the low-pressure particles (m/m0 1.04),
removes the density deficit that would pull them back: the gap grows (1.19, 1.41, 2.11, 3.98
spacings at 50, 100, 150, 200 ns).  Three remedies, each switched by a scheme key:

* ``shift``, ``shift_xsph``: u0 = u_half + du with (Fickian shifting, Lind et al. 2012, in the ALE form
  of Oger et al. 2016, plus an XSPH-type smoothing)

      du_i = -shift h_i c_i sum_j w_j grad_i W_ij + (shift_xsph / dim) sum_j w_j |W'_ij| r_ij (u_j - u_i),

  which moves particles down the gradient of the Shepard sum and keeps sum_j w_j grad_i W_ij near zero;
  gated off (continuously, so that mirror symmetry survives) next to free surfaces, at the edge of
  cavitated liquid and below a round-off dead band, capped at 0.1 c.  It acts in compression too: on
  a +-25% jittered 10 GPa tube it brings the L1 density error from 6.6x to 1.4x that of the regular
  tube (with shifting gated off above 0.1 B).  The
  fluxes are taken relative to u0 (the ALE terms), so mass and momentum stay conserved to round-off.
* ``volume_rate = "normalised"``: inside the liquid dw/dt is divided by
  lam_i = sum_j w_j (x_j - x_i) . grad_i W_ij / dim (1 for a consistent, full kernel; 1/2 at a free
  surface), so volumes that exceed what the spacing implies no longer feed their own growth.
* ``void_wall_clip``: a free-surface particle (a void wall) keeps at most the volume m / rho(p_cut):
  torn liquid holds its void between particles, not inside them.
Every gate and threshold below was measured (docs/method.md, "Held tension").
"""

import taichi as ti

SHIFT_MAX = 0.1  # |du| <= SHIFT_MAX c
# dead band of the Fickian part: |h grad(Gamma)| below it is round-off of the positions (f32: ~1e-5),
# not disorder; shifting on it would only make the run depend on the rounding of the backend
SHIFT_DEADBAND = 1e-4
SHIFT_CAV_RAMP = 1e-3  # a particle counts as cavitated from p_floor + SHIFT_CAV_RAMP B down (linear)
# a void wall (VOID_WALL[1] <= lam <= VOID_WALL[2]) keeps at most the volume m / rho(p_cut), linear to
# nothing at lam = VOID_WALL[3] and at lam = VOID_WALL[0] (fragments with a nearly empty kernel are left
# alone: at liquid density their sound speed would set the time step of the whole run)
VOID_WALL = (0.2, 0.3, 0.65, 0.75)
# below SHIFT_SURFACE[0] a particle counts as a free-surface (or void-wall) particle, above [1] as inside
SHIFT_SURFACE = (0.75, 0.85)
VOLUME_RATES = ("normalised", "sph")


@ti.data_oriented
class Transport:
    """Shifting velocity, free-surface detection, volume-rate normalisation and the void-wall clip."""

    def __init__(self, particles, eos, neighbors, shift: float = 1.0, shift_xsph: float = 1.0,
                 volume_rate: str = "normalised", void_wall_clip: bool = True):
        if not (shift >= 0.0 and shift_xsph >= 0.0):
            raise ValueError(f"shift={shift} and shift_xsph={shift_xsph} must be >= 0")
        if volume_rate not in VOLUME_RATES:
            raise KeyError(f"unknown volume_rate {volume_rate!r}; choose one of {', '.join(VOLUME_RATES)}")
        self.ps, self.eos, self.nl = particles, eos, neighbors
        self.dim = particles.dim
        self.shift, self.xsph = float(shift), float(shift_xsph)
        self.shifting = self.shift > 0.0 or self.xsph > 0.0
        self.normalise_dw = volume_rate == "normalised"
        # without a finite cut-off (p_floor = -B) there is nothing to clip to; a hair below the cut-off
        # density, so that a clipped particle is unambiguously cavitated (at exactly rho(p_cut) round-off
        # would decide the mass-flux rule and break mirror symmetry)
        self.clip = bool(void_wall_clip) and eos.p_floor > -eos.B
        self.rho_cut = (1.0 - 1e-6) * float(eos.model.density(eos.p_floor)) if self.clip else 0.0
        self.cav_ramp = SHIFT_CAV_RAMP * eos.B

    @ti.func
    def cavitated(self, p):
        """1 at the cut-off, 0 from p_floor + SHIFT_CAV_RAMP B up (linear between): continuous in p."""
        return ti.min(ti.max((self.eos.p_floor + self.cav_ramp - p) / self.cav_ramp, 0.0), 1.0)

    @ti.func
    def surface(self, lam):
        """1 for a free-surface particle (lam below SHIFT_SURFACE[0]), 0 inside (above [1])."""
        return ti.min(ti.max((SHIFT_SURFACE[1] - lam) / (SHIFT_SURFACE[1] - SHIFT_SURFACE[0]), 0.0), 1.0)

    @ti.func
    def shift_velocity(self, i, a, g_c, u_x, cav):
        """Store lam_i and the gated shifting velocity du_i (in u0, completed by :meth:`complete`).

        ``a`` = sum_j w_j |W'|/r d d^T, ``g_c`` = sum_j w_j grad_i W_ij, ``u_x`` = sum_j w_j |W'| r (u_j - u_i),
        ``cav`` = cavitated-ness summed over i and its neighbours."""
        ps = self.ps
        ps.lam[i] = a.trace() / self.dim
        g = ps.h[i] * g_c
        n_g = g.norm()
        g *= ti.max(1.0 - SHIFT_DEADBAND / ti.max(n_g, 1e-30), 0.0)  # soft threshold
        du = (self.xsph / self.dim) * u_x - self.shift * ps.c[i] * g
        # none at the edge of cavitated liquid (a neighbourhood holding both cavitated and liquid
        # particles): there the liquid tears or closes by its own dynamics, and shifting would diffuse
        # the void into the liquid; inside cavitated liquid (uniform p_cut) it keeps the particles from
        # clumping just as in the liquid
        liq = self.nl.count[i] + 1.0 - cav
        du *= 1.0 - ti.min(ti.max(ti.min(cav, liq), 0.0), 1.0)
        n_du = du.norm()
        cap = SHIFT_MAX * ps.c[i]
        if n_du > cap:
            du *= cap / n_du
        ps.u0[i] = du

    @ti.kernel
    def complete(self):
        """u0 = u_half + s du with s = 0 when a neighbour (or i) sits at a free surface, 1 when all are
        inside, s = max(1 - sum of the surface ramps, 0) between: next to a free surface the gradient
        of the Shepard sum is the truncated kernel, not disorder, and shifting along it would crowd the
        surface."""
        ps, nl = self.ps, self.nl
        for i in range(ps.n):
            n_s = self.surface(ps.lam[i])  # a sum, which vectorises (a min does not)
            for k in range(nl.count[i]):
                n_s += self.surface(ps.lam[nl.nbr[i, k]])
            du = ti.max(1.0 - n_s, 0.0) * ps.u0[i]
            ps.du[i] = du
            ps.u0[i] = ps.u_half[i] + du

    @ti.func
    def volume_rate(self, acc_w, acc_s, lam):
        """The relative volume rate: the flow part ``acc_w`` = sum_j w_j (u_j - u_i) . grad_i W_ij (divided
        by lam inside the liquid with ``volume_rate = normalised``) plus the shifting part ``acc_s`` =
        sum_j w_j (du_i + du_j) . grad_i W_ij.  The shifting part has the form of the ALE mass flux of the
        shifting velocity, rho sum_j w_j (du_i + du_j) . grad_i W_ij, so that shifting a uniform liquid
        changes masses and volumes alike and leaves its density alone (with the difference form it would
        change the density by 2 rho du_i . sum_j w_j grad_i W_ij: an irregular particle set at rest, like
        the pseudo-grid, went to the cut-off pressure in 40 steps)."""
        out = acc_w
        if ti.static(self.normalise_dw):
            f = self.inside(lam)
            out = acc_w / ((1.0 - f) + f * lam)
        return out + acc_s

    @ti.func
    def inside(self, lam):
        """1 inside the liquid (lam above SHIFT_SURFACE[1]), 0 at a free surface (below [0]), linear between."""
        return ti.min(ti.max((lam - SHIFT_SURFACE[0]) / (SHIFT_SURFACE[1] - SHIFT_SURFACE[0]), 0.0), 1.0)

    @ti.func
    def clip_void_wall(self, i):
        """A void wall (free-surface particle, lam of this step's fluxes) holds at most the volume of its
        mass at the cut-off density: the void is the space between particles; counted again inside the
        particle it would pull the wall back with p_cut."""
        ps = self.ps
        lam = ps.lam[i]
        f = ti.min(ti.max((VOID_WALL[3] - lam) / (VOID_WALL[3] - VOID_WALL[2]), 0.0), 1.0)
        f *= ti.min(ti.max((lam - VOID_WALL[0]) / (VOID_WALL[1] - VOID_WALL[0]), 0.0), 1.0)
        cut = f * ti.max(ps.w[i] - ps.m[i] / self.rho_cut, 0.0)
        ps.w[i] -= cut
        if cut > 0.0:
            ps.dw[i] *= 1.0 - f  # the clip, not the rate, sets this volume (the stable step's limit)
