"""The cavity view: the iso-surface of the liquid that is not cavitated, with the quarter x > 0,
y < 0 cut away (the cut faces capped), so that the cavities and the hollow inside the droplet show.

Density field (on a grid, :mod:`.fields`): the Shepard-normalised SPH density
rho_S = sum_j m_j W / sum_j V_j W, tapered to 0 where the kernel sum S = sum_j V_j W falls below
0.4 (about 1 inside the liquid, 1/2 on the outer particle layer of a free surface, 0 beyond 2h),
so that the free surface sits at the particles' edge and not 2h outside them::

    F = rho_S * clip((S - 0.1) / 0.3, 0, 1)

Liquid torn below the cut-off has a density below rho_c = rho(p_cut) (its particles move apart);
its void fraction is 1 - rho / rho_c.  The droplet's contour level is rho_c (1 - f) with f the void
fraction above which :func:`laserdrop.analysis.cavitation.cavitation` counts a particle as
cavitated (1%): the surface is the boundary of the liquid the cavity measures call intact, its holes
the cavitated regions and the hollow.  (The level rho_c itself, 0.17% below rho0 for -50 MPa, is
within a few MPa of the acoustic noise of the late frames, and its surface is ragged there.)  The
surface is coloured by the distance from the centre [µm] (the cavity walls are the near ones) or by
a particle field interpolated onto it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .fields import Grid, shepard
from .scene3d import UM, BlankSpec, PyVistaView, blank_mask, lookup_table
from .style import save_png, scalar

PathLike = str | os.PathLike

TAPER = (0.1, 0.4)  # kernel sum S: F = 0 below the first, the full Shepard density above the second


def liquid_field(grid: Grid, fields: dict[str, np.ndarray], kernel: str, extra: Sequence[str] = ()):
    """The tapered Shepard density F [kg/m^3] on ``grid`` (see the module docstring) and the
    Shepard-interpolated ``extra`` particle scalars (NaN where no particle reaches)."""
    vals = {"rho": np.asarray(fields["mass"]) / np.asarray(fields["volume"])}
    vals.update({name: scalar(fields, name) for name in extra})
    s, out = shepard(grid, fields["x"], fields["volume"], fields["h"], vals, kernel)
    taper = np.clip((s - TAPER[0]) / (TAPER[1] - TAPER[0]), 0.0, 1.0)
    return np.nan_to_num(out.pop("rho")) * taper, out


def liquid_grid(fields: dict[str, np.ndarray], level: float, bounds: Sequence[float], resolution: float,
                max_nodes: int) -> Grid | None:
    """The grid of the iso-surface: the bulk (0.5-99.5 percentiles) of the particles at or above
    ``level`` [kg/m^3] inside ``bounds`` [m], plus 3 h; node spacing ``resolution`` x median h."""
    x = np.asarray(fields["x"], dtype=np.float64)
    h = np.asarray(fields["h"], dtype=np.float64)
    b = np.asarray(bounds, dtype=np.float64).reshape(3, 2)
    rho = np.asarray(fields["mass"]) / np.asarray(fields["volume"])
    sel = (rho >= level) & np.all((x >= b[:, 0]) & (x <= b[:, 1]), axis=1)
    if sel.sum() < 2:
        return None
    pad = 3.0 * float(h[sel].max())
    lo = np.maximum(np.percentile(x[sel], 0.5, axis=0) - pad, b[:, 0])
    hi = np.minimum(np.percentile(x[sel], 99.5, axis=0) + pad, b[:, 1])
    return Grid.box(lo, hi, resolution * float(np.median(h[sel])), max_nodes)


def isosurface(grid: Grid, values: np.ndarray, level: float, blank: np.ndarray | None = None):
    """The surface ``values`` = ``level`` on ``grid`` as a PyVista PolyData (coordinates in um).

    Nodes in ``blank`` (bool, grid shape) and on the grid's border are set to 0 first, so the
    surface is closed and the blanked region's cut faces are capped.
    """
    from .scene3d import pyvista

    f = np.array(values, dtype=np.float64)
    if blank is not None:
        f[blank] = 0.0
    f[[0, -1], :, :] = f[:, [0, -1], :] = f[:, :, [0, -1]] = 0.0
    img = pyvista().ImageData(dimensions=grid.shape, spacing=tuple(s * UM for s in grid.spacing),
                              origin=tuple(o * UM for o in grid.origin))
    img.point_data["F"] = f.ravel(order="F")
    return img.contour([float(level)], scalars="F", method="flying_edges", compute_normals=True)


def grid_points(grid: Grid) -> np.ndarray:
    """Node coordinates (nx, ny, nz, 3) [m]."""
    return np.stack(np.meshgrid(grid.axis(0), grid.axis(1), grid.axis(2), indexing="ij"), axis=-1)


class Cavity3DRenderer(PyVistaView):
    """Iso-surface rho = ``level`` of the liquid with a region cut away, from a fixed camera.

    Parameters: ``level`` the contour density [kg/m^3] (the droplet: rho(p_cut) (1 - the cavitation
    measure's void fraction), so that the holes in the surface are the cavitated liquid the timeline
    counts); ``void_fraction`` that fraction, for the title (0: the level is named as it is); ``field``
    'distance' (from ``center``, default) or a particle scalar interpolated onto the surface;
    ``value_range`` its colour range [SI]; ``kernel`` 'wendland_c2' | 'cubic_spline' (the run's);
    ``resolution`` grid spacing / median smoothing length; ``max_nodes`` grid size cap; the
    camera, ``blank``, ``bounds``, ``extent`` and the image options as in
    :class:`~laserdrop.viz.view3d.View3DRenderer`.
    """

    def __init__(
        self,
        level: float,
        field: str = "distance",
        value_range: tuple[float, float] | None = None,
        elevation: float = 20.0,
        azimuth: float = -50.0,
        blank: BlankSpec = "quarter",
        center: Sequence[float] = (0.0, 0.0, 0.0),
        bounds: Sequence[float] | None = None,
        extent: Sequence[float] | None = None,
        dpi: int = 100,
        size_px: tuple[int, int] = (900, 800),
        *,
        kernel: str = "wendland_c2",
        resolution: float = 1.0,
        max_nodes: int = 1_500_000,
        cmap: str | None = None,
        margin: float = 0.06,
        void_fraction: float = 0.0,
    ):
        super().__init__(field, value_range, cmap, elevation, azimuth, center, bounds, extent, dpi, size_px, margin)
        self.level = float(level)
        self.void_fraction = float(void_fraction)
        self.blank = blank
        self.kernel = kernel
        self.resolution = float(resolution)
        self.max_nodes = int(max_nodes)
        self.last_surface = None  # the latest iso-surface (PolyData, um), for tests and inspection

    def _title(self) -> str:
        cut = f", {self.blank} cut away" if isinstance(self.blank, str) and self.blank != "none" else ""
        if self.void_fraction > 0.0:
            return (f"liquid with < {100 * self.void_fraction:g}% void ($\\rho \\geq$ {self.level:.0f} kg/m$^3$)"
                    f"{cut}")
        return f"liquid at $\\rho \\geq$ {self.level:.0f} kg/m$^3${cut}"

    def _setup_actors(self, plotter) -> None:
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

        m = vtkPolyDataMapper()
        m.SetLookupTable(lookup_table(self.cmap))
        m.SetScalarModeToUsePointFieldData()
        m.SelectColorArray("value")
        m.SetColorModeToMapScalars()
        m.UseLookupTableScalarRangeOff()
        actor = vtkActor()
        actor.SetMapper(m)
        prop = actor.GetProperty()
        prop.SetInterpolationToPhong()
        prop.SetAmbient(0.25)
        prop.SetDiffuse(0.75)
        prop.SetSpecular(0.15)
        plotter.renderer.AddActor(actor)
        self._mapper = m

    def surface(self, fields: dict[str, np.ndarray]):
        """The iso-surface of a particle state (PolyData in um with a point array ``value``, the
        colour in SI units), or None when no liquid is at or above the level."""
        self._prepare(fields["x"])
        grid = liquid_grid(fields, self.level, self.bounds, self.resolution, self.max_nodes)
        if grid is None:
            return None
        extra = () if self.field == "distance" else (self.field,)
        F, interp = liquid_field(grid, fields, self.kernel, extra)
        pts = grid_points(grid)
        blank = blank_mask(self.blank, pts.reshape(-1, 3) - self.center).reshape(grid.shape)
        surf = isosurface(grid, F, self.level, blank)
        if surf.n_points == 0:
            return None
        xyz = np.asarray(surf.points, dtype=np.float64) / UM
        if self.field == "distance":
            surf["value"] = np.linalg.norm(xyz - self.center, axis=1)
        else:
            surf["value"] = _trilinear(grid, np.nan_to_num(interp[self.field]), xyz)
        return surf

    def render_array(self, fields: dict[str, np.ndarray], time: float) -> np.ndarray:
        """Render one frame of a particle state's fields, (H, W, 3) uint8."""
        surf = self.surface(fields)
        self.last_surface = surf
        values = np.asarray(surf["value"]) if surf is not None else np.zeros(0)
        lo, hi = self._range.update(values)
        self._set_clim(lo * self._factor, hi * self._factor)
        if surf is None:
            from .scene3d import pyvista

            surf = pyvista().PolyData()
        else:
            surf["value"] = values * self._factor
        self._mapper.SetInputData(surf)
        self._mapper.SetScalarRange(*self._clim)
        return self._compose(time)

    def render_fields(self, path: PathLike, fields: dict[str, np.ndarray], time: float) -> Path:
        """Write one PNG frame of a particle state's fields (``x``, ``volume``, ``mass``, ``h``; the
        colour field) at time ``time`` [s]."""
        return save_png(path, self.render_array(fields, time))


def _trilinear(grid: Grid, values: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    """``values`` on the grid interpolated (trilinear) at the points ``xyz`` (M, 3) [m]."""
    from scipy.ndimage import map_coordinates

    idx = (xyz - np.asarray(grid.origin)) / np.asarray(grid.spacing)
    return map_coordinates(values, idx.T, order=1, mode="nearest")
