"""In-kernel Riemann solvers against the exact solver (reference/tait_riemann.py), plus properties.

Table-driven (Toro-style star values): each solver's star pressure and velocity for tin states from
weak to 125 GPa, compared with ``exact.star_state``; properties: consistency for equal states, mirror
symmetry, star pressure clipped at the cut-off.  The default ``adaptive`` solver is also checked
against the exact solver on a table of hard pairs and on random pairs (hypothesis), and its fitted
wave curves (tait_fits.py) against the exact Tait curves.
"""

import numpy as np
import pytest
from conftest import use_backend
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from laserdrop.config import schema
from laserdrop.config.schema import RIEMANN_SOLVERS
from laserdrop.reference import tait_riemann as exact
from laserdrop.sph import tait_fits
from laserdrop.sph.eos import Tait
from laserdrop.sph.eos_funcs import TaitFuncs
from laserdrop.sph.riemann import RIEMANN, evaluate

TIN = dict(rho0=7300.0, c0=2000.0, n=7.15)
# (p_l, u_l, p_r, u_r)
CASES = [
    (1e8, 0.0, 0.0, 0.0),
    (1e9, 0.0, 1e5, 0.0),
    (10e9, 0.0, 0.0, 0.0),
    (1.25e11, 0.0, 0.0, 0.0),
    (0.0, 100.0, 0.0, -100.0),
    (0.0, -50.0, 0.0, 50.0),
    (2e9, 30.0, 5e8, -20.0),
]
# relative tolerance on (p* - p_mean) scale, per solver: the exact solver must agree to 1e-9,
# approximate solvers within their known accuracy for weak waves and loosely for strong ones
TOL = {"exact": {"weak": 1e-9, "strong": 1e-9}, "adaptive": {"weak": 1e-3, "strong": 3e-3},
       "acoustic": {"weak": 0.03, "strong": 0.3},
       "hll": {"weak": 0.05, "strong": 0.3}, "zhang": {"weak": 0.03, "strong": 0.3}}
# Zhang-Hu-Adams scale the pressure dissipation by beta = min(3 max(u_l - u_r, 0)/c, 1) on purpose
# (low dissipation): in a 100 m/s collision it keeps 30% of the acoustic pressure rise, in an
# expansion none (no tension).  Where u_l != u_r its star pressure is checked against that design.


def _solve(eos, name, states):
    """Run solver ``name`` on rows (rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r); return (n, 5)."""
    return evaluate(name, TaitFuncs(eos), states)


def _row(eos, p_l, u_l, p_r, u_r):
    rl, rr = eos.density(p_l), eos.density(p_r)
    return [rl, u_l, eos.pressure_tait(rl), eos.sound_speed(rl),
            rr, u_r, eos.pressure_tait(rr), eos.sound_speed(rr)]


@pytest.mark.parametrize("name", list(RIEMANN))
def test_star_state_against_exact(name):
    use_backend("cpu", "f64")
    eos = Tait(**TIN, p_cut=-1.9e9)
    ref_eos = Tait(**TIN, p_cut=-np.inf)
    rows = [_row(eos, *c) for c in CASES]
    got = _solve(eos, name, rows)
    for (p_l, u_l, p_r, u_r), g in zip(CASES, got):
        st = exact.star_state(eos.density(p_l), u_l, eos.density(p_r), u_r, ref_eos)
        strength = abs(p_l - p_r) + eos.density(0.0) * eos.c0 * abs(u_l - u_r)
        tol = TOL[name]["strong" if strength > 0.3 * eos.B else "weak"]
        if name == "zhang" and u_l != u_r and p_l == p_r:
            z = eos.rho0 * eos.c0
            beta = min(3 * max(u_l - u_r, 0.0) / eos.c0, 1.0)
            assert g[2] == pytest.approx(p_l + beta * z * (u_l - u_r) / 2, rel=0.02, abs=1e-3 * eos.B)
            continue
        scale_p = strength  # errors are measured relative to the wave strength
        scale_u = strength / (eos.rho0 * eos.c0)
        assert abs(g[2] - st.p) <= tol * scale_p + 1e-6 * eos.B, (name, p_l, p_r, g[2], st.p)
        assert abs(g[1] - st.u) <= tol * scale_u + 1e-9, (name, g[1], st.u)
        if name == "exact":
            assert abs(g[0] - st.rho) <= 1e-9 * st.rho
        assert g[3] <= g[1] <= g[4]  # wave speeds bracket the star velocity


@pytest.mark.parametrize("name", list(RIEMANN))
def test_properties(name, arch):
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = Tait(**TIN, p_cut=-50e6)
    rng = np.random.default_rng(3)
    p = rng.uniform(0, 2e10, size=(40, 2))
    u = rng.uniform(-300, 300, size=(40, 2))
    rows = [_row(eos, p[k, 0], u[k, 0], p[k, 1], u[k, 1]) for k in range(40)]
    mirror = [[r[4], -r[5], r[6], r[7], r[0], -r[1], r[2], r[3]] for r in rows]
    equal = [r[:4] + r[:4] for r in rows]
    a, b, c = (_solve(eos, name, x) for x in (rows, mirror, equal))
    rtol = 1e-9 if arch == "cpu" else 1e-4
    # mirror symmetry: same pressure and density, negated velocity
    assert np.allclose(a[:, 2], b[:, 2], rtol=rtol, atol=rtol * eos.B)
    assert np.allclose(a[:, 1], -b[:, 1], rtol=rtol, atol=1e-6 if arch == "cpu" else 1e-2)
    assert np.allclose(a[:, 0], b[:, 0], rtol=rtol)
    # consistency: equal states give back the state
    eq = np.asarray(equal)
    assert np.allclose(c[:, 2], eq[:, 2], rtol=rtol, atol=rtol * eos.B)
    assert np.allclose(c[:, 1], eq[:, 1], rtol=rtol, atol=1e-6 if arch == "cpu" else 1e-2)
    # strong expansion: the star pressure is clipped at the cut-off
    pull = [_row(eos, 0.0, -400.0, 0.0, 400.0)]
    p_pull = _solve(eos, name, pull)[0, 2]
    if name == "zhang":  # no dissipation in expansion: the mean pressure, no tension
        assert p_pull == pytest.approx(0.0, abs=1e-6 * eos.B)
    else:
        assert p_pull == pytest.approx(eos.p_cut, rel=1e-6)


@pytest.mark.parametrize("name", ["exact", "adaptive", "acoustic"])
def test_weak_jumps_with_the_schemes_linearised_density(name):
    """The scheme passes a reconstructed pressure with a density linearised about the particle, not
    the Tait density of that pressure.  In a weak jump (acoustic waves) that difference, 1e-8 of rho
    here, is the size of rho* - rho_K, so a shock speed from mass conservation on the passed density
    was off by up to 27 km/s (the interface then sampled the wrong side: a 10 MPa pulse in the droplet
    lost a quarter of its impulse with ``exact``).  The star state and the wave speeds must be those of
    the consistent states, to the jump's order."""
    use_backend("cpu", "f64")
    eos = Tait(**TIN, p_cut=-3e9)
    rng = np.random.default_rng(5)
    k = 400
    p = rng.uniform(-1e6, 1e7, k)
    u = rng.uniform(-1.0, 1.0, k)
    dp = rng.normal(0.0, 1.0, k) * 10 ** rng.uniform(-2, 5, k)  # jumps from 0.01 Pa to 0.1 MPa
    du = rng.normal(0.0, 1.0, k) * 10 ** rng.uniform(-8, -2, k)
    rows = [_row(eos, p[i], u[i], p[i] + dp[i], u[i] + du[i]) for i in range(k)]
    off = [list(r) for r in rows]
    for r in off:
        r[0] *= 1.0 + 1e-8 * rng.normal()
        r[4] *= 1.0 + 1e-8 * rng.normal()
    good, got = _solve(eos, name, rows), _solve(eos, name, off)
    scale = np.abs(dp) + eos.rho0 * eos.c0 * np.abs(du)
    assert np.all(np.abs(got[:, 2] - good[:, 2]) <= 1e-3 * scale + 1e-9 * eos.B)
    assert np.all(np.abs(got[:, 3] - good[:, 3]) < 1.0) and np.all(np.abs(got[:, 4] - good[:, 4]) < 1.0)
    c = np.array([r[3] for r in rows])
    assert np.all(np.abs(got[:, 3] - (u - c)) < 2.0) and np.all(np.abs(got[:, 4] - (u + du + c)) < 2.0)


def test_exact_in_f32_stops_at_its_precision():
    """In f32, Newton stops at a step of NEWTON_RTOL['f32'] (|p| + B) (the f64 tolerance lies below
    f32's round-off noise: with it every pair would run all iterations); the star pressure keeps f32's accuracy:
    within 2e-6 of (|p*| + B) of the exact solution on random pairs up to 20 GPa and 300 m/s."""
    from laserdrop.sph.riemann import NEWTON_RTOL, newton_rtol

    use_backend("cpu", "f32")
    assert newton_rtol() == NEWTON_RTOL["f32"]
    eos = Tait(**TIN, p_cut=-1.9e9)
    ref_eos = Tait(**TIN, p_cut=-np.inf)
    rng = np.random.default_rng(11)
    p = rng.uniform(0, 2e10, (60, 2))
    u = rng.uniform(-300, 300, (60, 2))
    got = _solve(eos, "exact", [_row(eos, p[k, 0], u[k, 0], p[k, 1], u[k, 1]) for k in range(60)])
    for k in range(60):
        st = exact.star_state(eos.density(p[k, 0]), u[k, 0], eos.density(p[k, 1]), u[k, 1], ref_eos)
        assert abs(got[k, 2] - st.p) <= 2e-6 * (abs(st.p) + eos.B), (k, got[k, 2], st.p)


def test_registry_names_match_the_schema():
    assert list(RIEMANN) == list(RIEMANN_SOLVERS)


# ---- the default solver (adaptive) against the exact solver ------------------------------------
# Range of the acceptance test: pressures from the cut-off p_cut = -50 MPa to the laser pressure
# 1.25e11 Pa, velocities -2000 .. 2000 m/s, tin (B = 4.084 GPa).  Error measure of the star
# pressure: |p* - p*_exact| / max(|p*_exact|, 1 MPa) (p* crosses zero: the 1 MPa floor is 2% of the
# cut-off); required <= 2% (measured: 5e-3 at most, where the acoustic branch serves weak jumps that
# end near 0 Pa; 1.6e-3 for strong ones; 1.2e-4 for the 125 GPa | 0 Pa pair).
P_CUT, P_MAX, U_MAX = -50e6, 1.25e11, 2000.0
P_FLOOR_ERR = 1e6
HARD = [  # (p_l, u_l, p_r, u_r)
    (1.25e11, 0.0, 0.0, 0.0),  # the first laser-liquid pair: p* 35.36 GPa, u* 1147.3 m/s
    (0.0, 0.0, 1.25e11, 0.0),  # its mirror
    (1.25e11, 0.0, P_CUT, 0.0),  # laser layer against liquid at the cut-off
    (10e9, 0.0, 0.0, 0.0),  # the validation shock tube: p* 4.127 GPa
    (1.25e11, U_MAX, 0.0, -U_MAX),  # strongest collision of the range (two shocks)
    (0.0, U_MAX, 0.0, -U_MAX),  # two strong shocks from rest pressure
    (1.25e11, U_MAX, 1.25e11, -U_MAX),
    (1.25e11, -U_MAX, 0.0, U_MAX),  # strong expansion: cavitation, p* = p_cut
    (P_CUT, -U_MAX, P_CUT, U_MAX),
    (P_CUT, 0.0, P_CUT, 0.0),  # equal states at the cut-off
    (P_CUT, 10.0, P_CUT, -10.0),  # weak collision at the cut-off
    (P_CUT, -10.0, P_CUT, 10.0),  # weak expansion at the cut-off: clipped
    (P_CUT + 1e6, 0.0, 1e9, 0.0),  # near the cut-off against 1 GPa
    (-49.9e6, 100.0, 2e9, -100.0),
    (0.0, 50.0, 0.0, -50.0),  # weak collision (acoustic branch)
    (1e5, 0.0, 0.0, 0.0),
    (3e10, 500.0, 1e9, 300.0),
    (5e10, -700.0, 4e10, 900.0),
]


def _exact_row(eos, p_l, u_l, p_r, u_r):
    st_ = exact.star_state(eos.density(p_l), u_l, eos.density(p_r), u_r, eos)
    return st_.p, st_.u, st_.rho


def _check_adaptive(eos, rows, got, tol_p=0.02):
    """Errors of the adaptive star states against exact.star_state; returns the largest p* error."""
    worst = 0.0
    z0 = eos.rho0 * eos.c0
    for (p_l, u_l, p_r, u_r), g in zip(rows, got):
        p_ex, u_ex, _ = _exact_row(eos, p_l, u_l, p_r, u_r)
        err = abs(g[2] - p_ex) / max(abs(p_ex), P_FLOOR_ERR)
        worst = max(worst, err)
        assert err <= tol_p, (p_l, u_l, p_r, u_r, g[2], p_ex)
        u_scale = abs(u_l - u_r) + abs(p_l - p_r) / z0 + 1.0  # velocity scale of the problem
        assert abs(g[1] - u_ex) <= 2e-3 * u_scale, (p_l, u_l, p_r, u_r, g[1], u_ex)
        assert g[2] >= eos.p_floor * (1.0 + 1e-6)
        assert g[3] <= g[1] <= g[4]
    return worst


def test_adaptive_is_the_default():
    assert schema.SCHEMA["scheme"]["riemann"].default == "adaptive"


def test_adaptive_hard_pairs(arch):
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = Tait(**TIN, p_cut=P_CUT)
    got = _solve(eos, "adaptive", [_row(eos, *c) for c in HARD])
    worst = _check_adaptive(eos, HARD, got)
    assert worst < 6e-3
    # the laser pair to 2e-4, with its density and the shock speed from mass conservation
    p_ex, u_ex, rho_ex = _exact_row(eos, *HARD[0])
    g = got[0]
    assert g[2] == pytest.approx(p_ex, rel=2e-4) and p_ex == pytest.approx(3.536e10, rel=1e-3)
    assert g[1] == pytest.approx(u_ex, rel=2e-4) and g[0] == pytest.approx(rho_ex, rel=2e-4)
    rho_r = eos.density(0.0)
    assert g[4] == pytest.approx(rho_ex * u_ex / (rho_ex - rho_r), rel=2e-3)  # S = [rho u] / [rho]
    assert g[3] == pytest.approx(-float(eos.sound_speed(eos.density(1.25e11))), rel=1e-6)  # fan head
    # the mirror pair: the same pressure, negated velocity and speeds
    assert got[1][2] == pytest.approx(g[2], rel=1e-9 if arch == "cpu" else 1e-5)
    assert got[1][1] == pytest.approx(-g[1], rel=1e-9 if arch == "cpu" else 1e-5)
    assert got[1][3] == pytest.approx(-g[4], rel=1e-9 if arch == "cpu" else 1e-5)
    # cavitating expansions are clipped at the cut-off
    assert got[7][2] == pytest.approx(P_CUT, rel=1e-9) and got[8][2] == pytest.approx(P_CUT, rel=1e-9)


_pressure = st.one_of(st.floats(P_CUT, P_MAX), st.floats(-6.0, np.log10(P_MAX)).map(lambda e: 10.0 ** e),
                      st.sampled_from([P_CUT, P_CUT + 1.0, -49e6, 0.0, 1e5, P_MAX]))
_velocity = st.one_of(st.floats(-U_MAX, U_MAX), st.sampled_from([-U_MAX, 0.0, U_MAX]))
_pair = st.tuples(_pressure, _velocity, _pressure, _velocity)


def test_adaptive_random_pairs_against_exact(arch):
    """Random pairs over the whole range: p* within 2% of the exact solution (1 MPa floor)."""
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = Tait(**TIN, p_cut=P_CUT)
    batch = 64
    funcs = TaitFuncs(eos)
    # derandomized: the same pairs on every run, so that CI cannot fail by the draw; a pair the random
    # search once found outside the tolerance is kept below as a known failure
    @settings(max_examples=25 if arch == "cpu" else 8, deadline=None, derandomize=True, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
    @given(st.lists(_pair, min_size=batch, max_size=batch))
    def check(rows):
        _check_adaptive(eos, rows, evaluate("adaptive", funcs, [_row(eos, *r) for r in rows]))

    check()


# Double rarefactions from tens of GPa to near 0 Pa, where p* is a small part of either side's p + B:
# a random search over pairs found them (p* up to 20% off without the deep-rarefaction fit H of tait_fits).
DEEP_RAREFACTIONS = [  # (p_l, u_l, p_r, u_r)
    (125e9, -2000.0, 83642943118.17322, 2000.0),
    (6.347e10, -1973.0, 8.808e10, 1386.0),
    (5.634e10, -1641.0, 6.319e10, 1301.0),
    (5.39e10, -1866.0, 4.763e10, 806.0),
]


def test_adaptive_deep_double_rarefactions(arch):
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = Tait(**TIN, p_cut=P_CUT)
    got = _solve(eos, "adaptive", [_row(eos, *r) for r in DEEP_RAREFACTIONS])
    worst = _check_adaptive(eos, DEEP_RAREFACTIONS, got)
    # measured: 3.3e-4 (f64), 6.5e-4 (f32: p* + B = 4 GPa carries 250 Pa of round-off, y_K more)
    assert worst < (1e-3 if arch == "cpu" else 3e-3)


def test_tait_fits_accuracy():
    """The fitted wave curves of the adaptive solver against the exact Tait curves (tait_fits.py)."""
    for n in (7.15, 7.0, 6.0):
        err = tait_fits.max_fit_error(n)
        assert err["R"] < 1e-4 and err["W"] < 2e-4 and err["Phi"] < 1e-3 and err["T"] < 1e-3, (n, err)
        assert err["H"] < 3e-6, (n, err)  # deep rarefactions: relative error of p + B itself
    # the wave functions the fits stand for agree with exact.wave_function (shock branch)
    eos = Tait(**TIN, p_cut=P_CUT)
    rho_k = float(eos.density(1e9))
    c_k = float(eos.sound_speed(rho_k))
    for xi in (1.01, 1.5, 2.7, 6.0):
        rho = rho_k * xi ** (2.0 / (eos.n - 1.0))
        f_ex = exact.wave_function(float(eos.pressure_tait(rho)), rho_k, eos)[0]
        r, _ = tait_fits.shock_eval(tait_fits.shock_fit(eos.n), xi - 1.0, eos.n)
        assert c_k * (xi - 1.0) * r == pytest.approx(f_ex, rel=1e-4)
