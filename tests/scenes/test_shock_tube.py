"""The SPH-ALE scheme on 1D liquid-tin Riemann problems against the exact solution.

Small cases (a few hundred to 1000 particles, a few tens of ns): accuracy of MUSCL-Hancock and
Godunov, convergence with resolution, conservation to round-off, hard cases, the cavitation gap,
mirror symmetry and cpu/vulkan agreement.
"""

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation
from laserdrop.reference import tait_riemann as exact


def tube(overrides=(), arch="cpu", precision="f64", threads=None):
    use_backend(arch, precision, threads)
    cfg = scenes.resolve({"scene": "shock_tube"}, list(overrides))
    sim = Simulation(cfg)
    sim.advance_to(cfg["time"]["end"])
    return sim, sim.fields()


def l1(sim, fields):
    return sim.scene.errors(fields, sim.t)["l1_density"]


def test_muscl_accurate_and_better_than_godunov():
    sim_m, f_m = tube(["tube.particles=1000"])
    sim_g, f_g = tube(["tube.particles=1000", "scheme.order='godunov'"])
    e_m, e_g = l1(sim_m, f_m), l1(sim_g, f_g)
    assert e_m < 5e-3
    assert e_g > 1.5 * e_m
    # the star state is reproduced in the plateau between rarefaction tail and shock
    x = f_m["x"][:, 0]
    contact = 229.38 * sim_m.t  # the particles that started at the diaphragm carry a start-up blip
    plateau = (x > -0.08e-3) & (x < 0.08e-3) & (np.abs(x - contact) > 0.01e-3)
    assert np.allclose(f_m["pressure"][plateau], 4.127e9, rtol=0.01)
    assert np.allclose(f_m["velocity"][plateau, 0], 229.38, rtol=0.01)


@pytest.mark.parametrize("order", ["muscl", "godunov"])
def test_error_falls_with_resolution(order):
    errs = [l1(*tube([f"tube.particles={n}", f"scheme.order='{order}'", "time.end=30e-9"])) for n in (250, 500, 1000)]
    assert errs[0] > errs[1] > errs[2]
    order_obs = np.log2(errs[0] / errs[2]) / 2
    assert order_obs > 0.5  # shocks limit L1 convergence to first order at best


@pytest.mark.parametrize("riemann", ["adaptive", "exact", "acoustic", "hll", "zhang"])
def test_every_riemann_solver_runs_the_tube(riemann):
    sim, f = tube(["tube.particles=400", "time.end=20e-9", f"scheme.riemann='{riemann}'"])
    assert l1(sim, f) < 1.5e-2


@pytest.mark.parametrize("precision,tol", [("f64", 1e-13), ("f32", 1e-5)])
def test_conservation_to_round_off(precision, tol):
    sim, f = tube(["tube.particles=500", "time.end=30e-9", "tube.right.velocity=-100.0"], precision=precision)
    m0 = sim.initial.volumes * sim.initial.density
    mom0 = (m0[:, None] * sim.initial.velocity).sum(axis=0)
    scale = np.abs(f["momentum"]).sum()
    assert abs(f["mass"].sum() - m0.sum()) <= tol * m0.sum()
    assert np.all(np.abs(f["momentum"].sum(axis=0) - mom0) <= tol * scale)


def test_strong_shock_125_gpa_stable():
    sim, f = tube(["tube.particles=800", "tube.left.pressure=1.25e11", "time.end=20e-9"])
    assert np.all(np.isfinite(f["density"])) and np.all(f["density"] > 0)
    assert np.all(f["pressure"] >= sim.eos.p_cut - 1e-6 * sim.eos.B)
    assert l1(sim, f) < 2e-2
    x = f["x"][:, 0]
    # star plateau from the rarefaction tail (-0.083 mm) to the shock (+0.084 mm), away from the contact blip
    plateau = ((x > -0.06e-3) & (x < -0.01e-3)) | ((x > 0.035e-3) & (x < 0.07e-3))
    assert np.allclose(f["pressure"][plateau], 3.536e10, rtol=0.03)


def test_two_rarefactions_without_and_with_cavitation():
    common = ["tube.particles=600", "tube.left.pressure=0.0", "tube.right.pressure=0.0",
              "tube.left.velocity=-50.0", "tube.right.velocity=50.0", "time.end=30e-9"]
    sim, f = tube(common + ["eos.p_cut=-1.9e9"])
    x = f["x"][:, 0]
    centre = np.abs(x) < 0.02e-3
    assert np.allclose(f["pressure"][centre], -0.6931e9, rtol=0.03)  # exact p* (no cavitation)
    assert l1(sim, f) < 5e-3
    dx = sim.initial.spacing
    assert np.diff(np.sort(x)).max() < 1.5 * dx
    sim, f = tube(common + ["eos.p_cut=-50e6"])
    x = np.sort(f["x"][:, 0])
    # the liquid breaks: the exact solution opens a gap between material moving at u_left* and u_right*
    st = exact.star_state(sim.eos.rho0, -50.0, sim.eos.rho0, 50.0, sim.eos)
    assert st.cavitated
    gap_exact = (st.u_right - st.u_left) * sim.t
    gap = np.diff(x).max() - dx
    assert 0.6 * gap_exact < gap < 1.5 * gap_exact
    assert f["pressure"].min() >= -50e6 * (1 + 1e-9)


@pytest.mark.parametrize("speed", [100.0, 300.0])
def test_dilute_cavitated_liquid_hitting_liquid_stays_positive(speed):
    """Cavitated liquid (600 kg/m^3, p at the cut-off, c ~ 0.5 m/s) flying into liquid at +50 MPa.

    MUSCL lifts the cavitated particle's face pressure above the cut-off towards the liquid; the EoS
    linearised with its tiny sound speed gave a face density ~1e8 kg/m^3, and as the donor density of
    the mass flux it drained the particle below zero mass in the first step.
    """
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "shock_tube"}, ["tube.particles=200"])
    sim = Simulation(cfg)
    x, w = sim.initial.positions, sim.initial.volumes
    left = x[:, 0] < 0
    rho = np.where(left, 600.0, sim.eos.density(50e6))
    u = np.zeros_like(x)
    u[left, 0] = speed
    sim.ps.set_state(x, w, rho, u, cfg["scheme"]["h_factor"] * w)
    sim.scheme.primitives()
    m0 = sim.ps.m.to_numpy()
    sim.advance_steps(200)  # the watchdog (stable_dt) raises on a non-positive density
    m = sim.ps.m.to_numpy()
    assert m[left].min() > 0.5 * m0[left].min()  # the void side keeps its mass (only liquid gives mass away)
    assert abs(m.sum() - m0.sum()) <= 1e-13 * m0.sum()


def test_tension_is_held_and_the_cavity_opens_at_its_exact_width():
    """Sustained tension (the transport velocity of sph/transport.py): +-50 m/s at p_cut = -1.9 GPa stays
    at the exact p* with no gap at the diaphragm; at -50 MPa the cavity opens about (u_R* - u_L*) t."""
    common = ["tube.particles=2000", "tube.length=4e-3", "tube.left.pressure=0.0", "tube.right.pressure=0.0",
              "tube.left.velocity=-50.0", "tube.right.velocity=50.0"]
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "shock_tube"}, common + ["eos.p_cut=-1.9e9", "time.end=150e-9"])
    sim = Simulation(cfg)
    st = exact.star_state(sim.eos.rho0, -50.0, sim.eos.rho0, 50.0, sim.eos)
    dx = sim.initial.spacing
    for t in (50e-9, 100e-9, 150e-9):  # without shifting: gap 1.19, 1.41, 2.11 dx, p_c 0.3%, 3%, 27% off
        sim.advance_to(t)
        f = sim.fields()
        x = f["x"][:, 0]
        xs = np.sort(x)
        centre = np.abs(xs) < 0.1e-3
        assert np.diff(xs)[centre[1:] & centre[:-1]].max() < 1.1 * dx
        assert abs(np.mean(f["pressure"][np.abs(x) < 0.02e-3]) / st.p - 1) < 0.02
        assert l1(sim, f) < 5e-3
    sim, f = tube(common + ["eos.p_cut=-50e6", "time.end=250e-9"])
    st = exact.star_state(sim.eos.rho0, -50.0, sim.eos.rho0, 50.0, sim.eos)
    gap = np.diff(np.sort(f["x"][:, 0])).max() - sim.initial.spacing
    assert abs(gap / ((st.u_right - st.u_left) * sim.t) - 1) < 0.1  # without: +24%


def test_mirror_symmetry():
    _, a = tube(["tube.particles=400", "time.end=20e-9"])
    _, b = tube(["tube.particles=400", "time.end=20e-9", "tube.left.pressure=0.0", "tube.right.pressure=10e9"])
    ia = np.argsort(a["x"][:, 0])
    ib = np.argsort(-b["x"][:, 0])
    assert np.allclose(a["x"][ia, 0], -b["x"][ib, 0], rtol=0, atol=1e-12)
    assert np.allclose(a["density"][ia], b["density"][ib], rtol=1e-10)
    assert np.allclose(a["velocity"][ia, 0], -b["velocity"][ib, 0], atol=1e-7)


@pytest.mark.vulkan
def test_vulkan_agrees_with_cpu_f32():
    ov = ["tube.particles=500", "time.end=20e-9"]
    sim, c = tube(ov, arch="cpu", precision="f32")
    _, v = tube(ov, arch="vulkan", precision="f32")
    d_rho = np.abs(c["density"] - v["density"])
    assert d_rho.max() <= 1e-5 * np.abs(c["density"]).max()
    # the pressure is p(rho): it agrees as far as the density does, through the EoS's slope c^2 (n (p + B) / p
    # ~ 10 times the relative density difference at 10 GPa: about 1e-5 of the largest pressure from 1e-6 in
    # density), above the f32 floor of B ((rho / rho0)^n - 1), a few B eps
    floor = 8.0 * sim.eos.B * np.finfo(np.float32).eps
    assert np.all(np.abs(c["pressure"] - v["pressure"]) <= 2.0 * c["sound_speed"] ** 2 * d_rho + floor)
    assert np.abs(c["velocity"] - v["velocity"]).max() <= 1e-5 * np.abs(c["velocity"]).max()
    assert np.abs(c["x"] - v["x"]).max() <= 1e-5 * np.abs(c["x"]).max()
