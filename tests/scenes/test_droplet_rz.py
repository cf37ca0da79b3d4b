"""The axisymmetric droplet: the rings' load and measures against the 3D ones, and a short run."""

import math

import numpy as np
from conftest import use_backend

from laserdrop import scenes
from laserdrop.analysis.hollow import hollow_of
from laserdrop.analysis.voxels import voxel_body
from laserdrop.app.simulation import Simulation
from laserdrop.scenes.axisymmetric import half_disc, regions_3d
from laserdrop.scenes.droplet import Droplet
from laserdrop.scenes.geometry import lattice_sphere
from laserdrop.sph.eos import Tait

RZ = 'domain.geometry="axisymmetric"'


def _load(extra):
    cfg = scenes.resolve({"scene": "droplet"}, ["droplet.preset='custom'", *extra])
    sc = Droplet(cfg, Tait.from_config(cfg["eos"]))
    sc.initial()
    return sc.load


def test_rings_carry_the_load_of_the_3d_droplet():
    """A load of fixed depth is the same shell in rings and in 3D (energy, volume, added mass)."""
    rings = _load([RZ, "droplet.resolution=40.0", "laser.depth=2e-6"])
    ball = _load(["droplet.resolution=20.0", "laser.depth=2e-6"])
    for k in ("laser_energy", "laser_volume", "laser_added_mass"):
        assert math.isclose(rings[k], ball[k], rel_tol=1e-2), k
    shell = 2.0 * math.pi / 3.0 * (25e-6**3 - 23e-6**3)  # the upper half of the continuum shell
    assert math.isclose(rings["laser_volume"], shell, rel_tol=1e-3)


def test_ring_hollow_measures_a_central_void_as_the_3d_one():
    """A ball of radius 25 um with a spherical void of 8 um at its centre: the hollow of the rings
    (meridional picture, ring volumes) and of the 3D lattice are the void's volume."""
    radius, void, dx = 25e-6, 8e-6, 25e-6 / 24
    want = 4.0 / 3.0 * math.pi * void**3
    g = half_disc(radius, dx)
    keep = np.hypot(*g.positions.T) > void
    rz, area = g.positions[keep], np.full(int(keep.sum()), dx * dx)
    body = voxel_body(np.concatenate([rz, rz * [-1.0, 1.0]]), np.concatenate([area, area]), dx, probe=1.2e-6)
    rings = hollow_of(body, depth=5.7e-6, ring_axis=0)
    b = lattice_sphere(radius, dx)
    keep3 = np.linalg.norm(b.positions, axis=1) > void
    ball = hollow_of(voxel_body(b.positions[keep3], b.volumes[keep3], dx, probe=1.2e-6), depth=5.7e-6)
    assert rings.hollow.count == 1 and ball.hollow.count == 1
    assert math.isclose(rings.hollow.volume, want, rel_tol=0.05)
    assert math.isclose(rings.hollow.volume, ball.hollow.volume, rel_tol=0.03)
    c = regions_3d(rings.hollow)
    assert np.allclose(c.centroids[0], 0.0, atol=0.3 * dx)
    # a ring-shaped void off the axis is one region, not two
    ring = np.hypot(g.positions[:, 0] - 12e-6, g.positions[:, 1]) > 4e-6
    rz2 = g.positions[ring]
    a2 = np.full(len(rz2), dx * dx)
    torus = hollow_of(voxel_body(np.concatenate([rz2, rz2 * [-1.0, 1.0]]), np.concatenate([a2, a2]), dx, probe=1.2e-6),
                      depth=5.7e-6, ring_axis=0)
    assert torus.hollow.count == 1
    assert math.isclose(torus.hollow.volume, 2 * math.pi * 12e-6 * math.pi * (4e-6) ** 2, rel_tol=0.08)


def test_axisymmetric_droplet_runs_and_conserves_mass():
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "droplet"}, [RZ, "droplet.preset='custom'", "droplet.resolution=10.0",
                                                "time.end=3e-9", "output.render=false", "laser.depth=2e-6"])
    sim = Simulation(cfg)
    f0 = sim.fields()
    sim.advance_to(3e-9)
    f = sim.fields()
    assert set(f) >= {"x", "area", "momentum_body"} and f["x"].shape[1] == 3 and np.all(f["x"][:, 1] == 0)
    assert abs(f["mass"].sum() / f0["mass"].sum() - 1) < 1e-14
    row = sim.scene.measure(1, sim.t, f)
    assert row["p_center"] is not None and row["v_laser_mean"] > 100.0
    assert row["bulk_cavitation_volume"] is not None


def test_a_ring_run_writes_revolved_frames_and_its_axial_momentum(tmp_path):
    """output.revolved: revolved_NNNN.vtu holds the rings as 3D particles, with the rings' mass and
    their laser tag (refused for a cartesian run); summary.json's momentum is the rings' 3D momentum
    (0, 0, sum m u_z), conserved to round-off, although sum m u_r changes with the hoop force; run.log
    says the run is of rings (the scene file's mirror planes x = 0, y = 0 hold by themselves there)."""
    import pytest

    from laserdrop.app.runner import run
    from laserdrop.errors import ConfigError
    from laserdrop.io.vtk import frame_fields

    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "droplet"}, [RZ, "droplet.preset='custom'", "droplet.resolution=8.0",
                                                "time.end=2e-9", "output.frames=1", "output.render=false",
                                                "output.revolved=true", "output.background=false",
                                                'domain.symmetry=["x", "y"]'])
    summary = run(cfg, tmp_path / "run", quiet=True)
    scene_line = next(x for x in (tmp_path / "run" / "run.log").read_text().splitlines() if " scene: " in x)
    assert f"{summary['particles']} particles (rings of the (r, z) half-plane)," in scene_line, scene_line
    assert summary["momentum_drift_rel"] < 1e-13
    assert summary["end"]["momentum"][:2] == [0.0, 0.0] and summary["end"]["momentum_scale"] > 0.0
    rings = frame_fields(tmp_path / "run" / "particles_0001.vtu", 3)
    body = frame_fields(tmp_path / "run" / "revolved_0001.vtu", 3)
    assert (tmp_path / "run" / "revolved.pvd").exists()
    assert len(body["mass"]) > 5 * len(rings["mass"])
    assert abs(body["mass"].sum() / rings["mass"].sum() - 1.0) < 1e-12
    r = np.hypot(body["x"][:, 0], body["x"][:, 1])
    assert r.max() <= rings["x"][:, 0].max() * (1 + 1e-12) and np.abs(body["x"][:, 1]).max() > 0.5 * r.max()
    assert body["laser"].sum() > 0 and "laser" in rings
    with pytest.raises(ConfigError, match="output.revolved"):
        scenes.resolve({"scene": "droplet"}, ["output.revolved=true"])
