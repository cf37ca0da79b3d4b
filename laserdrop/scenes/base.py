"""The scene interface: set-up, scene-specific measures and views, chosen by name.

A scene is a small class overriding hooks of :class:`Scene`; it declares its own configuration
sections next to it (``sections``: name -> schema of :class:`~laserdrop.config.schema.Key`) and
class defaults for the common keys (``defaults``).  It knows nothing of files, images or the run
loop: the app calls its hooks and writes what they return (VTU, timeline, probes, images).

Hooks: ``initial`` (particles), ``measure`` (one timeline row per output frame), ``reference``
(an exact solution to draw over the profiles, if there is one), ``probe`` (a line probe and when to
take it), ``views`` (which images per frame, with their options), ``finish`` (end-of-run analysis
for ``summary.json``) and ``state`` / ``load_state`` (JSON-able data a checkpoint keeps).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from ..sph.eos import Tait

Fields = dict[str, np.ndarray]  # output fields of a particle state (see ParticleSet.fields)


@dataclass
class Initial:
    """Initial particle state (SI): positions (n, dim), volumes, density, velocity (n, dim), spacing."""

    positions: np.ndarray
    volumes: np.ndarray
    density: np.ndarray
    velocity: np.ndarray
    spacing: float  # nominal particle spacing [m]
    extra: dict[str, np.ndarray] | None = None  # per-particle tags written to the VTU (e.g. laser layer)


@dataclass(frozen=True)
class LineProbe:
    """Points [m] (k, dim) at which fields are interpolated, at the first frame with t >= ``time`` [s]."""

    points: np.ndarray
    time: float
    title: str  # e.g. "line along y at x = 0, z = 8 um"
    axis: int  # the coordinate that varies along the line (for the plot)


def output_times(cfg: dict[str, Any]) -> list[float]:
    """Frame times after t = 0: ``output.times`` if given, else ``output.frames`` evenly spaced."""
    end = cfg["time"]["end"]
    times = [t for t in cfg["output"]["times"] if 0 < t <= end]
    if not cfg["output"]["times"]:
        k = cfg["output"]["frames"]
        times = [end * (i + 1) / k for i in range(k)] if k > 0 else []
    if not times or times[-1] < end:
        times.append(end)
    return times


class Scene:
    """Base scene: subclasses set ``name``, ``doc``, ``sections``, ``defaults`` and override the hooks."""

    name: ClassVar[str] = ""
    doc: ClassVar[str] = ""
    sections: ClassVar[dict[str, dict[str, Any]]] = {}
    defaults: ClassVar[dict[str, Any]] = {}
    notes: ClassVar[list[str]] = []  # written to run.log as scene notes

    def __init__(self, cfg: dict[str, Any], eos: Tait):
        self.cfg, self.eos = cfg, eos

    @classmethod
    def check(cls, cfg: dict[str, Any]) -> None:
        """Cross-key validation after the schema checks (raise ConfigError)."""

    @classmethod
    def mirror_axes(cls, cfg: dict[str, Any]) -> str:
        """The axes whose planes through the origin the set-up of ``cfg`` is mirror-symmetric about
        (``domain.symmetry`` may name only these); none by default."""
        return ""

    @classmethod
    def mirror_note(cls, cfg: dict[str, Any]) -> str:
        """What would make the set-up symmetric (appended to the refusal of a plane), e.g. "; use ..."."""
        return ""

    @classmethod
    def not_axisymmetric(cls, cfg: dict[str, Any]) -> str:
        """Why the set-up of ``cfg`` cannot run with ``domain.geometry = "axisymmetric"`` ("" if it can)."""
        return "its set-up is not a body of revolution about z"

    @classmethod
    def check_domain(cls, cfg: dict[str, Any]) -> None:
        """Refuse mirror planes the set-up is not symmetric about, and an axisymmetric geometry for a
        set-up that is not axisymmetric (after :meth:`check`)."""
        from ..errors import ConfigError
        from .symmetry import check

        if cfg.get("domain", {}).get("geometry") == "axisymmetric":
            why = cls.not_axisymmetric(cfg)
            if why:
                raise ConfigError(f"domain.geometry='axisymmetric' is not allowed for scene {cfg['scene']!r}: {why}")
        check(cfg, cls)

    def initial(self) -> Initial:
        raise NotImplementedError

    def initial_state(self) -> Initial:
        """:meth:`initial` with the ``[perturb]`` section applied (jitter, uniform velocity)."""
        init = self.initial()
        pert = self.cfg.get("perturb", {})
        dim = init.positions.shape[1]
        if pert.get("jitter", 0.0) > 0.0:
            rng = np.random.default_rng(pert["seed"])
            x = init.positions + pert["jitter"] * init.spacing * rng.uniform(-1.0, 1.0, init.positions.shape)
            w = init.volumes
            if dim == 1:  # the cells follow the new spacing: half-way to each neighbour, the ends stay
                order = np.argsort(x[:, 0], kind="stable")
                xs, x0 = x[order, 0], init.positions[order, 0]
                mid = 0.5 * (xs[1:] + xs[:-1])
                lo = np.concatenate([[x0[0] - 0.5 * init.volumes[order[0]]], mid])
                hi = np.concatenate([mid, [x0[-1] + 0.5 * init.volumes[order[-1]]]])
                w = np.empty_like(init.volumes)
                w[order] = hi - lo
            init = replace(init, positions=x, volumes=w)
        if pert.get("velocity"):  # its length is checked with the scene (config.schema.check_common)
            v = np.asarray(pert["velocity"], dtype=np.float64)
            if dim == 2 and len(v) == 3:  # axisymmetric (r, z): only u_z (checked with the scene)
                v = np.array([v[0], v[2]])
            init = replace(init, velocity=init.velocity + v)
        return init

    def measure(self, index: int, t: float, fields: Fields) -> dict[str, Any]:
        """Scene-specific timeline columns of output frame ``index`` at time ``t`` [s] (numbers or short
        strings)."""
        return {}

    def reference(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Exact (rho, u, p) at positions ``x`` [m] and time ``t`` [s], if the scene has one."""
        return None

    def probe(self) -> LineProbe | None:
        """The line probe of this scene, if any."""
        return None

    def views(self, spacing: float) -> dict[str, dict[str, Any]]:
        """Images per frame: view name (``profile``, ``slice``, ``view3d``, ``plot2d``) -> renderer options.

        ``spacing`` [m] is the nominal particle spacing (slabs are at least one particle layer thick).
        """
        return {}

    def finish(self, t: float, fields: Fields, rows: list[dict[str, Any]]) -> dict[str, Any]:
        """End-of-run analysis for summary.json; ``rows`` are the timeline rows written so far."""
        return {}

    def state(self) -> dict[str, Any]:
        """JSON-able data a checkpoint must keep (what ``initial`` does not rebuild)."""
        return {}

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned."""
