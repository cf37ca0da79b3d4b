"""In-kernel Riemann solvers for a barotropic Tait liquid, one signature, chosen by name.

    solve(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r) -> ti.Vector([rho_s, u_s, p_s, s_l, s_r])

The states are the left (i side) and right (j side) values projected on n_ij (u = normal velocity);
the result is the star state (density, normal velocity, pressure, with the pressure clipped at the
cavitation cut-off) and estimates of the left and right wave speeds used to sample the solution at
the moving interface (:func:`interface_state`).  A barotropic liquid has no contact wave: one star density.

- ``adaptive`` (default): acoustic where the jump is weak (strength eps < 1e-3 of the bulk modulus,
  acoustic error < 0.05% of the jump) or a side is cavitated; otherwise the Tait two-rarefaction
  solution and one Newton step on the Tait wave curves, with fitted shock curves (tait_fits.py) so
  that the pair loop needs no pow/log/exp.  Within 0.5% of ``exact`` for jumps up to 125 GPa and
  +-2000 m/s (the 125 GPa | 0 Pa laser pair: p* 35.36 GPa, 1e-4; the worst of 2e5 random pairs 4.4e-3,
  with a 1 MPa floor, ``laserdrop validate --suite stability``; deep double rarefactions to near
  0 Pa need the p + B fit H of tait_fits).
  Its cost against ``acoustic`` on the droplet's flux pass is in docs/performance.md: a few percent
  of the pair entries are strong at t = 0, a quarter after a few steps, and a single pass with a
  branch beats two passes (every pair acoustic, the strong ones again).
- ``exact`` (:func:`newton`): Newton iterations on f_L(p) + f_R(p) + u_R - u_L = 0 with the Tait shock
  and rarefaction branches (Ivings, Causon & Toro 1998; the numpy reference is
  :mod:`laserdrop.reference.tait_riemann`).
- ``acoustic``: linearised (primitive-variable) solver, Toro (2009) sec. 9.3, acoustic impedances Z = rho c.
- ``hll``: Harten-Lax-van Leer two-wave average state (Toro 10.3) with Davis wave speeds; for a
  barotropic system HLLC reduces to HLL (no contact), tangential velocity is upwinded by the scheme.
- ``zhang``: Zhang, Hu & Adams (2017, JCP 335) low-dissipation solver: acoustic with the pressure
  dissipation limited to compression, beta = min(3 max(u_l - u_r, 0) / c_mean, 1).
"""


import taichi as ti

from .. import backend
from . import tait_fits

NEWTON_ITERATIONS = 30
#: Newton's last step, relative to |p| + B, by float precision.  In f32 the residual's round-off (about
#: eps c0 in velocity) moves p by kPa from one iteration to the next, so 1e-10 is never met there and
#: every pair would run all NEWTON_ITERATIONS; 1e-5 (40 kPa on tin's B) lies above that noise, and a
#: quadratically converging step that small leaves an error far below it.
NEWTON_RTOL = {"f64": 1e-10, "f32": 1e-5}


def newton_rtol() -> float:
    """:data:`NEWTON_RTOL` of the running backend's float precision (read when a kernel compiles)."""
    return NEWTON_RTOL[backend.current().precision]


@ti.func
def _star_density(eos, p_s, rho_l, p_l, c_l, rho_r, p_r, c_r):
    """Linearised star density about the mean state (keeps the solver free of pow calls)."""
    rho_m = 0.5 * (rho_l + rho_r)
    p_m = 0.5 * (p_l + p_r)
    c2 = 0.5 * (c_l * c_l + c_r * c_r)
    return ti.max(rho_m + (p_s - p_m) / c2, 1e-6 * rho_m)


@ti.func
def _linearised(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r, beta):
    """Acoustic star state with the pressure dissipation scaled by ``beta`` (1: full)."""
    z_l = rho_l * c_l
    z_r = rho_r * c_r
    p_s = (z_r * p_l + z_l * p_r + beta * z_l * z_r * (u_l - u_r)) / (z_l + z_r)
    u_s = (z_l * u_l + z_r * u_r + p_l - p_r) / (z_l + z_r)
    p_s = ti.max(p_s, eos.p_floor)
    rho_s = _star_density(eos, p_s, rho_l, p_l, c_l, rho_r, p_r, c_r)
    return ti.Vector([rho_s, u_s, p_s, ti.min(u_l - c_l, u_s - c_l), ti.max(u_r + c_r, u_s + c_r)])


@ti.func
def acoustic(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r):
    return _linearised(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r, 1.0)


@ti.func
def zhang(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r):
    beta = ti.min(3.0 * ti.max(u_l - u_r, 0.0) / (0.5 * (c_l + c_r)), 1.0)
    return _linearised(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r, beta)


@ti.func
def hll(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r):
    s_l = ti.min(u_l - c_l, u_r - c_r)
    s_r = ti.max(u_l + c_l, u_r + c_r)
    m_l = rho_l * u_l
    m_r = rho_r * u_r
    inv = 1.0 / (s_r - s_l)
    rho_s = (s_r * rho_r - s_l * rho_l + m_l - m_r) * inv
    mom_s = (s_r * m_r - s_l * m_l + (m_l * u_l + p_l) - (m_r * u_r + p_r)) * inv
    rho_s = ti.max(rho_s, 1e-6 * ti.min(rho_l, rho_r))
    p_s = eos.pressure(rho_s)
    return ti.Vector([rho_s, mom_s / rho_s, p_s, s_l, s_r])


@ti.func
def _wave(eos, p, rho_k, p_k, c_k):
    """Tait wave function f_K(p) and df_K/dp (shock branch above p_K, rarefaction below)."""
    rho = eos.density(p)
    f = 0.0
    df = 0.0
    if p > p_k:
        g = (p - p_k) * (1.0 / rho_k - 1.0 / rho)
        c = eos.sound_speed(rho)
        dg = (1.0 / rho_k - 1.0 / rho) + (p - p_k) / (rho * rho * c * c)
        f = ti.sqrt(ti.max(g, 0.0))
        df = dg / (2.0 * f) if f > 1e-12 * c_k else 1.0 / (rho_k * c_k)
    else:
        c = eos.sound_speed(rho)
        f = 2.0 / (eos.n - 1.0) * (c - c_k)
        df = 1.0 / (rho * c)
    return ti.Vector([f, df])


@ti.func
def newton(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r):
    # A liquid side is (p, u): its density and sound speed are taken as the Tait ones of its pressure.
    # The scheme's reconstructed density is linearised about the particle (not the Tait density of the
    # reconstructed pressure), and in a weak wave that difference dominates rho_s - rho_K, the divisor
    # of the shock speed below (wave speeds off by km/s, the interface then sampling the wrong side).
    # A cavitated side (as in ``adaptive``) keeps its dilute density and sound speed.
    rho_fl, c_fl = ti.static(_floor_state(eos))
    if c_l >= ti.static(CAVITATED_C * c_fl):
        rho_l = eos.density(p_l)
        c_l = eos.sound_speed(rho_l)
    if c_r >= ti.static(CAVITATED_C * c_fl):
        rho_r = eos.density(p_r)
        c_r = eos.sound_speed(rho_r)
    # initial guess: acoustic star pressure, kept above the vacuum limit
    z_l = rho_l * c_l
    z_r = rho_r * c_r
    p_vac = -eos.B * (1.0 - 1e-6)
    p = ti.max((z_r * p_l + z_l * p_r + z_l * z_r * (u_l - u_r)) / (z_l + z_r), 0.5 * (p_vac + ti.min(p_l, p_r)))
    du = u_r - u_l
    for _ in range(NEWTON_ITERATIONS):
        wl = _wave(eos, p, rho_l, p_l, c_l)
        wr = _wave(eos, p, rho_r, p_r, c_r)
        dp = (wl[0] + wr[0] + du) / (wl[1] + wr[1])
        p_new = ti.max(p - dp, 0.5 * (p + p_vac))
        converged = ti.abs(p_new - p) <= ti.static(newton_rtol()) * (ti.abs(p) + eos.B)
        p = p_new
        if converged:
            break
    p = ti.max(p, eos.p_floor)
    wl = _wave(eos, p, rho_l, p_l, c_l)
    wr = _wave(eos, p, rho_r, p_r, c_r)
    u_s = 0.5 * (u_l + u_r) + 0.5 * (wr[0] - wl[0])
    rho_s = eos.density(p)
    # wave speeds: shock speed from mass conservation, rarefaction head otherwise
    s_l = u_l - c_l
    if p > p_l and ti.abs(rho_s - rho_l) > 1e-12 * rho_l:
        s_l = (rho_s * u_s - rho_l * u_l) / (rho_s - rho_l)
    s_r = u_r + c_r
    if p > p_r and ti.abs(rho_s - rho_r) > 1e-12 * rho_r:
        s_r = (rho_s * u_s - rho_r * u_r) / (rho_s - rho_r)
    return ti.Vector([rho_s, u_s, p, s_l, s_r])


# ---- adaptive ----------------------------------------------------------------------------------
# Jumps with eps = (|p_l - p_r| + Z |u_l - u_r|) / (n (min(p_l, p_r) + B)) below ADAPTIVE_EPS take the
# acoustic star state: its error there is about eps / 2 of the jump (against the exact solver),
# i.e. below 0.05%; above it the two-rarefaction solution and one Newton step.
ADAPTIVE_EPS = 1e-3
# A side whose sound speed is below CAVITATED_C c(p_floor) is cavitated liquid (density below
# rho(p_floor): the scheme's void at the cut-off, not a Tait state); its pairs take the acoustic
# star state, as with ``acoustic``.
CAVITATED_C = 0.99


def _binomial(a: float) -> tuple[float, float, float]:
    """b_k with (1 + z)^a = 1 + z (b0 + b1 z + b2 z^2) + O(z^4)."""
    return a, a * (a - 1.0) / 2.0, a * (a - 1.0) * (a - 2.0) / 6.0


def _floor_state(eos) -> tuple[float, float]:
    """(rho, c) of the Tait liquid at the star-pressure floor p_floor."""
    q = max(eos.p_floor / eos.B + 1.0, 1e-6)
    rho = eos.rho0 * q ** (1.0 / eos.n)
    return rho, (eos.n * eos.B * q / rho) ** 0.5


@ti.func
def _poly7(c: ti.template(), u):
    """sum_k c_k u^k for 7 coefficients by Estrin's scheme (a short dependency chain: the pair
    loop is latency bound)."""
    u2 = u * u
    return (c[0] + c[1] * u) + u2 * (c[2] + c[3] * u) + (u2 * u2) * ((c[4] + c[5] * u) + u2 * c[6])


@ti.func
def adaptive(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r):
    """Adaptive solver (Toro 2009, sec. 9.5): the acoustic star state for weak jumps (sec. 9.3);
    otherwise the two-rarefaction solution (TRRS, sec. 9.4.1), exact for Tait when both waves are
    rarefactions, and one Newton step on the Tait wave curves (sec. 4.3) in the star sound speed,
    which makes it accurate for shocks.  The shock curves are tait_fits fits, so the pair loop
    needs no pow/log/exp and stays vectorised; the formulas are arranged for short dependency
    chains (the loop is latency bound).  Consistent for equal states and mirror-symmetric.
    """
    n = ti.static(eos.n)
    a = ti.static(2.0 / (eos.n - 1.0))
    B = ti.static(eos.B)
    qc = ti.static(tait_fits.shock_fit(eos.n))  # shock: f = c_K y (a + y^2 / Q(y))
    mc = ti.static(tait_fits.mass_flux_fit(eos.n))  # shock: Q = rho_K c_K (1 + y M(y))
    wc = ti.static(tait_fits.pressure_fit(eos.n))  # (p + B) / (p_K + B) = 1 + n y W
    s_c, hc = ti.static(tait_fits.rarefaction_fit(eos.n))  # xi < XI_DEEP: (p + B) / (p_K + B) = xi^2 H
    bp = ti.static(_binomial(2.0 + 2.0 / (eos.n - 1.0)))  # (1 + z)^(2 + a)
    br = ti.static(_binomial(2.0 / (eos.n - 1.0)))  # (1 + z)^a
    rho_fl, c_fl = ti.static(_floor_state(eos))
    # Side states with c recomputed from (p, rho): c^2 = n (p + B) / rho.  The scheme passes a
    # reconstructed p, a linearised rho and the particle's c; with the particle's c the shock tube
    # error doubles (L1 rho 1.2e-3 against 4.9e-4).  y_K = c* / c_K - 1, y > 0: a shock.
    q_l = p_l + B
    q_r = p_r + B
    if ti.static(eos.p_floor + eos.B < 1e-3 * eos.B):  # no cut-off: keep p + B > 0
        q_l = ti.max(q_l, 1e-6 * B)
        q_r = ti.max(q_r, 1e-6 * B)
    iq = (1.0 / n) / (q_l * q_r)  # 1 / c_K = c_K rho_K / (n (p_K + B)) = c_K rho_K (p_other + B) iq
    dudt = u_l - u_r
    # weak jumps and cavitated sides: the acoustic star state.  The strong-jump solution below is
    # only evaluated where it is used (a branch, not a select: the pair loop runs as scalar code on
    # cpu, and evaluating both and selecting costs every weak pair the strong one's work)
    eps = (ti.abs(p_l - p_r) + 0.5 * (rho_l * c_l + rho_r * c_r) * ti.abs(dudt)) * iq * ti.max(q_l, q_r)
    weak = eps < ti.static(ADAPTIVE_EPS)
    if ti.static(c_fl > 0.0):
        weak = weak or ti.min(c_l, c_r) < ti.static(CAVITATED_C * c_fl)
    out = _linearised(eos, rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r, 1.0)
    if not weak:
        inv = n / (rho_l * rho_r)
        cl = ti.sqrt(q_l * rho_r * inv)
        cr = ti.sqrt(q_r * rho_l * inv)
        # TRRS: u_L - a (c* - c_L) = u_R + a (c* - c_R) (Riemann invariants u +- 2 c / (n - 1)), with
        # d_K = c* - c_K formed from differences so that equal states give exactly zero jumps
        du = 0.25 * (n - 1.0) * dudt
        hd = 0.5 * (cr - cl)
        c0 = 0.5 * (cl + cr) + du
        ic2 = 1.0 / (c0 * c0)
        d_l = du + hd
        d_r = du - hd
        y_l = d_l * cl * (rho_l * q_r * iq)
        y_r = d_r * cr * (rho_r * q_l * iq)
        # p + B at c0 on the Tait curve of the side nearer the star state (xi closer to 1)
        y_k, q_k = y_r, q_r
        if ti.abs(y_l) <= ti.abs(y_r):
            y_k, q_k = y_l, q_l
        s_k = ti.sqrt(ti.max(1.0 + y_k, ti.static(tait_fits.XI_MIN)))  # (xi < XI_MIN: vacuum side, p* clipped)
        s2 = s_k * s_k
        pk = ti.select(1.0 + y_k < ti.static(tait_fits.XI_DEEP),  # deep rarefaction: p + B itself fitted
                       q_k * (s2 * s2) * _poly7(hc, s_k - ti.static(s_c)),
                       q_k + (n * q_k * y_k) * _poly7(wc, s_k - 1.0))
        # f_K(c0) = d_K (a + y^2 / Q) and df_K/dc = a + y^2 (3 Q - y Q') / Q^2, 3 Q - y Q' = 3 q0 + 2 q1 y
        # + q2 y^2; y clamped at 0 (rarefactions: f = a d_K, slope a, exact)
        yl = ti.max(y_l, 0.0)
        yr = ti.max(y_r, 0.0)
        sl = yl * yl
        sr = yr * yr
        ql_ = (qc[0] + qc[1] * yl) + sl * (qc[2] + qc[3] * yl)
        qr_ = (qc[0] + qc[1] * yr) + sr * (qc[2] + qc[3] * yr)
        gl = sl * ((3.0 * qc[0] + 2.0 * qc[1] * yl) + qc[2] * sl) * (qr_ * qr_)  # (T_L - a) P^2
        gr = sr * ((3.0 * qc[0] + 2.0 * qc[1] * yr) + qc[2] * sr) * (ql_ * ql_)
        pp = ql_ * qr_  # P = Q_L Q_R
        nfl = d_l * sl * qr_  # (f_L - a d_L) P
        nfr = d_r * sr * ql_
        # one Newton step on G(c) = f_L + f_R + u_R - u_L, where G(c0) = -(nfl + nfr) / P by the TRRS
        # (z = 0 when both waves are rarefactions: the TRRS is then exact)
        den = ti.max(c0, 1e-3 * (cl + cr)) * ((2.0 * a) * (pp * pp) + (gl + gr))  # P^2 c0 dG/dc
        z = ti.max(-(nfl + nfr) * pp / den, -0.5)  # dc / c0
        ip = 1.0 / pp
        # u* = (u_L + u_R + f_R(c1) - f_L(c1)) / 2 with f_K(c1) = f_K(c0) + (df_K/dc) c0 z
        u_n = (0.5 * (u_l + u_r) - a * hd + 0.5 * (nfr - nfl) * ip) + (0.5 * (gr - gl) * ip * ip * c0) * z
        # along the Tait curve from c0 to c1 = c0 (1 + z): p + B ~ (1 + z)^(2 + a), rho ~ (1 + z)^a
        # (rho = n (p + B) / c^2; at the floor rho(p_floor))
        z2 = z * z
        rk = n * pk * ic2
        p_n = ti.max(((pk - B) + (pk * bp[0]) * z) + z2 * ((pk * bp[1]) + (pk * bp[2]) * z), eos.p_floor)
        rho_n = ti.max((rk + (rk * br[0]) * z) + z2 * ((rk * br[1]) + (rk * br[2]) * z), rho_fl)
        # wave speeds: a shock moves at S_K = u_K -+ Q_K / rho_K = u_K -+ c_K Phi(y_K) (mass conservation
        # across it with the Rankine-Hugoniot mass flux), Phi at c1 to first order in z; a rarefaction
        # at its head u_K -+ c_K (Phi(0) = 1)
        s_l = ti.min((u_l - cl * (1.0 + yl * (mc[0] + yl * (mc[1] + mc[2] * yl))))
                     - (cl * (1.0 + yl) * (mc[0] + yl * (2.0 * mc[1] + 3.0 * mc[2] * yl)) if y_l > 0.0 else 0.0) * z,
                     u_n)
        s_r = ti.max((u_r + cr * (1.0 + yr * (mc[0] + yr * (mc[1] + mc[2] * yr))))
                     + (cr * (1.0 + yr) * (mc[0] + yr * (2.0 * mc[1] + 3.0 * mc[2] * yr)) if y_r > 0.0 else 0.0) * z,
                     u_n)
        out = ti.Vector([rho_n, u_n, p_n, s_l, s_r])
    return out


RIEMANN = {"adaptive": adaptive, "exact": newton, "acoustic": acoustic, "hll": hll, "zhang": zhang}


@ti.func
def interface_state(star, s, rho_l, u_l, p_l, rho_r, u_r, p_r):
    """State (rho, u_n, p) seen by an interface moving with normal speed ``s``."""
    out = ti.Vector([star[0], star[1], star[2]])
    if s <= star[3]:
        out = ti.Vector([rho_l, u_l, p_l])
    elif s >= star[4]:
        out = ti.Vector([rho_r, u_r, p_r])
    return out


_EVALUATORS: dict = {}  # (solver, liquid) -> (Taichi runtime, kernel, eos): compiled once per backend start


def _evaluator(name: str, eos):
    """The kernel of :func:`evaluate` for solver ``name`` and the liquid of ``eos`` (its parameters are
    compile-time constants), compiled once per Taichi start; rows come in as ndarray arguments."""
    from taichi.lang import impl

    runtime = impl.get_runtime()
    key = (name, float(eos.rho0), float(eos.n), float(eos.B), float(eos.p_floor))
    hit = _EVALUATORS.get(key)
    if hit is not None and hit[0] is runtime:
        return hit[1]
    solver = RIEMANN[name]

    @ti.kernel
    def run(inp: ti.types.ndarray(ndim=2), out: ti.types.ndarray(ndim=2)):
        for i in range(inp.shape[0]):
            r = solver(eos, inp[i, 0], inp[i, 1], inp[i, 2], inp[i, 3], inp[i, 4], inp[i, 5], inp[i, 6], inp[i, 7])
            for k in ti.static(range(5)):
                out[i, k] = r[k]

    _EVALUATORS[key] = (runtime, run, eos)
    return run


def evaluate(name: str, eos, states):
    """Star states of solver ``name`` for rows (rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r) (numpy (k, 8));
    returns (k, 5): rho_s, u_s, p_s, s_l, s_r.  ``eos``: a :class:`~laserdrop.sph.eos_funcs.TaitFuncs`.
    For tests and validation: one kernel per solver and liquid, compiled on the first call (the rows are
    ndarray arguments, in the backend's float precision)."""
    import numpy as np

    dtype = {"f32": np.float32, "f64": np.float64}[backend.current().precision]
    states = np.ascontiguousarray(np.asarray(states, dtype=np.float64).reshape(-1, 8), dtype=dtype)
    out = np.zeros((states.shape[0], 5), dtype=dtype)
    if states.shape[0]:
        _evaluator(name, eos)(states, out)
    return out.astype(np.float64)
