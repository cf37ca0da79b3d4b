"""A whole run: run directory, frames (VTU + images), ``particles.pvd``, ``summary.json``.

Nothing already on disk is lost: a non-empty run directory is refused unless ``overwrite`` is given
(then it is replaced only after the scene has been built successfully), and every file is written
atomically (temporary name, then rename).
"""

from __future__ import annotations

import json
import platform
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__, backend, config
from .errors import OutputError
from .progress import Progress
from .simulation import Simulation, output_times
from .vtk_io import atomic_write_text, write_pvd, write_vtu


def prepare_run_dir(run_dir: Path, overwrite: bool) -> None:
    """Check (before any computation) that the run directory can be written."""
    if run_dir.exists() and not run_dir.is_dir():
        raise OutputError(f"run directory {str(run_dir)!r} exists and is not a directory")
    if run_dir.is_dir() and any(run_dir.iterdir()) and not overwrite:
        raise OutputError(f"run directory {str(run_dir)!r} is not empty; pass --overwrite to replace it "
                          "or --out to choose another")
    parent = run_dir if run_dir.is_dir() else run_dir.parent
    while not parent.exists():
        parent = parent.parent
    import os

    if not os.access(parent, os.W_OK):
        raise OutputError(f"run directory {str(run_dir)!r} is not writable")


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


def run(cfg: dict[str, Any], run_dir: Path, overwrite: bool = False, quiet: bool = False,
        command: str = "") -> dict[str, Any]:
    """Run a resolved scene into ``run_dir``; returns the summary dict."""
    run_dir = Path(run_dir)
    prepare_run_dir(run_dir, overwrite)
    wall0 = time.perf_counter()
    times = output_times(cfg)
    progress = Progress(cfg["time"]["end"], enabled=not quiet)
    sim = Simulation(cfg, progress=progress)
    setup_wall = time.perf_counter() - wall0
    _clear(run_dir)
    atomic_write_text(run_dir / "scene.toml", config.dumps(cfg))
    pvd: list[tuple[float, str]] = []
    start = sim.fields()
    tot0 = _totals(start)
    frame_wall = 0.0

    def output(index: int, fields: dict[str, np.ndarray]) -> None:
        nonlocal frame_wall
        t0 = time.perf_counter()
        if cfg["output"]["vtu"]:
            name = f"particles_{index:04d}.vtu"
            write_vtu(run_dir / name, fields["x"], point_data(fields, sim.initial.extra))
            pvd.append((sim.t, name))
            write_pvd(run_dir / "particles.pvd", pvd)
        sim.scene.frame(sim, index, sim.t, fields, run_dir)
        frame_wall += time.perf_counter() - t0

    output(0, start)
    for k, t_out in enumerate(times, start=1):
        sim.advance_to(t_out)
        output(k, sim.fields())
    progress.close()
    end = sim.fields()
    wall = time.perf_counter() - wall0
    b = backend.current()
    summary: dict[str, Any] = {
        "scene": cfg["scene"], "title": cfg.get("title", ""), "laserdrop": __version__,
        "command": command, "arch": b.arch, "taichi_arch": b.taichi_arch, "precision": b.precision,
        "threads": b.threads, "machine": platform.node(), "processor": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
        "particles": sim.n, "steps": sim.steps, "sim_time": sim.t, "frames": len(times) + 1,
        "wall_time": wall, "setup_time": setup_wall, "step_time": sim.step_wall, "output_time": frame_wall,
        "particle_steps_per_second": sim.n * sim.steps / max(sim.step_wall, 1e-12),
        "pair_interactions_per_second": sim.pairs / max(sim.step_wall, 1e-12),
        "start": tot0, "end": _totals(end),
    }
    summary["mass_drift_rel"] = abs(summary["end"]["mass"] - tot0["mass"]) / tot0["mass"]
    scale = max(tot0["momentum_scale"], summary["end"]["momentum_scale"], 1e-300)
    summary["momentum_drift_rel"] = float(np.max(np.abs(np.subtract(summary["end"]["momentum"],
                                                                    tot0["momentum"]))) / scale)
    summary.update(sim.scene.finish(sim, end, run_dir))
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def _totals(fields: dict[str, np.ndarray]) -> dict[str, Any]:
    from .scheme import totals

    return totals(fields)
