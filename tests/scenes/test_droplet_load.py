"""The laser load of a fixed depth (laser.depth): which particles it loads, the same energy and added
mass at every resolution, the state of a partly loaded particle, the frame's fractions through the
mirror planes, and the flow's timeline columns.  numpy only (no Taichi): the scene's set-up."""

from __future__ import annotations

import math

import numpy as np
import pytest

from laserdrop import scenes
from laserdrop.errors import ConfigError
from laserdrop.scenes import geometry, laser_load, symmetry
from laserdrop.scenes.droplet import Droplet
from laserdrop.sph.eos import Tait

R = 25e-6
EOS = Tait(7300.0, 2000.0, 7.15, p_cut=-50e6)
P = 1.25e11


def _scene(*sets: str) -> Droplet:
    cfg = scenes.resolve({"scene": "droplet"}, ["output.render=false", *sets])
    sc = Droplet(cfg, Tait.from_config(cfg["eos"]))
    sc.initial()
    return sc


def _eps_l() -> float:
    """Tait elastic energy per volume of the loaded liquid [J/m^3] (1.74e10 at 125 GPa)."""
    rho_l = float(EOS.density(P))
    return rho_l * float(EOS.specific_energy(rho_l))


def test_depth_selects_the_particles_within_it():
    """1 um on the coarser preset (dx 1.38 um): the cells wholly in r > R - d + 0.1 um above z = 0
    carry the full load, the cells wholly below R - d - 0.1 um and those below z = 0 none, and the
    loaded volume is the continuum shell's."""
    sc = _scene("laser.depth=1e-6")
    init = sc._initial
    g = sc.particles()
    f = init.extra["laser_fraction"]
    x, s = g.positions, g.spacing
    ax = np.abs(x)
    r_near = np.linalg.norm(np.maximum(ax - 0.5 * s, 0.0), axis=1)
    r_far = np.linalg.norm(ax + 0.5 * s, axis=1)
    inner = R - 1e-6
    assert np.all(f[(r_near > inner + 0.1e-6) & (x[:, 2] > 0.5 * s)] == 1.0)
    assert np.all(f[r_far < inner - 0.1e-6] == 0.0) and np.all(f[x[:, 2] < 0.0] == 0.0)
    part = (f > 0.0) & (f < 1.0)
    assert part.sum() > 1000  # most of the 1 um layer is thinner than a cell
    assert np.all((r_near[part] < inner + 0.1e-6) | (x[part, 2] < 0.5 * s))
    assert sc.load["laser_inner_radius"] == pytest.approx(inner, abs=0.05 * s)
    shell = 2.0 / 3.0 * math.pi * (R**3 - inner**3)
    assert sc.load["laser_volume"] == pytest.approx(shell, rel=1e-9)
    assert sc.load["laser_thickness"] == pytest.approx(shell / (2.0 * math.pi * R**2), rel=1e-9)
    np.testing.assert_array_equal(init.extra["laser"], (f > 0.0).astype(np.uint8))
    # mirror images share their fraction: x -> -x, y -> -y, x <-> y
    key = {tuple(np.rint(p / s * 2).astype(int)): i for i, p in enumerate(x)}
    for m in ([-1, 1, 1], [1, -1, 1]):
        j = np.array([key[tuple(np.rint(p * m / s * 2).astype(int))] for p in x])
        np.testing.assert_array_equal(f, f[j])
    j = np.array([key[tuple(np.rint(p[[1, 0, 2]] / s * 2).astype(int))] for p in x])
    np.testing.assert_array_equal(f, f[j])


@pytest.mark.parametrize("depth", [0.5e-6, 1e-6, 3e-6])
def test_same_energy_and_added_mass_at_two_resolutions(depth):
    """The coarser and the coarse preset (dx 1.38 and 1.00 um) carry the continuum shell's elastic
    energy and added mass within 1 % (the one-particle layer: 7.5e-5 against 5.8e-5 J)."""
    vol = laser_load.shell_volume(R, depth)
    e_shell = _eps_l() * vol
    rows = [_scene(f"droplet.preset='{p}'", f"laser.depth={depth}").load for p in ("coarser", "coarse")]
    for s in rows:
        assert s["laser_energy"] == pytest.approx(e_shell, rel=0.01)
        assert s["laser_energy_shell"] == pytest.approx(e_shell, rel=1e-12)
        assert s["laser_added_mass"] == pytest.approx((float(EOS.density(P)) - EOS.rho0) * vol, rel=0.01)
        assert s["laser_mass"] == pytest.approx(float(EOS.density(P)) * vol, rel=0.01)
    assert rows[0]["laser_energy"] == pytest.approx(rows[1]["laser_energy"], rel=0.01)
    assert rows[0]["laser_added_mass_rel"] == pytest.approx(rows[1]["laser_added_mass_rel"], rel=0.01)
    layer = [_scene(f"droplet.preset='{p}'").load["laser_energy"] for p in ("coarser", "coarse")]
    assert layer[0] > 1.2 * layer[1]  # the paper's layer is not the same problem at two resolutions


def test_depth_zero_is_the_one_particle_layer():
    sc = _scene()
    g = sc.particles()
    layer = geometry.laser_layer(g, 1, 0.0)
    init = sc._initial
    np.testing.assert_array_equal(init.extra["laser"], layer.astype(np.uint8))
    rho = np.full(g.n, EOS.rho0)
    rho[layer] = float(EOS.density(P))
    np.testing.assert_array_equal(init.density, rho)  # bitwise the paper's set-up
    np.testing.assert_array_equal(init.volumes, g.volumes)
    s = sc.load
    assert s["laser_particles"] == s["laser_full_particles"] == int(layer.sum())
    assert s["laser_energy"] == pytest.approx(_eps_l() * g.volumes[layer].sum(), rel=1e-12)
    assert s["laser_energy"] == pytest.approx(7.5e-5, rel=0.02)  # the coarser layer: 1,644 particles
    assert 0.035 < s["laser_added_mass_rel"] < 0.045 and s["laser_inner_radius"] is None
    assert s["laser_energy_shell"] is None and s["laser_impulse"] is None and s["laser_impulse_note"]


@pytest.mark.parametrize("partial", ["energy", "density"])
def test_partial_particle_state(partial):
    """energy: each particle holds f of the loaded cell's elastic energy and added mass (smaller volume);
    density: the cell's volume at the mean density (added mass shared, energy less)."""
    v = np.full(5, 2e-18)
    f = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    rho, w = laser_load.load_state(EOS, P, v, f, partial)
    rho_l = float(EOS.density(P))
    m = rho * w
    np.testing.assert_allclose(m - EOS.rho0 * v, f * (rho_l - EOS.rho0) * v, rtol=1e-12, atol=1e-30)
    energy = m * EOS.specific_energy(rho)
    assert rho[0] == EOS.rho0 and rho[-1] == rho_l and w[0] == w[-1] == v[0]
    if partial == "energy":
        np.testing.assert_allclose(energy, f * _eps_l() * v, rtol=1e-9)
        assert np.all(w[1:4] < v[1:4]) and np.all(w > 0.8 * v)
    else:
        np.testing.assert_array_equal(w, v)
        assert np.all(energy[1:4] < 0.85 * f[1:4] * _eps_l() * v[1:4])
    with pytest.raises(ValueError, match="partial"):
        laser_load.load_state(EOS, P, v, f, "mass")


def test_meridional_set_gives_the_same_shell():
    """The same selection on a meridional (r, z) set, each particle a ring of volume 2 pi r a^2: the
    ring volumes sum to the ball's, the loaded volume is the shell's and its inner radius that of the
    3D lattice within a few hundredths of a spacing."""
    a = R / 30.0
    i = (np.arange(31) + 0.5) * a
    rr, zz = np.meshgrid(i, np.concatenate([-i[::-1], i]), indexing="ij")
    inside = rr**2 + zz**2 <= R**2
    x = np.stack([rr[inside], zz[inside]], axis=1)
    ld = geometry.load_fraction(x, a, R, 1e-6, 0.0)
    ring = 2.0 * math.pi * x[:, 0] * a * a
    assert ring.sum() == pytest.approx(4.0 / 3.0 * math.pi * R**3, rel=0.01)
    assert float(ld.fraction @ ring) == pytest.approx(laser_load.shell_volume(R, 1e-6), rel=1e-9)
    assert ld.inner_radius == pytest.approx(R - 1e-6, abs=0.05 * a)
    assert np.all(ld.fraction[x[:, 1] < 0.0] == 0.0)
    lower = geometry.load_fraction(x, a, R, 1e-6, -R)  # the whole shell
    assert float(lower.fraction @ ring) == pytest.approx(laser_load.shell_volume(R, 1e-6, -R), rel=1e-9)


def test_bad_keys():
    for sets, match in ((["laser.depth=3e-5"], "laser.depth"),
                        (["laser.depth=1e-6", "laser.shell_layers=2"], "laser.shell_layers"),
                        (["laser.depth=1e-6", "laser.z_min=3e-5"], "laser.z_min"),
                        (["laser.partial='mass'"], "laser.partial"),
                        (["droplet.bulk_depth=7.0"], "droplet.bulk_depth")):
        with pytest.raises(ConfigError, match=match):
            scenes.resolve({"scene": "droplet"}, sets)


def test_frame_fraction_follows_the_mirror_planes():
    """With domain.symmetry = [x, y] the frames hold the kept quarter, then its images: the fraction
    of each frame particle is the set-up's at its position."""
    sc = _scene("laser.depth=1e-6", "domain.symmetry=['x', 'y']")
    init = sc._initial
    axes = symmetry.axes_of(sc.cfg)
    whole = symmetry.unfold_initial(symmetry.keep(init, axes), axes)
    f = sc.frame_fraction({"x": whole.positions})
    key = {tuple(np.rint(p * 1e9).astype(np.int64)): k for k, p in enumerate(init.positions)}
    idx = np.array([key[tuple(np.rint(p * 1e9).astype(np.int64))] for p in whole.positions])
    np.testing.assert_array_equal(f, init.extra["laser_fraction"][idx])
    assert sc.frame_fraction({"x": whole.positions[:10]}) is None
    tagged = {"x": whole.positions[:10], "laser_fraction": np.ones(10)}  # a frame read back with its tags
    np.testing.assert_array_equal(sc.frame_fraction(tagged), np.ones(10))


def test_flow_columns():
    """A constructed frame: radial outflow u = x / (1 ns) of everything, one particle stretched."""
    g = geometry.lattice_sphere(R, R / 8.0)
    x = g.positions
    f = np.where(x[:, 2] > 0.8 * R, 0.5, 0.0)
    rho = np.full(g.n, EOS.rho0)
    rho[0] = 0.5 * EOS.rho0  # far below rho(p_cut): p_Tait ~ -B
    u = x / 1e-9
    m = g.volumes * rho
    fields = {"x": x, "velocity": u, "mass": m, "density": rho}
    inside = np.ones(g.n, dtype=bool)
    out = laser_load.flow_columns(fields, EOS, inside, f)
    assert out["p_tait_min"] == pytest.approx(float(EOS.pressure_tait(rho[0])))
    assert out["p_tait_min"] < -0.99 * EOS.B
    inside[0] = False  # outside the main body: the rest is at rest density
    assert laser_load.flow_columns(fields, EOS, inside, f)["p_tait_min"] == pytest.approx(0.0, abs=1e-3)
    sel = f > 0
    speed = np.linalg.norm(x, axis=1) / 1e-9
    assert out["v_laser_mean"] == pytest.approx(float((m[sel] * speed[sel]).sum() / m[sel].sum()))
    assert out["v_nonlaser_out_max"] == pytest.approx(float(speed[~sel].max()))
    assert out["momentum_z_nonlaser"] == pytest.approx(float(m[~sel] @ u[~sel, 2]))
    none = laser_load.flow_columns(fields, EOS, inside, None)
    assert none["v_laser_mean"] is None and none["p_tait_min"] is not None
