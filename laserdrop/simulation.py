"""The run driver: builds a scene on a backend and advances it through the output times.

``Simulation(cfg)`` allocates (Taichi must already be started by ``backend.init``); ``advance_to(t)``
steps with the CFL time step, clipped to land on ``t`` exactly; ``run(run_dir)`` does the whole
job: frames (VTU + images), the PVD index and ``summary.json``.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from . import backend, kernels
from .eos import Tait
from .errors import PhysicsError
from .neighbors import NeighborList
from .particles import ParticleSet
from .scenes import SCENES
from .scheme import SPHALE

# expected neighbours within 2 h (h = h_factor dx), times a margin for compression
_BALL = {1: lambda r: 2 * r, 2: lambda r: math.pi * r * r, 3: lambda r: 4 / 3 * math.pi * r**3}


def default_max_neighbors(dim: int, h_factor: float) -> int:
    """Neighbour-list width: 2.5x the neighbours of an unstrained lattice, at least 8."""
    return max(8, int(math.ceil(2.5 * _BALL[dim](2.0 * h_factor))) + 4)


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


class Simulation:
    """One scene on the current Taichi backend."""

    def __init__(self, cfg: dict[str, Any], progress=None):
        self.cfg = cfg
        self.backend = backend.current()
        self.eos = Tait.from_config(cfg["eos"])
        self.scene = SCENES[cfg["scene"]](cfg, self.eos)
        init = self.scene.initial()
        self.initial = init
        dim = cfg["dim"]
        sch = cfg["scheme"]
        n = init.positions.shape[0]
        self.ps = ParticleSet(dim, n)
        h = sch["h_factor"] * init.volumes ** (1.0 / dim)
        self.ps.set_state(init.positions, init.volumes, init.density, init.velocity, h)
        width = sch["max_neighbors"] or default_max_neighbors(dim, sch["h_factor"])
        self.nl = NeighborList(dim, n, width)
        self.kernel = kernels.make(sch["kernel"], dim)
        self.scheme = SPHALE(self.ps, self.eos, self.kernel, self.nl, sch["riemann"], sch["limiter"],
                             sch["order"], sch["smoothing"], sch["h_factor"], (sch["h_min_ratio"], sch["h_max_ratio"]),
                             cfg["time"]["cfl"])
        self.scheme.primitives()
        self.t = 0.0
        self.steps = 0
        self.pairs = 0  # pair interactions evaluated (sum of neighbour counts over steps)
        self.step_wall = 0.0  # wall time inside steps [s]
        self._pairs_per_step = 0
        self.progress = progress
        self.on_step = None  # called as on_step(sim) after every step (checkpoints, interrupts)

    @property
    def n(self) -> int:
        return self.ps.n

    def dt(self) -> float:
        """CFL time step [s]; raises PhysicsError on an invalid particle."""
        dt_min, bad = self.scheme.stable_dt()
        if bad >= 0:
            f = self.ps.fields()
            raise PhysicsError(
                f"invalid state at step {self.steps}, t={self.t:.6g} s: particle {bad} at x={f['x'][bad].tolist()} "
                f"has density {f['density'][bad]:.6g}, pressure {f['pressure'][bad]:.6g}, "
                f"volume {f['volume'][bad]:.6g}")
        return self.cfg["time"]["cfl"] * dt_min

    def _collapse(self, dt: float) -> PhysicsError:
        f = self.ps.fields()
        speed = f["sound_speed"] + np.linalg.norm(f["velocity"], axis=1)
        k = int(np.argmin(f["h"] / np.maximum(speed, 1e-300)))
        return PhysicsError(
            f"time step collapsed to {dt:.3g} s at step {self.steps}, t={self.t:.6g} s: particle {k} at "
            f"x={f['x'][k].tolist()} has h {f['h'][k]:.3g} m, speed c+|u| {speed[k]:.3g} m/s, "
            f"density {f['density'][k]:.6g}")

    def state(self) -> dict[str, Any]:
        """Everything a checkpoint needs to continue bitwise: the conserved particle arrays in the
        fields' own dtype, time, step and pair counters."""
        return {"arrays": self.ps.state(), "t": self.t, "steps": self.steps, "pairs": self.pairs,
                "pairs_per_step": self._pairs_per_step, "step_wall": self.step_wall}

    def load_state(self, st: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned (primitives are recomputed from the conserved state)."""
        self.ps.load_state(st["arrays"])
        self.scheme.primitives()
        self.t = float(st["t"])
        self.steps = int(st["steps"])
        self.pairs = int(st["pairs"])
        self._pairs_per_step = int(st["pairs_per_step"])
        self.step_wall = float(st.get("step_wall", 0.0))

    def advance_to(self, t_end: float) -> None:
        """Step until t == t_end (the last step is shortened to land on it)."""
        max_steps = self.cfg["time"]["max_steps"]
        while self.t < t_end * (1 - 1e-12):
            dt = self.dt()
            if dt <= 1e-12 * max(self.cfg["time"]["end"], 1e-30):
                raise self._collapse(dt)
            dt = min(dt, t_end - self.t)
            if t_end - self.t - dt < 1e-3 * dt:
                dt = t_end - self.t
            t0 = time.perf_counter()
            try:
                self.scheme.step(dt)
            except PhysicsError as exc:  # e.g. the neighbour search: say where in the run
                raise PhysicsError(f"at step {self.steps + 1}, t={self.t:.6g} s: {exc}") from exc
            self.steps += 1
            if self.steps % 16 == 1:  # pair count changes slowly; sampling it is cheap
                self._pairs_per_step = self.nl.pairs()
            self.pairs += self._pairs_per_step
            self.t = t_end if t_end - self.t - dt <= 0 else self.t + dt
            self.step_wall += time.perf_counter() - t0
            if self.progress is not None:
                self.progress.update(self.t, self.steps)
            if self.on_step is not None:
                self.on_step(self)
            if self.steps >= max_steps:
                raise PhysicsError(f"time.max_steps={max_steps} reached at step {self.steps}, t={self.t:.6g} s")
        backend.sync()

    def fields(self) -> dict[str, np.ndarray]:
        return self.ps.fields()
