"""The axisymmetric (r, z) mode: ring measures, balance at the axis, conservation, a small implosion
against the spherical reference, and the refusal of set-ups that are not axisymmetric."""

import math

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation
from laserdrop.errors import ConfigError
from laserdrop.scenes.axisymmetric import half_disc, revolve

RZ = 'domain.geometry="axisymmetric"'


def ball(extra=(), resolution=12.0):
    use_backend("cpu", "f64")
    return Simulation(scenes.resolve({"scene": "implosion"}, ["dim=3", RZ, f"implosion.resolution={resolution}",
                                                              "output.render=false", *extra]))


def test_ring_volumes_of_the_half_disc_sum_to_the_sphere():
    radius = 25e-6
    err = []
    for res in (20, 40, 80):
        g = half_disc(radius, radius / res)
        assert (g.positions[:, 0] > 0).all()
        err.append(abs(g.volumes.sum() / (4.0 / 3.0 * math.pi * radius**3) - 1.0))
    assert err[0] < 1e-2 and err[2] < 2e-4 and err[2] < err[0]
    # the axis is not a free surface: the innermost column is deep inside
    g = half_disc(radius, radius / 20)
    assert g.layer[np.argmin(np.hypot(*g.positions.T))] > 5


def test_uniform_pressure_is_in_balance_inside_and_next_to_the_axis():
    sim = ball(["implosion.ring_inner=0.0", "implosion.ring_outer=0.9999", "implosion.pressure=1e9"], 16.0)
    sim.scheme.rhs(1e-12)
    n = sim.ps.n
    x, dmom = sim.ps.x.to_numpy()[:n], sim.ps.dmom.to_numpy()[:n]
    m, h = sim.ps.m.to_numpy()[:n], float(sim.ps.h.to_numpy()[:n].max())
    acc = np.linalg.norm(dmom, axis=1) / m / (1e9 / (7300.0 * h))  # in units of p / (rho h)
    inside = np.linalg.norm(x, axis=1) < 25e-6 - 3.0 * h
    assert (inside & (x[:, 0] < 2.0 * h)).sum() >= 5  # rings next to the axis are tested
    assert acc[inside].max() < 1e-12
    assert acc[~inside].max() > 0.5  # the free surface is pushed by the pressure


def test_uniform_tension_does_not_pull_the_poles_onto_the_axis():
    """A ball in uniform tension (-1 GPa): at the poles the free surface is normal to the axis, so the
    rings there are pulled along z, not towards the axis (the 3D lattice ball: a_r = 0 there).  With the
    exact hoop source of a free surface next to the axis the innermost ring was pulled inward with 0.43 of
    its axial acceleration, and a ring of strongly held liquid collapsed onto the axis."""
    sim = ball(["implosion.pressure=0.0", "eos.p_cut=-1.9e9"], 16.0)
    ps, n = sim.ps, sim.ps.n
    m = ps.m.to_numpy()
    m[:n] *= float(sim.eos.density(-1e9)) / sim.eos.rho0
    ps.m.from_numpy(m)
    sim.scheme.primitives()
    sim.scheme.rhs(1e-12)
    x, acc = ps.x.to_numpy()[:n], ps.dmom.to_numpy()[:n] / ps.m.to_numpy()[:n, None]
    h = float(ps.h.to_numpy()[:n].max())
    assert np.allclose(ps.p.to_numpy()[:n], -1e9, rtol=1e-12)
    poles = (x[:, 0] < 2.0 * h) & (np.abs(x[:, 1]) > 25e-6 - 0.5 * h)  # the outermost rings at the poles
    assert poles.sum() >= 4
    a_r, a_z = np.abs(acc[poles, 0]), np.abs(acc[poles, 1])
    assert a_z.min() > 0.3e9 / (7300.0 * h)  # the surface is pulled inward along z, as it should be
    assert (a_r < 0.1 * a_z).all()  # the 3D lattice ball: up to 0.047 at r = 2h (the tilt of the surface)
    inner = x[poles, 0] < h
    assert inner.any() and (a_r[inner] < 1e-9 * a_z[inner]).all()


def test_a_fragment_keeps_its_volume_and_speed_and_merges_with_its_image_on_the_axis():
    """An isolated torn ring (a fragment) flying onto the axis: no hoop stretch (its volume is kept: an
    unresolved torus thickens instead) and no hoop force (its speed is kept) while it is alone; next to
    the axis it meets its own image and the two come to rest there as one drop, never at r < 0 and with
    no collapse.  With the exact stretch and source the torn ring's hoop tension pulls it onto the
    axis, where it is compressed to TPa."""
    sim = ball(["implosion.pressure=0.0", "eos.p_cut=-1.9e9"], 8.0)
    ps, n = sim.ps, sim.ps.n
    h = float(ps.h.to_numpy()[:n].max())
    k = n - 1
    x, mom, m, w = ps.x.to_numpy(), ps.mom.to_numpy(), ps.m.to_numpy(), ps.w.to_numpy()
    w[k] *= 1.5 * h / x[k, 0]  # the same meridional area at the new radius
    x[k] = (1.5 * h, 25e-6 + 6.0 * h)  # above the ball, beyond every support
    m[k] = 0.9 * float(sim.eos.cut_off_density()) * w[k]  # torn: below the cut-off density
    mom[k] = m[k] * np.array([-200.0, 0.0])
    for f, a in ((ps.x, x), (ps.w, w), (ps.m, m), (ps.mom, mom)):
        f.from_numpy(a)
    sim.scheme.primitives()
    sim.energy0 = math.inf  # the watchdog's lowest energy: from the moving fragment's first step on
    track = []  # r, u_r, w, p of the fragment
    for _ in range(300):
        sim.advance_steps(1)
        track.append((ps.x.to_numpy()[k, 0], ps.mom.to_numpy()[k, 0] / ps.m.to_numpy()[k], ps.w.to_numpy()[k],
                      ps.p.to_numpy()[k]))
    r, u_r, vol, p = np.array(track).T
    alone = r > 1.25 * h  # its own image beyond the support
    assert alone.sum() >= 5
    assert np.abs(vol[alone] / w[k] - 1.0).max() < 1e-12 and np.abs(u_r[alone] + 200.0).max() < 1e-9
    assert r.min() >= 0.0 and r[-1] < h and abs(u_r[-1]) < 1.0  # at rest on the axis with its image
    assert np.abs(p).max() < 1e10  # the two halves meet at about 200 m/s: GPa, not the TPa of a collapse


def test_liquid_at_rest_and_in_uniform_motion_stays_so_next_to_the_axis():
    sim = ball(["implosion.pressure=0.0", "perturb.velocity=[0.0, 0.0, 100.0]"], 8.0)
    sim.advance_steps(1000)
    u = sim.fields()["velocity"]
    assert np.abs(u[:, 0]).max() < 1e-9 and np.abs(u[:, 2] - 100.0).max() < 1e-9
    assert abs(u[:, 1]).max() == 0.0


def test_mass_and_axial_momentum_are_conserved_to_round_off():
    sim = ball(["perturb.velocity=[0.0, 0.0, 300.0]", "implosion.expansion_velocity=50.0"], 10.0)
    f0 = sim.fields()
    sim.advance_steps(60)
    f1 = sim.fields()
    assert abs(f1["mass"].sum() / f0["mass"].sum() - 1.0) < 1e-14
    scale = float((f1["mass"] * np.linalg.norm(f1["velocity"], axis=1)).sum())
    pz0, pz1 = f0["momentum_body"][:, 2].sum(), f1["momentum_body"][:, 2].sum()
    assert abs(pz1 - pz0) < 1e-14 * scale
    assert np.abs(f1["momentum_body"][:, :2]).max() == 0.0
    assert np.abs(f1["velocity"][:, 0]).max() > 10.0  # the ring's pressure drove a real radial flow


def test_small_axisymmetric_implosion_against_the_spherical_reference():
    use_backend("cpu", "f64")
    from laserdrop.app.validation.radial import implosion_row

    r = implosion_row(3, 15.0, 24, 9e-9, [RZ])
    # the 3D lattice ball at the same R/dx: 7.0% / 1.3% / 12.5% (docs/validation.md)
    assert r["l1_p_before"] < 0.08 and r["l1_p_after"] < 0.02 and r["focus_time_rel_err"] < 0.1
    assert r["particles"] == 2 * r["simulated"]  # the half-disc's upper quarter with the plane z = 0


def test_revolved_rings_keep_volume_and_mass():
    sim = ball([], 10.0)
    f = sim.fields()
    rev = revolve(f, sim.initial.spacing)
    assert len(rev["x"]) > 5 * len(f["x"])
    for k in ("volume", "mass"):
        assert np.isclose(rev[k].sum(), f[k].sum(), rtol=1e-12)
    r_rev = np.sort(np.hypot(rev["x"][:, 0], rev["x"][:, 1]))
    assert r_rev.min() > 0 and abs(r_rev.max() - f["x"][:, 0].max()) < 1e-12


@pytest.mark.parametrize("scene,over,text", [
    ("implosion", ["dim=2", RZ], "dim=2"),
    ("implosion", ["dim=3", RZ, "perturb.jitter=0.1"], "jitter"),
    ("implosion", ["dim=3", RZ, "perturb.velocity=[1.0, 0.0, 0.0]"], "along z"),
    ("shock_tube", ["dim=3", RZ], "dim"),
])
def test_set_ups_that_are_not_axisymmetric_are_refused(scene, over, text):
    with pytest.raises(ConfigError) as exc:
        scenes.resolve({"scene": scene}, over)
    assert text in str(exc.value) and "\n" not in str(exc.value)
