"""1D Riemann problem in a free-standing liquid column (both ends face vacuum).

The diaphragm is at x = 0; the tube spans [-L/2, L/2].  The exact solution
(:mod:`laserdrop.reference.tait_riemann`) holds where the waves from the two free ends have not yet
arrived: |x| < L/2 - (c + |u|) t - 3 h.
"""

from __future__ import annotations

import numpy as np

from ..analysis.norms import relative_l1
from ..config.schema import F, Key
from ..errors import ConfigError
from ..reference.tait_riemann import similarity_solution, states_from_pressure
from ..sph.eos import Tait
from . import geometry
from .base import Fields, Initial, Scene


class ShockTube(Scene):
    """1D tin shock tube against the exact barotropic Riemann solution."""

    name = "shock_tube"
    doc = "1D tin shock tube against the exact barotropic Riemann solution"
    sections = {"tube": {
        "length": Key(1.0e-3, F, "tube length [m]; the diaphragm is at x = 0", gt=0),
        "particles": Key(1000, int, "number of particles", ge=4, le=10_000_000),
        "left": {
            "pressure": Key(10e9, F, "initial pressure left of the diaphragm [Pa]"),
            "velocity": Key(0.0, F, "initial velocity left [m/s]"),
        },
        "right": {
            "pressure": Key(0.0, F, "initial pressure right of the diaphragm [Pa]"),
            "velocity": Key(0.0, F, "initial velocity right [m/s]"),
        },
    }}
    # h = 2 dx: at h/dx = 1.3 the 1D Wendland sums leave a resolution-independent 0.3% pressure bias
    # in the rarefied plateau (validate shows it); at 2.0 the error converges.
    defaults = {"dim": 1, "time": {"end": 50e-9}, "output": {"frames": 5}, "scheme": {"h_factor": 2.0}}

    @classmethod
    def check(cls, cfg):
        if cfg["dim"] != 1:
            raise ConfigError(f"dim={cfg['dim']} is not allowed for scene 'shock_tube'; it is 1D (dim = 1)")
        eos = Tait.from_config(cfg["eos"])
        for side in ("left", "right"):
            p = cfg["tube"][side]["pressure"]
            if p <= -eos.B:
                raise ConfigError(f"tube.{side}.pressure={p:g} is not allowed; it must be > -B = {-eos.B:g} Pa "
                                  "(no liquid state at or below -B)")

    @classmethod
    def mirror_axes(cls, cfg):
        """A tube with equal pressures and opposite velocities (two rarefactions or two shocks about
        x = 0) is symmetric about x = 0: the half tube x > 0 with a mirror plane."""
        t = cfg["tube"]
        same = t["left"]["pressure"] == t["right"]["pressure"] and t["left"]["velocity"] == -t["right"]["velocity"]
        return "x" if same else ""

    @classmethod
    def mirror_note(cls, cfg):
        return (" (the half tube needs tube.left.pressure == tube.right.pressure and tube.left.velocity == "
                "-tube.right.velocity)")

    def states(self) -> tuple[float, float, float, float]:
        """(rho_l, u_l, rho_r, u_r) of the two initial states [kg/m^3, m/s]."""
        t = self.cfg["tube"]
        return states_from_pressure(t["left"]["pressure"], t["left"]["velocity"],
                                    t["right"]["pressure"], t["right"]["velocity"], self.eos)

    def initial(self) -> Initial:
        t = self.cfg["tube"]
        g = geometry.line(t["length"], t["particles"])
        rho_l, u_l, rho_r, u_r = self.states()
        left = g.positions[:, 0] < 0.0
        rho = np.where(left, rho_l, rho_r)
        u = np.where(left, u_l, u_r)[:, None]
        return Initial(g.positions, g.volumes, rho, u, g.spacing)

    def region(self, x: np.ndarray, t: float, h: float) -> np.ndarray:
        """Particles not yet reached by waves from the free ends at time t."""
        L = self.cfg["tube"]["length"]
        rho_l, u_l, rho_r, u_r = self.states()
        reach_l = (float(self.eos.sound_speed(rho_l)) + abs(u_l)) * t + 3 * h
        reach_r = (float(self.eos.sound_speed(rho_r)) + abs(u_r)) * t + 3 * h
        return (x > -L / 2 + reach_l) & (x < L / 2 - reach_r)

    def reference(self, x: np.ndarray, t: float):
        if t <= 0.0:
            return None
        rho_l, u_l, rho_r, u_r = self.states()
        return similarity_solution(np.asarray(x, dtype=np.float64) / t, rho_l, u_l, rho_r, u_r, self.eos)

    def views(self, spacing: float):
        return {"profile": {"reference": self.reference}}

    def errors(self, fields: Fields, t: float) -> dict[str, float]:
        """Relative L1 errors of density, velocity, pressure against the exact solution."""
        x = fields["x"][:, 0]
        mask = self.region(x, t, float(fields["h"].max()))
        rho_e, u_e, p_e = self.reference(x, max(t, 1e-30))
        ok = mask & np.isfinite(rho_e) & (rho_e > 0)
        if not ok.any():  # the free-end waves have reached every particle: nothing left to compare
            return {"l1_density": float("nan"), "l1_velocity_rel_max": float("nan"),
                    "l1_pressure_rel_jump": float("nan"), "compared_particles": 0, "compared_range": [0.0, 0.0]}
        tube = self.cfg["tube"]
        jump_p = max(abs(tube["left"]["pressure"] - tube["right"]["pressure"]), 1.0)
        u = fields["velocity"][:, 0]
        return {"l1_density": relative_l1(fields["density"][ok], rho_e[ok]),
                "l1_velocity_rel_max": relative_l1(u[ok], u_e[ok], scale=float(np.abs(u_e[ok]).max())),
                "l1_pressure_rel_jump": relative_l1(fields["pressure"][ok], p_e[ok], scale=jump_p),
                "compared_particles": int(ok.sum()), "compared_range": [float(x[ok].min()), float(x[ok].max())]}

    def finish(self, t, fields, rows):
        return {"errors": self.errors(fields, t)}
