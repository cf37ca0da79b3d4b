"""The exact Riemann solver of the 1D barotropic Tait liquid with a cavitation cut-off (numpy, float64):
vectorised over arrays of problems (the radial reference's faces, the validation's random pairs), with
a scalar front end (:func:`star_state`: wave types and the two star velocities of an opening cavity)
and the self-similar solution of the shock tube.

Model (docs/method.md): mass and momentum only, no energy equation,

    rho_t + (rho u)_x = 0,    (rho u)_t + (rho u^2 + p)_x = 0,    p = B ((rho / rho0)^n - 1),
    c^2 = n (p + B) / rho,    rho(p) = rho0 (1 + p / B)^(1 / n)   (the Tait inverse),

and p_eff(rho) = max(p_Tait(rho), p_cut), convex in 1/rho.  The solution is the one of Toro,
"Riemann Solvers and Numerical Methods for Fluid Dynamics" (3rd ed., 2009), ch. 4, adapted to a
barotropic EoS as in Ivings, Causon & Toro (1998), Int. J. Numer. Meth. Fluids 28, 395-418 (Tait
liquid): two nonlinear waves and no contact discontinuity, so there is a single star state
(p*, u*, rho* = rho(p*)).  With the wave function of side K,

    shock       (p > p_K):  f_K(p) = sqrt((p - p_K) (1 / rho_K - 1 / rho(p))),
    rarefaction (p <= p_K): f_K(p) = 2 c_K / (n - 1) ((rho(p) / rho_K)^((n - 1) / 2) - 1)
                                   = 2 (c(p) - c_K) / (n - 1),

p* solves F(p) = f_L(p) + f_R(p) + u_R - u_L = 0 and u* = (u_L + u_R + f_R(p*) - f_L(p*)) / 2.  The
Tait Rankine-Hugoniot curve above is the barotropic one; the stiffened-gas curve with an energy
equation is a different model and is deliberately not used.  A cavitated state (rho_K < rho(p_cut),
p_K = p_cut, no sound speed) has only the shock branch, from its own density.  Rarefaction fans
follow from the Riemann invariants u +/- 2 c / (n - 1) (exact for Tait, where c is proportional to
rho^((n - 1) / 2)); shock speeds from mass conservation, S_K = (rho* u* - rho_K u_K) / (rho* - rho_K).

Cavitation: if the star pressure would fall below a finite cut-off ``eos.p_cut`` (> -B), the liquid
cannot carry the tension: p* = p_cut, each rarefaction stops at p_cut and the two star regions move
apart with u_left = u_L - f_L(p_cut) < u_right = u_R + f_R(p_cut); a cavity (rho = 0, p = p_cut)
opens between them.  Without such a cut-off, u_R - u_L >= 2 (c_L + c_R) / (n - 1) means vacuum and
:func:`star_state` raises :class:`VacuumError`.  All quantities are SI: Pa, m/s, kg/m^3.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..sph.eos import Tait


class VacuumError(ValueError):
    """The two rarefactions cannot absorb the velocity difference even at p -> -B: vacuum forms."""


@dataclass(frozen=True)
class StarState:
    """Solution of the Riemann problem between the two waves (SI units)."""

    p: float  # star pressure [Pa] (p_cut when cavitated)
    u: float  # star velocity [m/s] (mean of u_left and u_right when cavitated)
    rho: float  # star density rho(p) [kg/m^3]
    u_left: float  # velocity of the left star region [m/s]
    u_right: float  # velocity of the right star region [m/s] (> u_left only when cavitated)
    cavitated: bool  # True when p* was limited by eos.p_cut and a cavity opens
    left_wave: str  # "shock" | "rarefaction"
    right_wave: str  # "shock" | "rarefaction"


# ---- the vectorised solver ------------------------------------------------------------------------
# the only uses of laserdrop's EoS (laserdrop.sph.eos.Tait, numpy)
def _eos_params(eos) -> tuple[float, float, float, float]:
    """(rho0 [kg/m^3], B [Pa], n [-], p_floor [Pa]) of a laserdrop Tait instance."""
    return float(eos.rho0), float(eos.B), float(eos.n), float(eos.p_floor)


def _eos_pressure(eos, rho: np.ndarray) -> np.ndarray:
    """p_eff(rho) = max(p_Tait, p_cut) [Pa]."""
    return eos.pressure(rho)


def _eos_density(eos, p):
    """Tait inverse rho(p) [kg/m^3], p > -B (float for a scalar p, else an array)."""
    rho = np.asarray(eos.density(p), dtype=np.float64)
    return float(rho) if rho.ndim == 0 else rho


def _eos_sound_speed(eos, rho: float) -> float:
    """Tait sound speed [m/s]."""
    return float(eos.sound_speed(rho))


# ---- fused Tait arithmetic for the inner loop (checked against the EoS in the tests) --------------
def _pow(x: np.ndarray, a: float) -> np.ndarray:
    """x^a for x > 0 as exp(a log x): numpy's SIMD exp/log are several times faster than its pow."""
    return np.exp(a * np.log(x))


@dataclass(frozen=True)
class TaitLiquid:
    """Tait parameters in the form the vectorised loop needs.

    p_lo is the lowest pressure the liquid carries: p_cut, or -B (1 - 1e-9) without a finite cut-off;
    rho_lo = rho_Tait(p_lo), c_lo = c_Tait(rho_lo).
    """

    rho0: float
    B: float
    n: float
    p_lo: float
    rho_lo: float
    c_lo: float

    @classmethod
    def from_eos(cls, eos) -> TaitLiquid:
        rho0, B, n, p_floor = _eos_params(eos)
        p_lo = p_floor if p_floor > -B else -B * (1.0 - 1e-9)
        rho_lo = _eos_density(eos, p_lo)
        return cls(rho0, B, n, p_lo, rho_lo, _eos_sound_speed(eos, rho_lo))

    @property
    def c0(self) -> float:
        """Sound speed at p = 0 [m/s]."""
        return math.sqrt(self.n * self.B / self.rho0)

    def state(self, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(p_eff [Pa], q_K = p_eff + B [Pa], c_K [m/s], c_eff^2 [m^2/s^2]) of densities rho.

        c_K is the Tait sound speed at the isentrope's pressure p_eff (c_lo below the cut), used by the
        rarefaction branch; c_eff^2 = dp_eff/drho is zero below the cut.
        """
        q = self.B * _pow(rho / self.rho0, self.n)  # p_Tait + B
        cav = q < self.p_lo + self.B
        c2 = self.n * q / rho
        p = np.where(cav, self.p_lo, q - self.B)
        return p, p + self.B, np.where(cav, self.c_lo, np.sqrt(c2)), np.where(cav, 0.0, c2)

    def pressure(self, rho: np.ndarray) -> np.ndarray:
        """p_eff(rho) [Pa]."""
        return np.maximum(self.B * _pow(rho / self.rho0, self.n) - self.B, self.p_lo)


class _Sides:
    """The two states of a set of Riemann problems, and F(p) = f_L + f_R + u_R - u_L on them."""

    KEYS = ("p_l", "q_l", "c_l", "p_r", "q_r", "c_r", "inv_l", "inv_r", "z_l", "z_r", "du")

    def __init__(self, rho_l, u_l, rho_r, u_r, liq: TaitLiquid):
        self.liq = liq
        self.p_l, self.q_l, self.c_l, _ = liq.state(rho_l)
        self.p_r, self.q_r, self.c_r, _ = liq.state(rho_r)
        self.inv_l, self.inv_r = 1.0 / rho_l, 1.0 / rho_r
        self.z_l, self.z_r = rho_l * self.c_l, rho_r * self.c_r
        self.du = u_r - u_l

    def take(self, idx: np.ndarray) -> _Sides:
        out = object.__new__(_Sides)
        out.liq = self.liq
        for key in self.KEYS:
            setattr(out, key, getattr(self, key)[idx])
        return out

    def residual_s(self, s):
        """(F, dF/ds, f_L, f_R) at p = p_lo + s^2 [Pa], s >= 0.

        Shock branch (p > p_K): f_K = sqrt((p - p_K)(1/rho_K - 1/rho(p))), Rankine-Hugoniot from
        (rho_K, p_K), also from a cavitated state (rho_K < rho_lo, p_K = p_lo), where f_K ~ s: the
        variable s keeps F regular there. Rarefaction branch: f_K = 2 (c(p) - c_K) / (n - 1).
        """
        liq = self.liq
        qp = liq.p_lo + liq.B + s * s
        inv_rho_p = _pow(qp / liq.B, -1.0 / liq.n) / liq.rho0
        c_p = np.sqrt(liq.n * qp * inv_rho_p)
        inv_rc_p = inv_rho_p / c_p
        k = 2.0 / (liq.n - 1.0)
        out = []
        for inv_k, p_k, c_k in ((self.inv_l, self.p_l, self.c_l), (self.inv_r, self.p_r, self.c_r)):
            dp = s * s - (p_k - liq.p_lo)  # = p - p_K, exact (= s^2) at a cavitated side
            h = np.maximum(inv_k - inv_rho_p, 0.0)
            shock = (dp > 0.0) | ((dp == 0.0) & (h > 0.0))  # the second: a cavitated side at p = p_lo
            dpp = np.maximum(dp, 0.0)
            root_h = np.sqrt(h)
            # df/ds = 2 s df/dp = (s / sqrt(dp)) (h + dp / (rho c)^2) / sqrt(h) on the shock branch,
            # s / sqrt(dp) -> 1 at a cavitated side (p_K = p_lo), df/ds -> 2 s / (rho c) at a liquid one
            ratio = np.where(dpp > 0.0, s / np.sqrt(dpp), 1.0)
            df_s = np.where(h > 0.0, ratio * (h + dpp * inv_rc_p**2) / root_h, 2.0 * s * inv_rc_p)
            out.append((np.where(shock, np.sqrt(dpp) * root_h, k * (c_p - c_k)),
                        np.where(shock, df_s, 2.0 * s * inv_rc_p)))
        (f_l, d_l), (f_r, d_r) = out
        return f_l + f_r + self.du, d_l + d_r, f_l, f_r


def _newton(s: _Sides, p, tol_f, max_iter: int):
    """Bracket-safeguarded Newton in x = sqrt(p - p_lo) from p on problems s; returns (p, f_L, f_R).

    On entry F(x = 0) < 0 (no cavitation), so the root is bracketed by [0, first x with F > 0].
    """
    x = np.sqrt(np.maximum(p - s.liq.p_lo, 0.0))
    lo = np.zeros_like(x)
    hi = np.full_like(x, np.inf)
    x_step = 1e-3 * math.sqrt(s.liq.B)  # a first bracket step of ~1e-6 B in p
    for _ in range(max_iter):
        F, dF, f_l, f_r = s.residual_s(x)
        if np.all(np.abs(F) <= tol_f):
            return s.liq.p_lo + x * x, f_l, f_r
        lo = np.where(F < 0.0, x, lo)
        hi = np.where(F > 0.0, x, hi)
        x_new = x - F / dF
        bad = (x_new < lo) | (x_new > hi) | ~np.isfinite(x_new)
        x = np.where(bad, np.where(np.isfinite(hi), 0.5 * (lo + hi), 2.0 * x + x_step), x_new)
    raise RuntimeError(f"tait_riemann.riemann: Newton did not converge in {max_iter} iterations "
                       f"(max |F| = {np.abs(F).max():.3g} m/s)")


def riemann(rho_l: np.ndarray, u_l: np.ndarray, rho_r: np.ndarray, u_r: np.ndarray, liq: TaitLiquid,
            tol: float = 1e-10, max_iter: int = 60, speed: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Star pressure p* [Pa] and interface velocity u* [m/s] for arrays of Riemann problems.

    Solves F(p) = f_L(p) + f_R(p) + u_R - u_L = 0 to |F| <= tol_f = tol (speed + |u_R - u_L|) [m/s],
    ``speed`` the sound speed c_lo at the lowest pressure by default:
    - cavitation (F(p_lo) >= 0): p* = p_lo, and u* = (u_left + u_right) / 2, the mean of the two star
      velocities u_L - f_L(p_lo) and u_R + f_R(p_lo) (the opening cavity is shared by both cells);
    - acoustic solution p_a = (Z_R p_L + Z_L p_R - Z_L Z_R du) / (Z_L + Z_R), Z = rho c, kept where
      its a-priori residual bound E = (n + 1) / (4 n) sum_K (p_a - p_K)^2 / (Z_K q_K) (from
      d^2 f/dp^2 = -(n + 1) / (2 n q rho c) on both branches, q = p + B) satisfies 2 E <= tol_f and
      neither side is cavitated: the smooth-flow faces, whose jumps are O(dr^2);
    - Newton (bracketed, in sqrt(p - p_lo)) from p_a on the other faces.
    """
    with np.errstate(all="ignore"):
        s = _Sides(rho_l, u_l, rho_r, u_r, liq)
        k = 2.0 / (liq.n - 1.0)
        f_l_lo, f_r_lo = k * (liq.c_lo - s.c_l), k * (liq.c_lo - s.c_r)
        cav = f_l_lo + f_r_lo + s.du >= 0.0
        p = (s.z_r * s.p_l + s.z_l * s.p_r - s.z_l * s.z_r * s.du) / (s.z_l + s.z_r)
        dl, dr = p - s.p_l, p - s.p_r
        err = (liq.n + 1.0) / (4.0 * liq.n) * (dl * dl / (s.z_l * s.q_l) + dr * dr / (s.z_r * s.q_r))
        tol_f = tol * ((liq.c_lo if speed is None else speed) + np.abs(s.du))
        liquid = (s.inv_l <= 1.0 / liq.rho_lo) & (s.inv_r <= 1.0 / liq.rho_lo) & (p > liq.p_lo)
        acoustic = liquid & (2.0 * err <= tol_f) & ~cav
        f_l = np.where(cav, f_l_lo, dl / s.z_l)
        f_r = np.where(cav, f_r_lo, dr / s.z_r)
        p = np.where(cav, liq.p_lo, p)
        todo = np.flatnonzero(~(cav | acoustic))
        if todo.size:
            p[todo], f_l[todo], f_r[todo] = _newton(s.take(todo), p[todo], tol_f[todo], max_iter)
    return p, 0.5 * (u_l + u_r + f_r - f_l)


def free_surface_velocity(rho_k: float, u_k: float, liq: TaitLiquid, side: int = +1) -> float:
    """Velocity [m/s] of a free surface (p* = 0) bounding the liquid state (rho_k, u_k); side +1: vacuum on
    the right (u* = u_K - f_K(0)), -1: on the left (u* = u_K + f_K(0)). Scalar math: one face per step."""
    n, B = liq.n, liq.B
    q_k = B * (rho_k / liq.rho0) ** n
    p_k = max(q_k - B, liq.p_lo)
    if p_k >= 0.0:  # rarefaction from p_K down to 0: f = 2 (c(0) - c_K) / (n - 1)
        f = 2.0 / (n - 1.0) * (liq.c0 - math.sqrt(n * q_k / rho_k))
    else:  # shock from (rho_K, p_K) up to 0 (also from a cavitated state)
        f = math.sqrt(-p_k * max(1.0 / rho_k - 1.0 / liq.rho0, 0.0))
    return u_k - side * f

# ---- the scalar front end ------------------------------------------------------------------------
@functools.lru_cache(maxsize=64)
def _liquid(eos: Tait) -> TaitLiquid:
    return TaitLiquid.from_eos(eos)


def star_state(rho_l: float, u_l: float, rho_r: float, u_r: float, eos: Tait, tol: float = 1e-12,
               max_iter: int = 60) -> StarState:
    """Star state of the Riemann problem (rho_l, u_l) | (rho_r, u_r) [kg/m^3, m/s] for ``eos``: the
    vectorised :func:`riemann` on one problem, to |F| <= ``tol`` (c0 + |u_R - u_L|), with the wave
    types and, when a cavity opens, the velocities of its two walls.  Raises :class:`VacuumError`
    when the waves cannot absorb the velocity difference and there is no finite cut-off."""
    L, R = _side(rho_l, eos), _side(rho_r, eos)
    u_l, u_r = float(u_l), float(u_r)
    liq = _liquid(eos)
    one = _Sides(np.array([L.rho]), np.array([u_l]), np.array([R.rho]), np.array([u_r]), liq)
    k = 2.0 / (eos.n - 1.0)
    f_l_lo, f_r_lo = float(k * (liq.c_lo - one.c_l[0])), float(k * (liq.c_lo - one.c_r[0]))  # waves down to p_lo
    cavitated = f_l_lo + f_r_lo + u_r - u_l >= 0.0  # the test of riemann()
    if cavitated and not (math.isfinite(eos.p_cut) and eos.p_cut > -eos.B):
        raise VacuumError(
            f"vacuum forms: u_R - u_L = {u_r - u_l:g} m/s >= 2 (c_L + c_R)/(n - 1) = "
            f"{2.0 * (L.c + R.c) / (eos.n - 1.0):g} m/s for left (rho={L.rho:g}, u={u_l:g}, p={L.p:g}) "
            f"| right (rho={R.rho:g}, u={u_r:g}, p={R.p:g}) and no cut-off above -B = {-eos.B:g} Pa")
    p, u = riemann(np.array([L.rho]), np.array([u_l]), np.array([R.rho]), np.array([u_r]), liq, tol=tol,
                   max_iter=max_iter, speed=liq.c0)
    p, u = float(p[0]), float(u[0])
    ul, ur = (u_l - f_l_lo, u_r + f_r_lo) if cavitated else (u, u)
    return StarState(p=p, u=0.5 * (ul + ur) if cavitated else u, rho=float(eos.density(p)), u_left=ul,
                     u_right=ur, cavitated=bool(cavitated), left_wave="shock" if p > L.p else "rarefaction",
                     right_wave="shock" if p > R.p else "rarefaction")


@dataclass(frozen=True)
class _Side:
    """One initial state: density [kg/m^3], pressure [Pa], p + B [Pa], sound speed [m/s]."""

    rho: float
    p: float
    q: float
    c: float


def _side(rho: float, eos: Tait) -> _Side:
    rho = float(rho)
    if not (rho > 0.0 and math.isfinite(rho)):
        raise ValueError(f"density must be positive and finite, got {rho!r} kg/m^3")
    q = eos.B * (rho / eos.rho0) ** eos.n  # p + B without cancellation
    return _Side(rho, float(eos.pressure_tait(rho)), q, float(eos.sound_speed(rho)))


def _wave(p: float, s: _Side, eos: Tait) -> tuple[float, float]:
    """Wave function f_K(p) [m/s] and its derivative df_K/dp [m/(s Pa)], for -B <= p."""
    n = eos.n
    if p + eos.B <= 0.0:  # vacuum limit: rho = c = 0
        return -2.0 * s.c / (n - 1.0), math.inf
    x = (p - s.p) / s.q  # (p + B) / (p_K + B) - 1
    lr = math.log1p(x) / n  # log(rho(p) / rho_K)
    rho = s.rho * math.exp(lr)
    rc = math.sqrt(n * (p + eos.B) * rho)  # rho(p) c(p): dp/drho = c^2
    if p <= s.p:  # rarefaction: df/dp = 1 / (rho c)
        return 2.0 * s.c / (n - 1.0) * math.expm1(0.5 * (n - 1.0) * lr), 1.0 / rc
    h = -math.expm1(-lr) / s.rho  # 1/rho_K - 1/rho(p), accurate for p -> p_K
    f = math.sqrt((p - s.p) * h)
    if f == 0.0:
        return 0.0, 1.0 / (s.rho * s.c)
    return f, (h + (p - s.p) / rc**2) / (2.0 * f)


def wave_function(p: float, rho_k: float, eos: Tait) -> tuple[float, float]:
    """(f_K(p) [m/s], df_K/dp [m/(s Pa)]) of the liquid state rho_k [kg/m^3] (scalar; the shock speeds
    of :func:`similarity_solution` and the tests use it)."""
    return _wave(float(p), _side(rho_k, eos), eos)


def similarity_solution(xi, rho_l: float, u_l: float, rho_r: float, u_r: float, eos: Tait,
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Self-similar solution (rho [kg/m^3], u [m/s], p [Pa]) at xi = (x - x0) / t [m/s].

    In a cavity (between u_left and u_right when cavitated) rho = 0, u = nan, p = p_cut.
    """
    xi = np.asarray(xi, dtype=np.float64)
    st = star_state(rho_l, u_l, rho_r, u_r, eos)
    L, R = _side(rho_l, eos), _side(rho_r, eos)
    n, c_s = eos.n, float(eos.sound_speed(st.rho))
    rho = np.empty_like(xi)
    u = np.empty_like(xi)
    p = np.empty_like(xi)

    def put(mask, r, v, pr) -> None:
        rho[mask], u[mask], p[mask] = r, v, pr

    # middle: star regions (and the cavity between them)
    put(xi < st.u_left, st.rho, st.u_left, st.p)
    put(xi >= st.u_left, st.rho, st.u_right, st.p)
    if st.cavitated:
        put((xi >= st.u_left) & (xi <= st.u_right), 0.0, np.nan, st.p)
    for K, uk, us, sgn, wave in ((L, float(u_l), st.u_left, -1.0, st.left_wave),
                                 (R, float(u_r), st.u_right, 1.0, st.right_wave)):
        # sgn * xi > sgn * edge is "outside" (towards the initial state K)
        if wave == "shock":
            f = _wave(st.p, K, eos)[0]
            m = (st.p - K.p) / f if f > 0.0 else K.rho * K.c  # mass flux through the shock
            S = uk + sgn * m / K.rho  # = (rho* u* - rho_K u_K) / (rho* - rho_K)
            put(sgn * (xi - S) > 0.0, K.rho, uk, K.p)
            continue
        head, tail = uk + sgn * K.c, us + sgn * c_s
        put(sgn * (xi - head) > 0.0, K.rho, uk, K.p)
        fan = (sgn * (xi - tail) > 0.0) & (sgn * (xi - head) <= 0.0)
        # Riemann invariant u - sgn 2c/(n-1) = const and characteristic u + sgn c = xi
        c = (n - 1.0) / (n + 1.0) * sgn * (xi[fan] - (uk - sgn * 2.0 * K.c / (n - 1.0)))
        r = K.rho * (c / K.c) ** (2.0 / (n - 1.0))
        put(fan, r, xi[fan] - sgn * c, eos.pressure_tait(r))
    return rho, u, p


def solution(x, t: float, x0: float, rho_l: float, u_l: float, rho_r: float, u_r: float, eos: Tait,
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact solution (rho, u, p) at positions x [m] and time t > 0 [s] for a jump initially at x0 [m]."""
    if not t > 0.0:
        raise ValueError(f"time must be positive, got t = {t!r} s")
    return similarity_solution((np.asarray(x, dtype=np.float64) - x0) / t, rho_l, u_l, rho_r, u_r, eos)


def states_from_pressure(p_l: float, u_l: float, p_r: float, u_r: float, eos: Tait,
                         ) -> tuple[float, float, float, float]:
    """(rho_l, u_l, rho_r, u_r) from pressures [Pa] and velocities [m/s] on the Tait branch."""
    return float(eos.density(p_l)), float(u_l), float(eos.density(p_r)), float(u_r)
