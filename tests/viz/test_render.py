"""The slice image, the 1D/2D views, animations and run re-rendering (laserdrop.viz, laserdrop.app.render).

All data are synthetic (viz_data): a cubic-lattice sphere (50 um diameter) with a radial pressure
field that only loads the upper half and a velocity field, checked through the pixels of the images.
The 3D views are tested in test_view3d.py and test_cavity3d.py, the smooth slice fields in
test_slice_smooth.py.
"""

from __future__ import annotations

import os

import imageio.v2 as iio2
import imageio.v3 as iio
import numpy as np
import pytest
from viz_data import R, fields, has_colorbar, lattice_sphere, non_white, only_files, rgb

from laserdrop import scenes
from laserdrop.app.render import rerender
from laserdrop.config.load import dumps
from laserdrop.errors import OutputError
from laserdrop.io.vtk import point_data, write_pvd, write_vtu
from laserdrop.viz.animate import animate, write_live
from laserdrop.viz.plot2d import ParticlePlot2D
from laserdrop.viz.profile import ProfileRenderer
from laserdrop.viz.rerender import render_run
from laserdrop.viz.slice import SliceRenderer


@pytest.fixture(scope="module")
def sphere():
    pos, dx = lattice_sphere(5000)
    return pos, dx, fields(pos, dx)


# --------------------------------------------------------------------------------------------------
# slice
# --------------------------------------------------------------------------------------------------


def test_slice_content(tmp_path, sphere):
    pos, dx, f = sphere
    speed = np.linalg.norm(f["velocity"], axis=1)
    sr = SliceRenderer()
    a = tmp_path / "slice_0000.png"
    sr.render(a, pos, f["pressure"], speed, f["volume"], 1e-9)
    img = rgb(a)
    assert img.shape == (800, 900, 3)
    assert img.std() > 20.0
    left, top, right, bottom = sr.plot_box
    mid = (left + right) // 2
    lh = non_white(img[top + 2 : bottom - 2, left + 2 : mid - 2])
    rh = non_white(img[top + 2 : bottom - 2, mid + 2 : right - 2])
    assert len(lh) > 1000 and len(rh) > 1000
    assert np.linalg.norm(lh.mean(axis=0) - rh.mean(axis=0)) > 30.0  # pressure half != velocity half
    W = img.shape[1]
    assert has_colorbar(img, slice(int(0.8 * W), W))  # velocity bar, right
    assert has_colorbar(img, slice(0, int(0.2 * W)))  # pressure bar, left
    # the time label changes the image, and only in the top band
    b = tmp_path / "slice_0001.png"
    sr.render(b, pos, f["pressure"], speed, f["volume"], 2e-9)
    diff = np.abs(rgb(b) - img).sum(axis=2)
    assert diff.any()
    assert not diff[int(0.1 * img.shape[0]) :].any()
    only_files(tmp_path, ["slice_0000.png", "slice_0001.png"])


def test_slice_ranges_and_extent_fixed(tmp_path, sphere):
    pos, dx, f = sphere
    sr = SliceRenderer()
    zero = np.zeros(len(pos))
    sr.render(tmp_path / "a.png", pos, f["pressure"], zero, f["volume"], 0.0)
    p0 = sr.ranges["pressure"]
    in_slab = np.abs(pos[:, 0]) <= 1e-6
    assert p0 == (f["pressure"][in_slab].min(), f["pressure"][in_slab].max())
    assert sr.ranges["speed"] is None  # all-zero speed: not a range yet
    ext = sr.extent
    assert ext[0] < pos[:, 1].min() and ext[1] > pos[:, 1].max()

    speed = np.linalg.norm(f["velocity"], axis=1)
    sr.render(tmp_path / "b.png", pos, f["pressure"] * 3.0, speed, f["volume"], 1e-9)
    v0 = sr.ranges["speed"]
    assert v0 is not None and v0[1] == pytest.approx(speed[in_slab].max())
    sr.render(tmp_path / "c.png", pos * 1.5, f["pressure"] * 5.0, speed * 4.0, f["volume"], 2e-9)
    assert sr.ranges == {"pressure": p0, "speed": v0}
    assert sr.extent == ext

    fixed = SliceRenderer(p_range=(-1e8, 2e11), v_range=(0.0, 3000.0))
    fixed.render(tmp_path / "d.png", pos, f["pressure"], speed, f["volume"], 0.0)
    assert fixed.ranges == {"pressure": (-1e8, 2e11), "speed": (0.0, 3000.0)}


# --------------------------------------------------------------------------------------------------
# 1D and 2D
# --------------------------------------------------------------------------------------------------


def test_profile_renderer(tmp_path):
    x = np.linspace(0.0, 1e-3, 300)
    rho = np.where(x < 5e-4, 8000.0, 7300.0)
    u = np.zeros_like(x)
    p = np.where(x < 5e-4, 1e10, 0.0)
    pr = ProfileRenderer()
    pr.render(tmp_path / "profile_0000.png", x, rho, u, p, 0.0)
    img0 = rgb(tmp_path / "profile_0000.png")
    assert img0.std() > 10.0
    assert pr.ranges["density"] == (7300.0, 8000.0) and pr.ranges["velocity"] is None
    ex = (x, rho * 1.01, u + 200.0 * (abs(x - 5e-4) < 1e-4), p)
    pr.render(tmp_path / "profile_0001.png", x, rho, u, p, 0.0, exact=ex)
    img1 = rgb(tmp_path / "profile_0001.png")
    assert np.abs(img1 - img0).sum() > 0  # exact line drawn
    assert pr.ranges["velocity"] == (0.0, 200.0)
    pr.render(tmp_path / "profile_0002.png", x, rho * 2, u + 1e3, p * 3, 1e-9)
    assert pr.ranges["density"] == (7300.0, 8000.0) and pr.ranges["velocity"] == (0.0, 200.0)


def test_particle_plot_2d(tmp_path):
    g = np.arange(-20, 21) * 1.25e-6
    X, Y = np.meshgrid(g, g)
    pos = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    pos = pos[np.linalg.norm(pos, axis=1) <= R]
    pressure = 1e10 * np.linalg.norm(pos, axis=1) / R
    pp = ParticlePlot2D()
    pp.render(tmp_path / "plot2d_0000.png", pos, pressure, np.full(len(pos), 1.25e-6**2), 1e-9)
    img = rgb(tmp_path / "plot2d_0000.png")
    assert img.std() > 20.0
    assert has_colorbar(img, slice(int(0.8 * img.shape[1]), img.shape[1]))
    assert pp.ranges == {"pressure": (pressure.min(), pressure.max())}
    dens = ParticlePlot2D(field="density", value_range=(7000.0, 9000.0))
    dens.render(tmp_path / "plot2d_0001.png", pos[:, :2], np.full(len(pos), 8000.0), None, 1e-9)
    assert dens.ranges == {"density": (7000.0, 9000.0)}


# --------------------------------------------------------------------------------------------------
# animations, live frame
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("size", [(320, 240), (321, 241)])
def test_animate_gif_and_mp4(tmp_path, sphere, size):
    pos, dx, f = sphere
    speed = np.linalg.norm(f["velocity"], axis=1)
    sr = SliceRenderer(size_px=size, dpi=50)
    frames = []
    for i in range(3):
        frames.append(sr.render(tmp_path / f"slice_{i:04d}.png", pos, f["pressure"], speed * (i + 1),
                                f["volume"], i * 1e-9))
    out = animate(frames, tmp_path / "slice.gif", tmp_path / "slice.mp4", fps=5)
    assert out == [str(tmp_path / "slice.gif"), str(tmp_path / "slice.mp4")]
    gif = iio.imread(tmp_path / "slice.gif", index=None)
    assert gif.shape[0] == 3 and gif.shape[1:3] == (size[1], size[0])
    reader = iio2.get_reader(tmp_path / "slice.mp4")
    assert reader.count_frames() == 3
    first = reader.get_data(0)
    reader.close()
    assert first.shape[:2] == (size[1] + size[1] % 2, size[0] + size[0] % 2)
    only_files(tmp_path, [f"slice_{i:04d}.png" for i in range(3)] + ["slice.gif", "slice.mp4"])
    assert animate([], tmp_path / "x.gif") == []


def test_write_live(tmp_path):
    src = tmp_path / "frame.png"
    iio.imwrite(src, np.zeros((8, 8, 3), dtype=np.uint8))
    run = tmp_path / "run"
    run.mkdir()
    assert write_live(run, src) == run / "live.png"
    assert (run / "live.png").read_bytes() == src.read_bytes()
    only_files(run, ["live.png"])


# --------------------------------------------------------------------------------------------------
# render_run
# --------------------------------------------------------------------------------------------------


def make_run(run_dir, pos, dx, tags=(0, 5, 10), dt=1e-9, scene="droplet"):
    """Synthetic frames and the scene.toml of a run of ``scene``."""
    entries = []
    for k, tag in enumerate(tags):
        f = fields(pos, dx, scale=1.0 + k)
        name = f"particles_{tag:04d}.vtu"
        write_vtu(run_dir / name, pos * (1.0 + 0.05 * k), point_data(f), time=k * dt)
        entries.append((k * dt, name))
    write_pvd(run_dir / "particles.pvd", entries)
    (run_dir / "scene.toml").write_text(dumps(scenes.resolve({"scene": scene})))


def test_render_run_3d(tmp_path):
    pos, dx = lattice_sphere(2000)
    make_run(tmp_path, pos, dx)
    out = rerender(tmp_path)
    names = {os.path.basename(p) for p in out}
    expected = {f"{v}_{t:04d}.png" for v in ("slice", "view3d", "cavity3d") for t in (0, 5, 10)}
    expected |= {"slice.gif", "slice.mp4", "view3d.mp4", "cavity3d.mp4"}
    assert names == expected
    for n in expected:
        assert (tmp_path / n).stat().st_size > 0
    assert not [n for n in os.listdir(tmp_path) if ".tmp" in n]


def test_render_run_uses_the_runs_own_ranges(tmp_path):
    """A re-rendered slice is the run's slice: colour ranges from its scene.toml ([render] p_range)."""
    pos, dx = lattice_sphere(2000)
    make_run(tmp_path, pos, dx, tags=(0,))
    cfg = scenes.resolve({"scene": "droplet"}, ["render.p_range=[0.0, 1e9]"])
    (tmp_path / "scene.toml").write_text(dumps(cfg))
    rerender(tmp_path, views=("slice",), animations=False)
    a = rgb(tmp_path / "slice_0000.png")
    s = SliceRenderer(slab=(-max(1e-6, 0.6 * dx), max(1e-6, 0.6 * dx)), p_range=(0.0, 1e9), v_range=(0.0, 1500.0),
                      extent=scenes.Droplet(cfg, None)._extent(), kernel=cfg["scheme"]["kernel"])
    f = fields(pos, dx)
    s.render(tmp_path / "ref.png", pos, f["pressure"], np.linalg.norm(f["velocity"], axis=1), f["volume"], 0.0,
             h=f["h"])
    assert np.array_equal(a, rgb(tmp_path / "ref.png"))


def test_render_run_views_and_errors(tmp_path):
    pos, dx = lattice_sphere(1000)
    make_run(tmp_path, pos, dx, tags=(0, 1))
    out = rerender(tmp_path, views=("slice",), animations=False)
    assert sorted(os.path.basename(p) for p in out) == ["slice_0000.png", "slice_0001.png"]
    with pytest.raises(OutputError):
        rerender(tmp_path / "missing")
    with pytest.raises(OutputError):
        rerender(tmp_path, field="temperature", views=("view3d",), animations=False)
    with pytest.raises(OutputError, match="this run has the views slice, view3d, cavity3d"):
        rerender(tmp_path, views=("profile",))
    with pytest.raises(OutputError):
        render_run(tmp_path / "missing", {}, 3)


@pytest.mark.slow
def test_render_run_1d_and_2d(tmp_path):
    x = np.linspace(-1e-3, 1e-3, 200)
    pos1 = np.stack([x, 0 * x, 0 * x], axis=1)
    d1 = tmp_path / "run1d"
    d1.mkdir()
    make_run(d1, pos1, x[1] - x[0], tags=(0, 1), scene="shock_tube")
    names1 = sorted(os.path.basename(p) for p in rerender(d1))
    assert names1 == ["profile.gif", "profile.mp4", "profile_0000.png", "profile_0001.png"]

    g = np.arange(-12, 13) * 2e-6
    X, Y = np.meshgrid(g, g)
    pos2 = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    d2 = tmp_path / "run2d"
    d2.mkdir()
    make_run(d2, pos2, 2e-6, tags=(3, 4), scene="implosion")
    names2 = sorted(os.path.basename(p) for p in rerender(d2, field="speed", animations=False))
    assert names2 == ["plot2d_0003.png", "plot2d_0004.png", "radial_profile_0003.png", "radial_profile_0004.png"]


def test_render_command_options(tmp_path, capsys):
    from laserdrop.app.cli import main

    pos, dx = lattice_sphere(3000)
    make_run(tmp_path, pos, dx)
    rc = main(["render", str(tmp_path), "--views", "view3d", "--rho-range", "7000", "8000", "--no-animations"])
    assert rc == 0
    printed = capsys.readouterr().out.split()
    assert sorted(os.path.basename(p) for p in printed) == ["view3d_0000.png", "view3d_0005.png", "view3d_0010.png"]
    assert main(["render", str(tmp_path), "--p-range", "5", "1"]) == 2
    assert main(["render", str(tmp_path), "--views", "top"]) == 2
    assert main(["render", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("laserdrop: error:") for e in err)


def test_render_redraws_the_probe_with_the_cut_off(tmp_path):
    from laserdrop.io.tables import write_csv

    pos, dx = lattice_sphere(1000)
    make_run(tmp_path, pos, dx, tags=(0,))
    with pytest.raises(OutputError, match="this run has the views slice, view3d, cavity3d \\(comma"):
        rerender(tmp_path, views=("probe",))  # no probe_line.csv: no probe view
    y = np.linspace(-30e-6, 30e-6, 41)
    write_csv(tmp_path / "probe_line.csv", [{"y": v, "density": 7290.0, "pressure": -5e7, "speed": 1.0} for v in y],
              comments=["line probe along y at x = 0, z = 8 um, t = 9e-09 s (SPH, Shepard-normalised); SI units"])
    out = rerender(tmp_path, views=("probe",), animations=False)
    assert out == [str(tmp_path / "probe_line.png")] and non_white(rgb(tmp_path / "probe_line.png")).size
    with pytest.raises(OutputError, match="slice, view3d, cavity3d, probe"):
        rerender(tmp_path, views=("profile",))
