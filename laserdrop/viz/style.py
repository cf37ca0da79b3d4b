"""Shared look of the images: field styles, time labels, fixed colour ranges, figure and PNG helpers.

Every renderer keeps one matplotlib ``Figure`` on an Agg canvas and only updates its artists per
frame.  Colour ranges and axis extents are fixed over a run: given, or taken from the first frame
with a non-trivial range and then kept (:class:`LockedRange`).  Images are written atomically.
Units: inputs are SI; images show micrometres, GPa, m/s, kg/m^3 and ns.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import imageio.v3 as iio
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure

from ..io.atomic import atomic_path

PathLike = str | os.PathLike
Range = tuple[float, float]

#: display name, unit label, factor SI -> display unit, default colormap, atol of a "trivial" range [SI]
FIELD_STYLES: dict[str, tuple[str, str, float, str, float]] = {
    "pressure": ("pressure", "GPa", 1e-9, "viridis", 1e2),
    "density": ("density", "kg/m$^3$", 1.0, "viridis", 1e-3),
    "speed": ("|u|", "m/s", 1.0, "inferno", 1e-2),
    "volume": ("volume", "m$^3$", 1.0, "viridis", 0.0),
    "mass": ("mass", "kg", 1.0, "viridis", 0.0),
    "distance": ("distance from the centre", "$\\mu$m", 1e6, "plasma", 0.0),
}


def field_style(field: str) -> tuple[str, str, float, str, float]:
    return FIELD_STYLES.get(field, (field, "", 1.0, "viridis", 0.0))


def micro(text: str) -> str:
    """A label with micrometres written as µm (``um``, ``um^3`` from the tables and the scenes' titles)."""
    import re

    return re.sub(r"(?<![A-Za-z])um(?![A-Za-z])", "\u00b5m", text)


# --------------------------------------------------------------------------------------------------
# the pressure scale: tension and the GPa pulse on one colour bar
# --------------------------------------------------------------------------------------------------


def pressure_linthresh(lo: float, hi: float) -> float:
    """The linear half-width of the symmetric-log pressure scale [the unit of lo, hi]: a tenth of
    the deepest tension of the range (so its lower end, 0 and the first positive decades each get
    their own colours), else a thousandth of the range's top."""
    return abs(lo) / 10.0 if lo < 0.0 else max(abs(hi), 1e-300) * 1e-3


def pressure_norm(lo: float, hi: float):
    """A symmetric-log colour norm for pressures from ``lo`` to ``hi`` (GPa): linear within
    +-:func:`pressure_linthresh`, logarithmic beyond, so that -50 MPa of tension and a 20 GPa pulse
    both show on one scale (on a linear 0-20 GPa scale -50 MPa would be 0.25% of it).  It depends on
    the range only: images rendered with one range share one colour bar."""
    from matplotlib.colors import SymLogNorm

    return SymLogNorm(linthresh=pressure_linthresh(lo, hi), linscale=1.0, vmin=lo, vmax=hi, base=10)


def pressure_ticks(lo: float, hi: float) -> tuple[list[float], list[str]]:
    """Colour-bar ticks of :func:`pressure_norm` (0, the decades and the ends) and their labels."""
    lin = pressure_linthresh(lo, hi)
    ticks = {lo, hi} | ({0.0} if lo < 0.0 < hi else set())
    for sign, end in ((1.0, hi), (-1.0, -lo)):
        if end <= lin:
            continue
        k = math.ceil(math.log10(lin) - 1e-9)
        while 10.0**k < end * (1.0 - 1e-6):
            ticks.add(sign * 10.0**k)
            k += 1
    ticks = sorted(ticks)
    keep = [ticks[0]]  # drop a decade crowding an end of the bar (less than a third of a decade apart)
    for t in ticks[1:]:
        close = t * keep[-1] > 0.0 and abs(math.log10(abs(t) / abs(keep[-1]))) < 0.35
        if close and t != hi:
            continue
        if close and keep[-1] not in (lo, 0.0):
            keep.pop()
        keep.append(t)
    return keep, [f"{t:g}" for t in keep]


def time_label(time: float) -> str:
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


class LockedRange:
    """A (lo, hi) range fixed for a whole run: given, or locked at the first non-trivial frame."""

    def __init__(self, fixed: Sequence[float] | None, atol: float = 0.0, placeholder_width: float = 1.0):
        self.value: Range | None = None if fixed is None else (float(fixed[0]), float(fixed[1]))
        if self.value is not None and not self.value[1] > self.value[0]:
            raise ValueError(f"range must have hi > lo, got {self.value}")
        self.atol = float(atol)
        self.placeholder_width = float(placeholder_width)

    def restore(self, value: Sequence[float] | None) -> None:
        """Lock the range saved by a checkpoint (None: leave it as it is)."""
        if value is not None:
            self.value = (float(value[0]), float(value[1]))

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


def figure(size_px: tuple[int, int], dpi: int) -> tuple[Figure, FigureCanvasAgg]:
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi, facecolor="white")
    canvas = FigureCanvasAgg(fig)
    return fig, canvas


def draw_rgb(canvas: FigureCanvasAgg) -> np.ndarray:
    """Draw the figure and return it as an (H, W, 3) uint8 array."""
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3]


class Blit:
    """Draw a figure's static part once, then only its animated artists per frame (Agg blitting).

    The ``artists`` are marked animated (left out of a full draw) and drawn in the given order over
    the saved background; :meth:`invalidate` (e.g. after a colour bar changed) makes the next
    frame redraw the background.
    """

    def __init__(self, fig: Figure, canvas: FigureCanvasAgg, artists: Sequence):
        self.fig, self.canvas, self.artists = fig, canvas, list(artists)
        for a in self.artists:
            a.set_animated(True)
        self._bg = None

    def invalidate(self) -> None:
        self._bg = None

    def frame(self) -> np.ndarray:
        """The figure as an (H, W, 3) uint8 array (a copy)."""
        if self._bg is None:
            self.canvas.draw()
            self._bg = self.canvas.copy_from_bbox(self.fig.bbox)
        else:
            self.canvas.restore_region(self._bg)
        for a in self.artists:
            self.fig.draw_artist(a)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def save_png(path: PathLike, rgb: np.ndarray, compress_level: int = 1) -> Path:
    """Write an RGB array as PNG, atomically (fast zlib level by default)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, np.ascontiguousarray(rgb), extension=".png", compress_level=compress_level)
    return path


def fit_box(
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


def box_px(rect: Sequence[float], size_px: tuple[int, int]) -> tuple[int, int, int, int]:
    """Figure-fraction rect (left, bottom, w, h) -> image pixel box (left, top, right, bottom)."""
    W, H = size_px
    return (
        int(round(rect[0] * W)),
        int(round(H - (rect[1] + rect[3]) * H)),
        int(round((rect[0] + rect[2]) * W)),
        int(round(H - rect[1] * H)),
    )


class Framed:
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
        fig, self._canvas = figure(self.size_px, self.dpi)
        left_px, right_px, bottom_px, top_px = (m * s for m in margins_px)
        amin, amax, bmin, bmax = self._extent
        rect, self._px_per_m = fit_box(
            (amax - amin, bmax - bmin),
            (left_px, bottom_px, W - left_px - right_px, H - bottom_px - top_px),
            (W, H),
        )
        self._plot_box = box_px(rect, self.size_px)
        ax = fig.add_axes(rect)
        ax.set_xlim(amin * 1e6, amax * 1e6)
        ax.set_ylim(bmin * 1e6, bmax * 1e6)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        return fig, ax, rect


def extent_with_margin(a: np.ndarray, b: np.ndarray, margin: float) -> tuple[float, float, float, float]:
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


def marker_area_pt2(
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


def colorbar(fig: Figure, rect: list[float], mappable: ScalarMappable, label: str, left: bool = False):
    cax = fig.add_axes(rect)
    cb = fig.colorbar(mappable, cax=cax, ticklocation="left" if left else "right")
    cb.set_label(label)
    return cb


def scalar(fields: dict[str, np.ndarray], name: str) -> np.ndarray:
    """A scalar per particle from a fields dict: ``speed`` = |velocity|, a vector -> its magnitude."""
    if name == "speed":
        return np.linalg.norm(np.asarray(fields["velocity"], dtype=np.float64), axis=1)
    if name not in fields:
        from ..errors import OutputError

        raise OutputError(f"field {name!r} is not in the particle data (have: speed, {', '.join(sorted(fields))})")
    a = np.asarray(fields[name], dtype=np.float64)
    return a if a.ndim == 1 else np.linalg.norm(a, axis=1)


def padded3(x: np.ndarray) -> np.ndarray:
    """Positions (N, dim) padded with zeros to (N, 3)."""
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros((x.shape[0], 3))
    out[:, : x.shape[1]] = x
    return out

