"""A whole run: run directory, frames (VTU + images), ``particles.pvd``, ``summary.json``, ``run.log``,
checkpoints and resume.

Nothing already on disk is lost:

* a non-empty run directory is refused unless ``overwrite`` (replace it, only after the scene has been
  built successfully) or ``resume`` (continue it from its last checkpoint) is given;
* every file is written atomically (temporary name, then rename);
* ``run.log`` records the command, versions, backend, machine, every warning, every checkpoint and
  how the run ended; a resumed run appends to it;
* a checkpoint (``checkpoints/checkpoint_<step>.npz``, see :mod:`laserdrop.checkpoint`) is written
  every ``checkpoint.every_steps`` steps and every ``checkpoint.every_minutes`` minutes, and on
  SIGINT / SIGTERM, after which :class:`Interrupted` is raised (the CLI exits 130 / 143);
* the watchdog (:meth:`Simulation.dt`) stops on NaN, infinity, non-positive density or a collapsing
  time step; frames and checkpoints are only written from a state it has checked, so what is kept
  is good.  Checkpoints are removed when a run completes.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import platform
import shutil
import signal
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__, backend, checkpoint, config
from .errors import OutputError, PhysicsError
from .progress import Progress
from .simulation import Simulation, output_times
from .vtk_io import atomic_write_text, write_pvd, write_vtu

LOG = "run.log"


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


# ---- run directory ----------------------------------------------------------------------------------

def prepare_run_dir(run_dir: Path, overwrite: bool, resume: bool = False) -> None:
    """Check (before any computation) that the run directory may and can be written.

    Leaves no trace: a directory created to test writing is removed again.
    """
    run_dir = Path(run_dir)
    name = str(run_dir)
    if overwrite and resume:
        raise OutputError("--overwrite and --resume exclude each other: --overwrite replaces the run directory, "
                          "--resume continues it")
    if run_dir.exists() and not run_dir.is_dir():
        raise OutputError(f"run directory {name!r} exists and is not a directory")
    non_empty = run_dir.is_dir() and any(run_dir.iterdir())
    if resume:
        if not non_empty:
            raise OutputError(f"nothing to resume: run directory {name!r} does not exist or is empty; "
                              "start the run without --resume")
        if (run_dir / "summary.json").is_file():
            raise OutputError(f"nothing to resume: the run in {name!r} is complete (summary.json exists); "
                              "use --overwrite to run it again")
        if not checkpoint.list_checkpoints(run_dir):
            checkpoint.latest(run_dir)  # raises the "no checkpoint" error
    elif non_empty and not overwrite:
        hint = " or --resume to continue it" if checkpoint.list_checkpoints(run_dir) else ""
        raise OutputError(f"run directory {name!r} is not empty; pass --overwrite to replace it{hint}, "
                          "or --out to choose another")
    _probe_writable(run_dir)


def _probe_writable(run_dir: Path) -> None:
    """Create the directory (and parents), write and delete a file there, remove what was created."""
    created: list[Path] = []
    p = run_dir
    missing = []
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        raise OutputError(f"run directory {str(run_dir)!r} cannot be created: {str(p)!r} is a file")
    try:
        for d in reversed(missing):
            try:
                d.mkdir()
            except OSError as exc:
                raise OutputError(f"run directory {str(run_dir)!r} cannot be created: {exc.strerror or exc}") from None
            created.append(d)
        probe = run_dir / f".laserdrop-write-test-{os.getpid()}"
        with open(probe, "wb") as fh:
            fh.write(b"x")
        probe.unlink()
    except OSError as exc:
        raise OutputError(f"run directory {str(run_dir)!r} is not writable: {exc.strerror or exc}") from None
    finally:
        for d in reversed(created):
            with contextlib.suppress(OSError):
                d.rmdir()


def _clear(run_dir: Path) -> None:
    if run_dir.is_dir():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)


def point_data(fields: dict[str, np.ndarray], extra: dict[str, np.ndarray] | None) -> dict[str, np.ndarray]:
    """VTU point data: density, pressure, velocity (3-vector), volume, mass, h (+ scene tags)."""
    vel = fields["velocity"]
    v3 = np.zeros((vel.shape[0], 3))
    v3[:, : vel.shape[1]] = vel
    out = {"density": fields["density"], "pressure": fields["pressure"], "velocity": v3,
           "volume": fields["volume"], "mass": fields["mass"], "h": fields["h"]}
    out.update(extra or {})
    return out


# ---- run.log ----------------------------------------------------------------------------------------

class RunLog:
    """``run.log`` lines; held in memory until the run directory is ready, then appended."""

    def __init__(self):
        self.path: Path | None = None
        self.pending: list[str] = []
        self.warnings: list[str] = []

    def open(self, path: Path) -> None:
        self.path = Path(path)
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.writelines(self.pending)
        self.pending = []

    def write(self, text: str) -> None:
        line = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {text}\n"
        if self.path is None:
            self.pending.append(line)
            return
        with open(self.path, "a", encoding="utf-8") as fh:
            fh.write(line)

    def warning(self, text: str) -> None:
        self.warnings.append(text)
        self.write(f"warning: {text}")


class _LogHandler(logging.Handler):
    def __init__(self, log: RunLog):
        super().__init__(logging.WARNING)
        self.log = log

    def emit(self, record):
        with contextlib.suppress(Exception):
            self.log.warning(f"{record.name}: {record.getMessage()}")


@contextlib.contextmanager
def _capture_warnings(log: RunLog):
    """Python warnings and logging warnings go to run.log (and are still shown as usual)."""
    handler = _LogHandler(log)
    root = logging.getLogger()
    root.addHandler(handler)
    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            log.warning(f"{category.__name__}: {message} ({Path(filename).name}:{lineno})")
            shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        try:
            yield
        finally:
            root.removeHandler(handler)


def _version(pkg: str) -> str:
    try:
        from importlib.metadata import version

        return version(pkg)
    except Exception:  # pragma: no cover
        return "?"


def _header(log: RunLog, cfg: dict[str, Any], sim: Simulation, command: str, how: str) -> None:
    b = backend.current()
    log.write(f"==== laserdrop run: {how}")
    log.write(f"command: {command or ' '.join(sys.argv)}")
    log.write(f"versions: laserdrop {__version__}, taichi {_version('taichi')}, numpy {np.__version__}, "
              f"python {platform.python_version()}")
    log.write(f"backend: arch {b.arch} (taichi {b.taichi_arch}), precision {b.precision}, "
              f"threads {b.threads if b.threads else 'all cores'}")
    log.write(f"machine: {platform.node()}, {platform.platform()}, {platform.processor() or platform.machine()}, "
              f"{os.cpu_count()} cores")
    log.write(f"scene: {cfg['scene']} {cfg.get('title', '')!r}, {sim.n} particles, end {cfg['time']['end']:g} s")
    for note in getattr(sim.scene, "notes", None) or ():
        log.warning(f"scene note: {note}")


# ---- signals ----------------------------------------------------------------------------------------

class _Stop:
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


# ---- the run ----------------------------------------------------------------------------------------

def run(cfg: dict[str, Any], run_dir: Path, overwrite: bool = False, quiet: bool = False,
        command: str = "", resume: bool = False) -> dict[str, Any]:
    """Run a resolved scene into ``run_dir`` (or continue it with ``resume``); returns the summary dict.

    Raises :class:`Interrupted` after a checkpoint on SIGINT / SIGTERM, and PhysicsError (watchdog),
    ConfigError / BackendError / OutputError (a resume that does not fit the checkpoint).
    """
    run_dir = Path(run_dir)
    log = RunLog()
    with _Stop() as stop:
        prepare_run_dir(run_dir, overwrite, resume)
        try:
            with _capture_warnings(log):
                return _run(cfg, run_dir, quiet, command, resume, log, stop)
        except Interrupted as exc:
            if log.path is not None:
                log.write(f"stopped: {exc}; " + (f"checkpoint {exc.checkpoint}" if exc.checkpoint else
                                                 "no new checkpoint"))
            raise
        except BaseException as exc:
            if log.path is not None:
                log.write(f"error: {type(exc).__name__}: {exc}")
            raise


def _run(cfg, run_dir: Path, quiet: bool, command: str, resume: bool, log: RunLog, stop: _Stop) -> dict[str, Any]:
    wall0 = time.perf_counter()
    times = output_times(cfg)
    b = backend.current()
    ck = None
    if resume:  # refuse a mismatch before compiling anything
        ck = checkpoint.latest(run_dir, warn=log.warning)
        checkpoint.compatible(ck, cfg, b.arch, b.precision)
    ckcfg = {"every_steps": 0, "every_minutes": 10.0, "keep": 2, **cfg.get("checkpoint", {})}
    progress = Progress(cfg["time"]["end"], enabled=not quiet)
    sim = Simulation(cfg, progress=progress)
    setup_wall = time.perf_counter() - wall0
    if stop.signum:  # Ctrl-C while the kernels compiled: stop before touching the run directory
        raise Interrupted(stop.signum, None, None, None, started=False)
    if ck is not None and ck.arrays["w"].shape[0] != sim.n:
        raise OutputError(f"cannot resume: the checkpoint holds {ck.arrays['w'].shape[0]} particles but the scene "
                          f"now has {sim.n} (written by laserdrop {ck.meta.get('laserdrop')}, this is {__version__})")

    if ck is not None:
        sim.load_state({"arrays": ck.arrays, **ck.meta})
        vars(sim.scene).update(ck.scene)
        progress.resume(sim.t, sim.steps)
        pvd: list[tuple[float, str]] = [(float(t), str(n)) for t, n in ck.meta["pvd"]]
        next_index = int(ck.meta["next_index"])
        tot0 = ck.meta["tot0"]
        wall_before = float(ck.meta["wall_time"])
        resumes = [*ck.meta.get("resumes", []), sim.steps]
        log.open(run_dir / LOG)
        _header(log, cfg, sim, command, f"resume from {ck.path.name} (step {sim.steps}, t={sim.t:.6g} s, "
                                        f"next frame {next_index})")
        if ck.meta.get("laserdrop") != __version__:
            log.warning(f"the checkpoint was written by laserdrop {ck.meta.get('laserdrop')}, this is {__version__}")
        if ck.meta.get("threads") != b.threads:
            log.warning(f"threads differ from the checkpoint's ({ck.meta.get('threads') or 'all cores'} -> "
                        f"{b.threads or 'all cores'}): the result agrees to round-off, not bitwise")
        for k, old, new in checkpoint.free_changes(ck.meta["cfg"], cfg):
            log.write(f"changed on resume: {k} = {old!r} -> {new!r}")
        atomic_write_text(run_dir / "scene.toml", config.dumps(cfg))
        if cfg["output"]["vtu"]:
            write_pvd(run_dir / "particles.pvd", pvd)
    else:
        _clear(run_dir)
        log.open(run_dir / LOG)
        _header(log, cfg, sim, command, "new run")
        atomic_write_text(run_dir / "scene.toml", config.dumps(cfg))
        pvd, next_index, wall_before, resumes = [], 0, 0.0, []
        tot0 = None

    frame_wall = 0.0
    state = {"next_index": next_index, "last_ck_time": time.monotonic()}

    def elapsed() -> float:
        return wall_before + time.perf_counter() - wall0

    def write_checkpoint(reason: str) -> Path:
        sim.dt()  # the watchdog: never checkpoint an invalid state
        path = checkpoint.save(run_dir, sim, next_index=state["next_index"], pvd=pvd, tot0=tot0,
                               wall_time=elapsed(), keep=ckcfg["keep"], extra={"resumes": resumes})
        state["last_ck_time"] = time.monotonic()
        log.write(f"checkpoint ({reason}): step {sim.steps}, t={sim.t:.6g} s, {path.relative_to(run_dir)}")
        return path

    def check_stop() -> None:
        if stop.signum:
            path = write_checkpoint(signal.Signals(stop.signum).name)
            raise Interrupted(stop.signum, sim.t, sim.steps, path)

    def on_step(s: Simulation) -> None:
        check_stop()
        every, minutes = ckcfg["every_steps"], ckcfg["every_minutes"]
        if (every and s.steps % every == 0) or (minutes and time.monotonic() - state["last_ck_time"] >= 60 * minutes):
            write_checkpoint("every_steps" if every and s.steps % every == 0 else "every_minutes")
        elif s.steps >= cfg["time"]["max_steps"]:  # the run stops here: keep its state
            write_checkpoint("time.max_steps")

    def output(index: int) -> None:
        nonlocal frame_wall
        sim.dt()  # the watchdog: frames only of a valid state
        fields = sim.fields()
        t0 = time.perf_counter()
        if cfg["output"]["vtu"]:
            name = f"particles_{index:04d}.vtu"
            write_vtu(run_dir / name, fields["x"], point_data(fields, sim.initial.extra))
            pvd.append((sim.t, name))
            write_pvd(run_dir / "particles.pvd", pvd)
        sim.scene.frame(sim, index, sim.t, fields, run_dir)
        frame_wall += time.perf_counter() - t0
        state["next_index"] = index + 1

    sim.on_step = on_step
    try:
        if next_index == 0:
            tot0 = _totals(sim.fields())
            output(0)
            check_stop()
        for k in range(state["next_index"], len(times) + 1):
            sim.advance_to(times[k - 1])
            output(k)
            if k < len(times):
                check_stop()
    except PhysicsError as exc:
        raise PhysicsError(f"{exc}; {_kept(run_dir, state['next_index'])}") from exc
    finally:
        sim.on_step = None
        progress.close()

    end = sim.fields()
    wall = elapsed()
    summary: dict[str, Any] = {
        "scene": cfg["scene"], "title": cfg.get("title", ""), "laserdrop": __version__,
        "command": command, "arch": b.arch, "taichi_arch": b.taichi_arch, "precision": b.precision,
        "threads": b.threads, "machine": platform.node(), "processor": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
        "particles": sim.n, "steps": sim.steps, "sim_time": sim.t, "frames": len(times) + 1,
        "wall_time": wall, "setup_time": setup_wall, "step_time": sim.step_wall, "output_time": frame_wall,
        "particle_steps_per_second": sim.n * sim.steps / max(sim.step_wall, 1e-12),
        "pair_interactions_per_second": sim.pairs / max(sim.step_wall, 1e-12),
        "resumed_at_steps": resumes, "warnings": log.warnings,
        "start": tot0, "end": _totals(end),
    }
    summary["mass_drift_rel"] = abs(summary["end"]["mass"] - tot0["mass"]) / tot0["mass"]
    scale = max(tot0["momentum_scale"], summary["end"]["momentum_scale"], 1e-300)
    summary["momentum_drift_rel"] = float(np.max(np.abs(np.subtract(summary["end"]["momentum"],
                                                                    tot0["momentum"]))) / scale)
    summary.update(sim.scene.finish(sim, end, run_dir))
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    shutil.rmtree(checkpoint.folder(run_dir), ignore_errors=True)
    log.write(f"finished: {sim.steps} steps, t={sim.t:.6g} s, {len(times) + 1} frames, wall {wall:.1f} s")
    return summary


def _kept(run_dir: Path, next_index: int) -> str:
    """What a failed run leaves behind (for the error line)."""
    frames = f"frames 0-{next_index - 1}" if next_index > 1 else ("frame 0" if next_index == 1 else "no frames")
    cks = checkpoint.list_checkpoints(run_dir)
    if not cks:
        return f"kept in {str(run_dir)!r}: {frames}, no checkpoint"
    step = int(cks[-1].stem.split("_")[-1])
    return (f"kept in {str(run_dir)!r}: {frames} and the checkpoint at step {step} (continue from it with "
            f"--resume; time.cfl and time.max_steps may be changed for it)")


def _totals(fields: dict[str, np.ndarray]) -> dict[str, Any]:
    from .scheme import totals

    return totals(fields)


__all__ = ["Interrupted", "RunLog", "point_data", "prepare_run_dir", "run"]
