"""Offscreen images and animations of particle states, from numpy arrays (no display, no VTK).

Renderers are built once per run and called once per output frame, inside the simulation loop:

* :class:`SliceRenderer` (paper Fig 2): thin slab ``x in slab`` seen in the (y, z) plane, pressure
  [GPa] on the y < 0 half and velocity magnitude [m/s] on the y > 0 half, one colour bar each.
* :class:`View3DRenderer` (paper Fig 3): orthographic view from a fixed camera of all particles,
  coloured by density [kg/m^3] (or any scalar), with a region blanked (default: the quarter
  x > 0, y < 0) so the cut faces show the interior.  Rasterised with a numpy z-buffer of shaded
  sphere splats, then framed by matplotlib (colour bar, time label, axis triad).
* :class:`ProfileRenderer` (1D runs): density, velocity, pressure against x, optional exact line.
* :class:`ParticlePlot2D` (2D runs): particles in the (x, y) plane coloured by one field.

Each renderer keeps one matplotlib ``Figure`` on an Agg canvas and only updates its artists per
frame.  Colour ranges and axis extents are fixed over a run: given, or taken from the first frame
with a non-trivial range and then kept (``ranges`` / ``extent`` properties).  Marker sizes follow
the particle volume (side ``volume**(1/dim)`` on the pixel scale, so lattice neighbours touch).

:func:`animate` turns frames into a GIF (imageio) and an MP4 (imageio-ffmpeg, libx264 yuv420p),
:func:`write_live` publishes the latest frame as ``live.png``, :func:`render_run` re-renders a
finished run from its ``particles.pvd`` / ``particles_NNNN.vtu``.  Every file is written
atomically (temporary name in the same folder, then ``os.replace``).

Units: inputs are SI (positions [m], pressure [Pa], speed [m/s], density [kg/m^3], volume [m^dim],
time [s]); images show micrometres (mm for long 1D domains), GPa, m/s, kg/m^3 and ns.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from PIL import Image

from .errors import OutputError
from .vtk_io import atomic_copy, atomic_path, read_pvd, read_vtu

__all__ = [
    "SliceRenderer",
    "View3DRenderer",
    "ProfileRenderer",
    "ParticlePlot2D",
    "animate",
    "write_live",
    "render_run",
    "FIELD_STYLES",
]

PathLike = str | os.PathLike
Range = tuple[float, float]

#: display name, unit label, factor SI -> display unit, default colormap, atol of a "trivial" range [SI]
FIELD_STYLES: dict[str, tuple[str, str, float, str, float]] = {
    "pressure": ("pressure", "GPa", 1e-9, "viridis", 1e2),
    "density": ("density", "kg/m$^3$", 1.0, "viridis", 1e-3),
    "speed": ("|u|", "m/s", 1.0, "inferno", 1e-2),
    "volume": ("volume", "m$^3$", 1.0, "viridis", 0.0),
    "mass": ("mass", "kg", 1.0, "viridis", 0.0),
}


def _field_style(field: str) -> tuple[str, str, float, str, float]:
    return FIELD_STYLES.get(field, (field, "", 1.0, "viridis", 0.0))


def _time_label(time: float) -> str:
    """Simulated time [s] as a label: ns below 10 us (the droplet runs), else us or ms."""
    a = abs(time)
    if a < 1e-5:
        return f"t = {time * 1e9:.2f} ns"
    if a < 1e-2:
        return f"t = {time * 1e6:.3f} $\\mu$s"
    return f"t = {time * 1e3:.3f} ms"


# --------------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------------


class _LockedRange:
    """A (lo, hi) range fixed for a whole run: given, or locked at the first non-trivial frame."""

    def __init__(self, fixed: Sequence[float] | None, atol: float = 0.0, placeholder_width: float = 1.0):
        self.value: Range | None = None if fixed is None else (float(fixed[0]), float(fixed[1]))
        if self.value is not None and not self.value[1] > self.value[0]:
            raise ValueError(f"range must have hi > lo, got {self.value}")
        self.atol = float(atol)
        self.placeholder_width = float(placeholder_width)

    def update(self, values: np.ndarray) -> Range:
        """Range to use for this frame (locks it the first time ``values`` span a real range)."""
        if self.value is not None:
            return self.value
        v = np.asarray(values, dtype=np.float64).ravel()
        v = v[np.isfinite(v)]
        if v.size == 0:
            return (0.0, self.placeholder_width)
        lo, hi = float(v.min()), float(v.max())
        if hi - lo > max(self.atol, 1e-9 * max(abs(lo), abs(hi))):
            self.value = (lo, hi)
            return self.value
        width = max(0.1 * abs(lo), self.placeholder_width, self.atol)
        return (lo, lo + width)


def _figure(size_px: tuple[int, int], dpi: int) -> tuple[Figure, FigureCanvasAgg]:
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    return fig, canvas


def _draw_rgb(canvas: FigureCanvasAgg) -> np.ndarray:
    """Draw the figure and return it as an (H, W, 3) uint8 array."""
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3]


def _save_png(path: PathLike, rgb: np.ndarray, compress_level: int = 1) -> Path:
    """Write an RGB array as PNG, atomically (fast zlib level by default)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        Image.fromarray(np.ascontiguousarray(rgb)).save(tmp, format="PNG", compress_level=compress_level)
    return path


def _fit_box(
    span: tuple[float, float], region_px: tuple[float, float, float, float], fig_px: tuple[int, int]
) -> tuple[list[float], float]:
    """Largest box with the aspect of ``span`` (w, h) [m] inside ``region_px`` (x0, y0, w, h) [px].

    Returns the axes rectangle in figure fractions and the scale [px/m].
    """
    x0, y0, bw, bh = region_px
    scale = min(bw / span[0], bh / span[1])
    w, h = span[0] * scale, span[1] * scale
    left = x0 + 0.5 * (bw - w)
    bottom = y0 + 0.5 * (bh - h)
    return [left / fig_px[0], bottom / fig_px[1], w / fig_px[0], h / fig_px[1]], scale


def _box_px(rect: Sequence[float], size_px: tuple[int, int]) -> tuple[int, int, int, int]:
    """Figure-fraction rect (left, bottom, w, h) -> image pixel box (left, top, right, bottom)."""
    W, H = size_px
    return (
        int(round(rect[0] * W)),
        int(round(H - (rect[1] + rect[3]) * H)),
        int(round((rect[0] + rect[2]) * W)),
        int(round(H - rect[1] * H)),
    )


class _Framed:
    """Common part of the renderers that draw into one fixed plot box."""

    _plot_box: tuple[int, int, int, int] | None = None

    @property
    def plot_box(self) -> tuple[int, int, int, int] | None:
        """Pixel box (left, top, right, bottom) of the particle area in the image (after frame 1)."""
        return self._plot_box

    def _framed_axes(self, margins_px: tuple[float, float, float, float], xlabel: str, ylabel: str):
        """New figure with one equal-scale axes on the fixed extent [m], shown in um.

        ``margins_px`` = (left, right, bottom, top) at 100 dpi; returns (figure, axes, rect).
        """
        assert self._extent is not None
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, self._canvas = _figure(self.size_px, self.dpi)
        left_px, right_px, bottom_px, top_px = (m * s for m in margins_px)
        amin, amax, bmin, bmax = self._extent
        rect, self._px_per_m = _fit_box(
            (amax - amin, bmax - bmin),
            (left_px, bottom_px, W - left_px - right_px, H - bottom_px - top_px),
            (W, H),
        )
        self._plot_box = _box_px(rect, self.size_px)
        ax = fig.add_axes(rect)
        ax.set_xlim(amin * 1e6, amax * 1e6)
        ax.set_ylim(bmin * 1e6, bmax * 1e6)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        return fig, ax, rect


def _extent_with_margin(a: np.ndarray, b: np.ndarray, margin: float) -> tuple[float, float, float, float]:
    """Bounding box of (a, b) with ``margin`` x the larger span added on every side."""
    if a.size == 0:
        return (-1e-6, 1e-6, -1e-6, 1e-6)
    amin, amax, bmin, bmax = float(a.min()), float(a.max()), float(b.min()), float(b.max())
    span = max(amax - amin, bmax - bmin, 1e-12)
    pad = margin * span
    if amax - amin < 1e-3 * span:
        amin, amax = amin - 0.5 * span, amax + 0.5 * span
    if bmax - bmin < 1e-3 * span:
        bmin, bmax = bmin - 0.5 * span, bmax + 0.5 * span
    return (amin - pad, amax + pad, bmin - pad, bmax + pad)


def _marker_area_pt2(
    volume: np.ndarray | float | None, n: int, dim: int, px_per_m: float, dpi: float, scale: float
) -> np.ndarray:
    """Scatter marker areas [pt^2]: diameter = volume**(1/dim) on the pixel scale (neighbours touch)."""
    if volume is None:
        side_px = np.full(n, 4.0)
    else:
        vol = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,))
        side_px = np.abs(vol) ** (1.0 / dim) * px_per_m
    side_pt = np.maximum(side_px * scale, 0.8) * 72.0 / dpi
    return side_pt * side_pt


def _colorbar(fig: Figure, rect: list[float], mappable: ScalarMappable, label: str, left: bool = False):
    cax = fig.add_axes(rect)
    cb = fig.colorbar(mappable, cax=cax, ticklocation="left" if left else "right")
    cb.set_label(label)
    return cb


# --------------------------------------------------------------------------------------------------
# slice (paper Fig 2)
# --------------------------------------------------------------------------------------------------


class SliceRenderer(_Framed):
    """Thin slab ``slab[0] <= x <= slab[1]`` [m] in the (y, z) plane: pressure left, speed right.

    Parameters: ``slab`` x range [m]; ``p_range`` pressure colour range [Pa]; ``v_range`` speed
    colour range [m/s]; ``extent`` (ymin, ymax, zmin, zmax) [m]; ``dpi`` (font scale);
    ``size_px`` (width, height) of the image; ``marker_scale`` marker diameter / particle side.
    Unset ranges and extent are taken from the first frame (ranges: the first non-trivial one).
    """

    def __init__(
        self,
        slab: tuple[float, float] = (-1e-6, 1e-6),
        p_range: tuple[float, float] | None = None,
        v_range: tuple[float, float] | None = None,
        extent: tuple[float, float, float, float] | None = None,
        dpi: int = 100,
        size_px: tuple[int, int] = (900, 800),
        *,
        margin: float = 0.08,
        marker_scale: float = 1.0,
        p_cmap: str = "viridis",
        v_cmap: str = "inferno",
    ):
        self.slab = (float(slab[0]), float(slab[1]))
        self._p = _LockedRange(p_range, atol=FIELD_STYLES["pressure"][4], placeholder_width=1e9)
        self._v = _LockedRange(v_range, atol=FIELD_STYLES["speed"][4], placeholder_width=1.0)
        self._extent = None if extent is None else tuple(float(e) for e in extent)
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.margin = float(margin)
        self.marker_scale = float(marker_scale)
        self._cmaps = (p_cmap, v_cmap)
        self._fig: Figure | None = None

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Colour ranges in SI: ``{"pressure": (lo, hi) [Pa], "speed": (lo, hi) [m/s]}`` (None: not yet)."""
        return {"pressure": self._p.value, "speed": self._v.value}

    @property
    def extent(self) -> tuple[float, float, float, float] | None:
        """Axis extent (ymin, ymax, zmin, zmax) [m], fixed at the first frame."""
        return self._extent

    def _build(self) -> None:
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, ax, rect = self._framed_axes((175, 115, 60, 55), r"y [$\mu$m]", r"z [$\mu$m]")
        ymin, ymax, zmin, zmax = self._extent
        if ymin < 0 < ymax:
            ax.axvline(0.0, color="0.6", lw=0.6, zorder=0)
            xl, xr = 0.5 * (ymin + 0.0) * 1e6, 0.5 * (ymax + 0.0) * 1e6
        else:
            xl, xr = (0.75 * ymin + 0.25 * ymax) * 1e6, (0.25 * ymin + 0.75 * ymax) * 1e6
        tr = ax.get_xaxis_transform()
        ax.text(xl, 1.01, "pressure", transform=tr, ha="center", va="bottom")
        ax.text(xr, 1.01, "velocity magnitude", transform=tr, ha="center", va="bottom")
        empty = np.empty((0, 2))
        self._sc_p = ax.scatter(empty[:, 0], empty[:, 1], c=[], cmap=self._cmaps[0], marker="o", linewidths=0)
        self._sc_v = ax.scatter(empty[:, 0], empty[:, 1], c=[], cmap=self._cmaps[1], marker="o", linewidths=0)
        self._sc_p.set_clim(0.0, 1.0)
        self._sc_v.set_clim(0.0, 1.0)
        cb_w, gap = 18 * s, 72 * s
        _colorbar(
            fig,
            [(rect[0] * W - gap - cb_w) / W, rect[1], cb_w / W, rect[3]],
            self._sc_p,
            "pressure [GPa]",
            left=True,
        )
        _colorbar(
            fig,
            [(rect[0] + rect[2]) * 1.0 + 14 * s / W, rect[1], cb_w / W, rect[3]],
            self._sc_v,
            "velocity magnitude [m/s]",
        )
        self._time_text = fig.text(0.02, 1.0 - 16 * s / H, "", ha="left", va="top", fontsize=13)
        self._title = fig.text(
            0.98,
            1.0 - 16 * s / H,
            f"slice {self.slab[0] * 1e6:g} < x < {self.slab[1] * 1e6:g} $\\mu$m",
            ha="right",
            va="top",
        )
        self._fig = fig

    def render_array(
        self,
        positions: np.ndarray,
        pressure: np.ndarray,
        speed: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must be (N, 3), got {pos.shape}")
        n = pos.shape[0]
        pressure = np.broadcast_to(np.asarray(pressure, dtype=np.float64), (n,))
        speed = np.broadcast_to(np.asarray(speed, dtype=np.float64), (n,))
        if self._extent is None:
            self._extent = _extent_with_margin(pos[:, 1], pos[:, 2], self.margin)
        if self._fig is None:
            self._build()
        sel = (pos[:, 0] >= self.slab[0]) & (pos[:, 0] <= self.slab[1])
        left = sel & (pos[:, 1] < 0.0)
        right = sel & (pos[:, 1] >= 0.0)
        sizes = _marker_area_pt2(volume, n, 3, self._px_per_m, self.dpi, self.marker_scale)
        p_lo, p_hi = self._p.update(pressure[sel])
        v_lo, v_hi = self._v.update(speed[sel])
        yz = pos[:, 1:3] * 1e6
        self._sc_p.set_offsets(yz[left])
        self._sc_p.set_sizes(sizes[left])
        self._sc_p.set_array(pressure[left] * 1e-9)
        self._sc_p.set_clim(p_lo * 1e-9, p_hi * 1e-9)
        self._sc_v.set_offsets(yz[right])
        self._sc_v.set_sizes(sizes[right])
        self._sc_v.set_array(speed[right])
        self._sc_v.set_clim(v_lo, v_hi)
        self._time_text.set_text(_time_label(time))
        return _draw_rgb(self._canvas)

    def render(
        self,
        path: PathLike,
        positions: np.ndarray,
        pressure: np.ndarray,
        speed: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
    ) -> Path:
        """Write one PNG frame.

        ``positions`` (N, 3) [m]; ``pressure`` (N,) [Pa]; ``speed`` (N,) velocity magnitude [m/s];
        ``volume`` (N,) particle volume [m^3] (sets the marker size; None: 4 px markers);
        ``time`` simulated time [s].
        """
        return _save_png(path, self.render_array(positions, pressure, speed, volume, time))


# --------------------------------------------------------------------------------------------------
# 3D view (paper Fig 3)
# --------------------------------------------------------------------------------------------------

BlankSpec = str | Callable[[np.ndarray], np.ndarray] | None


def _blank_mask(blank: BlankSpec, rel: np.ndarray) -> np.ndarray:
    """Boolean mask of the particles to remove; ``rel`` are positions relative to the centre [m]."""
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


_LIGHT = np.array([-0.45, 0.55, 0.70]) / np.linalg.norm([-0.45, 0.55, 0.70])  # screen (right, up, out)


def _disc_offsets(r: float, row: int) -> np.ndarray:
    """Flat-index offsets of the pixels of a disc of radius ``r`` [px] in an image ``row`` px wide."""
    R = int(np.ceil(r))
    dy, dx = np.mgrid[-R : R + 1, -R : R + 1]
    keep = dx * dx + dy * dy <= r * r
    keep[R, R] = True
    return (dy[keep] * row + dx[keep]).astype(np.intp)


class View3DRenderer(_Framed):
    """Orthographic 3D view of the particles with a region blanked, coloured by one scalar.

    Parameters: ``field`` name of the scalar (units/colormap from :data:`FIELD_STYLES`; default
    density [kg/m^3]); ``value_range`` colour range [SI units of the field]; ``elevation``,
    ``azimuth`` camera angles [deg] (matplotlib convention: the camera sits in direction
    (cos el cos az, cos el sin az, sin el)); ``blank`` 'quarter' (x > 0, y < 0; default), 'half'
    (y < 0), 'octant', 'none' or a callable(rel_positions) -> bool mask of removed particles;
    ``center`` [m] of the blanked region; ``extent`` (umin, umax, vmin, vmax) [m] in screen
    coordinates; ``size_px``, ``dpi``; ``marker_scale`` sphere diameter / particle side.
    """

    def __init__(
        self,
        field: str = "density",
        value_range: tuple[float, float] | None = None,
        elevation: float = 20.0,
        azimuth: float = -50.0,
        blank: BlankSpec = "quarter",
        center: tuple[float, float, float] = (0.0, 0.0, 0.0),
        extent: tuple[float, float, float, float] | None = None,
        dpi: int = 100,
        size_px: tuple[int, int] = (900, 800),
        *,
        cmap: str | None = None,
        margin: float = 0.06,
        marker_scale: float = 1.0,
    ):
        self.field = field
        name, unit, factor, default_cmap, atol = _field_style(field)
        self._label = f"{name} [{unit}]" if unit else name
        self._factor = factor
        self._range = _LockedRange(value_range, atol=atol, placeholder_width=1.0 / factor)
        self.elevation = float(elevation)
        self.azimuth = float(azimuth)
        self.blank = blank
        self.center = np.asarray(center, dtype=np.float64)
        self._extent = None if extent is None else tuple(float(e) for e in extent)
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.margin = float(margin)
        self.marker_scale = float(marker_scale)
        self._cmap = colormaps[cmap or default_cmap]
        self._lut = (self._cmap(np.linspace(0.0, 1.0, 256))[:, :3] * 255.0).astype(np.float32)
        el, az = np.radians(self.elevation), np.radians(self.azimuth)
        self._toward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        self._right = np.array([-np.sin(az), np.cos(az), 0.0])
        self._up = np.cross(self._toward, self._right)
        self._offsets: dict[tuple[float, int], np.ndarray] = {}
        self._fig: Figure | None = None

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Colour range in SI units of the field, e.g. ``{"density": (lo, hi)}`` (None: not yet)."""
        return {self.field: self._range.value}

    @property
    def extent(self) -> tuple[float, float, float, float] | None:
        """Screen extent (umin, umax, vmin, vmax) [m], fixed at the first frame."""
        return self._extent

    def project(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Screen coordinates (u right, v up) [m] and depth [m] (smaller = nearer the camera)."""
        rel = np.asarray(positions, dtype=np.float64) - self.center
        return rel @ self._right, rel @ self._up, -(rel @ self._toward)

    def _build(self) -> None:
        assert self._extent is not None
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, self._canvas = _figure(self.size_px, self.dpi)
        left_px, right_px, bottom_px, top_px = 20 * s, 150 * s, 20 * s, 50 * s
        umin, umax, vmin, vmax = self._extent
        rect, self._px_per_m = _fit_box(
            (umax - umin, vmax - vmin),
            (left_px, bottom_px, W - left_px - right_px, H - bottom_px - top_px),
            (W, H),
        )
        x0, y0 = int(round(rect[0] * W)), int(round(rect[1] * H))
        self._img_w, self._img_h = max(int(rect[2] * W), 1), max(int(rect[3] * H), 1)
        self._img_x0, self._img_y0 = x0, H - (y0 + self._img_h)  # top-left corner in buffer rows/cols
        self._plot_box = (x0, self._img_y0, x0 + self._img_w, self._img_y0 + self._img_h)
        self._mappable = ScalarMappable(norm=Normalize(0.0, 1.0), cmap=self._cmap)
        cb_w = 18 * s
        _colorbar(
            fig,
            [(x0 + self._img_w + 20 * s) / W, rect[1] + 0.1 * rect[3], cb_w / W, 0.8 * rect[3]],
            self._mappable,
            self._label,
        )
        self._time_text = fig.text(0.02, 1.0 - 16 * s / H, "", ha="left", va="top", fontsize=13)
        fig.text(
            0.98,
            1.0 - 16 * s / H,
            f"elev {self.elevation:g}$^\\circ$, azim {self.azimuth:g}$^\\circ$",
            ha="right",
            va="top",
            color="0.4",
        )
        # axis triad (fixed camera: drawn once)
        tri = fig.add_axes([(x0 + self._img_w + 10 * s) / W, 0.01, 0.11 * H / W, 0.11])
        tri.set_xlim(-1.3, 1.3)
        tri.set_ylim(-1.3, 1.3)
        tri.set_axis_off()
        for k, (name, color) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"), strict=True)):
            e = np.zeros(3)
            e[k] = 1.0
            a, b = float(e @ self._right), float(e @ self._up)
            tri.plot([0, a], [0, b], color=color, lw=1.5)
            tri.text(1.18 * a, 1.18 * b, name, color=color, ha="center", va="center", fontsize=9)
        self._fig = fig

    def _disc(self, r: float, row: int) -> np.ndarray:
        key = (r, row)
        off = self._offsets.get(key)
        if off is None:
            off = self._offsets[key] = _disc_offsets(r, row)
        return off

    def rasterize(self, positions: np.ndarray, values: np.ndarray, volume: np.ndarray | float | None) -> np.ndarray:
        """The particle image (H_img, W_img, 3) uint8: shaded sphere splats on white.

        Visibility: every particle writes its depth rank (far -> near) into the pixels of its disc
        with ``np.maximum.at``, so each pixel keeps the nearest particle (exact for equal,
        non-overlapping spheres); the shading is then computed for the winning pixels only.
        """
        pos = np.asarray(positions, dtype=np.float64)
        n = pos.shape[0]
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), (n,))
        lo, hi = self._range.update(values)
        self._mappable.set_clim(lo * self._factor, hi * self._factor)
        W, H = self._img_w, self._img_h
        img = np.full((H, W, 3), 255, dtype=np.uint8)
        keep = ~_blank_mask(self.blank, pos - self.center)
        if not keep.any():
            return img
        u, v, depth = self.project(pos[keep])
        umin, umax, vmin, vmax = self._extent  # type: ignore[misc]
        px = (u - umin) * self._px_per_m
        py = (vmax - v) * self._px_per_m
        if volume is None:
            r_px = np.full(px.shape, 2.0)
        else:
            vol = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,))[keep]
            r_px = 0.5 * self.marker_scale * np.abs(vol) ** (1.0 / 3.0) * self._px_per_m
        rq = np.clip(np.round(np.nan_to_num(r_px, nan=1.0) * 2.0) / 2.0, 0.5, 60.0)  # few disc sizes
        good = np.isfinite(px) & np.isfinite(py) & np.isfinite(depth)
        px, py = np.where(good, px, -1e9), np.where(good, py, -1e9)
        cx = np.rint(np.clip(px, -1e6, 1e6)).astype(np.intp)
        cy = np.rint(np.clip(py, -1e6, 1e6)).astype(np.intp)
        vis = np.nonzero((cx + rq >= 0) & (cx - rq < W) & (cy + rq >= 0) & (cy - rq < H))[0]
        if vis.size == 0:
            return img
        pad = int(2 * np.ceil(rq[vis].max()) + 1)  # no bounds checks: splats land in a padded buffer
        Wp, Hp = W + 2 * pad, H + 2 * pad
        order = vis[np.argsort(-depth[vis], kind="stable")]  # far -> near
        rank = np.empty(px.shape[0], dtype=np.int32)
        rank[order] = np.arange(order.size, dtype=np.int32)
        rankbuf = np.full(Hp * Wp, -1, dtype=np.int32)
        base = (cy + pad) * Wp + (cx + pad)
        rv = rq[vis]
        for r in np.unique(rv):
            g = vis[rv == r]
            off = self._disc(float(r), Wp)
            pix = (base[g, None] + off[None, :]).ravel()
            np.maximum.at(rankbuf, pix, np.repeat(rank[g], off.size))
        rb = rankbuf.reshape(Hp, Wp)[pad : pad + H, pad : pad + W]
        ys, xs = np.nonzero(rb >= 0)
        pid = order[rb[ys, xs]]
        r = rq[pid]
        nx = (xs - cx[pid]) / r
        ny = (cy[pid] - ys) / r  # screen rows point down
        nz = np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, 1.0))
        lam = np.clip(nx * _LIGHT[0] + ny * _LIGHT[1] + nz * _LIGHT[2], 0.0, 1.0)
        t = (values[keep][pid] - lo) / (hi - lo)
        cidx = np.clip(np.nan_to_num(t, nan=0.0) * 255.0, 0.0, 255.0).astype(np.intp)
        rgb = self._lut[cidx] * (0.45 + 0.55 * lam)[:, None].astype(np.float32)
        img[ys, xs] = np.clip(rgb, 0.0, 255.0).astype(np.uint8)
        return img

    def render_array(
        self, positions: np.ndarray, values: np.ndarray, volume: np.ndarray | float | None, time: float
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must be (N, 3), got {pos.shape}")
        if self._extent is None:
            u, v, _ = self.project(pos)
            self._extent = _extent_with_margin(u, v, self.margin)
        if self._fig is None:
            self._build()
        img = self.rasterize(pos, values, volume)
        self._time_text.set_text(_time_label(time))
        frame = _draw_rgb(self._canvas).copy()
        r0, c0 = self._img_y0, self._img_x0
        frame[r0 : r0 + img.shape[0], c0 : c0 + img.shape[1]] = img
        return frame

    def render(
        self,
        path: PathLike,
        positions: np.ndarray,
        values: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
    ) -> Path:
        """Write one PNG frame.

        ``positions`` (N, 3) [m]; ``values`` (N,) the field (density [kg/m^3] by default);
        ``volume`` (N,) [m^3] (sphere diameter = volume**(1/3); None: 4 px); ``time`` [s].
        """
        return _save_png(path, self.render_array(positions, values, volume, time))


# --------------------------------------------------------------------------------------------------
# 1D profiles and 2D particle plots
# --------------------------------------------------------------------------------------------------

_X_UNITS = {"m": 1.0, "mm": 1e3, "um": 1e6}


class ProfileRenderer:
    """1D runs: density [kg/m^3], velocity [m/s], pressure [GPa] against x, three stacked panels.

    ``x_unit`` 'm', 'mm', 'um' or 'auto' (from the first frame's span); ``ranges`` optional fixed
    y ranges in SI ``{"density": .., "velocity": .., "pressure": ..}``; unset ones (and the x range)
    are fixed from the first frame with a non-trivial range (exact solution included).
    """

    _PANELS = (
        ("density", "density [kg/m$^3$]", 1.0, 1e-3),
        ("velocity", "velocity [m/s]", 1.0, 1e-2),
        ("pressure", "pressure [GPa]", 1e-9, 1e2),
    )

    def __init__(
        self,
        x_unit: str = "auto",
        ranges: Mapping[str, tuple[float, float]] | None = None,
        x_range: tuple[float, float] | None = None,
        dpi: int = 100,
        size_px: tuple[int, int] = (800, 900),
        *,
        margin: float = 0.06,
    ):
        if x_unit not in ("auto", *_X_UNITS):
            raise ValueError(f"x_unit must be 'auto', 'm', 'mm' or 'um', got {x_unit!r}")
        self.x_unit = x_unit
        ranges = dict(ranges or {})
        self._ranges = {
            k: _LockedRange(ranges.get(k), atol=atol, placeholder_width=1.0 / f) for k, _, f, atol in self._PANELS
        }
        self._x_range = None if x_range is None else (float(x_range[0]), float(x_range[1]))
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.margin = float(margin)
        self._fig: Figure | None = None

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Fixed y ranges in SI (None: not yet fixed) and the x range [m]."""
        out: dict[str, Range | None] = {k: r.value for k, r in self._ranges.items()}
        out["x"] = self._x_range
        return out

    def _build(self) -> None:
        assert self._x_range is not None
        if self.x_unit == "auto":
            span = self._x_range[1] - self._x_range[0]
            self.x_unit = "m" if span >= 0.1 else ("mm" if span >= 1e-4 else "um")
        self._xf = _X_UNITS[self.x_unit]
        fig, self._canvas = _figure(self.size_px, self.dpi)
        axes = fig.subplots(3, 1, sharex=True)
        fig.subplots_adjust(left=0.14, right=0.96, bottom=0.07, top=0.93, hspace=0.08)
        self._axes = axes
        self._dots, self._lines = [], []
        for ax, (_, label, _, _) in zip(axes, self._PANELS, strict=True):
            (d,) = ax.plot([], [], ".", ms=3, color="tab:blue", label="SPH-ALE")
            (ln,) = ax.plot([], [], "-", lw=1.2, color="k", label="exact")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            self._dots.append(d)
            self._lines.append(ln)
        unit = r"$\mu$m" if self.x_unit == "um" else self.x_unit
        axes[-1].set_xlabel(f"x [{unit}]")
        axes[-1].set_xlim(self._x_range[0] * self._xf, self._x_range[1] * self._xf)
        self._legend = axes[0].legend(loc="upper right", fontsize=9)
        for ln in self._lines:
            ln.set_visible(False)
        self._time_text = fig.text(0.02, 0.985, "", ha="left", va="top", fontsize=13)
        self._fig = fig

    def render_array(
        self,
        x: np.ndarray,
        rho: np.ndarray,
        u: np.ndarray,
        p: np.ndarray,
        time: float,
        exact: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        x = np.asarray(x, dtype=np.float64).ravel()
        if self._x_range is None:
            xs = x if exact is None else np.concatenate([x, np.asarray(exact[0], dtype=np.float64)])
            lo, hi = float(xs.min()), float(xs.max())
            pad = 0.02 * max(hi - lo, 1e-12)
            self._x_range = (lo - pad, hi + pad)
        if self._fig is None:
            self._build()
        data = (rho, u, p)
        for k, (name, _, f, _) in enumerate(self._PANELS):
            yv = np.asarray(data[k], dtype=np.float64).ravel()
            both = yv if exact is None else np.concatenate([yv, np.asarray(exact[k + 1], dtype=np.float64)])
            lo, hi = self._ranges[name].update(both)
            pad = self.margin * (hi - lo)
            self._axes[k].set_ylim((lo - pad) * f, (hi + pad) * f)
            self._dots[k].set_data(x * self._xf, yv * f)
            if exact is not None:
                self._lines[k].set_data(
                    np.asarray(exact[0], dtype=np.float64) * self._xf,
                    np.asarray(exact[k + 1], dtype=np.float64) * f,
                )
            self._lines[k].set_visible(exact is not None)
        self._legend.set_visible(exact is not None)
        self._time_text.set_text(_time_label(time))
        return _draw_rgb(self._canvas)

    def render(
        self,
        path: PathLike,
        x: np.ndarray,
        rho: np.ndarray,
        u: np.ndarray,
        p: np.ndarray,
        time: float,
        exact: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> Path:
        """Write one PNG frame: ``x`` [m], ``rho`` [kg/m^3], ``u`` [m/s], ``p`` [Pa], ``time`` [s];
        ``exact`` optional ``(x, rho, u, p)`` drawn as lines over the particles."""
        return _save_png(path, self.render_array(x, rho, u, p, time, exact))


class ParticlePlot2D(_Framed):
    """2D runs: particles in the (x, y) plane coloured by ``field`` (pressure [GPa] by default).

    ``value_range`` colour range [SI]; ``extent`` (xmin, xmax, ymin, ymax) [m]; ``volume_dim``
    exponent for the marker side ``volume**(1/volume_dim)`` (2: volume is an area [m^2]).
    """

    def __init__(
        self,
        field: str = "pressure",
        value_range: tuple[float, float] | None = None,
        extent: tuple[float, float, float, float] | None = None,
        dpi: int = 100,
        size_px: tuple[int, int] = (900, 800),
        *,
        cmap: str | None = None,
        margin: float = 0.06,
        marker_scale: float = 1.0,
        volume_dim: int = 2,
    ):
        self.field = field
        name, unit, factor, default_cmap, atol = _field_style(field)
        self._label = f"{name} [{unit}]" if unit else name
        self._factor = factor
        self._cmap = cmap or default_cmap
        self._range = _LockedRange(value_range, atol=atol, placeholder_width=1.0 / factor)
        self._extent = None if extent is None else tuple(float(e) for e in extent)
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.margin = float(margin)
        self.marker_scale = float(marker_scale)
        self.volume_dim = int(volume_dim)
        self._fig: Figure | None = None

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Colour range in SI units of the field (None: not yet fixed)."""
        return {self.field: self._range.value}

    @property
    def extent(self) -> tuple[float, float, float, float] | None:
        """Axis extent (xmin, xmax, ymin, ymax) [m], fixed at the first frame."""
        return self._extent

    def _build(self) -> None:
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, ax, rect = self._framed_axes((85, 125, 60, 50), r"x [$\mu$m]", r"y [$\mu$m]")
        self._sc = ax.scatter([], [], c=[], cmap=self._cmap, marker="o", linewidths=0)
        self._sc.set_clim(0.0, 1.0)
        _colorbar(fig, [rect[0] + rect[2] + 14 * s / W, rect[1], 18 * s / W, rect[3]], self._sc, self._label)
        self._time_text = fig.text(0.02, 1.0 - 16 * s / H, "", ha="left", va="top", fontsize=13)
        self._fig = fig

    def render_array(
        self, positions: np.ndarray, values: np.ndarray, volume: np.ndarray | float | None, time: float
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] < 2:
            raise ValueError(f"positions must be (N, 2) or (N, 3), got {pos.shape}")
        n = pos.shape[0]
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), (n,))
        if self._extent is None:
            self._extent = _extent_with_margin(pos[:, 0], pos[:, 1], self.margin)
        if self._fig is None:
            self._build()
        lo, hi = self._range.update(values)
        self._sc.set_offsets(pos[:, :2] * 1e6)
        self._sc.set_sizes(_marker_area_pt2(volume, n, self.volume_dim, self._px_per_m, self.dpi, self.marker_scale))
        self._sc.set_array(values * self._factor)
        self._sc.set_clim(lo * self._factor, hi * self._factor)
        self._time_text.set_text(_time_label(time))
        return _draw_rgb(self._canvas)

    def render(
        self,
        path: PathLike,
        positions: np.ndarray,
        values: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
    ) -> Path:
        """Write one PNG frame: ``positions`` (N, 2|3) [m], ``values`` (N,) [SI], ``volume`` (N,)
        [m^volume_dim] or None, ``time`` [s]."""
        return _save_png(path, self.render_array(positions, values, volume, time))


# --------------------------------------------------------------------------------------------------
# animations, live frame
# --------------------------------------------------------------------------------------------------


def _read_rgb(path: PathLike) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _pad_to(img: np.ndarray, h: int, w: int) -> np.ndarray:
    if img.shape[0] == h and img.shape[1] == w:
        return img
    out = np.full((h, w, 3), 255, dtype=np.uint8)
    out[: img.shape[0], : img.shape[1]] = img[:h, :w]
    return out


def animate(
    frames: Sequence[PathLike],
    gif_path: PathLike | None = None,
    mp4_path: PathLike | None = None,
    fps: float = 5,
) -> list[str]:
    """Assemble image files into a GIF (Pillow) and/or an MP4 (imageio-ffmpeg, libx264, yuv420p).

    Frames of different sizes are padded (white) to the largest; the MP4 frame size is padded to
    even numbers.  Both files are written atomically.  Returns the paths written.  Note: the GIF
    writer (Pillow) merges consecutive identical frames.
    """
    import imageio_ffmpeg

    frames = [Path(f) for f in frames]
    if not frames or (gif_path is None and mp4_path is None):
        return []
    sizes = []
    for f in frames:
        with Image.open(f) as im:
            sizes.append(im.size)
    w = max(s[0] for s in sizes)
    h = max(s[1] for s in sizes)
    written: list[str] = []
    if gif_path is not None:
        # Pillow (the writer imageio uses for GIF), fed palette images: the fast-octree quantiser
        # is ~15x faster than the median cut Pillow applies to RGB input.
        def paletted(f: Path) -> Image.Image:
            return Image.fromarray(_pad_to(_read_rgb(f), h, w)).quantize(256, method=Image.Quantize.FASTOCTREE)

        first, rest = paletted(frames[0]), (paletted(f) for f in frames[1:])
        with atomic_path(gif_path) as tmp:
            first.save(tmp, format="GIF", save_all=True, append_images=rest, duration=1000.0 / fps, loop=0)
        written.append(str(gif_path))
    if mp4_path is not None:
        we, he = w + (w % 2), h + (h % 2)
        with atomic_path(mp4_path) as tmp:
            gen = imageio_ffmpeg.write_frames(
                str(tmp),
                (we, he),
                fps=fps,
                codec="libx264",
                pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p",
                macro_block_size=1,
                ffmpeg_log_level="error",
                output_params=["-movflags", "+faststart"],
            )
            gen.send(None)
            try:
                for f in frames:
                    gen.send(np.ascontiguousarray(_pad_to(_read_rgb(f), he, we)))
            finally:
                gen.close()
        written.append(str(mp4_path))
    return written


def write_live(run_dir: PathLike, image_path: PathLike) -> Path:
    """Copy a frame to ``run_dir/live.png`` atomically (a viewer never sees a partial image)."""
    return atomic_copy(image_path, Path(run_dir) / "live.png")


# --------------------------------------------------------------------------------------------------
# re-render a finished run
# --------------------------------------------------------------------------------------------------

_FRAME_RE = re.compile(r"(\d+)\.vtu$")


def _frame_tag(fname: str, index: int) -> str:
    m = _FRAME_RE.search(fname)
    return m.group(1) if m else f"{index:04d}"


def _scalar(point_data: Mapping[str, np.ndarray], field: str, n: int) -> np.ndarray:
    """A scalar per particle: a point-data array (vectors -> magnitude) or 'speed' = |velocity|."""
    if field == "speed":
        vel = point_data.get("velocity")
        return np.zeros(n) if vel is None else np.linalg.norm(np.asarray(vel, dtype=np.float64).reshape(n, -1), axis=1)
    if field not in point_data:
        raise OutputError(f"field {field!r} not in the particle files (have: {', '.join(sorted(point_data))})")
    a = np.asarray(point_data[field], dtype=np.float64)
    return a if a.ndim == 1 else np.linalg.norm(a, axis=1)


def _volume(point_data: Mapping[str, np.ndarray]) -> np.ndarray | None:
    if "volume" in point_data:
        return np.asarray(point_data["volume"], dtype=np.float64)
    if "mass" in point_data and "density" in point_data:
        return np.asarray(point_data["mass"], dtype=np.float64) / np.asarray(point_data["density"], dtype=np.float64)
    return None


def render_run(
    run_dir: PathLike,
    field: str = "pressure",
    slab: tuple[float, float] | None = None,
    p_range: tuple[float, float] | None = None,
    v_range: tuple[float, float] | None = None,
    rho_range: tuple[float, float] | None = None,
    views: Iterable[str] = ("slice", "view3d"),
    animations: bool = True,
    *,
    fps: float = 5,
) -> list[str]:
    """Re-render images and animations of a finished run from ``particles.pvd`` + ``particles_NNNN.vtu``.

    3D runs: ``slice_NNNN.png`` and ``view3d_NNNN.png`` (``views``), ``slice.gif``, ``slice.mp4``,
    ``view3d.mp4``; 1D runs (all y = z = 0): ``profile_NNNN.png``, ``profile.gif``, ``profile.mp4``;
    2D runs (all z = 0): ``plot2d_NNNN.png``, ``plot2d.gif``, ``plot2d.mp4``.  ``field`` colours the
    non-slice views ('pressure', 'density', 'speed' or any point-data name); ranges [Pa, m/s,
    kg/m^3] fix the colour scales (default: first frame with a non-trivial range).  ``slab`` [m]
    defaults to x in [-1, 1] um, widened to +-0.6 particle spacings if that is thinner (so the
    slice is never empty on coarse lattices).  Returns the paths written.
    """
    run_dir = Path(run_dir)
    pvd = run_dir / "particles.pvd"
    if not pvd.is_file():
        raise OutputError(f"{run_dir}: no particles.pvd (is this a run directory?)")
    entries = read_pvd(pvd)
    if not entries:
        raise OutputError(f"{pvd}: no frames")
    views = tuple(views)
    ranges_by_field = {"pressure": p_range, "speed": v_range, "density": rho_range}
    written: list[str] = []
    outputs: dict[str, list[Path]] = {}
    renderers: dict[str, object] = {}
    dim: int | None = None
    for index, (t, fname) in enumerate(entries):
        pos, pdata = read_vtu(run_dir / fname)
        pos = np.asarray(pos, dtype=np.float64)
        n = pos.shape[0]
        if dim is None:
            dim = 1 if not np.any(pos[:, 1:]) else (2 if not np.any(pos[:, 2]) else 3)
            if dim == 1:
                renderers["profile"] = ProfileRenderer(
                    ranges={"density": rho_range, "pressure": p_range, "velocity": v_range}
                )
            elif dim == 2:
                renderers["plot2d"] = ParticlePlot2D(field, value_range=ranges_by_field.get(field))
            else:
                if "slice" in views:
                    if slab is None:
                        vol0 = _volume(pdata)
                        half = 1e-6 if vol0 is None else max(1e-6, 0.6 * float(np.median(vol0)) ** (1 / 3))
                        slab = (-half, half)
                    renderers["slice"] = SliceRenderer(slab=slab, p_range=p_range, v_range=v_range)
                if "view3d" in views:
                    renderers["view3d"] = View3DRenderer(field, value_range=ranges_by_field.get(field))
        tag = _frame_tag(fname, index)
        vol = _volume(pdata)
        for name, r in renderers.items():
            out = run_dir / f"{name}_{tag}.png"
            if isinstance(r, SliceRenderer):
                r.render(out, pos, _scalar(pdata, "pressure", n), _scalar(pdata, "speed", n), vol, t)
            elif isinstance(r, View3DRenderer):
                r.render(out, pos, _scalar(pdata, field, n), vol, t)
            elif isinstance(r, ParticlePlot2D):
                r.render(out, pos, _scalar(pdata, field, n), vol, t)
            elif isinstance(r, ProfileRenderer):
                vel = pdata.get("velocity")
                ux = np.zeros(n) if vel is None else np.asarray(vel, dtype=np.float64).reshape(n, -1)[:, 0]
                r.render(out, pos[:, 0], _scalar(pdata, "density", n), ux, _scalar(pdata, "pressure", n), t)
            outputs.setdefault(name, []).append(out)
            written.append(str(out))
    if animations:
        for name, frames in outputs.items():
            gif = run_dir / f"{name}.gif" if name != "view3d" else None
            written += animate(frames, gif_path=gif, mp4_path=run_dir / f"{name}.mp4", fps=fps)
    return written


def probe_plot(path: PathLike, y: np.ndarray, values: Mapping[str, np.ndarray], time: float, z: float) -> Path:
    """Line probe (paper Fig 1): density, pressure and velocity magnitude against y [um]."""
    fig, canvas = _figure((700, 800), 100)
    specs = (("density", "density [kg/m$^3$]", 1.0), ("pressure", "pressure [GPa]", 1e-9),
             ("speed", "velocity magnitude [m/s]", 1.0))
    for k, (name, label, scale) in enumerate(specs):
        ax = fig.add_subplot(3, 1, k + 1)
        ax.plot(np.asarray(y) * 1e6, np.asarray(values[name]) * scale, "-", lw=1.2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if k == 0:
            ax.set_title(f"line probe x = 0, z = {z * 1e6:.3g} um, {_time_label(time)}")
    ax.set_xlabel("y [um]")
    fig.tight_layout()
    canvas.draw()
    return _save_png(path, _draw_rgb(canvas))
