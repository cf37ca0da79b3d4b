"""What the PyVista 3D views share: the off-screen plotter, the fixed parallel-projection camera and
the matplotlib frame around the rendered image (colour bar, time label, title, axis triad).

Off-screen rendering: VTK through EGL (Mesa: llvmpipe on a CPU machine; Debian packages libegl1
libegl-mesa0 libgl1-mesa-dri libgbm1).  Without a ``DISPLAY``, ``VTK_DEFAULT_OPENGL_WINDOW`` is set to
``vtkEGLRenderWindow`` before VTK is imported, so VTK does not try X first.  PyVista is imported on
first use: importing :mod:`laserdrop.viz` stays light.

The camera is fixed for a whole run: it looks from (elevation, azimuth) at the ellipsoid inscribed
in a 3D box ``bounds`` [m] (the scene's room for the droplet and its ejecta) and frames its
projection with a margin, so the same point is at the same pixel in every frame.  The plotter is
built once; every frame only replaces the data and renders.  The frame (colour bar, triad, labels)
is drawn once by matplotlib and only the time label is redrawn per frame (blitting).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Sequence

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from .style import Blit, Framed, LockedRange, Range, colorbar, field_style, figure, fit_box, time_label

BlankSpec = str | Callable[[np.ndarray], np.ndarray] | None
Extent = tuple[float, float, float, float]
UM = 1e6  # the VTK scene is in micrometres (numbers of order 1-100 for the depth buffer)


def pyvista():
    """The ``pyvista`` module, set up for off-screen rendering (EGL when there is no X display)."""
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.OFF_SCREEN = True
    return pv


@functools.cache
def opengl_problem() -> str | None:
    """Why off-screen OpenGL (the 3D views) does not work on this machine, or None when it does."""
    try:
        p = pyvista().Plotter(off_screen=True, window_size=(16, 16))
        try:
            ok = bool(p.render_window.SupportsOpenGL())
        finally:
            p.close()
    except Exception as exc:  # a missing libGL / libEGL shows up as ImportError or OSError
        return f"{type(exc).__name__}: {exc}"
    return None if ok else "VTK found no OpenGL context"


def lookup_table(cmap: str, n: int = 256):
    """A VTK lookup table with the colours of the matplotlib colormap ``cmap``."""
    from vtkmodules.vtkCommonCore import vtkLookupTable

    lut = vtkLookupTable()
    lut.SetNumberOfTableValues(n)
    for i, c in enumerate(colormaps[cmap](np.linspace(0.0, 1.0, n))):
        lut.SetTableValue(i, *c)
    lut.Build()
    return lut


def blank_mask(blank: BlankSpec, rel: np.ndarray) -> np.ndarray:
    """Boolean mask of the points to remove; ``rel`` (N, 3) are positions relative to the centre [m].

    ``quarter``: x > 0 and y < 0 (the cut-away of the paper's Fig 3); ``half``: y < 0; ``octant``:
    x > 0, y < 0, z > 0; ``none``; or a callable(rel) -> bool mask.
    """
    if blank is None or blank == "none":
        return np.zeros(rel.shape[0], dtype=bool)
    if callable(blank):
        return np.asarray(blank(rel), dtype=bool)
    if blank == "quarter":
        return (rel[:, 0] > 0.0) & (rel[:, 1] < 0.0)
    if blank == "half":
        return rel[:, 1] < 0.0
    if blank == "octant":
        return (rel[:, 0] > 0.0) & (rel[:, 1] < 0.0) & (rel[:, 2] > 0.0)
    raise ValueError(f"unknown blank {blank!r}: use 'quarter', 'half', 'octant', 'none' or a callable")


def camera_axes(elevation: float, azimuth: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors (toward the camera, screen right, screen up) for angles [deg].

    matplotlib's convention: the camera sits in direction (cos el cos az, cos el sin az, sin el).
    """
    el, az = np.radians(elevation), np.radians(azimuth)
    toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    right = np.array([-np.sin(az), np.cos(az), 0.0])
    return toward, right, np.cross(toward, right)


def ellipsoid_extent(bounds: Sequence[float], center: np.ndarray, right: np.ndarray, up: np.ndarray,
                     margin: float) -> Extent:
    """Screen extent (umin, umax, vmin, vmax) [m] of the ellipsoid inscribed in ``bounds``
    (xmin, xmax, ymin, ymax, zmin, zmax) [m], relative to ``center``, grown by ``margin`` x its size."""
    b = np.asarray(bounds, dtype=np.float64).reshape(3, 2)
    mid, semi = b.mean(axis=1) - center, 0.5 * (b[:, 1] - b[:, 0])
    uc, vc = float(mid @ right), float(mid @ up)
    hu, hv = float(np.linalg.norm(semi * right)), float(np.linalg.norm(semi * up))
    pad = margin * max(hu, hv)
    return (uc - hu - pad, uc + hu + pad, vc - hv - pad, vc + hv + pad)


def bounds_of(positions: np.ndarray, margin: float) -> tuple[float, ...]:
    """Bounding box (xmin, xmax, ..., zmax) [m] of ``positions`` grown by ``margin`` x its largest side."""
    pos = np.asarray(positions, dtype=np.float64)
    pos = pos[np.isfinite(pos).all(axis=1)]
    if pos.shape[0] == 0:
        return (-1e-6, 1e-6) * 3
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    pad = margin * max(float((hi - lo).max()), 1e-12)
    return tuple(float(v) for pair in zip(lo - pad, hi + pad) for v in pair)


class PyVistaView(Framed):
    """Base of the 3D views: camera, plotter, frame.  Subclasses fill the plotter per frame.

    Parameters: ``elevation``, ``azimuth`` [deg]; ``center`` [m] (of the blanked region and the
    camera axes); ``bounds`` (xmin, xmax, ymin, ymax, zmin, zmax) [m] the camera frames (None: the
    first frame's particles); ``extent`` (umin, umax, vmin, vmax) [m] screen extent relative to the
    centre (overrides ``bounds``); ``size_px``; ``dpi`` (font scale); ``margin`` around the framing.
    Attribute ``fxaa`` (True): FXAA anti-aliasing (MSAA is off: it costs llvmpipe 4x the time);
    ``scale_bar`` (True): a length scale beside the image.
    """

    needs_opengl = True  # a run leaves the view out, with a warning, where :func:`opengl_problem` says why

    def __init__(self, field: str, value_range: Sequence[float] | None, cmap: str | None, elevation: float,
                 azimuth: float, center: Sequence[float], bounds: Sequence[float] | None,
                 extent: Sequence[float] | None, dpi: int, size_px: tuple[int, int], margin: float):
        self.field = field
        name, unit, factor, default_cmap, atol = field_style(field)
        self._label = f"{name} [{unit}]" if unit else name
        self._factor = factor
        self._range = LockedRange(value_range, atol=atol, placeholder_width=1.0 / factor)
        self.cmap = cmap or default_cmap
        self.elevation, self.azimuth = float(elevation), float(azimuth)
        self.center = np.asarray(center, dtype=np.float64)
        self.bounds = None if bounds is None else tuple(float(b) for b in bounds)
        self._extent: Extent | None = None if extent is None else tuple(float(e) for e in extent)
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.margin = float(margin)
        self._toward, self._right, self._up = camera_axes(self.elevation, self.azimuth)
        self._fig = None
        self._plotter = None
        self._clim: tuple[float, float] | None = None
        self.fxaa = True
        self.scale_bar = True

    @property
    def extent(self) -> Extent | None:
        """Screen extent (umin, umax, vmin, vmax) [m] relative to the centre, fixed at the first frame."""
        return self._extent

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Colour range in SI units of the field, e.g. ``{"density": (lo, hi)}`` (None: not yet)."""
        return {self.field: self._range.value}

    def state(self) -> dict:
        """Colour range and framing locked so far (JSON-able), for a checkpoint."""
        return {"ranges": {"value": self._range.value}, "extent": self._extent, "bounds": self.bounds}

    def load_state(self, state: dict) -> None:
        """Restore what :meth:`state` returned (before the first frame is drawn)."""
        self._range.restore(state.get("ranges", {}).get("value"))
        if state.get("extent") is not None:
            self._extent = tuple(float(e) for e in state["extent"])
        if state.get("bounds") is not None:
            self.bounds = tuple(float(b) for b in state["bounds"])
        self._fig = None
        self.close()

    def project(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Screen coordinates (u right, v up) [m] and depth [m] (smaller = nearer the camera)."""
        rel = np.asarray(positions, dtype=np.float64) - self.center
        return rel @ self._right, rel @ self._up, -(rel @ self._toward)

    def close(self) -> None:
        """Release the plotter (its GL context); the next frame builds a new one."""
        if self._plotter is not None:
            self._plotter.close()
        self._plotter = None

    # ---- per-frame steps for the subclasses --------------------------------------------------------
    def _prepare(self, positions: np.ndarray) -> None:
        """Lock the framing (first frame) and build the figure and the plotter once."""
        if self.bounds is None:
            self.bounds = bounds_of(positions, self.margin)
        if self._extent is None:
            self._extent = ellipsoid_extent(self.bounds, self.center, self._right, self._up, self.margin)
        if self._fig is None:
            self._build_figure()
        if self._plotter is None:
            self._build_plotter()

    def _set_clim(self, lo: float, hi: float) -> None:
        """Colour range of the colour bar (display units); a change redraws the frame."""
        if self._clim != (lo, hi):
            self._clim = (lo, hi)
            self._mappable.set_clim(lo, hi)
            self._blit.invalidate()

    def _compose(self, time: float) -> np.ndarray:
        """The frame: the static figure, the time label and the rendered 3D image, (H, W, 3) uint8."""
        self._time_text.set_text(time_label(time))
        frame = self._blit.frame()
        r0, c0 = self._img_y0, self._img_x0
        frame[r0 : r0 + self._img_h, c0 : c0 + self._img_w] = self._screenshot()
        return frame

    def _screenshot(self) -> np.ndarray:
        """Render the plotter and read its pixels, (img_h, img_w, 3) uint8, top row first."""
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkCommonCore import vtkUnsignedCharArray

        self._plotter.renderer.ResetCameraClippingRange()
        rw = self._plotter.render_window
        rw.Render()
        buf = vtkUnsignedCharArray()
        rw.GetPixelData(0, 0, self._img_w - 1, self._img_h - 1, 1, buf, 0)
        return vtk_to_numpy(buf).reshape(self._img_h, self._img_w, 3)[::-1]

    # ---- building ---------------------------------------------------------------------------------
    def _build_plotter(self) -> None:
        pv = pyvista()
        p = pv.Plotter(off_screen=True, window_size=(self._img_w, self._img_h))
        if not p.render_window.SupportsOpenGL():
            from ..errors import OutputError

            p.close()
            raise OutputError("no OpenGL for the off-screen 3D views: install Mesa EGL (Debian: libegl1 libegl-mesa0 "
                              "libgl1-mesa-dri libgbm1), or turn the views off (render.view3d = false, "
                              "render.cavity3d = false)")
        p.render_window.SetMultiSamples(0)  # MSAA costs llvmpipe 4x the time; FXAA smooths the edges instead
        p.renderer.SetUseFXAA(self.fxaa)
        p.set_background("white")
        umin, umax, vmin, vmax = self._extent
        focal = self.center + 0.5 * (umin + umax) * self._right + 0.5 * (vmin + vmax) * self._up
        span = max(umax - umin, vmax - vmin)
        cam = p.camera
        cam.SetParallelProjection(True)
        cam.SetFocalPoint(*(focal * UM))
        cam.SetPosition(*((focal + 4.0 * span * self._toward) * UM))
        cam.SetViewUp(*self._up)
        cam.SetParallelScale(0.5 * (vmax - vmin) * UM)
        self._plotter = p
        self._setup_actors(p)

    def _setup_actors(self, plotter) -> None:
        """Add the actors once (subclasses)."""

    def _title(self) -> str:
        return f"elev {self.elevation:g}$^\\circ$, azim {self.azimuth:g}$^\\circ$"

    def _build_figure(self) -> None:
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, self._canvas = figure(self.size_px, self.dpi)
        umin, umax, vmin, vmax = self._extent
        left_px, right_px, bottom_px, top_px = 20 * s, 150 * s, 20 * s, 50 * s
        rect, self._px_per_m = fit_box((umax - umin, vmax - vmin),
                                       (left_px, bottom_px, W - left_px - right_px, H - bottom_px - top_px), (W, H))
        x0, y0 = int(round(rect[0] * W)), int(round(rect[1] * H))
        self._img_w, self._img_h = max(int(rect[2] * W), 2), max(int(rect[3] * H), 2)
        self._img_x0, self._img_y0 = x0, H - (y0 + self._img_h)
        self._plot_box = (x0, self._img_y0, x0 + self._img_w, self._img_y0 + self._img_h)
        self._mappable = ScalarMappable(norm=Normalize(0.0, 1.0), cmap=colormaps[self.cmap])
        bar_rect = [(x0 + self._img_w + 20 * s) / W, rect[1] + 0.1 * rect[3], 18 * s / W, 0.8 * rect[3]]
        if self.scale_bar:  # the bar shorter, a length scale under it (parallel projection: one scale)
            bar_rect = [bar_rect[0], rect[1] + 0.3 * rect[3], bar_rect[2], 0.6 * rect[3]]
            self._length_scale(fig, x0 + self._img_w + 14 * s, (rect[1] + 0.2 * rect[3]) * H, 120 * s)
        colorbar(fig, bar_rect, self._mappable, self._label)
        self._time_text = fig.text(0.02, 1.0 - 16 * s / H, "", ha="left", va="top", fontsize=13)
        fig.text(0.98, 1.0 - 16 * s / H, self._title(), ha="right", va="top", color="0.4")
        self._triad(fig, [(x0 + self._img_w + 10 * s) / W, 0.01, 0.11 * H / W, 0.11])
        self._fig = fig
        self._blit = Blit(fig, self._canvas, [self._time_text])
        self._clim = None  # the new colour bar gets its range at the next frame

    def _length_scale(self, fig, x_px: float, y_px: float, room_px: float) -> None:
        """A scale bar of a round length (1, 2 or 5 x 10^k um) at most ``room_px`` long, from the
        figure pixel (x_px, y_px), labelled in um."""
        from matplotlib.lines import Line2D

        W, H = self.size_px
        most = room_px / self._px_per_m * UM  # the longest bar that fits [um]
        k = math.floor(math.log10(most))
        length = max(m * 10.0**k for m in (1, 2, 5) if m * 10.0**k <= most)
        px = length / UM * self._px_per_m
        fig.add_artist(Line2D([x_px / W, (x_px + px) / W], [y_px / H, y_px / H], color="black", lw=3,
                              solid_capstyle="butt"))
        fig.text((x_px + 0.5 * px) / W, (y_px - 6) / H, f"{length:g} \u00b5m", ha="center", va="top")

    def _triad(self, fig, rect: list[float]) -> None:
        """The x, y, z axes as the fixed camera sees them."""
        tri = fig.add_axes(rect)
        tri.set_xlim(-1.3, 1.3)
        tri.set_ylim(-1.3, 1.3)
        tri.set_axis_off()
        for k, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
            e = np.zeros(3)
            e[k] = 1.0
            a, b = float(e @ self._right), float(e @ self._up)
            tri.plot([0, a], [0, b], color=color, lw=1.5)
            tri.text(1.18 * a, 1.18 * b, name, color=color, ha="center", va="center", fontsize=9)
