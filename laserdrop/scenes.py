"""Scene classes: initial state, scene-specific outputs and checks, chosen by name (:data:`SCENES`).

A scene is a small class overriding hooks of :class:`Scene`: ``initial`` (particles), ``frame``
(per output frame) and ``finish`` (end-of-run analysis).  Its scene-specific keys live in its own
config sections (``sections``), declared in the schema.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ConfigError


@dataclass
class Initial:
    """Initial particle state (SI): positions (n, dim), volumes, density, velocity (n, dim), h."""

    positions: np.ndarray
    volumes: np.ndarray
    density: np.ndarray
    velocity: np.ndarray
    spacing: float  # nominal particle spacing [m]
    extra: dict[str, np.ndarray] | None = None  # per-particle tags written to the VTU (e.g. laser layer)


class Scene:
    """Base scene: subclasses set ``name``, ``sections``, ``defaults`` and override the hooks."""

    name = ""
    sections: tuple[str, ...] = ()
    defaults: dict[str, Any] = {}
    doc = ""

    def __init__(self, cfg: dict[str, Any], eos):
        self.cfg, self.eos = cfg, eos

    @classmethod
    def check(cls, cfg: dict[str, Any]) -> None:
        """Cross-key validation after the schema checks (raise ConfigError)."""

    def initial(self) -> Initial:
        raise NotImplementedError

    def frame(self, sim, index: int, t: float, fields: dict[str, np.ndarray], run_dir) -> dict[str, Any]:
        """Per-frame hook: write scene-specific images/rows; returns values for the timeline."""
        return {}

    def finish(self, sim, fields: dict[str, np.ndarray], run_dir) -> dict[str, Any]:
        """End-of-run hook: analysis written into summary.json."""
        return {}


class ShockTube(Scene):
    """1D Riemann problem in a free-standing liquid column (both ends face vacuum).

    The diaphragm is at x = 0; the tube spans [-L/2, L/2].  The exact solution (``exact.py``) holds
    where the waves from the two free ends have not yet arrived: |x| < L/2 - c_max t - 3 h.
    """

    name = "shock_tube"
    sections = ("tube",)
    # h = 2 dx: at h/dx = 1.3 the 1D Wendland sums leave a resolution-independent 0.3% pressure bias
    # in the rarefied plateau (validate shows it); at 2.0 the error converges.
    defaults = {"dim": 1, "time": {"end": 50e-9}, "output": {"frames": 5}, "scheme": {"h_factor": 2.0}}
    doc = "1D tin shock tube against the exact barotropic Riemann solution"

    @classmethod
    def check(cls, cfg):
        if cfg["dim"] != 1:
            raise ConfigError(f"dim={cfg['dim']} is not allowed for scene 'shock_tube'; it is 1D (dim = 1)")
        from .eos import Tait

        eos = Tait.from_config(cfg["eos"])
        for side in ("left", "right"):
            p = cfg["tube"][side]["pressure"]
            if p <= -eos.B:
                raise ConfigError(f"tube.{side}.pressure={p:g} is not allowed; it must be > -B = {-eos.B:g} Pa "
                                  "(no liquid state at or below -B)")

    def states(self):
        from .exact import states_from_pressure

        t = self.cfg["tube"]
        try:
            return states_from_pressure(t["left"]["pressure"], t["left"]["velocity"],
                                        t["right"]["pressure"], t["right"]["velocity"], self.eos)
        except ValueError as exc:
            raise ConfigError(f"tube pressures: {exc}") from None

    def initial(self) -> Initial:
        from . import geometry

        t = self.cfg["tube"]
        g = geometry.line(t["length"], t["particles"])
        rho_l, u_l, rho_r, u_r = self.states()
        x = g.positions[:, 0]
        left = x < 0.0
        rho = np.where(left, rho_l, rho_r)
        u = np.where(left, u_l, u_r)[:, None]
        return Initial(g.positions, g.volumes, rho, u, g.spacing)

    def region(self, x: np.ndarray, t: float, h: float) -> np.ndarray:
        """Particles not yet reached by waves from the free ends at time t."""
        L = self.cfg["tube"]["length"]
        rho_l, u_l, rho_r, u_r = self.states()
        reach_l = (float(self.eos.sound_speed_np(rho_l)) + abs(u_l)) * t + 3 * h
        reach_r = (float(self.eos.sound_speed_np(rho_r)) + abs(u_r)) * t + 3 * h
        return (x > -L / 2 + reach_l) & (x < L / 2 - reach_r)

    def exact(self, x: np.ndarray, t: float):
        from .exact import solution

        rho_l, u_l, rho_r, u_r = self.states()
        return solution(x, max(t, 1e-30), 0.0, rho_l, u_l, rho_r, u_r, self.eos)

    def errors(self, fields, t: float) -> dict[str, float]:
        """Relative L1 errors of density, velocity, pressure against the exact solution."""
        x = fields["x"][:, 0]
        h = float(fields["h"].max())
        mask = self.region(x, t, h)
        rho_e, u_e, p_e = self.exact(x, t)
        ok = mask & np.isfinite(rho_e) & (rho_e > 0)
        if not ok.any():  # the free-end waves have reached every particle: nothing left to compare
            return {"l1_density": float("nan"), "l1_velocity_rel_max": float("nan"),
                    "l1_pressure_rel_jump": float("nan"), "compared_particles": 0, "compared_range": [0.0, 0.0]}
        rho, u, p = fields["density"], fields["velocity"][:, 0], fields["pressure"]

        def rel(v, e, scale):
            return float(np.abs(v[ok] - e[ok]).sum() / max(scale, 1e-300))

        jump_p = max(abs(self.cfg["tube"]["left"]["pressure"] - self.cfg["tube"]["right"]["pressure"]), 1.0)
        return {"l1_density": rel(rho, rho_e, np.abs(rho_e[ok]).sum()),
                "l1_velocity_rel_max": rel(u, u_e, np.abs(u_e[ok]).max() * ok.sum() + 1e-300),
                "l1_pressure_rel_jump": rel(p, p_e, jump_p * ok.sum()),
                "compared_particles": int(ok.sum()), "compared_range": [float(x[ok].min()), float(x[ok].max())]}

    def frame(self, sim, index, t, fields, run_dir):
        if not self.cfg["output"]["render"]:
            return {}
        from .render import ProfileRenderer

        if not hasattr(self, "_profile"):
            self._profile = ProfileRenderer()
        x = fields["x"][:, 0]
        ex = None
        if t > 0:
            xs = np.linspace(x.min(), x.max(), 4001)
            ex = (xs, *self.exact(xs, t))
        self._profile.render(run_dir / f"profile_{index:04d}.png", x, fields["density"],
                             fields["velocity"][:, 0], fields["pressure"], t, exact=ex)
        return {}

    def finish(self, sim, fields, run_dir):
        from .vtk_io import atomic_copy

        out = self.errors(fields, sim.t)
        last = sorted(run_dir.glob("profile_*.png"))
        if last:
            atomic_copy(last[-1], run_dir / "profile.png")
        return {"errors": out}


SCENES: dict[str, type[Scene]] = {ShockTube.name: ShockTube}


def register(cls: type[Scene]) -> type[Scene]:
    """Class decorator adding a scene to the registry."""
    SCENES[cls.name] = cls
    return cls


from . import droplet as _droplet  # noqa: E402,F401  (registers the droplet scene)
from . import implosion as _implosion  # noqa: E402,F401  (registers the 2D implosion scene)
