"""The laser-impact tin droplet (paper sections 2-3): the main scene of laserdrop.

A 50 um liquid-tin sphere in vacuum, at rest; the laser's ablation pressure (1.25e11 Pa) is put on
the outermost particle layer of the upper hemisphere (z > 0) at t = 0, density from the Tait EoS,
zero pressure elsewhere.  Radial shocks run inward and focus near the centre, the following
rarefaction puts the liquid into tension below the cut-off, and cavities open (paper Fig 2).

Outputs beside the VTU frames: ``timeline.csv`` (one row per frame), ``probe_line.csv`` and
``probe_line.png`` (paper Fig 1 line along y at x = 0, z = 8 um, at the frame nearest 9 ns), slice
and 3D-view images per frame and their animations.
"""

from __future__ import annotations

import csv
import io
import time
from typing import Any

import numpy as np

from . import analysis, geometry
from .config import F, Key, register_section
from .errors import ConfigError
from .scenes import Initial, Scene, register

PAPER_FRAMES_NS = [0.2, 1, 3, 5, 7, 9, 11, 12, 14, 15, 17, 24, 40, 50, 70]

register_section("droplet", {
    "diameter": Key(50e-6, F, "droplet diameter [m]", gt=0),
    "packing": Key("lattice", str, "lattice (cubic lattice clipped to the sphere) | pseudo_grid (paper's "
                   "tetrahedral pseudo-grid, variable volumes)", choices=geometry.PACKINGS),
    "preset": Key("coarser", str, "particle-independence preset: coarser ~25k, coarse ~66k, fine ~120k, "
                  "finer ~220k particles; 'custom' uses droplet.resolution",
                  choices=(*geometry.PRESETS, "custom")),
    "resolution": Key(18.0, F, "with preset = 'custom': lattice spacings across the radius (R/dx), or "
                      "shells of the pseudo-grid", gt=1, le=400),
    "probe_z": Key(8e-6, F, "z of the line probe along y at x = 0 [m] (paper Fig 1)"),
    "probe_time": Key(9e-9, F, "time of the line probe [s] (nearest output frame)", ge=0),
    "probe_points": Key(201, int, "points on the line probe", ge=2, le=100_000),
    "cavity_every": Key(1, int, "cavity detection every k-th frame (0: never)", ge=0),
})
register_section("laser", {
    "pressure": Key(1.25e11, F, "initial (ablation) pressure on the laser layer [Pa]", gt=0),
    "shell_layers": Key(1, int, "number of outermost particle layers that carry the pressure", ge=1, le=100),
    "z_min": Key(0.0, F, "only particles with z > z_min [m] (upper hemisphere by default)"),
})
register_section("render", {
    "slab": Key(1e-6, F, "half-width of the slice |x| < slab for the slice images [m]", gt=0),
    "p_range": Key([], list, "pressure colour range [Pa] as [lo, hi]; empty: from the first frames",
                   item_type=F),
    "v_range": Key([], list, "velocity colour range [m/s]; empty: from the first frames", item_type=F),
    "rho_range": Key([], list, "density colour range of the 3D view [kg/m^3]; empty: automatic", item_type=F),
    "view3d": Key(True, bool, "write a 3D view (density, quarter blanked) per frame"),
    "animations": Key(True, bool, "write slice.gif, slice.mp4, view3d.mp4 at the end"),
    "live": Key(False, bool, "replace run_dir/live.png after every frame (watch a long run)"),
})

TIMELINE_COLUMNS = ["time", "p_max", "p_max_x", "p_max_y", "p_max_z", "p_center", "cavity_volume",
                    "cavity_count", "cavity_centroids", "mass", "momentum_x",
                    "momentum_y", "momentum_z", "kinetic_energy", "v_max", "rho_min", "rho_max"]


def _range(v: list[float], key: str) -> tuple[float, float] | None:
    if not v:
        return None
    if len(v) != 2 or not v[0] < v[1]:
        raise ConfigError(f"{key}={v!r} is not allowed; expected [lo, hi] with lo < hi")
    return (v[0], v[1])


@register
class Droplet(Scene):
    """3D tin droplet hit by a laser pulse (paper Fig 2 timeline)."""

    name = "droplet"
    sections = ("droplet", "laser", "render")
    defaults = {"dim": 3, "time": {"end": 70e-9, "cfl": 0.3},
                "output": {"times": [t * 1e-9 for t in PAPER_FRAMES_NS]},
                "render": {"p_range": [-0.05e9, 20e9], "v_range": [0.0, 1500.0], "rho_range": [3000.0, 9000.0]}}
    doc = "50 um tin droplet, laser pressure on the upper outer layer (paper sections 2-3)"
    notes = ["the paper quotes B = 4.36 GPa and a laser-layer density of 12530 kg/m^3; rho0 c0^2 / n = 4.084 GPa "
             "and the Tait density at 1.25e11 Pa is 11833 kg/m^3 (11728 with 4.36 GPa): B is derived unless "
             "eos.B is set (README)"]

    @classmethod
    def check(cls, cfg):
        if cfg["dim"] != 3:
            raise ConfigError(f"dim={cfg['dim']} is not allowed for scene 'droplet'; it is 3D (dim = 3)")
        r = cfg["render"]
        for k in ("p_range", "v_range", "rho_range"):
            _range(r[k], f"render.{k}")

    def particles(self) -> geometry.Particles:
        d = self.cfg["droplet"]
        radius = 0.5 * d["diameter"]
        if d["preset"] != "custom":
            return geometry.preset_sphere(radius, d["preset"], d["packing"])
        if d["packing"] == "lattice":
            return geometry.lattice_sphere(radius, radius / d["resolution"])
        return geometry.pseudo_grid_sphere(radius, int(round(d["resolution"])))

    def initial(self) -> Initial:
        g = self.particles()
        las = self.cfg["laser"]
        self.laser = geometry.laser_layer(g, las["shell_layers"], las["z_min"])
        rho = np.full(g.n, self.eos.rho0)
        rho[self.laser] = float(self.eos.density_np(las["pressure"]))
        self.radius = 0.5 * self.cfg["droplet"]["diameter"]
        self.rows: list[dict[str, Any]] = []
        self.probe_done = False
        self.images: dict[str, list[str]] = {"slice": [], "view3d": []}
        self.render_time = 0.0  # wall time spent on images and animations [s]
        return Initial(g.positions, g.volumes, rho, np.zeros_like(g.positions), g.spacing,
                       extra={"laser": self.laser.astype(np.uint8), "layer": g.layer})

    # ---- analysis ------------------------------------------------------------------------------
    def _bounds(self, x):
        """Box around the bulk (0.5-99.5 percentiles): far-flying ablated particles stay out of the grids."""
        lo = np.percentile(x, 0.5, axis=0) - 4 * self.initial_spacing
        hi = np.percentile(x, 99.5, axis=0) + 4 * self.initial_spacing
        return np.all((x >= lo) & (x <= hi), axis=1)

    def _cavities(self, fields) -> analysis.CavityReport | None:
        """Cavitated liquid inside the body (``analysis.cavitation``).

        In this model the liquid cannot carry tension below p_cut: where it is pulled further it
        tears, its density falls below rho(p_cut) and the excess volume w - m / rho(p_cut) of each
        such particle is void.  Cavities are connected groups of such particles at least two
        spacings inside the free surface (the ablating, stretched shell does not count).
        """
        x = fields["x"]
        inside = self._bounds(x)
        rho_l = float(self.eos.density_np(max(self.eos.p_cut, -0.999 * self.eos.B)))
        try:
            return analysis.cavitation(x[inside], fields["volume"][inside], fields["mass"][inside], rho_l,
                                       link=2.0 * float(np.median(fields["h"])))
        except ValueError:
            return None

    def _probe(self, fields, points):
        return analysis.line_probe(points, fields["x"], fields["volume"], fields["h"],
                                   {"density": fields["density"], "pressure": fields["pressure"],
                                    "speed": np.linalg.norm(fields["velocity"], axis=1)},
                                   kernel=self.cfg["scheme"]["kernel"])

    def frame(self, sim, index, t, fields, run_dir):
        self.initial_spacing = sim.initial.spacing
        p = fields["pressure"]
        k = int(np.argmax(p))
        speed = np.linalg.norm(fields["velocity"], axis=1)
        cons = analysis.conservation(fields["mass"], fields["velocity"])
        centre = self._probe(fields, np.zeros((1, 3)))["pressure"][0]
        every = self.cfg["droplet"]["cavity_every"]
        cav = self._cavities(fields) if every and index % every == 0 else None
        row = {"time": t, "p_max": float(p[k]), "p_max_x": float(fields["x"][k, 0]),
               "p_max_y": float(fields["x"][k, 1]), "p_max_z": float(fields["x"][k, 2]), "p_center": float(centre),
               "cavity_volume": cav.volume if cav else float("nan"), "cavity_count": cav.count if cav else -1,
               "cavity_centroids": ";".join("{:.3e} {:.3e} {:.3e}".format(*c) for c in cav.centroids) if cav else "",
               "mass": float(cons["mass"]), "momentum_x": float(cons["momentum"][0]),
               "momentum_y": float(cons["momentum"][1]), "momentum_z": float(cons["momentum"][2]),
               "kinetic_energy": float(cons["kinetic_energy"]), "v_max": float(speed.max()),
               "rho_min": float(fields["density"].min()), "rho_max": float(fields["density"].max())}
        self.rows.append(row)
        self._write_timeline(run_dir)
        if not self.probe_done and t >= self.cfg["droplet"]["probe_time"] * (1 - 1e-9):
            self._write_probe(fields, t, run_dir)
        if self.cfg["output"]["render"]:
            t0 = time.perf_counter()
            self._render(index, t, fields, speed, run_dir)
            self.render_time += time.perf_counter() - t0
        return row

    def _write_timeline(self, run_dir) -> None:
        from .vtk_io import atomic_write_text

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=TIMELINE_COLUMNS)
        w.writeheader()
        w.writerows(self.rows)
        atomic_write_text(run_dir / "timeline.csv", buf.getvalue())

    def _write_probe(self, fields, t, run_dir) -> None:
        from .render import probe_plot
        from .vtk_io import atomic_write_text

        self.probe_done = True
        d = self.cfg["droplet"]
        y = np.linspace(-1.2 * self.radius, 1.2 * self.radius, d["probe_points"])
        pts = np.stack([np.zeros_like(y), y, np.full_like(y, d["probe_z"])], axis=1)
        vals = self._probe(fields, pts)
        lines = [f"# line probe along y at x = 0, z = {d['probe_z']:.6g} m, t = {t:.6g} s (SPH, Shepard-normalised)",
                 "y,density,pressure,speed"]
        lines += [f"{yy:.6e},{r:.6e},{pp:.6e},{s:.6e}" for yy, r, pp, s in
                  zip(y, vals["density"], vals["pressure"], vals["speed"])]
        atomic_write_text(run_dir / "probe_line.csv", "\n".join(lines) + "\n")
        if self.cfg["output"]["render"]:
            probe_plot(run_dir / "probe_line.png", y, vals, t, d["probe_z"])

    # ---- images --------------------------------------------------------------------------------
    def _render(self, index, t, fields, speed, run_dir) -> None:
        from .render import SliceRenderer, View3DRenderer, write_live

        r = self.cfg["render"]
        if not hasattr(self, "_slice"):
            slab = max(r["slab"], 0.6 * self.initial_spacing)  # at least one lattice layer each side of x = 0
            self._slice = SliceRenderer(slab=(-slab, slab), p_range=_range(r["p_range"], "p_range"),
                                        v_range=_range(r["v_range"], "v_range"),
                                        extent=self._extent())
            self._view = View3DRenderer(field="density", value_range=_range(r["rho_range"], "rho_range"),
                                        extent=self._extent()) if r["view3d"] else None
        path = run_dir / f"slice_{index:04d}.png"
        self._slice.render(path, fields["x"], fields["pressure"], speed, fields["volume"], t)
        self.images["slice"].append(str(path))
        if self._view is not None:
            vpath = run_dir / f"view3d_{index:04d}.png"
            self._view.render(vpath, fields["x"], fields["density"], fields["volume"], t)
            self.images["view3d"].append(str(vpath))
        if r["live"]:
            write_live(run_dir, path)

    def _extent(self):
        """Fixed plot extent: the droplet plus room for the ablating shell (about 1000 m/s)."""
        reach = self.radius + 1000.0 * self.cfg["time"]["end"]
        lim = min(reach, 3.0 * self.radius)
        return (-lim, lim, -lim, lim)

    def finish(self, sim, fields, run_dir):
        out: dict[str, Any] = {"laser_particles": int(self.laser.sum())}
        if self.cfg["output"]["render"] and self.cfg["render"]["animations"]:
            from .render import animate

            t0 = time.perf_counter()
            sl = animate(self.images["slice"], gif_path=run_dir / "slice.gif", mp4_path=run_dir / "slice.mp4")
            vw = animate(self.images["view3d"], mp4_path=run_dir / "view3d.mp4") if self.images["view3d"] else []
            out["animations"] = [str(p) for p in (*sl, *vw)]
            self.render_time += time.perf_counter() - t0
        out["render_time"] = self.render_time
        rows = [r for r in self.rows if r["cavity_count"] >= 0]
        first = next((r["time"] for r in rows if r["cavity_count"] > 0), None)
        out["timeline"] = {
            "p_max_initial": self.rows[0]["p_max"],
            "cavity_onset_time": first,
            "cavity_volume_max": max((r["cavity_volume"] for r in rows), default=None),
            "cavity_volume_end": rows[-1]["cavity_volume"] if rows else None,
            "cavity_count_end": rows[-1]["cavity_count"] if rows else None,
            "v_max_end": self.rows[-1]["v_max"],
        }
        return out
