"""What a run writes, as callbacks the run loop calls in turn (it knows none of them).

Every output has the hooks ``start(run)``, ``frame(run, index, t, fields)``, ``step(run)`` and
``finish(run, fields) -> dict`` (entries for summary.json), and ``state()`` / ``load_state()`` with
the JSON data a checkpoint keeps.  :func:`frame_outputs` gives those that write files per frame:

* :class:`VtuFrames` ``particles_NNNN.vtu`` and ``particles.pvd`` (ParaView opens the series);
* :class:`Timeline` ``timeline.csv``: time, conservation totals and the scene's own measures;
* :class:`Probe` the scene's line probe (``probe_line.csv`` and ``.png``) at its time;
* :class:`Images` the scene's views per frame (:mod:`laserdrop.viz`) and their animations;
* :class:`LiveImage` ``live.png``: the latest image, for watching a long run;
and :class:`ProgressLine` the progress line on the terminal.  With ``output.background`` the frame
outputs run in a second process (:mod:`laserdrop.app.output_worker`) while the stepping goes on.
Checkpoints are the run's own business (:mod:`laserdrop.app.runner`).
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.conservation import totals
from ..analysis.probes import line_probe, ring_probe
from ..io import tables
from ..io.atomic import atomic_copy
from ..io.vtk import point_data, write_pvd, write_vtu
from ..scenes.axisymmetric import revolve, view_fields
from .progress import Progress


class Output:
    """Base: every hook does nothing."""

    name = ""

    def start(self, run) -> None:
        """Called once before the first frame (new or resumed run)."""

    def frame(self, run, index: int, t: float, fields: dict[str, np.ndarray]) -> None:
        """Called at every output frame with the (watchdog-checked) state."""

    def step(self, run) -> None:
        """Called after every time step."""

    def finish(self, run, fields: dict[str, np.ndarray]) -> dict[str, Any]:
        """Called once at the end; returns entries for summary.json."""
        return {}

    def close(self) -> None:
        """Called when the run ends, however it ends."""

    def state(self) -> dict[str, Any]:
        return {}

    def load_state(self, state: dict[str, Any]) -> None:
        pass

    def states(self) -> dict[str, Any]:
        """``{name: state()}``, the entries of a checkpoint's ``outputs``."""
        return {self.name: self.state()} if self.name else {}

    def load_states(self, states: dict[str, Any]) -> None:
        """Restore this output's entry of a checkpoint's ``outputs``."""
        if self.name:
            self.load_state(states.get(self.name, {}))


class VtuFrames(Output):
    """``particles_NNNN.vtu`` per frame and the ``particles.pvd`` index; with ``revolved`` the rings of an
    axisymmetric run revolved about z (:func:`~laserdrop.scenes.axisymmetric.revolve`) as
    ``revolved_NNNN.vtu`` and ``revolved.pvd``."""

    def __init__(self, revolved: bool = False):
        self.revolved = revolved
        self.name = "revolved" if revolved else "vtu"
        self.prefix = "revolved" if revolved else "particles"
        self.entries: list[tuple[float, str]] = []

    def start(self, run):
        if self.entries:  # resumed: the index as the checkpoint knew it
            write_pvd(run.dir / f"{self.prefix}.pvd", self.entries)

    def frame(self, run, index, t, fields):
        name = f"{self.prefix}_{index:04d}.vtu"
        tags = run.sim.initial.extra
        extra = None
        if self.revolved:
            both = revolve({**fields, **{f"tag:{k}": v for k, v in tags.items()}}, run.sim.initial.spacing)
            fields = {k: v for k, v in both.items() if not k.startswith("tag:")}
            tags = {k[4:]: v for k, v in both.items() if k.startswith("tag:")}
        data = point_data(fields, tags)
        x, planes = fields["x"], run.cfg.get("domain", {}).get("symmetry", [])
        if planes and not run.cfg["output"]["mirror"] and not self.revolved:  # the kept part: the first image
            k = x.shape[0] >> len(planes)
            x, data = x[:k], {key: v[:k] for key, v in data.items()}
            extra = {"MirrorPlanes": np.array(["xyz".index(a) for a in planes], dtype=np.int32)}
        write_vtu(run.dir / name, x, data, field_data=extra)
        self.entries.append((t, name))
        write_pvd(run.dir / f"{self.prefix}.pvd", self.entries)

    def state(self):
        return {"entries": [[float(t), str(n)] for t, n in self.entries]}

    def load_state(self, state):
        self.entries = [(float(t), str(n)) for t, n in state.get("entries", [])]


class Timeline(Output):
    """``timeline.csv``: one row per frame with the conservation totals and the scene's measures; at
    the end the scene's summary of them (``Scene.finish``)."""

    name = "timeline"

    def __init__(self):
        self.rows: list[dict[str, Any]] = []

    def frame(self, run, index, t, fields):
        tot = totals(fields["mass"], fields["velocity"], fields.get("momentum_body"))
        row = {"time": t, **run.sim.scene.measure(index, t, fields), "mass": tot["mass"]}
        row.update({f"momentum_{'xyz'[k]}": v for k, v in enumerate(tot["momentum"])})
        row["kinetic_energy"] = tot["kinetic_energy"]
        self.rows.append(row)
        tables.write_csv(run.dir / "timeline.csv", self.rows)

    def finish(self, run, fields):
        return run.sim.scene.finish(run.sim.t, fields, self.rows)

    def state(self):
        return {"rows": self.rows}

    def load_state(self, state):
        self.rows = list(state.get("rows", []))


class Probe(Output):
    """The scene's line probe: density, pressure and speed along a line at the probe's time."""

    name = "probe"

    def __init__(self, render: bool):
        self.render = render
        self.done = False

    def frame(self, run, index, t, fields):
        spec = run.sim.scene.probe()
        if spec is None or self.done or t < spec.time * (1 - 1e-9):
            return
        self.done = True
        values = {"density": fields["density"], "pressure": fields["pressure"],
                  "speed": np.linalg.norm(fields["velocity"], axis=1)}
        kernel = run.cfg["scheme"]["kernel"]
        if "area" in fields:  # rings: interpolated in the meridional plane
            vals = ring_probe(spec.points, fields["x"], fields["area"], fields["h"], values, kernel=kernel)
        else:
            vals = line_probe(spec.points, fields["x"], fields["volume"], fields["h"], values, kernel=kernel)
        s = spec.points[:, spec.axis]
        axis = "xyz"[spec.axis]
        rows = [{axis: a, "density": r, "pressure": p, "speed": v}
                for a, r, p, v in zip(s, vals["density"], vals["pressure"], vals["speed"])]
        tables.write_csv(run.dir / "probe_line.csv", rows, comments=[
            f"{spec.title}, t = {t:.6g} s (SPH, Shepard-normalised); SI units"])
        if self.render:
            from ..viz.probe import probe_plot

            p_cut = run.cfg["eos"]["p_cut"]
            probe_plot(run.dir / "probe_line.png", s, vals, t, spec.title, f"{axis} [µm]",
                       p_cut=p_cut if p_cut > -run.sim.scene.eos.B else None)

    def state(self):
        return {"done": self.done}

    def load_state(self, state):
        self.done = bool(state.get("done", False))


class Images(Output):
    """The scene's views per frame (``<view>_NNNN.png``) and, at the end, their animations."""

    name = "images"

    def __init__(self, animations: bool):
        self.animations = animations
        self.images: dict[str, list[str]] = {}
        self.renderers: dict[str, Any] = {}
        self.saved: dict[str, Any] = {}
        self.wall = 0.0  # wall time spent on images and animations [s]
        self.latest: Path | None = None

    def start(self, run):
        from ..viz.views import make_renderers

        self.renderers = make_renderers(run.sim.scene.views(run.sim.initial.spacing))
        self._drop_views_without_opengl()
        for name, r in self.renderers.items():
            self.images.setdefault(name, [])
            if name in self.saved:
                r.load_state(self.saved[name])

    def _drop_views_without_opengl(self) -> None:
        """Leave the 3D views out, with a warning (stderr and run.log), where there is no OpenGL."""
        gl = [name for name, r in self.renderers.items() if getattr(r, "needs_opengl", False)]
        if not gl:
            return
        from ..viz.scene3d import opengl_problem

        why = opengl_problem()
        if why:
            for name in gl:
                self.renderers.pop(name).close()
            warnings.warn(f"no off-screen OpenGL here ({why}): the views {', '.join(gl)} are left out; "
                          "install Mesa EGL (Debian: libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1) to get them, "
                          "or set render.view3d = false and render.cavity3d = false", RuntimeWarning, stacklevel=2)

    def frame(self, run, index, t, fields):
        t0 = time.perf_counter()
        rings = "area" in fields  # axisymmetric: each view sees the meridional plane or the revolved body
        for name, r in self.renderers.items():
            path = run.dir / f"{name}_{index:04d}.png"
            r.render_fields(path, view_fields(name, fields, run.sim.initial.spacing) if rings else fields, t)
            self.images[name].append(str(path))
            self.latest = path
        self.wall += time.perf_counter() - t0

    def finish(self, run, fields):
        t0 = time.perf_counter()
        out: dict[str, Any] = {}
        if "profile" in self.images and self.images["profile"]:
            atomic_copy(self.images["profile"][-1], run.dir / "profile.png")
        if self.animations:
            from ..viz.animate import animate_view

            out["animations"] = [p for name, paths in self.images.items() if paths
                                 for p in animate_view(name, paths, run.dir)]
        self.wall += time.perf_counter() - t0
        out["render_time"] = self.wall
        return out

    def close(self):
        for r in self.renderers.values():
            if hasattr(r, "close"):
                r.close()  # the 3D views release their OpenGL contexts

    def state(self):
        return {"images": self.images, "wall": self.wall,
                "renderers": {name: r.state() for name, r in self.renderers.items()}}

    def load_state(self, state):
        self.images = {k: list(v) for k, v in state.get("images", {}).items()}
        self.wall = float(state.get("wall", 0.0))
        self.saved = dict(state.get("renderers", {}))


class LiveImage(Output):
    """``live.png``: a copy of the newest image after every frame (written atomically)."""

    name = "live"

    def __init__(self, images: Images):
        self.images = images

    def frame(self, run, index, t, fields):
        if self.images.latest is not None:
            atomic_copy(self.images.latest, run.dir / "live.png")


class ProgressLine(Output):
    """The progress line: simulated time, steps, steps per second, time left."""

    name = "progress"

    def __init__(self, t_end: float, enabled: bool):
        self.progress = Progress(t_end, enabled=enabled)

    def start(self, run):
        if run.sim.steps:
            self.progress.resume(run.sim.t, run.sim.steps)

    def step(self, run):
        self.progress.update(run.sim.t, run.sim.steps)

    def close(self):
        self.progress.close()


def states_of(outputs: list[Output]) -> dict[str, Any]:
    """Every output's state by name, a checkpoint's ``outputs`` (a background worker first writes the
    frames it still holds)."""
    out: dict[str, Any] = {}
    for o in outputs:
        out.update(o.states())
    return out


def frame_outputs(cfg: dict[str, Any]) -> list[Output]:
    """The outputs of a run of ``cfg`` that write files per frame, in the order they are called (they
    read of the run only ``dir``, ``cfg``, ``sim.scene``, ``sim.initial`` and, at the end, ``sim.t``:
    :mod:`laserdrop.app.output_worker` runs them in a second process)."""
    out: list[Output] = []
    if cfg["output"]["vtu"]:
        out.append(VtuFrames())
        if cfg["output"].get("revolved", False):
            out.append(VtuFrames(revolved=True))
    render = cfg["output"]["render"]
    out += [Timeline(), Probe(render)]
    if render:
        images = Images(animations=cfg.get("render", {}).get("animations", True))
        out.append(images)
        if cfg.get("render", {}).get("live", False):
            out.append(LiveImage(images))
    return out
