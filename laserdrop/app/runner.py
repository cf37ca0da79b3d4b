"""A whole run: run directory, the frames and outputs, ``summary.json``, ``run.log``, checkpoints and
resume.

:class:`Run` builds the simulation, calls its outputs (:mod:`laserdrop.app.outputs`) at every frame
and step (the frame outputs in a worker process with ``output.background``:
:mod:`laserdrop.app.output_worker`; a checkpoint waits for the frames before it), and owns the
checkpoints.  Nothing already on disk is lost:

* a non-empty run directory is refused unless ``overwrite`` or ``resume`` (:mod:`laserdrop.io.rundir`);
* every file is written atomically;
* ``run.log`` records the command, versions, backend, machine, every warning, every checkpoint and
  how the run ended; a resumed run appends to it;
* a checkpoint (:mod:`laserdrop.io.checkpoint`) is written every ``checkpoint.every_steps`` steps and
  every ``checkpoint.every_minutes`` minutes, when ``time.max_steps`` is reached, and on SIGINT /
  SIGTERM, after which :class:`Interrupted` is raised (the CLI exits 130 / 143);
* the watchdog stops on NaN, infinity, non-positive density or a collapsing time step; frames and
  checkpoints are only written from a state it has checked, so what is kept is good.  Checkpoints
  are removed when a run completes.
"""

from __future__ import annotations

import os
import platform
import resource
import shutil
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__, backend
from ..analysis.conservation import drift, totals
from ..config.load import dumps
from ..errors import OutputError, PhysicsError
from ..io import checkpoint
from ..io.atomic import atomic_write_text
from ..io.rundir import clear, kept, prepare_run_dir
from ..io.runlog import LOG, RunLog, capture_warnings, package_version
from ..io.tables import write_json
from ..scenes.base import output_times
from .output_worker import run_outputs
from .outputs import Output, states_of
from .simulation import Simulation


class Interrupted(Exception):
    """The run stopped on SIGINT / SIGTERM; a checkpoint was written (``checkpoint`` is its path)."""

    def __init__(self, signum: int, t: float | None, steps: int | None, checkpoint: Path | None,
                 started: bool = True):
        self.signum, self.t, self.steps, self.checkpoint = signum, t, steps, checkpoint
        self.started = started  # False: stopped before the run directory was touched
        name = signal.Signals(signum).name
        where = f" at t={t:.6g} s, step {steps}" if t is not None else ""
        super().__init__(f"interrupted by {name}{where}" if started else
                         f"interrupted by {name} before the run started; nothing was written")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class Stop:
    """SIGINT / SIGTERM set a flag the step loop checks; a second signal stops at once."""

    def __init__(self):
        self.signum = 0
        self.saved: dict[int, Any] = {}

    def _handler(self, signum, frame):
        if self.signum:
            raise Interrupted(signum, None, None, None)
        self.signum = signum

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self.saved[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc):
        for s, h in self.saved.items():
            signal.signal(s, h)
        return False


def run(cfg: dict[str, Any], run_dir: Path, overwrite: bool = False, quiet: bool = False,
        command: str = "", resume: bool = False) -> dict[str, Any]:
    """Run a resolved scene into ``run_dir`` (or continue it with ``resume``); returns the summary dict.

    Raises :class:`Interrupted` after a checkpoint on SIGINT / SIGTERM, and PhysicsError (watchdog),
    ConfigError / BackendError / OutputError (a resume that does not fit the checkpoint).
    """
    run_dir = Path(run_dir)
    log = RunLog()
    with Stop() as stop:
        prepare_run_dir(run_dir, overwrite, resume)
        r = Run(cfg, run_dir, log, stop, quiet=quiet, command=command)
        try:
            with capture_warnings(log):
                return r.execute(resume)
        except Interrupted as exc:
            if log.path is not None:
                log.write(f"stopped: {exc}; " + (f"checkpoint {exc.checkpoint}" if exc.checkpoint else
                                                 "no new checkpoint"))
            raise
        except BaseException as exc:
            if log.path is not None:
                log.write(f"error: {type(exc).__name__}: {exc}")
            raise
        finally:
            for o in r.outputs:
                o.close()


class Run:
    """One run of a resolved scene into a run directory: the loop over output frames with callbacks."""

    def __init__(self, cfg: dict[str, Any], run_dir: Path, log: RunLog, stop: Stop, quiet: bool = False,
                 command: str = ""):
        self.cfg, self.dir, self.log, self.stop, self.command = cfg, Path(run_dir), log, stop, command
        self.times = output_times(cfg)
        self.outputs: list[Output] = run_outputs(cfg, quiet)
        self.ck = {"every_steps": 0, "every_minutes": 10.0, "keep": 2, **cfg.get("checkpoint", {})}
        self.sim: Simulation | None = None
        self.next_index = 0
        self.tot0: dict[str, Any] | None = None
        self.wall_before = 0.0
        self.resumes: list[int] = []
        self.last_checkpoint = time.monotonic()
        self.frame_wall = 0.0

    # ---- set-up -------------------------------------------------------------------------------
    def execute(self, resume: bool) -> dict[str, Any]:
        """Build, run every remaining frame, finish; returns the summary."""
        self.wall0 = time.perf_counter()
        ck = None
        b = backend.current()
        if resume:  # refuse a mismatch before compiling anything
            ck = checkpoint.latest(self.dir, warn=self.log.warning)
            checkpoint.compatible(ck, self.cfg, b.arch, b.precision)
        self.sim = Simulation(self.cfg)
        self.setup_wall = time.perf_counter() - self.wall0
        if self.stop.signum:  # Ctrl-C while the kernels compiled: stop before touching the run directory
            raise Interrupted(self.stop.signum, None, None, None, started=False)
        if ck is not None:
            self._restore(ck)
        else:
            clear(self.dir)
            self.log.open(self.dir / LOG)
            self._header("new run")
        atomic_write_text(self.dir / "scene.toml", dumps(self.cfg))
        for o in self.outputs:
            o.start(self)
        try:
            self._loop()
        except PhysicsError as exc:
            try:
                states_of(self.outputs)  # the frames a background worker still holds are written first
            except Exception as worker:  # noqa: BLE001 - the physics error is the one to report
                self.log.warning(f"the frame outputs failed too: {worker}")
            raise PhysicsError(f"{exc}; {kept(self.dir, self.next_index)}") from exc
        return self._finish()

    def _restore(self, ck: checkpoint.Checkpoint) -> None:
        """Continue from a checkpoint: particle state, counters and every output's state."""
        m = ck.meta
        if ck.arrays["w"].shape[0] != self.sim.n:
            raise OutputError(f"cannot resume: the checkpoint holds {ck.arrays['w'].shape[0]} particles but the "
                              f"scene now has {self.sim.n} (written by laserdrop {m.get('laserdrop')}, this is "
                              f"{__version__})")
        self.sim.load_state({"arrays": ck.arrays, **m})
        self.sim.scene.load_state(m.get("scene_state", {}))
        for o in self.outputs:
            o.load_states(m.get("outputs", {}))
        self.next_index, self.tot0 = int(m["next_index"]), m["tot0"]
        self.wall_before = float(m["wall_time"])
        self.resumes = [*m.get("resumes", []), self.sim.steps]
        self.log.open(self.dir / LOG)
        self._header(f"resume from {ck.path.name} (step {self.sim.steps}, t={self.sim.t:.6g} s, "
                     f"next frame {self.next_index})")
        b = backend.current()
        if m.get("laserdrop") != __version__:
            self.log.warning(f"the checkpoint was written by laserdrop {m.get('laserdrop')}, this is {__version__}")
        if m.get("threads") != b.threads:
            self.log.warning(f"threads differ from the checkpoint's ({m.get('threads') or 'all cores'} -> "
                             f"{b.threads or 'all cores'}): the result agrees to round-off, not bitwise")
        for k, old, new in checkpoint.free_changes(m["cfg"], self.cfg):
            self.log.write(f"changed on resume: {k} = {old!r} -> {new!r}")

    def _layout(self) -> str:
        """What is simulated of the body, for the log: the kept part of its mirror planes, or its rings (an
        axisymmetric run, where ``domain.symmetry`` names only z = 0: x = 0 and y = 0 hold by themselves)."""
        sim = self.sim
        names = ("r", "z") if sim.axisymmetric else ("x", "y", "z")
        planes = ", ".join(f"{names[a]} = 0" for a in sim.planes)
        parts = (["rings of the (r, z) half-plane"] if sim.axisymmetric else []) + (
            [f"simulated: {sim.n}, mirror plane{'s' if len(sim.planes) > 1 else ''} {planes}"] if sim.planes else [])
        return f" ({'; '.join(parts)})" if parts else ""

    def _header(self, how: str) -> None:
        b, log, cfg = backend.current(), self.log, self.cfg
        log.write(f"==== laserdrop run: {how}")
        log.write(f"command: {self.command or ' '.join(sys.argv)}")
        log.write(f"versions: laserdrop {__version__}, taichi {package_version('taichi')}, numpy {np.__version__}, "
                  f"python {platform.python_version()}")
        log.write(f"backend: arch {b.arch} (taichi {b.taichi_arch}), precision {b.precision}, "
                  f"threads {b.threads if b.threads else 'all cores'}")
        log.write(f"machine: {platform.node()}, {platform.platform()}, "
                  f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
        log.write(f"scene: {cfg['scene']} {cfg.get('title', '')!r}, {self.sim.n_body} particles{self._layout()}, "
                  f"end {cfg['time']['end']:g} s")
        for note in self.sim.scene.notes:
            log.warning(f"scene note: {note}")
        if cfg["time"]["cfl"] > 1.0:
            log.warning(f"time.cfl = {cfg['time']['cfl']:g} > 1: the explicit scheme is unstable; the watchdog "
                        "is expected to stop the run")

    # ---- the loop -----------------------------------------------------------------------------
    def _loop(self) -> None:
        if self.next_index == 0:
            f = self.sim.fields()
            self.tot0 = totals(f["mass"], f["velocity"], f.get("momentum_body"))
            self._frame(0)
            self._check_stop()
        for k in range(self.next_index, len(self.times) + 1):
            self.sim.advance_to(self.times[k - 1], on_step=self._on_step)
            self._frame(k)
            if k < len(self.times):
                self._check_stop()

    def _frame(self, index: int) -> None:
        self.sim.stable_dt()  # the watchdog: frames only of a valid state
        fields = self.sim.fields()
        t0 = time.perf_counter()
        for o in self.outputs:
            o.frame(self, index, self.sim.t, fields)
        self.frame_wall += time.perf_counter() - t0
        self.next_index = index + 1

    def _on_step(self, sim: Simulation) -> None:
        for o in self.outputs:
            o.step(self)
        self._check_stop()
        every, minutes = self.ck["every_steps"], self.ck["every_minutes"]
        if every and sim.steps % every == 0:
            self.checkpoint("every_steps")
        elif minutes and time.monotonic() - self.last_checkpoint >= 60 * minutes:
            self.checkpoint("every_minutes")
        elif sim.steps >= self.cfg["time"]["max_steps"]:  # the run stops here: keep its state
            self.checkpoint("time.max_steps")

    def _check_stop(self) -> None:
        if self.stop.signum:
            path = self.checkpoint(signal.Signals(self.stop.signum).name)
            raise Interrupted(self.stop.signum, self.sim.t, self.sim.steps, path)

    def elapsed(self) -> float:
        return self.wall_before + time.perf_counter() - self.wall0

    def checkpoint(self, reason: str) -> Path:
        """Write a checkpoint of the current (watchdog-checked) state and every output's state."""
        self.sim.stable_dt()  # the watchdog: never checkpoint an invalid state
        st = self.sim.state()
        b = backend.current()
        meta = {k: v for k, v in st.items() if k != "arrays"}
        meta.update({"next_index": self.next_index, "tot0": self.tot0, "wall_time": self.elapsed(),
                     "cfg": self.cfg, "arch": b.arch, "precision": b.precision, "threads": b.threads,
                     "particles": self.sim.n, "resumes": self.resumes, "scene_state": self.sim.scene.state(),
                     "outputs": states_of(self.outputs)})
        path = checkpoint.save(self.dir, st["arrays"], meta, keep=self.ck["keep"])
        self.last_checkpoint = time.monotonic()
        self.log.write(f"checkpoint ({reason}): step {self.sim.steps}, t={self.sim.t:.6g} s, "
                       f"{path.relative_to(self.dir)}")
        return path

    # ---- the end ------------------------------------------------------------------------------
    def _finish(self) -> dict[str, Any]:
        sim, b = self.sim, backend.current()
        end = sim.fields()
        tot1 = totals(end["mass"], end["velocity"], end.get("momentum_body"))
        d = drift(self.tot0, tot1)
        summary: dict[str, Any] = {
            "scene": self.cfg["scene"], "title": self.cfg.get("title", ""), "laserdrop": __version__,
            "command": self.command, "arch": b.arch, "taichi_arch": b.taichi_arch, "precision": b.precision,
            "threads": b.threads, "machine": platform.node(),
            "processor": platform.processor() or platform.machine(), "python": sys.version.split()[0],
            "particles": sim.n_body, "particles_simulated": sim.n,
            "symmetry": self.cfg.get("domain", {}).get("symmetry", []), "steps": sim.steps, "sim_time": sim.t,
            "frames": len(self.times) + 1, "host_reads_per_step": sim.host_reads_per_step,
            "wall_time": self.elapsed(), "setup_time": self.setup_wall, "step_time": sim.step_wall,
            "output_time": self.frame_wall, "peak_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "particle_steps_per_second": sim.n * sim.steps / max(sim.step_wall, 1e-12),
            "pair_interactions_per_second": sim.pairs / max(sim.step_wall, 1e-12),
            "resumed_at_steps": self.resumes, "warnings": self.log.warnings,
            "start": self.tot0, "end": tot1, "mass_drift_rel": d["mass"], "momentum_drift_rel": d["momentum"],
        }
        for o in self.outputs:
            summary.update(o.finish(self, end))
        summary["wall_time"] = self.elapsed()
        write_json(self.dir / "summary.json", summary)
        shutil.rmtree(checkpoint.folder(self.dir), ignore_errors=True)
        self.log.write(f"finished: {sim.steps} steps, t={sim.t:.6g} s, {len(self.times) + 1} frames, "
                       f"wall {summary['wall_time']:.1f} s")
        return summary


__all__ = ["Interrupted", "Run", "run"]
