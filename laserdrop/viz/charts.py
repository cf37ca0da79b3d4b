"""Charts of the tables the project makes: one place for every x-y figure and image grid.

* :func:`line_chart`: one panel of :class:`Series` (convergence, speed against error with its Pareto
  front), log axes optional;
* :func:`overlay_plot`: panels stacked vertically with several labelled lines each (the line probe
  of a run, the overlaid probes and timelines of a study), reference lines and frame markers;
* :func:`image_grid`: frame images of several runs side by side;
* :func:`slice_grid`: slice images of several runs on one pair of colour bars (the cut-off study).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .style import colorbar, draw_rgb, figure, micro, pressure_norm, pressure_ticks, save_png

PathLike = str | os.PathLike


@dataclass
class Series:
    """One line or marker set: x and y values, a label and a matplotlib format (``"o-"``, ``"s"``, ...)."""

    x: Sequence[float]
    y: Sequence[float]
    label: str = ""
    fmt: str = "o-"
    notes: Sequence[str] = field(default_factory=tuple)  # a text next to each point (optional)


def pareto_front(x: Sequence[float], y: Sequence[float]) -> np.ndarray:
    """Indices of the points no other point beats in both x and y (smaller is better), sorted by x."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    order = np.argsort(x, kind="stable")
    front, best = [], np.inf
    for i in order:
        if y[i] < best:
            front.append(i)
            best = y[i]
    return np.asarray(front, dtype=np.int64)


def line_chart(path: PathLike, series: Sequence[Series], xlabel: str, ylabel: str, title: str = "",
               logx: bool = False, logy: bool = False, pareto: bool = False,
               size_px: tuple[int, int] = (800, 600)) -> Path:
    """Write a PNG chart of ``series``; with ``pareto`` the Pareto front of all points is drawn."""
    fig, canvas = figure(size_px, 100)
    ax = fig.add_subplot(1, 1, 1)
    for s in series:
        ax.plot(s.x, s.y, s.fmt, label=s.label or None, ms=6)
        for xx, yy, note in zip(s.x, s.y, s.notes):
            ax.annotate(note, (xx, yy), textcoords="offset points", xytext=(4, 4), fontsize=7)
    if pareto:
        xs = np.concatenate([np.asarray(s.x, dtype=np.float64) for s in series])
        ys = np.concatenate([np.asarray(s.y, dtype=np.float64) for s in series])
        ok = np.isfinite(xs) & np.isfinite(ys)
        idx = pareto_front(xs[ok], ys[ok])
        ax.step(xs[ok][idx], ys[ok][idx], "k--", where="post", lw=1, label="Pareto front")
    ax.set_xscale("log" if logx else "linear")
    ax.set_yscale("log" if logy else "linear")
    ax.set_xlabel(micro(xlabel))
    ax.set_ylabel(micro(ylabel))
    if title:
        ax.set_title(micro(title))
    ax.grid(True, which="both", alpha=0.3)
    if any(s.label for s in series) or pareto:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_png(path, draw_rgb(canvas))


Line = tuple[str, Sequence[float], Sequence[float]]


def overlay_plot(path: Path, panels: Sequence[tuple[str, Sequence[Line]]], xlabel: str, title: str,
                 size_px: tuple[int, int] = (800, 900), log: Sequence[int] = (),
                 hlines: Mapping[int, Sequence[tuple[float, str]]] | None = None,
                 include: Mapping[int, Sequence[float]] | None = None, sampled: bool = False) -> Path:
    """Panels stacked vertically, each with several labelled lines (``(label, x, y)``) overlaid.

    ``log``: the panels with a logarithmic y axis; ``hlines``: per panel, horizontal reference lines
    ``(y, label)`` (e.g. the cut-off pressure); ``include``: per panel, values the y axis must show
    (0 and p_cut: a few MPa of noise is then not blown up to the panel's height); ``sampled``: the
    x values are the frames of a run (times), drawn as markers joined by thin dashed lines, with the
    frame times as faint vertical lines, so that a stretch between two frames far apart does not read
    as measured.  Labels and the title write micrometres as µm.
    """
    fig, canvas = figure(size_px, 100)
    ax = None
    hlines, include = hlines or {}, include or {}
    for k, (ylabel, lines) in enumerate(panels):
        ax = fig.add_subplot(len(panels), 1, k + 1)
        if k in log:
            ax.set_yscale("log")
        if sampled:
            frames = sorted({float(v) for _, x, _ in lines for v in x})
            for t in frames:
                ax.axvline(t, color="0.85", lw=0.6, zorder=0)
        for name, x, y in lines:
            if sampled:
                ax.plot(x, y, "o--", lw=0.8, ms=3.5, label=name or None)
                continue
            dots = name and len(x) < 200  # markers only where they can be told apart
            ax.plot(x, y, ".-" if dots else "-", lw=1.2, ms=4, label=name or None)
        for y0, text in hlines.get(k, ()):
            ax.axhline(y0, color="0.35", lw=1.0, ls=":")
            ax.annotate(micro(text), (1.0, y0), xycoords=("axes fraction", "data"), xytext=(-4, 3),
                        textcoords="offset points", ha="right", va="bottom", fontsize=8, color="0.25")
        if include.get(k):
            lo, hi = ax.get_ylim()
            want = [float(v) for v in include[k]]
            lo, hi = min(lo, *want), max(hi, *want)
            pad = 0.05 * (hi - lo)
            ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(micro(ylabel))
        ax.grid(alpha=0.3)
        if k == 0:
            ax.set_title(micro(title) + (" (markers: the frames)" if sampled else ""), fontsize=10)
            if any(name for name, _, _ in lines):
                ax.legend(fontsize=8)
    if ax is not None:
        ax.set_xlabel(micro(xlabel))
    fig.tight_layout()
    return save_png(path, draw_rgb(canvas))


def image_grid(path: Path, panels: Sequence[tuple[str, Path | None]], title: str, cols: int = 3,
               panel_px: int = 420) -> Path:
    """The images ``panels`` (title, PNG path or None: "no image") on a grid, ``cols`` per row."""
    import imageio.v3 as iio

    imgs = [(t, iio.imread(p)[..., :3] if p is not None else None) for t, p in panels]
    cols = max(1, min(cols, len(imgs)))
    shape = next((im.shape for _, im in imgs if im is not None), (panel_px, panel_px))
    rows = math.ceil(len(imgs) / cols)
    h = panel_px * shape[0] / shape[1]
    fig, canvas = figure((cols * panel_px, int(rows * (h + 30) + 50)), 100)
    for i, (t, im) in enumerate(imgs):
        ax = fig.add_subplot(rows, cols, i + 1)
        ax.set_axis_off()
        ax.set_title(t, fontsize=9)
        if im is None:
            ax.text(0.5, 0.5, "no image", ha="center", va="center", transform=ax.transAxes)
        else:
            ax.imshow(im, interpolation="antialiased")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return save_png(path, draw_rgb(canvas))


def slice_grid(path: PathLike, panels: Sequence[tuple[str, PathLike | None]], title: str, options: dict,
               cols: int = 3, panel_px: int = 420) -> Path:
    """Slice images of several runs made with the same ``options`` (SliceRenderer keywords: a fixed
    extent and fixed colour ranges), as one figure: every panel cropped to its plot area and drawn
    with axes in µm, one colour bar for the pressure halves and one for the velocity halves.

    ``panels``: (panel title, PNG path or None: "no image").
    """
    import imageio.v3 as iio
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    from .slice import SliceRenderer, _cmap

    r = SliceRenderer(**options)
    if r.extent is None or r.ranges["pressure"] is None or r.ranges["speed"] is None:
        raise ValueError("slice_grid needs a fixed extent and fixed colour ranges (p_range, v_range)")
    left, top, right, bottom = r.layout()
    ext = [e * 1e6 for e in r.extent]
    cols = max(1, min(cols, len(panels)))
    rows = math.ceil(len(panels) / cols)
    aspect = (bottom - top) / (right - left)
    lm, bars = 80, 250  # left margin for the z label; the two colour bars with their labels [px]
    row_h = (panel_px - 60) * aspect + 80
    W, H = lm + cols * panel_px + bars, int(rows * row_h + 70)
    fig, canvas = figure((W, H), 100)
    for i, (name, png) in enumerate(panels):
        row, col = divmod(i, cols)
        ax = fig.add_axes([(lm + col * panel_px) / W, 1.0 - (60 + (row + 1) * row_h - 45) / H,
                           (panel_px - 60) / W, (panel_px - 60) * aspect / H])
        ax.set_title(name, fontsize=11)
        ax.tick_params(labelsize=9)
        if png is None:
            ax.text(0.5, 0.5, "no image", ha="center", va="center", transform=ax.transAxes)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        im = iio.imread(png)[top:bottom, left:right, :3]
        ax.imshow(im, extent=ext, origin="upper", interpolation="antialiased", aspect="equal")
        if col == 0:
            ax.set_ylabel("z [µm]")
        if row == rows - 1 or i + cols >= len(panels):
            ax.set_xlabel("y [µm]: pressure y < 0, velocity y > 0", fontsize=9)
    p, v = r.ranges["pressure"], r.ranges["speed"]
    sm_p = ScalarMappable(pressure_norm(p[0] * 1e-9, p[1] * 1e-9) if r.p_scale == "symlog"
                          else Normalize(p[0] * 1e-9, p[1] * 1e-9), _cmap(r._cmaps[0]))
    sm_v = ScalarMappable(Normalize(*v), _cmap(r._cmaps[1]))
    x_bar, bar_h = lm + cols * panel_px + 10, 0.6
    cb = colorbar(fig, [x_bar / W, 0.2, 16 / W, bar_h], sm_p, "pressure [GPa]")
    if r.p_scale == "symlog":
        ticks, labels = pressure_ticks(p[0] * 1e-9, p[1] * 1e-9)
        cb.set_ticks(ticks, labels=labels)
    colorbar(fig, [(x_bar + 125) / W, 0.2, 16 / W, bar_h], sm_v, "velocity magnitude [m/s]")
    fig.suptitle(micro(title), fontsize=13)
    return save_png(path, draw_rgb(canvas))
