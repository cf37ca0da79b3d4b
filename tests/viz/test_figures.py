"""What the figures show a reader: the pressure scale that holds tension and the GPa pulse, the
cut-off marked on the slice and the probe, the frames marked on timelines, one pair of colour bars
on a grid of slices, micrometres written as µm (laserdrop.viz.style, .charts, .probe, .slice)."""

from __future__ import annotations

import numpy as np
import pytest
from viz_data import R, fields, has_colorbar, lattice_sphere, non_white_mask, rgb

from laserdrop.viz.charts import overlay_plot, slice_grid
from laserdrop.viz.probe import probe_plot
from laserdrop.viz.slice import SliceRenderer
from laserdrop.viz.style import micro, pressure_linthresh, pressure_norm, pressure_ticks

EXT = (-1.6 * R, 1.6 * R, -1.6 * R, 1.6 * R)


def test_the_pressure_scale_gives_tension_zero_and_the_pulse_their_own_colours():
    lo, hi = -0.05, 20.0  # GPa: the droplet's default range
    norm = pressure_norm(lo, hi)
    at = {p: float(norm(p)) for p in (lo, -0.01, 0.0, 0.01, 1.0, hi)}
    assert at[lo] == pytest.approx(0.0) and at[hi] == pytest.approx(1.0)
    assert list(at.values()) == sorted(at.values())  # monotone
    assert at[0.0] > 0.2  # the tension has a fifth of the bar (on a linear scale: 0.25%)
    assert at[0.01] - at[0.0] > 0.1 and at[1.0] - at[0.01] > 0.2  # MPa and GPa both resolved
    assert pressure_linthresh(lo, hi) == pytest.approx(0.005)
    ticks, labels = pressure_ticks(lo, hi)
    assert ticks[0] == lo and ticks[-1] == hi and 0.0 in ticks and 1.0 in ticks
    assert labels[ticks.index(0.0)] == "0" and len(ticks) == len(labels)
    assert pressure_norm(0.0, 10.0)(0.0) == pytest.approx(0.0)  # no tension in the range: 0 at the bottom


def test_slice_marks_the_cut_off_and_colours_the_tension(tmp_path):
    pos, dx = lattice_sphere(3000)
    f = fields(pos, dx)
    p = np.where(pos[:, 2] < 0.0, -50e6, 0.0)  # the lower half held at the cut-off, the upper at 0 Pa
    sr = SliceRenderer(p_range=(-50e6, 20e9), v_range=(0.0, 1000.0), extent=EXT, p_cut=-50e6)
    img = sr.render_array(pos, p, np.zeros(len(pos)), f["volume"], 0.0, h=f["h"]).astype(int)
    assert sr._cut_line and "cut" in sr._cut_line[0].get_text()  # p_cut labelled beside the bar
    left, top, right, bottom = sr.plot_box
    col = left + int(0.25 * (right - left))  # in the pressure half
    upper, lower = img[top + int(0.4 * (bottom - top)), col], img[top + int(0.6 * (bottom - top)), col]
    assert np.abs(upper - lower).max() > 40  # -50 MPa and 0 Pa are told apart
    linear = SliceRenderer(p_range=(-50e6, 20e9), v_range=(0.0, 1000.0), extent=EXT, p_scale="linear")
    img2 = linear.render_array(pos, p, np.zeros(len(pos)), f["volume"], 0.0, h=f["h"]).astype(int)
    assert np.abs(img2[top + int(0.4 * (bottom - top)), col] - img2[top + int(0.6 * (bottom - top)), col]).max() < 8
    with pytest.raises(ValueError, match="p_scale"):
        SliceRenderer(p_scale="log")


def test_a_grid_of_slices_has_one_pair_of_colour_bars(tmp_path):
    pos, dx = lattice_sphere(2000)
    f = fields(pos, dx)
    opts = {"p_range": (-50e6, 20e9), "v_range": (0.0, 1000.0), "extent": EXT}
    paths = []
    for k in range(2):
        sr = SliceRenderer(**opts)
        paths.append(sr.render(tmp_path / f"s{k}.png", pos, f["pressure"] * (k + 1), np.zeros(len(pos)), f["volume"],
                               0.0, h=f["h"]))
        assert sr.layout() == sr.plot_box  # the crop box is known without rendering
    out = slice_grid(tmp_path / "grid.png", [("a", paths[0]), ("b", paths[1]), ("c", None)], "a study, t = 1 ns",
                     opts)
    img = rgb(out)
    W = img.shape[1]
    assert has_colorbar(img, slice(W - 245, W - 220)) and has_colorbar(img, slice(W - 120, W - 95))
    assert not has_colorbar(img, slice(0, W - 255), min_colors=200)  # no colour bars inside the panels
    with pytest.raises(ValueError, match="fixed colour ranges"):
        slice_grid(tmp_path / "g2.png", [("a", paths[0])], "t", {"extent": EXT})


@pytest.fixture
def figures(monkeypatch):
    """The matplotlib figures the charts draw (to read their axes back)."""
    from laserdrop.viz import charts

    made = []
    real = charts.figure

    def keep(*a, **k):
        made.append(real(*a, **k))
        return made[-1]

    monkeypatch.setattr(charts, "figure", keep)
    return made


def test_the_probe_shows_zero_and_the_cut_off(tmp_path, figures):
    s = np.linspace(-30e-6, 30e-6, 101)
    p = -50e6 + 6e6 * np.exp(-((s / 5e-6) ** 2))  # liquid at the cut-off with a 6 MPa bump
    vals = {"density": np.full_like(s, 7280.0), "pressure": p, "speed": np.abs(s) * 1e7}
    out = probe_plot(tmp_path / "probe.png", s, vals, 9e-9, "line probe along y at x = 0, z = 8 um", "y [um]",
                     p_cut=-50e6)
    assert non_white_mask(rgb(out)).any()
    fig = figures[-1][0]
    density, pressure, speed = fig.axes
    lo, hi = pressure.get_ylim()
    assert lo < -0.05 and hi >= 0.0  # 0 and p_cut on the axis: the 6 MPa bump is 12% of it, not all of it
    assert any(np.allclose(ln.get_ydata(), -0.05) for ln in pressure.lines[1:])  # the p_cut line
    assert "µm" in speed.get_xlabel() and "µm" in density.get_title() and "um" not in density.get_title()


def test_timelines_mark_their_frames(tmp_path, figures):
    t = [0.0, 1.0, 24.0, 40.0, 50.0]
    overlay_plot(tmp_path / "tl.png", [("hollow [um$^3$]", [("a", t, [0, 0, 1, 5, 9]), ("b", t, [0, 1, 2, 3, 4])])],
                 "t [ns]", "timelines", sampled=True)
    ax = figures[-1][0].axes[0]
    frames = sorted(ln.get_xdata()[0] for ln in ax.lines if len(set(ln.get_xdata())) == 1)
    assert frames == t  # a faint line at every frame
    data = [ln for ln in ax.lines if len(set(ln.get_xdata())) > 1]
    assert len(data) == 2 and all(ln.get_linestyle() == "--" and ln.get_marker() == "o" for ln in data)
    assert "µm" in ax.get_ylabel()
    assert micro("hollow [um$^3$], z = 8 um, number, umbrella") == "hollow [µm$^3$], z = 8 µm, number, umbrella"


def test_the_3d_views_say_what_they_leave_out():
    from laserdrop.viz.cavity3d import Cavity3DRenderer
    from laserdrop.viz.view3d import View3DRenderer

    v = View3DRenderer(bounds=(-R, R) * 3, crop=True)
    assert v._title() == "quarter cut away, particles within 25 µm of the centre (the box framed)"
    assert "azim" in View3DRenderer()._title()  # no crop: the camera angles
    c = Cavity3DRenderer(level=7214.5, void_fraction=0.01)
    assert c._title().startswith("liquid with < 1% void") and "7214" in c._title()
    assert "void" not in Cavity3DRenderer(level=7287.0)._title()
