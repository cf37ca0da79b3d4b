"""One scene on the current Taichi backend: particles, neighbour list, scheme and integrator wired
together, advanced through time.

``Simulation(cfg)`` allocates (Taichi must already be started by :func:`laserdrop.backend.init`);
:meth:`Simulation.advance_to` steps with the stable time step, the last step shortened to land on
the target time exactly, and checks every step with the watchdog (:mod:`laserdrop.sph.checks`).

With ``domain.symmetry`` only the kept part of the scene's set-up is simulated (x_k > 0 for every
mirror axis, :func:`laserdrop.scenes.symmetry.keep`), with mirror ghosts on the device
(:mod:`laserdrop.sph.mirror`); :meth:`Simulation.fields` gives the whole body (the kept part
mirrored), so every output sees what a full run would give.  When the ghosts outgrow their slots
the particle set is rebuilt with more room and the step is done again.

With ``domain.geometry = "axisymmetric"`` the scene's set-up is the (r, z) half-plane of a body of
revolution, simulated in 2D rings (:mod:`laserdrop.sph.axisymmetric`) with mirror ghosts at the axis;
:meth:`Simulation.fields` gives the rings as 3D fields of the meridional plane y = 0
(:func:`laserdrop.scenes.axisymmetric.embed`).

One host read per step: the mirror ghosts and the neighbour list of a state are built on the device
(:meth:`Simulation.prepare`) before its stable step is asked for, and the step's report
(:meth:`laserdrop.sph.integrator.Integrator.stable_dt`) brings the stable step, the first invalid
particle, the energy, the pair count, the neighbour list's status and the ghosts wanted in one read;
:meth:`Simulation.step` then raises what the status says (or grows the ghost slots and builds again)
before it changes anything.  :attr:`Simulation.host_reads_per_step` counts the reads
(:func:`laserdrop.backend.read`) of the time loop.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import backend
from ..errors import PhysicsError
from ..scenes import SCENES, symmetry
from ..scenes import axisymmetric as rz
from ..sph import kernels
from ..sph.checks import check_energy, check_step
from ..sph.eos import Tait
from ..sph.eos_funcs import TaitFuncs
from ..sph.integrator import Integrator
from ..sph.mirror import GhostOverflow, Mirror, capacity_for
from ..sph.neighbors import NeighborList
from ..sph.particles import ParticleSet
from ..sph.scheme import SPHALE
from ..sph.transport import Transport

# expected neighbours within 2 h (h = h_factor dx), times a margin for compression
_BALL = {1: lambda r: 2 * r, 2: lambda r: math.pi * r * r, 3: lambda r: 4 / 3 * math.pi * r**3}


def default_max_neighbors(dim: int, h_factor: float) -> int:
    """Neighbour-list width: 2.5x the neighbours of an unstrained lattice, at least 8."""
    return max(8, int(math.ceil(2.5 * _BALL[dim](2.0 * h_factor))) + 4)


class Simulation:
    """One scene on the current Taichi backend."""

    def __init__(self, cfg: dict[str, Any]):
        self.cfg = cfg
        self.backend = backend.current()
        self.eos = Tait.from_config(cfg["eos"])
        self.scene = SCENES[cfg["scene"]](cfg, self.eos)
        self.axisymmetric = rz.is_axisymmetric(cfg)
        self.planes = symmetry.axes_of(cfg)  # the body's own mirror planes (axis indices)
        if self.axisymmetric:  # the axis r = 0 is a mirror plane of the (r, z) half-plane too
            self.axes = (0, *self.planes)
            self.dim = dim = 2
        else:
            self.axes = self.planes
            self.dim = dim = cfg["dim"]
        init = symmetry.keep(self.scene.initial_state(), self.axes)
        self.initial = symmetry.unfold_initial(init, self.planes)  # of the whole body, as the frames are
        sch = cfg["scheme"]
        self.ps = None
        size = rz.ring_area(init.volumes, init.positions[:, 0]) if self.axisymmetric else init.volumes
        h = sch["h_factor"] * size ** (1.0 / dim)
        ghosts = capacity_for(init.positions, self.axes, 2.0 * float(h.max())) if self.axes else 0
        self._allocate(init.positions.shape[0], ghosts)
        self.ps.set_state(init.positions, init.volumes, init.density, init.velocity, h)
        self.scheme.primitives()
        self._report()
        self.energy0 = self.integrator.energy()  # the lowest total energy so far: it may only fall (watchdog)
        self.energy_scale = float((init.volumes * init.density).sum() * self.eos.c0**2)
        self.t = 0.0
        self.steps = 0
        self.pairs = 0  # pair interactions evaluated (sum of neighbour counts over steps)
        self.step_wall = 0.0  # wall time inside steps [s]
        self._pairs_per_step = 0
        self._loop_reads = self._loop_steps = 0  # host reads and steps of the time loop

    def _allocate(self, n: int, ghosts: int) -> None:
        """The Taichi objects for ``n`` particles and ``ghosts`` mirror-ghost slots (the state of a
        previous allocation is carried over)."""
        cfg, dim, sch = self.cfg, self.dim, self.cfg["scheme"]
        old = self.ps.state() if self.ps is not None else None
        self.ps = ParticleSet(dim, n, n + ghosts, axisymmetric=self.axisymmetric)
        self.nl = NeighborList(dim, n + ghosts, sch["max_neighbors"] or default_max_neighbors(dim, sch["h_factor"]),
                               rows=n)
        self.mirror = Mirror(self.ps, self.axes) if self.axes else None
        eos = TaitFuncs(self.eos)
        self.transport = Transport(self.ps, eos, self.nl, sch["shift"], sch["shift_xsph"], sch["volume_rate"],
                                   sch["void_wall_clip"])
        self.scheme = SPHALE(self.ps, eos, kernels.make(sch["kernel"], dim), self.nl, sch["riemann"],
                             sch["limiter"], sch["order"], self.transport, self.mirror)
        self.integrator = Integrator(self.ps, eos, cfg["time"]["cfl"], sch["smoothing"], sch["h_factor"],
                                     (sch["h_min_ratio"], sch["h_max_ratio"]), self.transport, self.nl, self.mirror)
        self._prepared = self._reported = False  # ghosts and neighbours of the state built / its report read
        if old is not None:
            self.ps.load_state(old)
            self.scheme.primitives()

    @property
    def n(self) -> int:
        """Particles simulated (the kept part with mirror planes)."""
        return self.ps.n

    @property
    def n_body(self) -> int:
        """Particles of the whole body (the kept part times its images; axisymmetric: rings)."""
        return self.ps.n * 2 ** len(self.planes)

    @property
    def host_reads_per_step(self) -> float:
        """Device-to-host reads per step of the time loop (:func:`laserdrop.backend.read`), measured."""
        return self._loop_reads / self._loop_steps if self._loop_steps else float("nan")

    def prepare(self) -> None:
        """Mirror ghosts and the neighbour list of the current state, on the device (no host read)."""
        ps = self.ps
        if self.mirror is not None:
            self.mirror.launch()
            self.nl.launch(ps.x, ps.support, ps.n, ps.n, self.mirror.wanted, self.mirror.capacity)
        else:
            self.nl.launch(ps.x, ps.support, ps.n, ps.n)
        self._prepared, self._reported = True, False

    def _report(self) -> tuple[float, int]:
        """The report of the current state (its ghosts and neighbours built first): one host read."""
        if not self._prepared:
            self.prepare()
        out = self.integrator.stable_dt()
        self._reported = True
        return out

    def stable_dt(self) -> float:
        """The stable time step [s] of the current state; the watchdog raises PhysicsError on a bad state."""
        dt, bad = self._report()
        check_step(self.ps, dt, bad, self.steps, self.t, self.cfg["time"]["end"])
        energy = self.integrator.energy()
        check_energy(self.ps, energy, self.energy0, self.energy_scale, self.steps, self.t)
        self.energy0 = min(self.energy0, energy)  # the lowest total energy so far
        return dt

    def step(self, dt: float) -> None:
        """One step of ``dt`` [s]: (mirror ghosts,) neighbours, gradients, fluxes, update.  The ghosts and
        the neighbour list come from :meth:`prepare`, their status from the report of the state (read
        here only if :meth:`stable_dt` has not read it)."""
        if not (self._prepared and self._reported):
            self._report()
        rep = self.integrator.last
        if self.mirror is not None and rep["ghosts"] > self.mirror.capacity:
            # nothing has been updated yet: more room, and the ghosts and neighbours again
            self._allocate(self.ps.n, int(1.5 * rep["ghosts"]) + 64)
            self._report()
            rep = self.integrator.last
            if rep["ghosts"] > self.mirror.capacity:
                raise GhostOverflow(rep["ghosts"], self.mirror.capacity)
        if self.mirror is not None:
            self.mirror.count = rep["ghosts"]
        self.nl.check(rep["neighbors"])
        self._pairs_per_step = rep["pairs"]
        self.scheme.passes(dt)
        self.integrator.update(dt)
        self._prepared = self._reported = False

    def state(self) -> dict[str, Any]:
        """Everything a checkpoint needs to continue bitwise: the conserved particle arrays in the
        fields' own dtype, time, step and pair counters (JSON-able besides the arrays)."""
        return {"arrays": self.ps.state(), "t": self.t, "steps": self.steps, "pairs": self.pairs,
                "pairs_per_step": self._pairs_per_step, "step_wall": self.step_wall, "energy0": self.energy0}

    def load_state(self, st: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned (primitives are recomputed from the conserved state)."""
        self.ps.load_state(st["arrays"])
        self.scheme.primitives()
        self._prepared = self._reported = False
        self.t = float(st["t"])
        self.steps = int(st["steps"])
        self.pairs = int(st["pairs"])
        self._pairs_per_step = int(st["pairs_per_step"])
        self.step_wall = float(st.get("step_wall", 0.0))
        self.energy0 = float(st.get("energy0", self.energy0))

    def advance_to(self, t_end: float, on_step: Callable[[Simulation], None] | None = None) -> None:
        """Step until t == t_end (the last step is shortened to land on it); ``on_step(sim)`` after each."""
        while self.t < t_end * (1 - 1e-12):
            reads = backend.host_reads()
            dt = min(self.stable_dt(), t_end - self.t)
            if t_end - self.t - dt < 1e-3 * dt:
                dt = t_end - self.t
            self._advance(dt, on_step, t_end=t_end, reads=reads)
        backend.sync()

    def advance_steps(self, n: int, on_step: Callable[[Simulation], None] | None = None) -> None:
        """``n`` steps of the stable time step."""
        for _ in range(n):
            reads = backend.host_reads()
            self._advance(self.stable_dt(), on_step, reads=reads)
        backend.sync()

    def _advance(self, dt: float, on_step, t_end: float | None = None, reads: int | None = None) -> None:
        """One step of the time loop; ``reads``: the host read count before its stable step was asked for."""
        t0 = time.perf_counter()
        try:
            self.step(dt)
        except PhysicsError as exc:  # e.g. the neighbour search: say where in the run
            raise PhysicsError(f"at step {self.steps + 1}, t={self.t:.6g} s: {exc}") from exc
        if reads is not None:
            self._loop_reads += backend.host_reads() - reads
            self._loop_steps += 1
        self.steps += 1
        self.pairs += self._pairs_per_step
        self.t = t_end if t_end is not None and t_end - self.t - dt <= 0 else self.t + dt
        self.step_wall += time.perf_counter() - t0
        if on_step is not None:
            on_step(self)
        max_steps = self.cfg["time"]["max_steps"]
        if self.steps >= max_steps:
            raise PhysicsError(f"time.max_steps={max_steps} reached at step {self.steps}, t={self.t:.6g} s")

    def fields(self, whole: bool = True) -> dict[str, np.ndarray]:
        """Output arrays of the current state (float64), see ParticleSet.fields; with mirror planes those
        of the whole body (``whole``) or of the kept part."""
        f = self.ps.fields()
        if whole:
            f = symmetry.unfold(f, self.planes, self.dim)
        return rz.embed(f) if self.axisymmetric else f
