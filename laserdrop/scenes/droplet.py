"""The laser-impact tin droplet (paper sections 2-3): the main scene of laserdrop.

A 50 µm liquid-tin sphere in vacuum, at rest; the laser's ablation pressure (1.25e11 Pa) is put on
the outermost particle layer of the upper hemisphere (z > 0) at t = 0, density from the Tait EoS,
zero pressure elsewhere.  With ``laser.depth`` > 0 the load is a shell of that depth instead, the same
volume, energy and added mass at every resolution (:mod:`~laserdrop.scenes.laser_load`).  Radial
shocks run inward and focus near the centre, the following rarefaction puts the liquid into tension
below the cut-off, and cavities open (paper Fig 2).

Per frame (:meth:`Droplet.measure`): the peak pressure and where it is, the pressure at the centre
(or that the centre is empty), bulk cavitation and surface spall
(:func:`~laserdrop.analysis.cavitation.cavitation`), the particle-free hollow
(:func:`~laserdrop.analysis.hollow.hollow_of`), with thresholds in metres; the largest speed, the
laser layer's mean speed, the ablation speed of the liquid under it, the impulse it has received, the
most negative unclipped Tait pressure (:func:`~laserdrop.scenes.laser_load.flow_columns`) and the
density range.  The line probe is the paper's Fig 1 line along y at x = 0, z = 8 µm at 9 ns; the
views are the slice (paper Fig 2), the 3D view (paper Fig 3) and the cavity view (the surface of the
liquid with less than 1% void, the cavitation measure's threshold, a quarter cut away).

Axisymmetric (``domain.geometry = "axisymmetric"``): the rings of the lattice half-disc in (r, z) at
the same spacing (:func:`~laserdrop.scenes.axisymmetric.half_disc`), the load shared by the rings'
cells as in 3D; the cavity measures on the voxel picture of the whole meridional plane (the rings and
their mirror images, so that the axis is inside the body), their regions taken on r > 0 with the
rings' volumes; the probes interpolated in the meridional plane
(:func:`~laserdrop.analysis.probes.ring_probe`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.cavitation import CavitationReport, cavitation
from ..analysis.hollow import HollowReport, hollow_of
from ..analysis.probes import line_probe, ring_probe
from ..analysis.voxels import RADIUS_FACTOR, main_body, voxel_body
from ..config.schema import F, Key, range_pair
from ..errors import ConfigError
from . import axisymmetric, geometry, laser_load, symmetry
from .base import Fields, Initial, LineProbe, Scene
from .droplet_timeline import cavity_columns, timeline_summary

PAPER_FRAMES_NS = [0.2, 1, 3, 5, 7, 9, 11, 12, 14, 15, 17, 24, 40, 50, 70]
BOTTOM = 0.9  # p_bottom is the pressure on the axis at z = -0.9 R (where the shock compresses the bottom)

SECTIONS = {
    "droplet": {
        "diameter": Key(50e-6, F, "droplet diameter [m]", gt=0),
        "packing": Key("lattice", str, "lattice (cubic lattice clipped to the sphere) | pseudo_grid (paper's "
                       "tetrahedral pseudo-grid, variable volumes)", choices=geometry.PACKINGS),
        "preset": Key("coarser", str, "particle-independence preset: coarser ~25k, coarse ~66k, fine ~120k, "
                      "finer ~220k particles; 'custom' uses droplet.resolution",
                      choices=(*geometry.PRESETS, "custom")),
        "resolution": Key(18.0, F, "with preset = 'custom': lattice spacings across the radius (R/dx), or "
                          "shells of the pseudo-grid", gt=1, le=2000),
        "pseudo_grid_merge": Key(geometry.PSEUDO_GRID_MERGE, F, "pseudo_grid: cells below this fraction of the "
                                 "mean volume join their largest face neighbour (Delaunay slivers; 0: keep all)",
                                 ge=0, lt=1),
        "probe_z": Key(8e-6, F, "z of the line probe along y at x = 0 [m] (paper Fig 1)"),
        "probe_time": Key(9e-9, F, "time of the line probe [s] (nearest output frame)", ge=0),
        "probe_points": Key(201, int, "points on the line probe", ge=2, le=100_000),
        "cavity_every": Key(1, int, "cavitation and hollow measures every k-th frame (0: never)", ge=0),
        "bulk_depth": Key(5.7e-6, F, "cavitated liquid at least this deep [m] below the free surface is bulk "
                          "cavitation, nearer it is surface spall; the deepest point of a hollow must lie this deep "
                          "(else: surface pocket). 7 particle sizes of the fine preset (analysis.cavitation)",
                          ge=0, le=1e-3),
        "cavity_link": Key(0.25e-6, F, "cavitated particles whose cells are at most this far apart [m] belong to one "
                           "region (lobe): intact liquid up to this thick does not separate two regions",
                           ge=0, le=1e-4),
        "hollow_probe": Key(1.2e-6, F, "probe-ball radius [m], from the cell walls, that defines the outside of the "
                            "hollow: openings narrower than about twice it do not open a shell; 0 = flood fill "
                            "(analysis.voxels)", ge=0, le=1e-4),
    },
    "laser": {
        "pressure": Key(1.25e11, F, "initial (ablation) pressure on the laser layer [Pa]", gt=0),
        "shell_layers": Key(1, int, "number of outermost particle layers that carry the pressure (with depth = 0)",
                            ge=1, le=100),
        "z_min": Key(0.0, F, "only particles with z > z_min [m] (upper hemisphere by default)"),
        "depth": Key(0.0, F, "depth [m] of the loaded shell below the upper surface: the particles' cells share the "
                     "load by the part of them in it, its volume that of the continuum shell at every resolution "
                     "(scenes.laser_load); 0: the outermost particle layer(s) (shell_layers, the paper's set-up)",
                     ge=0),
        "partial": Key("energy", str, "state of a partly loaded particle (depth > 0): " + "; ".join(
            f"{k}: {v}" for k, v in laser_load.PARTIAL.items()), choices=tuple(laser_load.PARTIAL)),
    },
    "render": {
        "slab": Key(1e-6, F, "half-width of the slice |x| < slab for the slice images [m]", gt=0),
        "p_range": Key([], list, "pressure colour range [Pa] as [lo, hi]; empty: from the first frames",
                       item_type=F, extra=range_pair),
        "v_range": Key([], list, "velocity colour range [m/s]; empty: from the first frames", item_type=F,
                       extra=range_pair),
        "rho_range": Key([], list, "density colour range of the 3D view [kg/m^3]; empty: automatic", item_type=F,
                         extra=range_pair),
        "slice_particles": Key(False, bool, "draw the slab's particles (open circles sized by volume) over the "
                               "smooth fields of the slice images"),
        "view3d": Key(True, bool, "write a 3D view (density, quarter blanked) per frame"),
        "cavity3d": Key(True, bool, "write the cavity view per frame: the surface of the liquid with less than 1% "
                        "void (the cavitation measure's threshold), "
                        "quarter blanked (about 0.2 s CPU a frame at 25k particles)"),
        "animations": Key(True, bool, "write slice.gif, slice.mp4, view3d.mp4, cavity3d.mp4 at the end"),
        "live": Key(False, bool, "replace run_dir/live.png after every frame (watch a long run)"),
    },
}


def _range(v: list[float]) -> tuple[float, float] | None:
    return (v[0], v[1]) if v else None


class Droplet(Scene):
    """3D tin droplet hit by a laser pulse (paper Fig 2 timeline)."""

    name = "droplet"
    doc = "50 um tin droplet, laser pressure on the upper outer layer (paper sections 2-3)"
    sections = SECTIONS
    defaults = {"dim": 3, "time": {"end": 70e-9, "cfl": 0.3},
                "output": {"times": [t * 1e-9 for t in PAPER_FRAMES_NS]},
                "render": {"p_range": [-0.05e9, 20e9], "v_range": [0.0, 1500.0], "rho_range": [3000.0, 9000.0]}}
    notes = ["the paper quotes B = 4.36 GPa and a laser-layer density of 12530 kg/m^3; rho0 c0^2 / n = 4.084 GPa "
             "and the Tait density at 1.25e11 Pa is 11833 kg/m^3 (11728 with 4.36 GPa): B is derived unless "
             "eos.B is set (docs/method.md)"]

    @classmethod
    def check(cls, cfg):
        if cfg["dim"] != 3:
            raise ConfigError(f"dim={cfg['dim']} is not allowed for scene 'droplet'; it is 3D (dim = 3)")
        las, radius = cfg["laser"], 0.5 * cfg["droplet"]["diameter"]
        if las["depth"] > 0.0:
            if las["depth"] >= radius:
                raise ConfigError(f"laser.depth={las['depth']:g} is not allowed; it must be < the droplet's radius "
                                  f"{radius:g} m")
            if las["shell_layers"] != 1:
                raise ConfigError(f"laser.shell_layers={las['shell_layers']} is not allowed with laser.depth > 0; "
                                  "the depth sets the load (shell_layers = 1)")
            if las["z_min"] >= radius:
                raise ConfigError(f"laser.z_min={las['z_min']:g} is not allowed with laser.depth > 0; it must be < "
                                  f"the droplet's radius {radius:g} m (the shell above it is empty)")

    @classmethod
    def mirror_axes(cls, cfg):
        """The lattice droplet and its load (about z) are symmetric about x = 0 and y = 0; the laser's
        hemisphere is not symmetric about z = 0, the pseudo-grid about no plane."""
        return "xy" if cfg["droplet"]["packing"] == "lattice" else ""

    @classmethod
    def mirror_note(cls, cfg):
        if cfg["droplet"]["packing"] != "lattice":
            return " (the pseudo-grid is not mirror-symmetric; use droplet.packing = 'lattice')"
        return " (the laser heats z > 0 only)"

    @classmethod
    def not_axisymmetric(cls, cfg):
        if cfg["droplet"]["packing"] != "lattice":
            return ("the pseudo-grid is a set of 3D tetrahedral cells, not rings (its (r, z) analogue, a triangular "
                    "pseudo-grid of the half-disc, is not built); use droplet.packing = 'lattice'")
        return ""

    @property
    def radius(self) -> float:
        return 0.5 * self.cfg["droplet"]["diameter"]

    @property
    def rings(self) -> bool:
        """Axisymmetric: the particles are the rings of the meridional half-disc."""
        return axisymmetric.is_axisymmetric(self.cfg)

    def particles(self) -> geometry.Particles:
        d = self.cfg["droplet"]
        if self.rings:  # the lattice of the (r, z) half-disc at the preset's (or the custom) spacing
            dx = (self.radius / d["resolution"] if d["preset"] == "custom" else
                  float(geometry.preset_spacing(self.radius, d["preset"], "lattice")))
            return axisymmetric.half_disc(self.radius, dx)
        if d["preset"] != "custom":
            return geometry.preset_sphere(self.radius, d["preset"], d["packing"], d["pseudo_grid_merge"])
        if d["packing"] == "lattice":
            return geometry.lattice_sphere(self.radius, self.radius / d["resolution"])
        return geometry.pseudo_grid_sphere(self.radius, int(round(d["resolution"])), merge_below=d["pseudo_grid_merge"])

    def initial(self) -> Initial:
        """The particles at rest; the load (``laser``) on the outermost layer(s) above z_min, or with
        ``laser.depth`` > 0 shared by the cells' parts in the outermost shell of that volume
        (:mod:`~laserdrop.scenes.laser_load`).  Tags: ``laser`` (1 on loaded particles), ``laser_fraction``
        (the share of the cell loaded), ``layer``.  The load is chosen on the whole droplet; with mirror
        planes the kept part takes its tags along."""
        g = self.particles()
        las = self.cfg["laser"]
        self.spacing = g.spacing
        r_in = None
        if las["depth"] > 0.0:
            side = g.spacing if self.rings else np.cbrt(g.volumes)
            load = geometry.load_fraction(g.positions, side, self.radius, las["depth"], las["z_min"],
                                          weight=g.volumes)
            fraction, r_in = load.fraction, load.inner_radius
        else:
            fraction = geometry.laser_layer(g, las["shell_layers"], las["z_min"]).astype(np.float64)
        self.laser = fraction > 0.0
        rho, w = laser_load.load_state(self.eos, las["pressure"], g.volumes, fraction, las["partial"])
        self.load = laser_load.load_summary(self.eos, las["pressure"], g.volumes, fraction, rho, w, self.radius,
                                            las["depth"], las["z_min"], r_in)
        self._initial = Initial(g.positions, w, rho, np.zeros_like(g.positions), g.spacing,
                                extra={"laser": self.laser.astype(np.uint8), "laser_fraction": fraction,
                                       "layer": g.layer})
        self._frame_fraction = None
        return self._initial

    def frame_fraction(self, fields: Fields) -> np.ndarray | None:
        """The load fraction of each particle of a frame (whole body, in the order of the frames' arrays):
        the frame's own ``laser_fraction`` tag (a frame read back from VTU), else the set-up's, through
        the mirror planes' keep and unfold as the simulation does; None if neither matches the frame."""
        n = fields["x"].shape[0]
        f = fields.get("laser_fraction")
        if f is not None and len(f) == n:
            return np.asarray(f, dtype=np.float64)
        if getattr(self, "_initial", None) is None:
            return None
        if getattr(self, "_frame_fraction", None) is None:
            axes = symmetry.axes_of(self.cfg)
            self._frame_fraction = symmetry.unfold_initial(symmetry.keep(self._initial, axes), axes).extra[
                "laser_fraction"]
        return self._frame_fraction if len(self._frame_fraction) == n else None

    # ---- analysis ------------------------------------------------------------------------------
    def _cavities(self, fields: Fields, inside: np.ndarray) -> tuple[CavitationReport, HollowReport] | None:
        """Bulk cavitation, spall and the hollow of a frame, on one voxel picture of the main body's
        particles ``inside`` (far spray, particles not connected to the main body,
        :func:`~laserdrop.analysis.voxels.main_body`, is left out of all of them).

        Thresholds in metres (``droplet.bulk_depth``, ``cavity_link``, ``hollow_probe``), the voxels in
        units of the nominal particle spacing; ``None`` when the voxel grid would be too big.
        """
        d = self.cfg["droplet"]
        if self.rings:
            return self._ring_cavities(fields, inside)
        x, w = fields["x"][inside], fields["volume"][inside]
        try:
            body = voxel_body(x, w, self.spacing, probe=d["hollow_probe"])
        except ValueError:
            return None
        cav = cavitation(x, w, fields["mass"][inside], self.eos.cut_off_density(), body, depth=d["bulk_depth"],
                         link=d["cavity_link"])
        return cav, hollow_of(body, depth=d["bulk_depth"])

    def _ring_cavities(self, fields: Fields, inside: np.ndarray) -> tuple[CavitationReport, HollowReport] | None:
        """:meth:`_cavities` of rings: the voxel picture of the whole meridional plane (the rings and their
        mirror images at -r, so that the axis is inside the body), the regions on the half-plane r > 0
        with the rings' own volumes, reported in 3D (:func:`~laserdrop.scenes.axisymmetric.regions_3d`)."""
        d = self.cfg["droplet"]
        rz = fields["x"][inside][:, [0, 2]]
        area = fields["area"][inside]
        try:
            body = voxel_body(np.concatenate([rz, rz * np.array([-1.0, 1.0])]), np.concatenate([area, area]),
                              self.spacing, probe=d["hollow_probe"])
        except ValueError:
            return None
        cav = cavitation(rz, fields["volume"][inside], fields["mass"][inside], self.eos.cut_off_density(), body,
                         depth=d["bulk_depth"], link=d["cavity_link"], sizes=np.sqrt(area))
        hol = hollow_of(body, depth=d["bulk_depth"], ring_axis=0)
        return (cav._replace(bulk=axisymmetric.regions_3d(cav.bulk), spall=axisymmetric.regions_3d(cav.spall)),
                hol._replace(hollow=axisymmetric.regions_3d(hol.hollow), pockets=axisymmetric.regions_3d(hol.pockets)))

    def _interpolate(self, fields: Fields, points: np.ndarray) -> dict[str, np.ndarray]:
        values = {"density": fields["density"], "pressure": fields["pressure"],
                  "speed": np.linalg.norm(fields["velocity"], axis=1)}
        kernel = self.cfg["scheme"]["kernel"]
        if "area" in fields:  # rings: interpolated in the meridional plane
            return ring_probe(points, fields["x"], fields["area"], fields["h"], values, kernel=kernel)
        return line_probe(points, fields["x"], fields["volume"], fields["h"], values, kernel=kernel)

    def _centre(self, fields: Fields) -> dict[str, Any]:
        """Pressure at the centre, or that the centre is empty (no particle i within 1.2 s_i of it, the
        liquid radius of :mod:`~laserdrop.analysis.voxels`).

        ``p_center`` [Pa] is the Shepard-interpolated pressure at the origin, left empty (None) when
        ``center_empty`` is 1; ``center_gap`` [m] is the distance from the origin to the nearest particle;
        ``p_bottom`` [Pa] the pressure at (0, 0, -0.9 R), whose peak times the shock's arrival at the bottom.
        """
        x = fields["x"]
        r = np.linalg.norm(x, axis=1)
        size = np.sqrt(fields["area"]) if "area" in fields else np.cbrt(fields["volume"])
        empty = not np.any(r < RADIUS_FACTOR * size)
        p = None if empty else float(self._interpolate(fields, np.zeros((1, 3)))["pressure"][0])
        bottom = self._interpolate(fields, np.array([[0.0, 0.0, -BOTTOM * self.radius]]))["pressure"][0]
        return {"p_center": p, "center_empty": int(empty), "center_gap": float(r.min()),
                "p_bottom": float(bottom) if np.isfinite(bottom) else None}

    def measure(self, index: int, t: float, fields: Fields) -> dict[str, Any]:
        """One timeline row (SI): the cavity measures (:func:`cavity_columns`), the pressure peak and
        centre, the speeds and the unclipped tension (:func:`~laserdrop.scenes.laser_load.flow_columns`),
        the density range."""
        p = fields["pressure"]
        k = int(np.argmax(p))
        every = self.cfg["droplet"]["cavity_every"]
        inside = main_body(fields["x"], self.spacing)
        res = self._cavities(fields, inside) if every and index % every == 0 else None
        row = {"p_max": float(p[k]), "p_max_x": float(fields["x"][k, 0]), "p_max_y": float(fields["x"][k, 1]),
               "p_max_z": float(fields["x"][k, 2]), **self._centre(fields), **cavity_columns(res),
               "v_max": float(np.linalg.norm(fields["velocity"], axis=1).max()),
               **laser_load.flow_columns(fields, self.eos, inside, self.frame_fraction(fields)),
               "rho_min": float(fields["density"].min()), "rho_max": float(fields["density"].max())}
        return row

    def probe(self) -> LineProbe:
        d = self.cfg["droplet"]
        y = np.linspace(-1.2 * self.radius, 1.2 * self.radius, d["probe_points"])
        pts = np.stack([np.zeros_like(y), y, np.full_like(y, d["probe_z"])], axis=1)
        return LineProbe(pts, d["probe_time"], f"line probe along y at x = 0, z = {d['probe_z'] * 1e6:.3g} µm",
                         axis=1)

    # ---- views ---------------------------------------------------------------------------------
    def views(self, spacing: float):
        """The slice (pressure on a symmetric-log scale, p_cut marked), the 3D density view of the body
        and the cavity view (the surface of the liquid with less than the cavitation
        measure's void fraction, so its holes are the cavitated regions the timeline counts)."""
        import inspect

        r = self.cfg["render"]
        slab = max(r["slab"], 0.6 * spacing)  # at least one lattice layer each side of x = 0
        kernel = self.cfg["scheme"]["kernel"]
        p_cut = self.eos.p_cut if self.eos.p_cut > -self.eos.B else None  # marked when in the colour range
        out = {"slice": {"slab": (-slab, slab), "p_range": _range(r["p_range"]), "v_range": _range(r["v_range"]),
                         "extent": self._extent(), "particles": r["slice_particles"], "kernel": kernel,
                         "p_cut": p_cut}}
        if r["view3d"]:  # the body to 70 ns (z down to -1.6 R); the far spray is the slice's to show
            box = 1.7 * self.radius
            out["view3d"] = {"field": "density", "value_range": _range(r["rho_range"]),
                             "bounds": (-box, box, -box, box, -box, box), "crop": True}
        body = 1.5 * self.radius  # the intact liquid stays within ~1.1 R up to 70 ns (25k-220k particles)
        if r["cavity3d"]:
            void = inspect.signature(cavitation).parameters["threshold"].default  # a cavitated particle's void
            out["cavity3d"] = {"level": self.eos.cut_off_density() * (1.0 - void), "void_fraction": void,
                               "field": "distance", "value_range": (0.0, body),
                               "bounds": (-body, body, -body, body, -body, body), "kernel": kernel}
        return out

    def _reach(self) -> float:
        """Half-width of the framing [m]: the droplet plus the ablating shell at about 1000 m/s, at most 3 R."""
        return min(self.radius + 1000.0 * self.cfg["time"]["end"], 3.0 * self.radius)

    def _extent(self) -> tuple[float, float, float, float]:
        """Fixed slice extent (ymin, ymax, zmin, zmax) [m]: the droplet plus room for the ablating shell
        (above and to the sides: the laser hits z > 0) and half as much below it."""
        lim = self._reach()
        return (-lim, lim, -0.5 * (self.radius + lim), lim)

    def finish(self, t, fields, rows):
        """summary.json: the load as set up (energy, volume, mass, added mass: whole droplet,
        :func:`~laserdrop.scenes.laser_load.load_summary`) and the timeline's summary."""
        return {**self.load, "timeline": timeline_summary(rows)}
