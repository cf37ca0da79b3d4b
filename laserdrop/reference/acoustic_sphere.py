"""Linear acoustics of a liquid sphere with a free surface: the weak-load droplet by modal expansion.

numpy / scipy, float64, SI units, no Taichi.  A sphere of radius R, sound speed c0, density rho0,
free surface p = 0 at r = R, at rest at t = 0 with an axisymmetric initial pressure p0(r, theta):

    p_tt = c0^2 lap p,   p(R, theta, t) = 0,   p(., 0) = p0,   p_t(., 0) = 0  (u = 0: p_t = -rho0 c0^2 div u),

    p(r, theta, t) = sum_{l, k} a_lk S_lk j_l(alpha_lk r / R) P_l(cos theta) cos(c0 alpha_lk t / R),

with alpha_lk (k = 1, 2, ...) the positive zeros of the spherical Bessel function j_l (the Dirichlet
condition at r = R), P_l the Legendre polynomials, and a_lk the projection of p0 on the orthogonal
eigenfunctions (weight r^2 sin theta):

    a_lk = int_0^R int_-1^1 p0 j_l(alpha_lk r / R) P_l(mu) r^2 dmu dr / (R^3 j_{l+1}(alpha_lk)^2 / (2 l + 1)).

The velocity follows from rho0 u_t = -grad p: u = -(1 / (rho0 c0)) sum a_lk S_lk grad_x[j_l(x) P_l]
sin(c0 alpha_lk t / R), x = alpha_lk r / R.  ``S_lk`` = exp(-(alpha_lk sigma / R)^2 / 2) is an optional
smoothing of width ``smooth`` = sigma [m]: the heat kernel of the ball with p = 0 on its surface,
which acts as the Gaussian of standard deviation sigma per axis away from the surface (the factor a
Gaussian puts on a Helmholtz mode of wavenumber alpha / R).  It stands in for the SPH kernel's and the
scheme's smearing when the reference is compared with a run; with sigma = 0 the series converges
slowly (the initial pressure jumps, so the solution has moving jumps: Gibbs oscillations, O(1/N) at a
point off the jumps), and a converging shell focuses to an infinite pressure at the centre.

The load of the droplet (:meth:`AcousticSphere.shell`): pressure P in the shell R - d < r < R above z
= z_min, zero elsewhere, i.e. the laser load of ``laser.depth`` = d and ``laser.pressure`` = P of the
droplet scene in the limit P << B (no cavitation: |p| < |p_cut| throughout needs P below about 2
|p_cut| for a thin layer, the rarefaction's half of the split pulse being -P/2).  The angular integral
is exact there, int_{mu0}^1 P_l dmu = (P_{l-1}(mu0) - P_{l+1}(mu0)) / (2 l + 1) with mu0 = z_min / r,
the radial one Gauss-Legendre.  A uniform load (z_min <= -R) has the radial modes l = 0 only, where r p
solves the 1D wave equation on [0, R] with r p = 0 at both ends: :func:`radial_exact`, the d'Alembert
solution with odd images about r = 0 and r = R.

Modes: all (l, k) with alpha_lk <= ``alpha_max``.  The shell's structure has the scale d, so the
default alpha_max = 12 R / d (wavelengths down to d / 2, l up to ~alpha_max, ~alpha_max^2 / (2 pi)
modes: 14,000 for d = 1 um on R = 25 um), or 6 R / sigma when smoothing (truncation below 1e-7).

Relation to the literature and to the paper.  Reijers, Snoeijer & Gelderblom, J. Fluid Mech. 828
(2017) 374-394 ("Droplet deformation by short laser-induced pressure pulses") solve the acoustic
response of a drop to a pressure pulse p_s(theta) f(t) applied on its surface, with the same
Legendre / spherical-Bessel modes (the Dirichlet eigenvalues alpha_lk; the surface load enters as an
inhomogeneous boundary condition, here as initial data).  The paper's set-up (Koukouvinis et al.
2018), a layer at the ablation pressure at t = 0 and at rest, is this initial-value problem: in the
linear limit and for d << R, an initial layer is equivalent to a surface pulse of amplitude P/2 lasting
d/c0 followed by -P/2 for d/c0 (the layer's pressure splits into an inward and an outward half; the
outward one reflects inverted from the free surface), a bipolar pulse of zero net impulse.  Nonlinear,
with a cut-off, the tensile half is clipped and the layer spalls off: then the load gives the droplet
an impulse, which this linear problem cannot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.special import spherical_jn


def spherical_bessel_zeros(alpha_max: float, l_max: int | None = None) -> list[np.ndarray]:
    """Positive zeros alpha_lk <= ``alpha_max`` of j_l for l = 0, 1, ... while j_l has one, at most up to
    ``l_max`` (arrays, per l).

    j_0 has the zeros k pi; the zeros of j_{l+1} interlace with those of j_l (alpha_{l,k} < alpha_{l+1,k} <
    alpha_{l,k+1}), so each bracket of two consecutive zeros of j_l holds exactly one of j_{l+1}: found by
    bisection (j_l changes sign there) and polished by safeguarded Newton steps.  Each degree keeps its
    zeros below alpha_max and one above (the upper end of the next degree's last bracket), found when
    missing by stepping pi / 4 past the last zero (zeros of j_l lie more than pi apart).
    """
    z = math.pi * np.arange(1, int(alpha_max / math.pi) + 3)
    out = [z[z <= alpha_max]]
    top = int(alpha_max) + 2 if l_max is None else min(int(l_max), int(alpha_max) + 2)
    for l in range(1, top + 1):  # alpha_l1 > l + 1: none below alpha_max past alpha_max + 2
        z = _roots(l, z[:-1], z[1:])
        while z[-1] <= alpha_max:  # one zero above alpha_max for the next degree's brackets
            a = z[-1] + 0.25 * math.pi
            while np.sign(spherical_jn(l, a)) == np.sign(spherical_jn(l, z[-1] + 1e-9 * a)):
                a += 0.25 * math.pi
            z = np.append(z, _roots(l, np.array([a - 0.25 * math.pi]), np.array([a])))
        if z[0] > alpha_max:
            break
        out.append(z[z <= alpha_max])
        z = z[: int(np.searchsorted(z, alpha_max, side="right")) + 1]
    return out


def _roots(l: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The zero of j_l in each bracket (a, b) holding one sign change: 12 bisections, 4 Newton steps."""
    a, b = a.copy(), b.copy()
    fa = spherical_jn(l, a)
    for _ in range(12):
        m = 0.5 * (a + b)
        fm = spherical_jn(l, m)
        left = np.sign(fm) == np.sign(fa)
        a, fa, b = np.where(left, m, a), np.where(left, fm, fa), np.where(left, b, m)
    x = 0.5 * (a + b)
    for _ in range(4):
        x = np.clip(x - spherical_jn(l, x) / spherical_jn(l, x, derivative=True), a, b)
    return x


def legendre(lmax: int, mu: np.ndarray) -> np.ndarray:
    """P_0 .. P_lmax at ``mu`` (array), shape (lmax + 1, *mu.shape), by the three-term recurrence."""
    mu = np.asarray(mu, dtype=np.float64)
    p = np.empty((lmax + 1, *mu.shape))
    p[0] = 1.0
    if lmax >= 1:
        p[1] = mu
    for l in range(1, lmax):
        p[l + 1] = ((2 * l + 1) * mu * p[l] - l * p[l - 1]) / (l + 1)
    return p


def _gauss(breaks: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights: at least ``n`` points between each two ``breaks``,
    on equal panels of 32 points."""
    x, w = np.polynomial.legendre.leggauss(32)
    m = -(-n // 32)
    edges = np.concatenate([np.linspace(a, b, m + 1)[:-1] for a, b in zip(breaks[:-1], breaks[1:])] + [breaks[-1:]])
    lo, hi = edges[:-1, None], edges[1:, None]
    return (0.5 * (hi - lo) * x + 0.5 * (hi + lo)).ravel(), (0.5 * (hi - lo) * w).ravel()


def radial_exact(r: np.ndarray, t: float, p0: Callable[[np.ndarray], np.ndarray], radius: float,
                 c0: float) -> np.ndarray:
    """Pressure [Pa] of a radial load p0(r) at r > 0 [m], time t [s]: r p = (Q(r - c0 t) + Q(r + c0 t)) / 2
    with Q the odd, 2R-periodic extension of r p0(r) (images about r = 0 and r = R: p finite at the
    centre, p = 0 at the free surface)."""
    r = np.asarray(r, dtype=np.float64)

    def q(s):
        s = np.mod(s + radius, 2.0 * radius) - radius  # in [-R, R)
        a = np.abs(s)
        return np.sign(s) * a * p0(a)

    return 0.5 * (q(r - c0 * t) + q(r + c0 * t)) / r


@dataclass(frozen=True)
class AcousticSphere:
    """The modal solution: degrees ``l`` (M,), zeros ``alpha`` (M,), coefficients ``coef`` (M,) [Pa]
    (smoothing included) of a sphere of ``radius`` [m], ``c0`` [m/s], ``rho0`` [kg/m^3]."""

    radius: float
    c0: float
    rho0: float
    l: np.ndarray
    alpha: np.ndarray
    coef: np.ndarray

    @classmethod
    def shell(cls, radius: float, c0: float, rho0: float, pressure: float, depth: float, z_min: float = 0.0,
              alpha_max: float | None = None, smooth: float = 0.0, points: int | None = None,
              l_max: int | None = None) -> AcousticSphere:
        """Initial pressure ``pressure`` [Pa] in R - depth < r < R with z > ``z_min`` [m] (module docstring);
        modes alpha_lk <= ``alpha_max``, degrees up to ``l_max`` (default: all; 0 for a uniform load,
        z_min <= -R, whose other degrees vanish).

        The radial integral: Gauss-Legendre with ``points`` nodes (default: 24 per wavelength of the
        highest mode across the shell, at least 32) on each side of r = |z_min| where that lies in the
        shell (the angular integral has a kink there).
        """
        if not 0.0 < depth <= radius:
            raise ValueError(f"need 0 < depth <= radius, got depth={depth}, radius={radius}")
        if alpha_max is None:
            alpha_max = 6.0 * radius / smooth if smooth > 0.0 else 12.0 * radius / depth
        zeros = spherical_bessel_zeros(alpha_max, l_max)
        n = points or max(32, int(24 * alpha_max * depth / (2.0 * math.pi * radius)) + 1)
        breaks = [radius - depth, radius]
        if radius - depth < abs(z_min) < radius:
            breaks.insert(1, abs(z_min))
        r, w = _gauss(np.array(breaks), n)
        mu0 = np.clip(z_min / r, -1.0, 1.0)
        pl = legendre(len(zeros), mu0)
        ls, als, cs = [], [], []
        for l, al in enumerate(zeros):
            if al.size == 0:
                continue
            g = (1.0 - mu0) if l == 0 else (pl[l - 1] - pl[l + 1]) / (2 * l + 1)  # int_mu0^1 P_l dmu
            num = pressure * (spherical_jn(l, np.outer(al, r) / radius) @ (w * r * r * g))
            cs.append(num / _norm(l, al, radius))
            ls.append(np.full(al.size, l))
            als.append(al)
        return cls._make(radius, c0, rho0, ls, als, cs, smooth)

    @classmethod
    def general(cls, radius: float, c0: float, rho0: float, p0: Callable[[np.ndarray, np.ndarray], np.ndarray],
                alpha_max: float, smooth: float = 0.0, r_breaks=(), mu_breaks=(), points: int | None = None,
                l_max: int | None = None) -> AcousticSphere:
        """Any axisymmetric initial pressure ``p0(r, mu)`` [Pa] (mu = cos theta, arrays), projected by
        Gauss-Legendre quadrature on panels between ``r_breaks`` [m] and ``mu_breaks`` (put the jumps of
        p0 there), ``points`` per panel (default alpha_max + 40); degrees up to ``l_max``."""
        zeros = spherical_bessel_zeros(alpha_max, l_max)
        n = points or int(alpha_max) + 40
        r, wr = _gauss(np.unique(np.r_[0.0, np.asarray(r_breaks, dtype=float), radius]), n)
        mu, wm = _gauss(np.unique(np.r_[-1.0, np.asarray(mu_breaks, dtype=float), 1.0]), n)
        f = p0(r[:, None], mu[None, :]) * (wr * r * r)[:, None] * wm[None, :]
        pl = legendre(len(zeros), mu)
        ls, als, cs = [], [], []
        for l, al in enumerate(zeros):
            if al.size == 0:
                continue
            num = spherical_jn(l, np.outer(al, r) / radius) @ (f @ pl[l])
            cs.append(num / _norm(l, al, radius))
            ls.append(np.full(al.size, l))
            als.append(al)
        return cls._make(radius, c0, rho0, ls, als, cs, smooth)

    @classmethod
    def _make(cls, radius, c0, rho0, ls, als, cs, smooth) -> AcousticSphere:
        al = np.concatenate(als)
        coef = np.concatenate(cs) * np.exp(-0.5 * (al * smooth / radius) ** 2)
        return cls(float(radius), float(c0), float(rho0), np.concatenate(ls), al, coef)

    @property
    def modes(self) -> int:
        return int(self.l.size)

    def _sum(self, r, mu, t, part: str) -> np.ndarray:
        r, mu, t = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (r, mu, t)))
        shape = r.shape
        r, mu, t = r.ravel(), mu.ravel(), t.ravel()
        out = np.zeros(r.size)
        lmax = int(self.l.max()) + 1
        # the Bessel and Legendre functions at the distinct radii and angles only (a history is one point
        # at many times), taken to the points by index
        r_u, r_of = np.unique(r, return_inverse=True)
        mu_u, mu_of = np.unique(mu, return_inverse=True)
        pl = legendre(lmax, mu_u)
        omega = self.c0 * self.alpha / self.radius
        for l in np.unique(self.l):
            sel = self.l == l
            x = np.outer(r_u, self.alpha[sel]) / self.radius
            if part == "p":
                radial, ang, time = spherical_jn(l, x), pl[l], np.cos(np.outer(t, omega[sel]))
            elif part == "ur":
                radial, ang, time = spherical_jn(l, x, derivative=True), pl[l], np.sin(np.outer(t, omega[sel]))
            else:  # u_theta: j_l(x) / x dP_l/dtheta, dP_l/dtheta = -l (P_{l-1} - mu P_l) / sin(theta)
                safe = np.where(x > 0.0, x, 1.0)
                radial = np.where(x > 0.0, spherical_jn(l, safe) / safe, 1.0 / 3.0 if l == 1 else 0.0)
                s = np.sqrt(np.maximum(1.0 - mu_u * mu_u, 0.0))
                ang = (np.where(s > 0.0, -l * (pl[l - 1] - mu_u * pl[l]) / np.where(s > 0.0, s, 1.0), 0.0)
                       if l > 0 else np.zeros_like(mu_u))
                time = np.sin(np.outer(t, omega[sel]))
            out += ang[mu_of] * np.einsum("ij,ij,j->i", radial[r_of], time, self.coef[sel])
        return out.reshape(shape)

    def pressure(self, r, theta, t) -> np.ndarray:
        """Pressure [Pa] at radius ``r`` [m], polar angle ``theta`` [rad] from +z, time ``t`` [s] (broadcast)."""
        return self._sum(r, np.cos(theta), t, "p")

    def velocity(self, r, theta, t) -> tuple[np.ndarray, np.ndarray]:
        """Velocity (u_r, u_theta) [m/s] at (r, theta, t) (broadcast)."""
        scale = -1.0 / (self.rho0 * self.c0)
        mu = np.cos(theta)
        return scale * self._sum(r, mu, t, "ur"), scale * self._sum(r, mu, t, "ut")

    def on_axis(self, z, t) -> np.ndarray:
        """Pressure [Pa] on the z axis at ``z`` [m] (|z| <= R; z > 0 towards the load), time ``t`` [s]."""
        z = np.asarray(z, dtype=np.float64)
        return self._sum(np.abs(z), np.where(z < 0.0, -1.0, 1.0), t, "p")

    def on_axis_velocity(self, z, t) -> np.ndarray:
        """Axial velocity u_z [m/s] on the z axis at ``z`` [m], time ``t`` [s]."""
        z = np.asarray(z, dtype=np.float64)
        mu = np.where(z < 0.0, -1.0, 1.0)
        return mu * (-1.0 / (self.rho0 * self.c0)) * self._sum(np.abs(z), mu, t, "ur")


def _norm(l: int, alpha: np.ndarray, radius: float) -> np.ndarray:
    """int_0^R j_l(alpha r / R)^2 r^2 dr int_-1^1 P_l^2 dmu = R^3 j_{l+1}(alpha)^2 / 2 * 2 / (2 l + 1)."""
    return radius**3 * spherical_jn(l + 1, alpha) ** 2 / (2 * l + 1)


#: Standard deviation per axis of the SPH kernels (support 2h), in units of h: sqrt(<r^2> / 3).  A
#: kernel-interpolated probe of a field is that field smoothed about as by a Gaussian of this width.
KERNEL_SIGMA = {"wendland_c2": 0.5164, "cubic_spline": 0.5477}


def compare_history(t: np.ndarray, p: np.ndarray, p_ref: np.ndarray) -> dict:
    """A run's pressure history ``p`` [Pa] at one point against the reference ``p_ref`` at the same
    times ``t`` [s] (e.g. the droplet's ``p_center`` against :meth:`AcousticSphere.on_axis` at z = 0).

    peak / peak_ref and peak_time - peak_time_ref [s] (the largest |p|, which depends on the smoothing:
    a focus is as high as it is narrow); compression / compression_ref and tension / tension_ref, the
    time integrals of max(p, 0) and min(p, 0) (trapezoidal): the impulse per area of each sign, which
    a smoothing of separate lobes keeps (a focused jump is a delta of finite weight in time), unlike the
    net impulse of a bipolar pulse (near zero); l1 = int |p - p_ref| dt / int |p_ref| dt.
    """
    t, p, q = (np.asarray(v, dtype=np.float64) for v in (t, p, p_ref))
    k, kr = int(np.argmax(np.abs(p))), int(np.argmax(np.abs(q)))
    out = {"peak": float(p[k]), "peak_ref": float(q[kr]), "peak_ratio": float(p[k] / q[kr]),
           "peak_time_shift": float(t[k] - t[kr])}
    for name, part in (("compression", np.maximum), ("tension", np.minimum)):
        a, b = float(np.trapezoid(part(p, 0.0), t)), float(np.trapezoid(part(q, 0.0), t))
        out.update({name: a, f"{name}_ref": b, f"{name}_ratio": a / b if b else float("nan")})
    out["l1"] = float(np.trapezoid(np.abs(p - q), t) / np.trapezoid(np.abs(q), t))
    return out
