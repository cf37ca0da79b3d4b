"""Tests of the 1D radial Lagrangian reference (laserdrop.reference.radial) against references that can fail.

Numbers in the thresholds are measured values with a margin of about 1.5x.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from laserdrop.reference import radial
from laserdrop.reference.tait_riemann import solution, star_state, wave_function
from laserdrop.sph.eos import Tait

TIN = {"rho0": 7300.0, "c0": 2000.0, "n": 7.15}
R = 25e-6  # droplet radius [m]


def tin(p_cut: float) -> Tait:
    return Tait(**TIN, p_cut=p_cut)


def rho_of(eos: Tait, p: float) -> float:
    return radial._eos_density(eos, p)


# ---- the fused EoS and the vectorised Riemann solver ----------------------------------------------
def test_fused_tait_matches_eos():
    eos = tin(-50e6)
    liq = radial.TaitLiquid.from_eos(eos)
    rho = np.array([3000.0, 7200.0, 7287.0, 7300.0, 8049.0, 11833.0])
    p, _, c, c2 = liq.state(rho)
    np.testing.assert_allclose(p, radial._eos_pressure(eos, rho), rtol=1e-13, atol=1e-6)
    np.testing.assert_allclose(liq.pressure(rho), p, rtol=1e-13, atol=1e-6)
    tait = rho >= liq.rho_lo
    np.testing.assert_allclose(c[tait], [radial._eos_sound_speed(eos, r) for r in rho[tait]], rtol=1e-13)
    assert np.all(c2[~tait] == 0.0) and np.all(c[~tait] == liq.c_lo)
    assert liq.rho_lo == pytest.approx(rho_of(eos, -50e6), rel=1e-15)


RIEMANN_CASES = [  # (p_cut, p_L, u_L, p_R, u_R) [Pa, m/s]
    (-1.9e9, 10e9, 0.0, 0.0, 0.0),  # docs/method.md: p* = 4.127 GPa, u* = 229.38 m/s
    (-1.9e9, 1.25e11, 0.0, 0.0, 0.0),  # p* = 3.536e10 Pa, u* = 1147.3 m/s
    (-1.9e9, 0.0, 100.0, 0.0, -100.0),  # two shocks
    (-1.9e9, 0.0, -50.0, 0.0, 50.0),  # two rarefactions, tension held
    (-50e6, 0.0, -50.0, 0.0, 50.0),  # cavitation: p* = p_cut
    (-50e6, 1e9, -300.0, 0.0, 200.0),  # asymmetric cavitation
    (-50e6, -20e6, 3.0, 2e9, -1.0),  # a weak shock into tension
]


@pytest.mark.parametrize("p_cut, p_l, u_l, p_r, u_r", RIEMANN_CASES)
def test_vectorised_riemann_matches_exact(p_cut, p_l, u_l, p_r, u_r):
    eos = tin(p_cut)
    liq = radial.TaitLiquid.from_eos(eos)
    rl, rr = rho_of(eos, p_l), rho_of(eos, p_r)
    st = star_state(rl, u_l, rr, u_r, eos)
    # the same problem twice and mirrored, in one vectorised call
    p, u = radial.riemann(np.array([rl, rl, rr]), np.array([u_l, u_l, -u_r]), np.array([rr, rr, rl]),
                          np.array([u_r, u_r, -u_l]), liq)
    assert p == pytest.approx(np.full(3, st.p), rel=1e-9, abs=1e-9 * eos.B)
    assert u[:2] == pytest.approx(np.full(2, 0.5 * (st.u_left + st.u_right)), abs=1e-6)
    assert u[2] == pytest.approx(-0.5 * (st.u_left + st.u_right), abs=1e-6)


def test_riemann_from_a_cavitated_state_against_brentq():
    """A void-laden cell (rho = 0.9 rho_cut) hit by liquid: shock from (rho_K, p_cut) on the effective EoS."""
    eos = tin(-50e6)
    liq = radial.TaitLiquid.from_eos(eos)
    rl, ul, rr, ur = 0.9 * liq.rho_lo, 30.0, eos.rho0, -30.0

    def F(p):
        f_l = math.sqrt((p - liq.p_lo) * (1.0 / rl - 1.0 / rho_of(eos, p)))
        return f_l + wave_function(p, rr, eos)[0] + ur - ul

    p_ref = brentq(F, liq.p_lo, 1e10, xtol=1e-3, rtol=1e-14)
    p, u = radial.riemann(np.array([rl]), np.array([ul]), np.array([rr]), np.array([ur]), liq)
    assert p[0] == pytest.approx(p_ref, rel=1e-9)
    assert u[0] == pytest.approx(ur + wave_function(p_ref, rr, eos)[0], abs=1e-6)


# ---- planar mode against the exact Riemann solution ---------------------------------------------
PLANAR_CASES = [  # name, p_cut, p_L, u_L, p_R, u_R, t [s], inner, max relative L1 errors (rho, u, p)
    ("10 GPa | 0 Pa", -1.9e9, 10e9, 0.0, 0.0, 0.0, 10e-9, "wall", (1.3e-3, 2.5e-3, 1.3e-3)),
    ("-50 | +50 m/s held", -1.9e9, 0.0, -50.0, 0.0, 50.0, 20e-9, "free", (4e-3, 2e-3, 4e-3)),
    ("-50 | +50 m/s cavitating", -50e6, 0.0, -50.0, 0.0, 50.0, 20e-9, "free", (9e-3, 3.5e-4, 9e-3)),
]


def _rel_l1(q, q_ex, dx):
    """L1 error over the window divided by (window length x range of the exact solution there)."""
    return float(np.sum(np.abs(q - q_ex) * dx) / (np.sum(dx) * np.ptp(q_ex)))


@pytest.mark.parametrize("name, p_cut, p_l, u_l, p_r, u_r, t, inner, limits", PLANAR_CASES,
                         ids=[c[0] for c in PLANAR_CASES])
def test_planar_against_exact(name, p_cut, p_l, u_l, p_r, u_r, t, inner, limits):
    eos = tin(p_cut)
    length, x0 = 100e-6, 50e-6
    rl, rr = rho_of(eos, p_l), rho_of(eos, p_r)
    sol = radial.solve(eos, "planar", length, lambda x: np.where(x < x0, rl, rr),
                       lambda x: np.where(x < x0, u_l, u_r), [t], cells=800, inner=inner)
    f = sol.frames[-1]
    dx = np.diff(f.r_faces)
    re, ue, pe = solution(f.r, t, x0, rl, u_l, rr, u_r, eos)
    w = (f.r > 5e-6) & (f.r < 95e-6)  # waves have not reached the ends
    st = star_state(rl, u_l, rr, u_r, eos)
    if st.cavitated:  # the cavity is spread over the cells next to it: compare its volume, the rest pointwise
        gap = (st.u_right - st.u_left) * t
        assert f.void_volume == pytest.approx(gap, rel=2e-4)  # measured 5.0e-5 at 800 cells
        w &= np.abs(f.r - x0) > gap + 3 * dx.mean()
    errors = [_rel_l1(q[w], qe[w], dx[w]) for q, qe in ((f.rho, re), (f.u, ue), (f.p, pe))]
    assert errors == [pytest.approx(0, abs=lim) for lim in limits], f"{name}: L1 errors {errors}"


# ---- convergence of the cylindrical and spherical modes ------------------------------------------
@pytest.mark.parametrize("geometry", ["cylindrical", "spherical"])
@pytest.mark.parametrize("amplitude, t, max_err", [(0.5e9, 2.5e-9, 5e-4), (50e6, 9e-9, 7e-3)],
                         ids=["converging 0.5 GPa pulse", "through the focus, 50 MPa"])
@pytest.mark.slow
def test_smooth_pulse_converges_at_second_order(geometry, amplitude, t, max_err):
    """Gaussian pressure pulse at 0.55 R (width 0.05 R), at rest; L1 error of p against a run 4x finer
    than the finest. Measured rates 2.04-2.16 (2.5 ns) and 2.1-2.2 (9 ns, after the focus at ~7 ns); errors at
    400 cells 2.6e-4 / 2.7e-4 (2.5 ns), at 200 cells 3.6e-3 / 4.8e-3 (9 ns; cylindrical / spherical)."""
    eos = tin(-1.9e9)

    def rho(r):
        return radial._eos_density(eos, amplitude * np.exp(-(((r - 0.55 * R) / (0.05 * R)) ** 2)))

    cells = (100, 200) if t > 5e-9 else (100, 200, 400)
    ref = radial.solve(eos, geometry, R, rho, np.zeros_like, [t], cells=4 * cells[-1]).frames[-1]
    errs = []
    for n in cells:
        f = radial.solve(eos, geometry, R, rho, np.zeros_like, [t], cells=n).frames[-1]
        errs.append(np.sum(np.abs(f.p - np.interp(f.r, ref.r, ref.p)) * np.diff(f.r_faces)) / (R * amplitude))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates > 1.8), f"{geometry}: errors {errs}, rates {rates}"
    assert errs[-1] < max_err


# ---- conservation and rest ---------------------------------------------------------------------
def _shell(eos, length):
    return radial.shell_state(eos, length)


@pytest.mark.parametrize("inner", ["free", "wall"])
def test_planar_mass_and_momentum_to_round_off(inner):
    """Isolated slab (both faces free): total momentum stays 0; with the wall: it equals the wall impulse."""
    eos = tin(-50e6)
    rho, u = _shell(eos, R)
    sol = radial.solve(eos, "planar", R, rho, u, [5e-9, 12e-9], cells=200, inner=inner)
    scale = float(np.sum(sol.mass * np.abs(sol.frames[0].u)))  # momentum magnitude in the flow
    assert scale > 1e-4  # the slab is moving
    for f in sol.frames:
        vol = np.diff(f.r_faces)
        assert np.sum(f.rho * vol) == pytest.approx(sol.mass.sum(), rel=1e-14)
        momentum = float(np.sum(sol.mass * f.u))
        k = int(np.searchsorted(sol.history["t"], f.t))
        expected = sol.history["wall_impulse"][k] if inner == "wall" else 0.0
        assert abs(momentum - expected) <= 1e-12 * scale
    if inner == "wall":
        assert sol.history["wall_impulse"][-1] > 1e-3 * scale  # the wall did push


@pytest.mark.parametrize("geometry", list(radial.GEOMETRIES))
def test_uniform_body_at_rest_stays_at_rest(geometry):
    eos = tin(-50e6)
    sol = radial.solve(eos, geometry, R, np.full(200, eos.rho0), np.zeros(200), [5e-9], cells=200)
    f = sol.frames[-1]
    if geometry == "planar":  # exactly: p = 0 everywhere, every face Riemann problem is trivial
        assert np.all(f.u == 0.0) and np.all(f.rho == eos.rho0) and f.r_surface == R
    else:  # m / V(r) is rho0 to round-off, p = O(n B eps) ~ 1e-5 Pa: measured |u| <= 3e-12 m/s
        assert np.max(np.abs(f.u)) <= 1e-10
        assert np.max(np.abs(f.rho / eos.rho0 - 1.0)) <= 1e-14
        assert f.r_surface == pytest.approx(R, rel=1e-14)


# ---- focusing -----------------------------------------------------------------------------------
def test_converging_shocks_focus_earlier_and_stronger_than_planar():
    """10 GPa shell 0.5-0.6 R in a 25 um tin body: the shock focuses before the acoustic time 0.5 R / c0
    (it is supersonic and strengthens as it converges), spherical before cylindrical before planar, and the
    centre pressure peaks in that order. Planar: the wall sees the reflected shock, whose exact pressure
    is that of the Riemann problem (rho*, u*) | (rho*, -u*) behind the 10 GPa | 0 Pa shock (9.97 GPa)."""
    eos = tin(-50e6)
    rho, u = _shell(eos, R)
    focus = {g: radial.solve(eos, g, R, rho, u, [5.5e-9], cells=400).focus() for g in radial.GEOMETRIES}
    t_acoustic = 0.5 * R / eos.c0
    t_fastest = 0.5 * R / radial._eos_sound_speed(eos, rho_of(eos, 10e9))
    (t1, p1), (t2, p2), (t3, p3) = focus["planar"], focus["cylindrical"], focus["spherical"]
    assert t_fastest < t3 < t2 < t1 < t_acoustic
    assert p3 > p2 > p1
    st = star_state(rho_of(eos, 10e9), 0.0, eos.rho0, 0.0, eos)
    p_reflected = star_state(st.rho, st.u, st.rho, -st.u, eos).p
    assert p1 == pytest.approx(p_reflected, rel=0.08)  # measured 0.95-0.99 of it at 400-2000 cells


def test_spherical_focus_time_is_resolution_independent():
    eos = tin(-50e6)
    rho, u = _shell(eos, R)
    t200, _ = radial.solve(eos, "spherical", R, rho, u, [4.5e-9], cells=200).focus()
    t400, _ = radial.solve(eos, "spherical", R, rho, u, [4.5e-9], cells=400).focus()
    assert t400 == pytest.approx(t200, rel=2e-3)  # measured 4.0090 / 4.0061 ns; 4.0058-4.0059 at 500-4000


# ---- expansion: tension held or cavitated -------------------------------------------------------
def test_expansion_with_high_cut_off_holds_the_tension():
    """u = U r / R at 0 Pa: the interior tension grows as rho0 c0^2 d U t / R until the surface signal
    arrives; at the centre about -rho0 c0 d U (acoustic), here -1.31 GPa for U = 30 m/s: held at -1.9 GPa."""
    eos = tin(-1.9e9)
    rho, u = radial.expansion_state(eos, R, 30.0)
    sol = radial.solve(eos, "spherical", R, rho, u, [16e-9], cells=200)
    p_min = sol.history["p_centre"].min()
    assert -1.9e9 < p_min < -50e6
    assert p_min == pytest.approx(-eos.rho0 * eos.c0 * 3 * 30.0, rel=0.15)  # measured -1.19 / -1.21 / -1.23 GPa
    assert np.all(sol.history["r_cavity"] == 0.0) and sol.history["void_volume"].max() == 0.0


def test_expansion_with_low_cut_off_cavitates_the_core():
    """U = 2 m/s, p_cut = -50 MPa: cavitation starts when rho0 c0^2 3 U t / R = 50 MPa (7.13 ns) and
    reaches about R (1 - |p_cut| / (rho0 c0 3 U)) = 10.7 um (acoustic estimate); the radius converges."""
    eos = tin(-50e6)
    rho, u = radial.expansion_state(eos, R, 2.0)
    runs = [radial.solve(eos, "spherical", R, rho, u, [12e-9], cells=n) for n in (100, 200)]
    h = runs[-1].history
    assert h["p_centre"].min() == pytest.approx(-50e6, rel=1e-9)
    t_onset = h["t"][np.argmin(h["p_centre"])]  # the first time the centre reaches the cut-off
    assert t_onset == pytest.approx(50e6 * R / (eos.rho0 * eos.c0**2 * 3 * 2.0), rel=0.02)  # measured 7.19 ns
    assert h["r_cavity"][h["t"] < t_onset].max() == 0.0 and h["r_cavity"].max() > 0.0
    r_max = [s.history["r_cavity"].max() for s in runs]
    assert r_max[-1] == pytest.approx(R * (1 - 50e6 / (eos.rho0 * eos.c0 * 3 * 2.0)), rel=0.1)  # measured -7%
    assert r_max[0] == pytest.approx(r_max[1], rel=0.04)  # measured 9.76 / 10.01 / 10.19 / 10.19 um, 100-800 cells


# ---- the solution object ------------------------------------------------------------------------
def test_which_modules_are_tested():
    assert radial.__name__ == "laserdrop.reference.radial"


def test_frames_and_sampler():
    eos = tin(-50e6)
    rho, u = _shell(eos, R)
    sol = radial.solve(eos, "cylindrical", R, rho, u, [0.0, 1e-9, 6e-9], cells=100)
    assert [f.t for f in sol.frames] == [0.0, 1e-9, 6e-9]
    f0 = sol.at(0.0)
    assert f0.sample([0.55 * R])["p"][0] == pytest.approx(10e9, rel=1e-12)
    f = sol.at(6e-9)  # the outward wave has reached the surface (0.4 R / c0 = 5 ns)
    s = f.sample(np.array([0.0, f.r[10], 2 * R]))
    assert s["rho"][1] == f.rho[10] and s["rho"][0] == f.rho[0] and np.isnan(s["p"][2])
    assert f.r.size == 100 and f.r_faces.size == 101 and f.r_surface > R


@pytest.mark.parametrize("kwargs", [{"geometry": "conical"}, {"geometry": "spherical", "inner": "free"},
                                    {"geometry": "planar", "limiter": "superbee"}, {"geometry": "planar", "cfl": 1.5}])
def test_bad_arguments_raise(kwargs):
    eos = tin(-50e6)
    args = {"eos": eos, "radius": R, "rho0_r": np.full(10, eos.rho0), "u0_r": np.zeros(10), "times": [1e-9],
            "cells": 10}
    with pytest.raises(ValueError):
        radial.solve(**{**args, **kwargs})
