"""Small laser-droplet runs: the laser layer, conservation, symmetry about the z axis, outputs."""

import csv
import json

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation
from laserdrop.scenes import geometry

SMALL = ["droplet.preset='custom'", "droplet.resolution=7.0", "output.render=false"]


def droplet(extra=(), precision="f64"):
    use_backend("cpu", precision)
    cfg = scenes.resolve({"scene": "droplet"}, [*SMALL, *extra])
    return cfg, Simulation(cfg)


def test_laser_layer_is_the_outermost_upper_layer():
    cfg, sim = droplet()
    g = sim.scene.particles()
    laser = sim.scene.laser
    x = g.positions
    dx = g.spacing
    # every laser particle: z > 0 and a missing face neighbour (outermost layer); all such are laser
    keys = {tuple(k) for k in np.rint(x / dx - 0.5).astype(int)}
    faces = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
    idx = np.rint(x / dx - 0.5).astype(int)
    outer = np.array([any(tuple(i + f) not in keys for f in faces) for i in idx])
    assert np.array_equal(laser, outer & (x[:, 2] > 0))
    rho = sim.ps.rho.to_numpy()
    p = sim.ps.p.to_numpy()
    assert np.allclose(p[laser], cfg["laser"]["pressure"], rtol=1e-9)
    assert np.allclose(p[~laser], 0.0, atol=1e-3) and np.allclose(rho[~laser], sim.eos.rho0, rtol=1e-14)
    assert np.allclose(rho[laser], sim.eos.density(1.25e11))
    # two layers: the next layer joins, still only z > 0
    g2 = geometry.laser_layer(g, layers=2)
    assert g2.sum() > laser.sum() and np.all(x[g2, 2] > 0) and np.all(g2[laser])


def _mirror_index(x):
    """Index of the particle at (-x, y, z), (x, -y, z) and (y, x, z) for a symmetric lattice."""
    key = {tuple(np.round(p * 1e9).astype(np.int64)): i for i, p in enumerate(x)}
    out = {}
    for name, m in (("x", [-1, 1, 1]), ("y", [1, -1, 1])):
        out[name] = np.array([key[tuple(np.round(p * np.array(m) * 1e9).astype(np.int64))] for p in x])
    out["swap"] = np.array([key[tuple(np.round(p[[1, 0, 2]] * 1e9).astype(np.int64))] for p in x])
    return out


def test_conservation_and_symmetry_about_z():
    cfg, sim = droplet(["time.end=3e-9"])
    x0 = sim.initial.positions
    mirror = _mirror_index(x0)
    m0 = (sim.initial.volumes * sim.initial.density).sum()
    sim.advance_to(3e-9)
    f = sim.fields()
    assert abs(f["mass"].sum() - m0) <= 1e-13 * m0
    scale = np.linalg.norm(f["momentum"], axis=1).sum()
    assert scale > 0
    assert np.all(np.abs(f["momentum"].sum(axis=0)) <= 1e-13 * scale)
    p_scale = np.abs(f["pressure"]).max()
    for name, idx in mirror.items():
        assert np.allclose(f["pressure"], f["pressure"][idx], rtol=0, atol=1e-8 * p_scale), name
        assert np.allclose(f["density"], f["density"][idx], rtol=1e-10), name
    xm = f["x"].copy()
    assert np.allclose(xm[:, 0], -xm[mirror["x"], 0], atol=1e-9 * 25e-6)
    assert np.allclose(xm[:, 1], -xm[mirror["y"], 1], atol=1e-9 * 25e-6)
    assert np.allclose(xm[:, [1, 0, 2]], xm[mirror["swap"]], atol=1e-9 * 25e-6)
    # the shock runs inward from the top: the pressure maximum has moved down from the surface
    k = np.argmax(f["pressure"])
    assert f["x"][k, 2] < 0.9 * 25e-6 and f["pressure"][k] > 1e9


def test_f32_follows_f64():
    _, s64 = droplet(["time.end=2e-9"])
    s64.advance_to(2e-9)
    a = s64.fields()
    _, s32 = droplet(["time.end=2e-9"], precision="f32")
    s32.advance_to(2e-9)
    b = s32.fields()
    p_scale = np.abs(a["pressure"]).max()
    assert np.abs(a["pressure"] - b["pressure"]).max() < 0.02 * p_scale
    assert np.abs(a["density"] - b["density"]).max() < 1e-3 * a["density"].max()


def test_droplet_run_writes_timeline_probe_and_frames(tmp_path):
    from laserdrop.app.runner import run

    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "droplet"}, [*SMALL[:2], "time.end=2e-9", "output.times=[1e-9, 2e-9]",
                                                "droplet.probe_time=1e-9", "render.animations=true"])
    summary = run(cfg, tmp_path / "run", quiet=True)
    d = tmp_path / "run"
    rows = list(csv.DictReader(open(d / "timeline.csv")))
    assert [float(r["time"]) for r in rows] == pytest.approx([0.0, 1e-9, 2e-9])
    for col in ("p_max", "p_max_x", "p_max_y", "p_max_z", "p_center", "center_empty", "bulk_cavitation_volume",
                "bulk_cavitation_count", "spall_volume", "hollow_volume", "hollow_count", "mass",
                "momentum_x", "momentum_y", "momentum_z", "kinetic_energy", "v_max", "p_tait_min", "v_laser_mean",
                "v_nonlaser_out_max", "momentum_z_nonlaser"):
        assert col in rows[0]
    assert float(rows[0]["kinetic_energy"]) == 0.0 < float(rows[-1]["kinetic_energy"])
    assert (d / "probe_line.csv").is_file() and (d / "probe_line.png").is_file()
    probe = np.loadtxt(d / "probe_line.csv", delimiter=",", comments="#", skiprows=2)
    assert np.nanmax(probe[:, 1]) > 7000  # liquid density on the line inside the droplet
    for k in range(3):
        assert (d / f"particles_{k:04d}.vtu").is_file() and (d / f"slice_{k:04d}.png").is_file()
        assert (d / f"view3d_{k:04d}.png").is_file()
    assert (d / "slice.gif").is_file() and (d / "slice.mp4").is_file() and (d / "view3d.mp4").is_file()
    s = json.loads((d / "summary.json").read_text())
    assert s["particles"] == summary["particles"] and s["mass_drift_rel"] < 1e-13
    assert s["laser_particles"] > 0 and s["laser_energy"] > 0 and s["laser_volume"] > 0
    # the load's momentum: the rest of the droplet is pushed down as much as the layer flies up
    assert float(rows[-1]["momentum_z_nonlaser"]) < 0.0 < float(rows[-1]["v_laser_mean"])
    assert float(rows[-1]["p_tait_min"]) <= float(rows[-1]["p_max"])


def test_without_opengl_the_run_leaves_the_3d_views_out_with_a_warning(tmp_path, monkeypatch):
    from laserdrop.app.runner import run
    from laserdrop.viz import scene3d

    monkeypatch.setattr(scene3d, "opengl_problem", lambda: "no libEGL (test)")
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "droplet"}, [*SMALL[:2], "time.end=1e-9", "output.frames=1",
                                                "output.vtu=false", "render.animations=false",
                                                "output.background=false"])  # the monkeypatch reaches here only
    with pytest.warns(RuntimeWarning, match="view3d, cavity3d are left out"):
        run(cfg, tmp_path / "run", quiet=True)
    d = tmp_path / "run"
    assert (d / "slice_0001.png").is_file() and (d / "summary.json").is_file()
    assert not list(d.glob("view3d_*.png")) and not list(d.glob("cavity3d_*.png"))
    assert "no libEGL (test)" in (d / "run.log").read_text()
