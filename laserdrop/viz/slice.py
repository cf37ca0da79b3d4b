"""The slice image (paper Fig 2): pressure [GPa] on the y < 0 half and velocity magnitude [m/s] on
the y > 0 half of the plane through the slab's middle, one colour bar each.

The pressure's colour scale is symmetric-logarithmic (:func:`~laserdrop.viz.style.pressure_norm`):
linear within a tenth of the range's deepest tension, logarithmic beyond, so that liquid held at
the cut-off (-50 MPa: the cavitated lobes of the paper's 50-70 ns frames), liquid near 0 Pa and the
GPa pulse each get their own colours; the cut-off pressure is marked on the colour bar.
``p_scale = "linear"`` gives a plain linear scale.

The fields are smooth: the Shepard-normalised SPH interpolation of the particles (the one of
:func:`laserdrop.analysis.probes.line_probe`, here on a grid of nodes, :mod:`.fields`), drawn as
images on the fixed extent.  A pixel is blank where the particles' kernel sum S = sum_j V_j W is
at or below ``min_weight``: the default 0.5 is the free surface (a half-filled kernel), so the
liquid ends at its particles' edge and empty cavities are blank, and a pixel on the disc of a
particle of the slab (radius of its volume-equivalent sphere) still shows (lone ejecta
particles); ``min_weight = 0`` blanks only where no particle's support (2h) reaches.  The
particles of the slab can be drawn over it (open circles sized by the particle volume).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize

from .fields import Grid, shepard
from .style import (
    FIELD_STYLES,
    Blit,
    Framed,
    LockedRange,
    Range,
    box_px,
    colorbar,
    extent_with_margin,
    fit_box,
    marker_area_pt2,
    pressure_norm,
    pressure_ticks,
    save_png,
    scalar,
    time_label,
)

PathLike = str | os.PathLike


def _cmap(name: str):
    return colormaps[name].with_extremes(bad=(1.0, 1.0, 1.0, 0.0))  # NaN (no liquid) is transparent


def _footprints(grid: Grid, positions: np.ndarray, volume: np.ndarray, in_slab: np.ndarray,
                pixels: np.ndarray) -> np.ndarray:
    """Which of the ``pixels`` (flat indices into the (nz, ny) image) lie on the disc of a particle of
    the slab, radius that of its volume-equivalent sphere (3 V / 4 pi)^(1/3) (lone particles, e.g.
    ejecta, still show)."""
    from scipy.spatial import cKDTree

    near = np.flatnonzero(in_slab)
    if near.size == 0 or pixels.size == 0:
        return np.zeros(pixels.size, dtype=bool)
    rc2 = np.cbrt(3.0 * np.asarray(volume, dtype=np.float64)[near] / (4.0 * np.pi)) ** 2  # [m^2]
    iz, iy = np.divmod(pixels, grid.shape[1])
    pix = np.stack([grid.axis(1)[iy], grid.axis(2)[iz]], axis=1)
    dist, j = cKDTree(positions[near][:, 1:3]).query(pix, distance_upper_bound=float(np.sqrt(rc2.max())))
    hit = np.isfinite(dist)
    hit[hit] = dist[hit] ** 2 < rc2[j[hit]]
    return hit


class SliceRenderer(Framed):
    """Plane x = middle of ``slab`` [m] in the (y, z) plane: pressure left, speed right.

    Parameters: ``slab`` x range [m] (the plane is its middle; its particles set the colour ranges
    and are the ones drawn with ``particles``); ``p_range`` pressure colour range [Pa]; ``v_range``
    speed colour range [m/s]; ``extent`` (ymin, ymax, zmin, zmax) [m]; ``dpi`` (font scale);
    ``size_px`` (width, height) of the image; ``particles`` draw the slab's particles over the
    fields; ``marker_scale`` marker diameter / particle side; ``kernel`` 'wendland_c2' |
    'cubic_spline' (the run's); ``resolution`` grid nodes along the longer side of the extent;
    ``min_weight`` blank where the kernel sum S <= this (module docstring); ``h_factor`` h = h_factor V^(1/3) when no
    smoothing lengths are given; ``p_cut`` the cavitation cut-off [Pa], marked on the pressure colour
    bar (None: not marked); ``p_scale`` 'symlog' (default) or 'linear'.  Unset ranges and extent are
    taken from the first frame (ranges: the first non-trivial one).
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
        particles: bool = False,
        margin: float = 0.08,
        marker_scale: float = 1.0,
        p_cmap: str = "viridis",
        v_cmap: str = "inferno",
        kernel: str = "wendland_c2",
        resolution: int = 300,
        min_weight: float = 0.5,
        h_factor: float = 1.3,
        p_cut: float | None = None,
        p_scale: str = "symlog",
    ):
        if p_scale not in ("symlog", "linear"):
            raise ValueError(f"p_scale={p_scale!r} is not allowed; choose symlog or linear")
        self.slab = (float(slab[0]), float(slab[1]))
        self.p_cut = None if p_cut is None else float(p_cut)
        self.p_scale = p_scale
        self._p = LockedRange(p_range, atol=FIELD_STYLES["pressure"][4], placeholder_width=1e9)
        self._v = LockedRange(v_range, atol=FIELD_STYLES["speed"][4], placeholder_width=1.0)
        self._extent = None if extent is None else tuple(float(e) for e in extent)
        self.dpi = int(dpi)
        self.size_px = (int(size_px[0]), int(size_px[1]))
        self.particles = bool(particles)
        self.margin = float(margin)
        self.marker_scale = float(marker_scale)
        self._cmaps = (p_cmap, v_cmap)
        self.kernel = kernel
        self.resolution = int(resolution)
        self.min_weight = float(min_weight)
        self.h_factor = float(h_factor)
        self._fig = None
        self.last_fields: dict[str, np.ndarray] | None = None  # the latest images [SI], for tests

    @property
    def ranges(self) -> dict[str, Range | None]:
        """Colour ranges in SI: ``{"pressure": (lo, hi) [Pa], "speed": (lo, hi) [m/s]}`` (None: not yet)."""
        return {"pressure": self._p.value, "speed": self._v.value}

    @property
    def extent(self) -> tuple[float, float, float, float] | None:
        """Axis extent (ymin, ymax, zmin, zmax) [m], fixed at the first frame."""
        return self._extent

    def state(self) -> dict:
        """Colour ranges and extent locked so far (JSON-able), for a checkpoint."""
        return {"ranges": {"pressure": self._p.value, "speed": self._v.value}, "extent": self._extent}

    def load_state(self, state: dict) -> None:
        """Restore what :meth:`state` returned (before the first frame is drawn)."""
        r = state.get("ranges", {})
        self._p.restore(r.get("pressure"))
        self._v.restore(r.get("speed"))
        if state.get("extent") is not None:
            self._extent = tuple(float(e) for e in state["extent"])
        self._fig = None

    @property
    def grid(self) -> Grid:
        """The nodes of the images: cell centres of the extent on the plane x = middle of the slab."""
        ymin, ymax, zmin, zmax = self._extent
        d = max(ymax - ymin, zmax - zmin) / self.resolution
        ny, nz = max(int(round((ymax - ymin) / d)), 1), max(int(round((zmax - zmin) / d)), 1)
        dy, dz = (ymax - ymin) / ny, (zmax - zmin) / nz
        x0 = 0.5 * (self.slab[0] + self.slab[1])
        return Grid((x0, ymin + 0.5 * dy, zmin + 0.5 * dz), (1.0, dy, dz), (1, ny, nz))

    MARGINS = (175, 115, 60, 55)  # left, right, bottom, top [px at 100 dpi] around the plot box

    def layout(self) -> tuple[int, int, int, int]:
        """Pixel box (left, top, right, bottom) of the plot area in the image, from the extent and the
        image size alone (what :attr:`plot_box` is after the first frame), e.g. to crop saved images."""
        if self._extent is None:
            raise ValueError("layout() needs the extent (given, or set by a first frame)")
        W, H = self.size_px
        left, right, bottom, top = (m * self.dpi / 100.0 for m in self.MARGINS)
        ymin, ymax, zmin, zmax = self._extent
        rect, _ = fit_box((ymax - ymin, zmax - zmin), (left, bottom, W - left - right, H - bottom - top), (W, H))
        return box_px(rect, self.size_px)

    def _build(self) -> None:
        W, H = self.size_px
        s = self.dpi / 100.0
        fig, ax, rect = self._framed_axes(self.MARGINS, r"y [$\mu$m]", r"z [$\mu$m]")
        ymin, ymax, zmin, zmax = self._extent
        ext_um = tuple(e * 1e6 for e in self._extent)
        self._sm_p = ScalarMappable(Normalize(0.0, 1.0), _cmap(self._cmaps[0]))
        self._sm_v = ScalarMappable(Normalize(0.0, 1.0), _cmap(self._cmaps[1]))
        self._im = ax.imshow(np.zeros((2, 2, 4), dtype=np.uint8), extent=ext_um, origin="lower",
                             interpolation="nearest", aspect="auto")
        dynamic = [self._im]
        if self.particles:
            self._sc = ax.scatter(np.zeros(0), np.zeros(0), s=[], facecolors="none", edgecolors="0.15",
                                  linewidths=0.4 * s)
            dynamic.append(self._sc)
        if ymin < 0 < ymax:
            dynamic.append(ax.axvline(0.0, color="0.6", lw=0.6))
            xl, xr = 0.5 * ymin * 1e6, 0.5 * ymax * 1e6
        else:
            xl, xr = (0.75 * ymin + 0.25 * ymax) * 1e6, (0.25 * ymin + 0.75 * ymax) * 1e6
        dynamic += list(ax.spines.values())
        tr = ax.get_xaxis_transform()
        ax.text(xl, 1.01, "pressure", transform=tr, ha="center", va="bottom")
        ax.text(xr, 1.01, "velocity magnitude", transform=tr, ha="center", va="bottom")
        cb_w, gap = 18 * s, 72 * s
        self._cb_p = colorbar(fig, [(rect[0] * W - gap - cb_w) / W, rect[1], cb_w / W, rect[3]], self._sm_p,
                              "pressure [GPa]" + (", symmetric-log scale" if self.p_scale == "symlog" else ""),
                              left=True)
        self._cut_line = None
        colorbar(fig, [(rect[0] + rect[2]) + 14 * s / W, rect[1], cb_w / W, rect[3]], self._sm_v,
                 "velocity magnitude [m/s]")
        self._time_text = fig.text(0.02, 1.0 - 16 * s / H, "", ha="left", va="top", fontsize=13)
        dynamic.append(self._time_text)
        x0 = 0.5 * (self.slab[0] + self.slab[1])
        title = f"SPH interpolation on x = {x0 * 1e6:g} $\\mu$m"
        if self.particles:
            title += f"; particles {self.slab[0] * 1e6:g} < x < {self.slab[1] * 1e6:g} $\\mu$m"
        fig.text(0.98, 1.0 - 16 * s / H, title, ha="right", va="top")
        self._blit = Blit(fig, self._canvas, dynamic)
        self._clims = None
        self._fig = fig

    def interpolate(self, positions: np.ndarray, pressure: np.ndarray, speed: np.ndarray, volume: np.ndarray,
                    h: np.ndarray) -> dict[str, np.ndarray]:
        """Pressure [Pa], speed [m/s] and the kernel sum S on :attr:`grid`, arrays (nz, ny) (rows: z),
        NaN where the pixel is blank (see the class docstring)."""
        grid = self.grid
        s, f = shepard(grid, positions, volume, h, {"pressure": pressure, "speed": speed}, self.kernel)
        s = np.ascontiguousarray(s[0].T)
        show = s > self.min_weight
        if self.min_weight > 0.0:
            thin = np.flatnonzero((s > 0.0) & ~show)
            in_slab = (positions[:, 0] >= self.slab[0]) & (positions[:, 0] <= self.slab[1])
            show.ravel()[thin] = _footprints(grid, positions, volume, in_slab, thin)
        out = {k: np.where(show, v[0].T, np.nan) for k, v in f.items()}
        out["weight"] = s
        return out

    def render_array(
        self,
        positions: np.ndarray,
        pressure: np.ndarray,
        speed: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
        h: np.ndarray | float | None = None,
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must be (N, 3), got {pos.shape}")
        if volume is None:
            raise ValueError("the smooth slice needs the particle volumes (volume=None)")
        n = pos.shape[0]
        pressure = np.broadcast_to(np.asarray(pressure, dtype=np.float64), (n,))
        speed = np.broadcast_to(np.asarray(speed, dtype=np.float64), (n,))
        vol = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,))
        h = self.h_factor * np.cbrt(vol) if h is None else np.broadcast_to(np.asarray(h, dtype=np.float64), (n,))
        if self._extent is None:
            self._extent = extent_with_margin(pos[:, 1], pos[:, 2], self.margin)
        if self._fig is None:
            self._build()
        sel = (pos[:, 0] >= self.slab[0]) & (pos[:, 0] <= self.slab[1])
        p_lo, p_hi = self._p.update(pressure[sel])
        v_lo, v_hi = self._v.update(speed[sel])
        self._set_clims((p_lo * 1e-9, p_hi * 1e-9), (v_lo, v_hi))
        f = self.last_fields = self.interpolate(pos, pressure, speed, vol, h)
        left = (self.grid.axis(1) < 0.0)[None, :]
        rgba = np.where(left[..., None], self._sm_p.to_rgba(f["pressure"] * 1e-9, bytes=True),
                        self._sm_v.to_rgba(f["speed"], bytes=True))
        self._im.set_data(rgba)
        if self.particles:
            sizes = marker_area_pt2(vol, n, 3, self._px_per_m, self.dpi, self.marker_scale)
            self._sc.set_offsets(pos[sel][:, 1:3] * 1e6)
            self._sc.set_sizes(sizes[sel])
        self._time_text.set_text(time_label(time))
        return self._blit.frame()

    def _set_clims(self, p: Range, v: Range) -> None:
        """Colour ranges of the images [GPa], [m/s]; a change redraws the colour bars."""
        if self._clims != (p, v):
            self._clims = (p, v)
            cut = None if self.p_cut is None else self.p_cut * 1e-9
            if self.p_scale == "symlog":
                self._sm_p.set_norm(pressure_norm(*p))
                self._cb_p.update_normal(self._sm_p)
                ticks, labels = pressure_ticks(*p)
                self._cb_p.set_ticks(ticks, labels=labels)
            else:
                self._sm_p.set_clim(*p)
            for a in self._cut_line or ():
                a.remove()
            self._cut_line = None
            if cut is not None and p[0] <= cut <= p[1]:  # p_cut marked beside the bar (and across it inside)
                ax = self._cb_p.ax
                self._cut_line = [ax.annotate("p$_{cut}$", (1.0, cut), xycoords=("axes fraction", "data"),
                                              xytext=(4, 0), textcoords="offset points", va="center", fontsize=9)]
                if cut > p[0]:
                    self._cut_line.append(ax.axhline(cut, color="white", lw=2.0))
            self._sm_v.set_clim(*v)
            self._blit.invalidate()

    def render_fields(self, path: PathLike, fields: dict[str, np.ndarray], time: float) -> Path:
        """Write one PNG frame of a particle state's fields (``x``, ``pressure``, ``velocity``, ``volume``,
        ``h``)."""
        return self.render(path, fields["x"], fields["pressure"], scalar(fields, "speed"), fields.get("volume"), time,
                           h=fields.get("h"))

    def render(
        self,
        path: PathLike,
        positions: np.ndarray,
        pressure: np.ndarray,
        speed: np.ndarray,
        volume: np.ndarray | float | None,
        time: float,
        h: np.ndarray | float | None = None,
    ) -> Path:
        """Write one PNG frame.

        ``positions`` (N, 3) [m]; ``pressure`` (N,) [Pa]; ``speed`` (N,) velocity magnitude [m/s];
        ``volume`` (N,) particle volume [m^3]; ``time`` simulated time [s]; ``h`` (N,) smoothing
        lengths [m] (None: ``h_factor`` V^(1/3)).
        """
        return save_png(path, self.render_array(positions, pressure, speed, volume, time, h))

