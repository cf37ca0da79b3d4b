"""The 3D view (paper Fig 3): all particles as shaded spheres coloured by density [kg/m^3] (or any
scalar), seen from a fixed parallel-projection camera, with a region cut away (default: the
quarter x > 0, y < 0) so the cut faces show the interior.  Rendered off-screen by PyVista (VTK
point gaussians drawn as spheres, radius from the particle volume); see :mod:`.scene3d`."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .scene3d import UM, BlankSpec, PyVistaView, blank_mask, lookup_table
from .style import save_png, scalar

PathLike = str | os.PathLike

#: fragment shader of a splat drawn as a sphere: discard outside the unit disc, shade by the normal
#: (x, y, sqrt(1 - x^2 - y^2)) with a light from the upper left (45% ambient, 55% diffuse)
SPHERE_SPLAT = """//VTK::Color::Impl
float dist2 = dot(offsetVCVSOutput.xy, offsetVCVSOutput.xy);
if (dist2 > 1.0) { discard; }
float lam = clamp(dot(vec3(offsetVCVSOutput.xy, sqrt(1.0 - dist2)), vec3(-0.4593, 0.5614, 0.6882)), 0.0, 1.0);
ambientColor *= 0.0;
diffuseColor *= (0.45 + 0.55 * lam);
"""


class View3DRenderer(PyVistaView):
    """Particles as spheres coloured by one scalar, a region cut away, a fixed camera.

    Parameters: ``field`` name of the scalar (units/colormap from :data:`~.style.FIELD_STYLES`;
    default density [kg/m^3]); ``value_range`` colour range [SI units of the field];
    ``elevation``, ``azimuth`` camera angles [deg]; ``blank`` the region removed: 'quarter'
    (x > 0, y < 0; default), 'half' (y < 0), 'octant', 'none' or a callable(rel_positions) -> mask;
    ``center`` [m] of the blanked region; ``bounds`` (xmin, xmax, ymin, ymax, zmin, zmax) [m] the
    camera frames for the whole run (None: the first frame's particles); ``extent`` (umin, umax,
    vmin, vmax) [m] screen extent (overrides ``bounds``); ``size_px``, ``dpi``; ``marker_scale``
    sphere diameter / particle side (volume**(1/3)); ``crop``: leave out the particles outside
    ``bounds`` (the far spray of the droplet, which would hide the body); a length scale is drawn
    beside the image.
    """

    def __init__(
        self,
        field: str = "density",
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
        cmap: str | None = None,
        margin: float = 0.06,
        marker_scale: float = 1.0,
        crop: bool = False,
    ):
        super().__init__(field, value_range, cmap, elevation, azimuth, center, bounds, extent, dpi, size_px, margin)
        self.blank = blank
        self.marker_scale = float(marker_scale)
        self.crop = bool(crop)

    def _title(self) -> str:
        if not (self.crop and self.bounds is not None):
            return super()._title()
        cut = f"{self.blank} cut away, " if isinstance(self.blank, str) and self.blank != "none" else ""
        half = 0.5 * max(b - a for a, b in zip(self.bounds[::2], self.bounds[1::2])) * UM
        return f"{cut}particles within {half:.3g} \u00b5m of the centre (the box framed)"

    def _setup_actors(self, plotter) -> None:
        from vtkmodules.vtkRenderingCore import vtkActor
        from vtkmodules.vtkRenderingOpenGL2 import vtkOpenGLPointGaussianMapper

        m = vtkOpenGLPointGaussianMapper()
        m.SetScaleArray("radius")
        m.SetScaleFactor(1.0)
        m.SetEmissive(0)
        m.SetSplatShaderCode(SPHERE_SPLAT)
        m.SetLookupTable(lookup_table(self.cmap))
        m.SetScalarModeToUsePointFieldData()
        m.SelectColorArray("value")
        m.SetColorModeToMapScalars()
        m.UseLookupTableScalarRangeOff()
        actor = vtkActor()
        actor.SetMapper(m)
        plotter.renderer.AddActor(actor)
        self._mapper = m

    def render_array(
        self, positions: np.ndarray, values: np.ndarray, volume: np.ndarray | float | None, time: float
    ) -> np.ndarray:
        """Render one frame and return it as an (H, W, 3) uint8 array (see :meth:`render`)."""
        pos = np.asarray(positions, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must be (N, 3), got {pos.shape}")
        n = pos.shape[0]
        values = np.broadcast_to(np.asarray(values, dtype=np.float64), (n,))
        self._prepare(pos)
        lo, hi = self._range.update(values)
        self._set_clim(lo * self._factor, hi * self._factor)
        keep = ~blank_mask(self.blank, pos - self.center) & np.isfinite(pos).all(axis=1)
        if self.crop:
            b = np.asarray(self.bounds, dtype=np.float64).reshape(3, 2)
            keep &= np.all((pos >= b[:, 0]) & (pos <= b[:, 1]), axis=1)
        if volume is None:
            radius = np.full(n, 2.0 / self._px_per_m)  # 2 px
        else:
            vol = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,))
            radius = 0.5 * self.marker_scale * np.cbrt(np.abs(vol))
        self._update_mesh(pos[keep], values[keep] * self._factor, radius[keep])
        return self._compose(time)

    def _update_mesh(self, pos: np.ndarray, values: np.ndarray, radius: np.ndarray) -> None:
        """Replace the particles (positions [m], colour values, sphere radii [m])."""
        from .scene3d import pyvista

        if pos.shape[0] == 0:  # nothing to show: one point of radius 0
            pos, values, radius = np.zeros((1, 3)), np.zeros(1), np.zeros(1)
        mesh = pyvista().PolyData(pos * UM)
        mesh["value"] = values
        mesh["radius"] = radius * UM
        self._mapper.SetInputData(mesh)
        self._mapper.SetScalarRange(*self._clim)
        self._mesh = mesh

    def render_fields(self, path: PathLike, fields: dict[str, np.ndarray], time: float) -> Path:
        """Write one PNG frame of a particle state's fields (``x``, the colour field, ``volume``)."""
        return self.render(path, fields["x"], scalar(fields, self.field), fields.get("volume"), time)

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
        return save_png(path, self.render_array(positions, values, volume, time))
