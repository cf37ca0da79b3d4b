"""1D radial Lagrangian finite-volume reference for the barotropic Tait liquid with a cavitation cut-off.

Equations (mass and momentum only, no energy equation), d = 1 (slab), 2 (disc), 3 (ball):

    D rho / Dt = -rho (1 / r^(d-1)) d(r^(d-1) u) / dr,      rho Du/Dt = -dp/dr,
    p = p_eff(rho) = max(p_Tait(rho), p_cut),               p_Tait = B ((rho / rho0)^n - 1).

Discretisation: Lagrangian cells (the faces move with the Riemann velocity u*, so each cell keeps its
mass m_i and the free surface r = R(t) is the last face), for cell i between faces r_- < r_+ with
areas A = omega r^(d-1) (omega = 1, 2 pi, 4 pi) and volume V = omega (r_+^d - r_-^d) / d:

    rho_i = m_i / V_i(r_faces),    dr_f / dt = u*_f,
    m_i du_i / dt = -(A_+ p*_+ - A_- p*_-) + p_i (A_+ - A_-)     (the last term: geometric source).

Second order: MUSCL reconstruction of (rho, u) in r with a named limiter (default van Leer), Hancock
half-step predictor (Toro 2009, "Riemann Solvers and Numerical Methods for Fluid Dynamics", 3rd ed.,
sec. 14.4, here in the Lagrangian frame: rho_t = -rho (u_r + (d-1) u / r), u_t = -p_r / rho), one
Riemann solve per face, areas and the cell pressure of the source term at the half step.

Time step: dt = cfl min_i w_i / (c_i + max(-du_i, 0)) with du_i the velocity jump across cell i and
w_i = dr_i, but w_0 = r_1 / 2 in the centre cell of a disc or ball: its mass per face area is only
r_1 / d, and with w_0 = r_1 the focus of the spherical implosion blows up.

Riemann solver (:func:`laserdrop.reference.tait_riemann.riemann`, vectorised over faces), laserdrop's
exact solver: F(p) = f_L(p) + f_R(p) + u_R - u_L = 0 with the Tait wave functions (Toro ch. 4; Ivings,
Causon & Toro 1998, Int. J. Numer. Meth. Fluids 28, 395): shock f_K = sqrt((p - p_K)(1/rho_K -
1/rho(p))), rarefaction f_K = 2 (c(p) - c_K) / (n - 1); p* = p_cut when F(p_cut) >= 0 (cavitation).
The acoustic solution is kept where its a-priori residual bound is below the tolerance (smooth flow,
face jumps O(dr^2)), the other faces get a bracketed Newton iteration in sqrt(p - p_cut) to
|F| <= 1e-10 (c_cut + |du|).

Boundaries: r = 0 is a reflecting wall (mirror state, u* = 0); r = R(t) is a free surface into
vacuum: half Riemann problem with p* = 0, u* = u_L - f_L(0). A planar slab may also have a free
inner face (``inner="free"``: an isolated slab, for momentum conservation).

Cavitation (the cut-off model of the paper, eq. 9 with p_cut): a cell with rho < rho_cut =
rho_Tait(p_cut) holds p = p_cut and expands freely; the Riemann solver sees it through the convex
effective EoS p_eff (its sound speed is zero, a compression must first close its void: the shock
branch from (rho_K, p_cut)). A cavity opening at a face (p* = p_cut, u_left < u_right) is shared by
the two neighbouring cells. Measures (all resolution-independent as dr -> 0):
void fraction alpha_i = 1 - rho_i / rho_cut (> 0 only below the cut);
void volume V_void = sum_i max(alpha_i, 0) V_i and its equivalent radius r_void (V_void = omega r^d / d);
cavitated core radius r_cavity = outer face of the contiguous run of cells with alpha > alpha_min
(default 1e-4) starting at the centre cell (0 if the centre cell is below alpha_min); the core's own
void volume (cells inside r_cavity) and its equivalent radius r_core_void, the size of the hollow if
the dispersed voids of the core merged.

All quantities SI: m, s, kg/m^3, m/s, Pa. 1D quantities are per unit area (slab) or per unit length
(disc).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .tait_riemann import TaitLiquid, _eos_density, _eos_pressure, _eos_sound_speed, free_surface_velocity, riemann

__all__ = [  # TaitLiquid, riemann, free_surface_velocity and the _eos_* adapters live in tait_riemann
    "GEOMETRIES",
    "LIMITERS",
    "Frame",
    "RadialSolution",
    "TaitLiquid",
    "_eos_density",
    "_eos_pressure",
    "_eos_sound_speed",
    "expansion_state",
    "free_surface_velocity",
    "riemann",
    "shell_state",
    "solve",
]

CENTRE_CELL_CFL = 0.5  # the centre cell steps with half its width: its mass per face area is r_1 / d
GEOMETRIES = {"planar": 1, "cylindrical": 2, "spherical": 3}
OMEGA = {1: 1.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}  # area of the unit "sphere" in d dimensions


# ---- limiters on slopes a, b (per unit length) ---------------------------------------------------
def _minmod(a, b):
    return np.where(a * b > 0.0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def _van_leer(a, b):
    ab = a * b
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ab > 0.0, 2.0 * ab / (a + b), 0.0)


def _mc(a, b):
    return np.where(a * b > 0.0, np.sign(a) * np.minimum(np.minimum(2.0 * np.abs(a), 2.0 * np.abs(b)),
                                                         0.5 * np.abs(a + b)), 0.0)


LIMITERS: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "minmod": _minmod, "van_leer": _van_leer, "mc": _mc, "none_first_order": lambda a, b: 0.0 * a}


# ---- solution containers -------------------------------------------------------------------------
@dataclass
class Frame:
    """Solution at one time t [s]: faces r_faces (N+1) [m], cell centres r [m], rho [kg/m^3], u [m/s], p [Pa],
    alpha (void fraction), free-surface radius, cavitation measures (module docstring): r_cavity [m],
    void_volume (all cells) and r_void, core_void_volume (cells inside r_cavity) and r_core_void [m]."""

    t: float
    r_faces: np.ndarray
    r: np.ndarray
    rho: np.ndarray
    u: np.ndarray
    p: np.ndarray
    alpha: np.ndarray
    r_surface: float
    r_cavity: float
    void_volume: float
    r_void: float
    core_void_volume: float
    r_core_void: float

    def sample(self, r) -> dict[str, np.ndarray]:
        """rho, u, p, alpha at radii r [m] (linear between cell centres; constant to r = 0; nan outside)."""
        r = np.asarray(r, dtype=np.float64)
        out = {k: np.interp(r, self.r, getattr(self, k)) for k in ("rho", "u", "p", "alpha")}
        outside = (r > self.r_surface) | (r < 0.0)
        for v in out.values():
            v[outside] = np.nan
        return out


@dataclass
class RadialSolution:
    """Frames at the requested times plus per-step histories (arrays keyed by name).

    history keys: t, p_centre (pressure of the innermost cell) [Pa], p_max [Pa], r_p_max [m],
    r_surface [m], r_cavity [m], void_volume [m^d / (unit area or length)], wall_impulse [Pa s];
    with probes: p_probes [Pa] (steps x probes) at radii probe_r [m].
    """

    geometry: str
    radius: float
    cells: int
    mass: np.ndarray
    frames: list[Frame]
    history: dict[str, np.ndarray] = field(default_factory=dict)
    steps: int = 0

    def at(self, t: float) -> Frame:
        """The frame at output time t [s] (nearest)."""
        return min(self.frames, key=lambda f: abs(f.t - t))

    def focus(self) -> tuple[float, float]:
        """(time [s], pressure [Pa]) of the maximum of the centre-cell pressure history."""
        k = int(np.argmax(self.history["p_centre"]))
        return float(self.history["t"][k]), float(self.history["p_centre"][k])


# ---- set-up helpers ----------------------------------------------------------------------------
def shell_state(eos, radius: float, p_shell: float = 10e9, r_in: float = 0.5, r_out: float = 0.6,
                ) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
    """(rho(r), u(r)) of a shell r_in R < r < r_out R at p_shell [Pa], the rest at 0 Pa, at rest."""
    rho_hi, rho_0 = _eos_density(eos, p_shell), _eos_density(eos, 0.0)

    def rho(r):
        return np.where((r > r_in * radius) & (r < r_out * radius), rho_hi, rho_0)

    return rho, lambda r: np.zeros_like(r)


def expansion_state(eos, radius: float, speed: float,
                    ) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
    """(rho(r), u(r)) of a body at 0 Pa in homologous expansion u = speed r / R [m/s]."""
    rho_0 = _eos_density(eos, 0.0)
    return (lambda r: np.full_like(r, rho_0)), (lambda r: speed * r / radius)


def _cell_averages(f_rho, f_u, r_faces: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Mass-weighted cell averages of callables rho(r), u(r) (4-point Gauss-Legendre, weight r^(d-1))."""
    xg, wg = np.polynomial.legendre.leggauss(4)
    a, b = r_faces[:-1, None], r_faces[1:, None]
    r = 0.5 * (a + b) + 0.5 * (b - a) * xg[None, :]
    w = wg[None, :] * r ** (d - 1)
    rho = np.asarray(f_rho(r), dtype=np.float64)
    u = np.asarray(f_u(r), dtype=np.float64)
    mass = (w * rho).sum(axis=1)
    return mass / w.sum(axis=1), (w * rho * u).sum(axis=1) / mass


def _initial(rho0_r, u0_r, r_faces: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    n = r_faces.size - 1
    if callable(rho0_r) or callable(u0_r):
        f_rho = rho0_r if callable(rho0_r) else (lambda r: np.interp(r, 0.5 * (r_faces[1:] + r_faces[:-1]),
                                                                      np.asarray(rho0_r, float)))
        f_u = u0_r if callable(u0_r) else (lambda r: np.interp(r, 0.5 * (r_faces[1:] + r_faces[:-1]),
                                                                np.asarray(u0_r, float)))
        return _cell_averages(f_rho, f_u, r_faces, d)
    rho, u = (np.asarray(v, dtype=np.float64).copy() for v in (rho0_r, u0_r))
    if rho.shape != (n,) or u.shape != (n,):
        raise ValueError(f"initial arrays must have one value per cell ({n}), got {rho.shape}, {u.shape}")
    return rho, u


# ---- the solver ------------------------------------------------------------------------------------
def _volumes(r_faces: np.ndarray, d: int) -> np.ndarray:
    rd = r_faces if d == 1 else (r_faces * r_faces if d == 2 else r_faces * r_faces * r_faces)
    return OMEGA[d] / d * (rd[1:] - rd[:-1])


def _equivalent_radius(volume: float, d: int) -> float:
    """Radius of the d-ball (slab, disc, ball) holding ``volume`` [m^d per unit area or length]."""
    return (d * volume / OMEGA[d]) ** (1.0 / d)


def _diagnostics(rho, vol, r_faces, liq: TaitLiquid, alpha_min: float) -> tuple[np.ndarray, float, int, float]:
    """(alpha, r_cavity, number of core cells, void_volume) as defined in the module docstring."""
    alpha = 1.0 - rho / liq.rho_lo
    void_cells = np.maximum(alpha, 0.0) * vol
    cav = alpha > alpha_min
    k = (int(np.argmin(cav)) if not cav.all() else cav.size) if cav[0] else 0
    return alpha, float(r_faces[k]), k, float(void_cells.sum())


@dataclass
class _State:
    """Lagrangian state: face radii r_f (N+1) [m], cell velocities u (N) [m/s], cell masses m (N) [kg/...]."""

    r_f: np.ndarray
    u: np.ndarray
    m: np.ndarray
    t: float = 0.0
    impulse: float = 0.0  # time integral of the inner-face pressure [Pa s] (planar wall force per area)


def _slopes(rho, u, x, lim, wall: bool) -> tuple[np.ndarray, np.ndarray]:
    """Limited slopes d rho/dr, du/dr per cell: mirror ghost at the centre, zero slope in the surface cell."""
    gx = np.diff(x)
    g_rho, g_u = np.diff(rho) / gx, np.diff(u) / gx
    zero = np.zeros(1)
    s_rho = lim(np.concatenate((zero, g_rho)), np.concatenate((g_rho, zero)))
    g_u0 = np.array([u[0] / x[0] if wall else 0.0])
    return s_rho, lim(np.concatenate((g_u0, g_u)), np.concatenate((g_u, zero)))


def _time_step(dr, c2eff, s_u, d: int, cfl: float, liq: TaitLiquid) -> float:
    """dt = cfl min w_i / (c_i + max(-du_i, 0)), w = dr (r_1 CENTRE_CELL_CFL in the centre cell)."""
    c = np.sqrt(np.maximum(c2eff, liq.c_lo**2))
    crit = dr / (c + np.maximum(-s_u * dr, 0.0))
    if d > 1:
        crit[0] *= CENTRE_CELL_CFL
    return cfl * float(crit.min())


def _face_states(rho, u, c2eff, s_rho, s_u, x, dr, d: int, h: float):
    """Hancock predictor to t + h (h = dt/2): (rho, u) at the inner (minus) and outer (plus) face of each cell.

    Lagrangian primitive equations: rho_t = -rho (u_r + (d - 1) u / r), u_t = -c_eff^2 rho_r / rho.
    """
    div = s_u + (d - 1) * u / x if d > 1 else s_u
    rho_h = rho * (1.0 - h * div)
    u_h = u - h * c2eff * s_rho / rho
    half_rho, half_u = 0.5 * s_rho * dr, 0.5 * s_u * dr
    floor = 1e-3 * rho
    return (np.maximum(rho_h - half_rho, floor), u_h - half_u, np.maximum(rho_h + half_rho, floor), u_h + half_u)


def _face_solution(rho_m, u_m, rho_p, u_p, liq: TaitLiquid, wall: bool) -> tuple[np.ndarray, np.ndarray]:
    """p*, u* on the N+1 faces: Riemann problems inside, mirror state (wall) or vacuum at r = 0, vacuum at R."""
    ps, us = riemann(np.concatenate((rho_m[:1], rho_p[:-1])), np.concatenate((-u_m[:1], u_p[:-1])), rho_m, u_m, liq)
    if wall:
        us[0] = 0.0
    else:
        ps[0], us[0] = 0.0, free_surface_velocity(float(rho_m[0]), float(u_m[0]), liq, side=-1)
    return (np.append(ps, 0.0), np.append(us, free_surface_velocity(float(rho_p[-1]), float(u_p[-1]), liq, side=+1)))


def _advance(st: _State, ps, us, dt: float, d: int, liq: TaitLiquid) -> None:
    """Move the faces with u*, update the momentum with the half-step areas and cell pressure (in place)."""
    r_h = st.r_f + 0.5 * dt * us
    if d == 1:
        force = ps[:-1] - ps[1:]
    else:
        area = OMEGA[d] * (r_h if d == 2 else r_h * r_h)
        p_c = liq.pressure(st.m / _volumes(r_h, d))
        force = -(area[1:] * ps[1:] - area[:-1] * ps[:-1]) + p_c * (area[1:] - area[:-1])
    st.u = st.u + dt * force / st.m
    st.r_f = st.r_f + dt * us
    st.impulse += dt * ps[0]


HISTORY_KEYS = ("t", "p_centre", "p_max", "r_p_max", "r_surface", "r_cavity", "void_volume", "wall_impulse")


def _record(hist, st: _State, rho, vol, p, liq, alpha_min) -> tuple[np.ndarray, float, int, float]:
    """Append one row of the per-step history; returns the cavitation diagnostics."""
    alpha, r_cav, k_core, void = _diagnostics(rho, vol, st.r_f, liq, alpha_min)
    k = int(np.argmax(p))
    for key, val in zip(HISTORY_KEYS, (st.t, p[0], p[k], 0.5 * (st.r_f[k] + st.r_f[k + 1]), st.r_f[-1], r_cav,
                                       void, st.impulse)):
        hist[key].append(float(val))
    return alpha, r_cav, k_core, void


def _frame(st: _State, x, rho, p, vol, diag, d: int) -> Frame:
    alpha, r_cav, k_core, void = diag
    core = float(np.sum(np.maximum(alpha[:k_core], 0.0) * vol[:k_core]))
    return Frame(st.t, st.r_f.copy(), x, rho, st.u.copy(), p, alpha, float(st.r_f[-1]), r_cav, void,
                 _equivalent_radius(void, d), core, _equivalent_radius(core, d))


def solve(eos, geometry: str, radius: float, rho0_r, u0_r, times: Sequence[float], cells: int = 4000,
          cfl: float = 0.5, limiter: str = "van_leer", inner: str = "wall", alpha_min: float = 1e-4,
          probes: Sequence[float] = (), max_steps: int = 10_000_000) -> RadialSolution:
    """Integrate a liquid body 0 < r < radius [m] in vacuum to the output times [s].

    geometry: "planar" (slab, x = r), "cylindrical" (disc / infinite cylinder), "spherical" (ball).
    rho0_r, u0_r: callables of r [m] (cell averages by quadrature) or arrays of ``cells`` cell values
    [kg/m^3], [m/s]. inner: "wall" (r = 0 reflecting; required for cylindrical/spherical) or "free"
    (planar only). limiter: a key of LIMITERS. alpha_min: void fraction that marks a cavitated cell.
    probes: fixed radii [m] whose pressure (linear between cell centres) is recorded every step in
    history["p_probes"] (steps x probes). Raises FloatingPointError if a cell collapses.
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {sorted(GEOMETRIES)}, got {geometry!r}")
    if inner not in ("wall", "free") or (inner == "free" and geometry != "planar"):
        raise ValueError(f"inner={inner!r}: 'wall', or 'free' for a planar slab only")
    if limiter not in LIMITERS:
        raise ValueError(f"limiter must be one of {sorted(LIMITERS)}, got {limiter!r}")
    if not 0.0 < cfl <= 1.0:
        raise ValueError(f"cfl must be in (0, 1], got {cfl}")
    times = sorted(float(t) for t in times)
    if not times or times[0] < 0.0:
        raise ValueError("times must be a non-empty list of non-negative output times [s]")
    d, lim, liq, wall = GEOMETRIES[geometry], LIMITERS[limiter], TaitLiquid.from_eos(eos), inner == "wall"
    r_f = np.linspace(0.0, float(radius), int(cells) + 1)
    rho, u = _initial(rho0_r, u0_r, r_f, d)
    if not np.all(rho > 0.0):
        raise ValueError("initial density must be positive")
    st = _State(r_f, u, rho * _volumes(r_f, d))
    sol = RadialSolution(geometry, float(radius), int(cells), st.m.copy(), [])
    hist: dict[str, list[float]] = {k: [] for k in HISTORY_KEYS}
    probes = [float(r) for r in probes]
    probe_rows: list[np.ndarray] = []
    steps, k_out = 0, 0
    while True:
        vol = _volumes(st.r_f, d)
        if not vol.min() > 0.0:  # also catches nan
            k = int(np.argmin(np.where(np.isnan(vol), -np.inf, vol)))
            raise FloatingPointError(f"radial.solve: cell {k} of {cells} collapsed or non-finite at t = {st.t:.6g} s "
                                     f"(step {steps}, volume {vol[k]:.3g})")
        rho = st.m / vol
        p, _, _, c2eff = liq.state(rho)
        diag = _record(hist, st, rho, vol, p, liq, alpha_min)
        x = 0.5 * (st.r_f[1:] + st.r_f[:-1])
        if probes:
            probe_rows.append(np.interp(probes, x, p))
        while k_out < len(times) and st.t >= times[k_out]:
            sol.frames.append(_frame(st, x, rho, p, vol, diag, d))
            k_out += 1
        if k_out == len(times):
            break
        if steps >= max_steps:
            raise RuntimeError(f"radial.solve: {max_steps} steps reached at t = {st.t:g} s")
        dr = np.diff(st.r_f)
        s_rho, s_u = _slopes(rho, st.u, x, lim, wall)
        dt = _time_step(dr, c2eff, s_u, d, cfl, liq)
        snap = times[k_out] - st.t <= dt
        if snap:
            dt = times[k_out] - st.t
        ps, us = _face_solution(*_face_states(rho, st.u, c2eff, s_rho, s_u, x, dr, d, 0.5 * dt), liq, wall)
        _advance(st, ps, us, dt, d, liq)
        st.t = times[k_out] if snap else st.t + dt
        steps += 1
    sol.history = {k: np.asarray(v) for k, v in hist.items()}
    if probes:
        sol.history["p_probes"] = np.array(probe_rows)
        sol.history["probe_r"] = np.array(probes)
    sol.steps = steps
    return sol
