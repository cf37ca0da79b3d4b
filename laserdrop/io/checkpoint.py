"""Checkpoints: everything needed to continue a run exactly where it stopped.

A checkpoint is one ``.npz`` file in ``<run dir>/checkpoints/``, named after its step
(``checkpoint_000001234.npz``), written atomically (temporary name, fsync, then ``os.replace``):

* the conserved particle arrays ``x, w, m, mom, h, h0`` in the fields' own dtype (float32 in f32
  runs), so a resumed run continues bitwise;
* ``meta`` (JSON): time, step and pair counters, the next output frame, the conservation totals at
  t = 0, wall time used so far, the resolved scene, arch, precision, threads, the laserdrop version,
  and the JSON data the scene and the run's outputs return from their ``state()`` methods (timeline
  rows, PVD entries, image lists, locked colour ranges, ...), given back to their ``load_state()``.

No pickle: a checkpoint holds arrays and JSON only.

:func:`compatible` refuses a resume whose scene, arch or precision differ from the checkpoint's.
"""

from __future__ import annotations

import json
import os
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..config.schema import fmt
from ..errors import BackendError, ConfigError, OutputError
from .atomic import atomic_path

FORMAT = 2
FOLDER = "checkpoints"
_NAME = re.compile(r"^checkpoint_(\d+)\.npz$")

# Keys that may differ between a checkpoint and the resumed run (they do not change the physics).
RESUME_FREE = ("checkpoint.", "output.dir", "output.render", "output.background", "render.live", "render.animations",
               "time.max_steps", "time.cfl")
@dataclass
class Checkpoint:
    path: Path
    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]

    @property
    def steps(self) -> int:
        return int(self.meta["steps"])

    @property
    def t(self) -> float:
        return float(self.meta["t"])


def folder(run_dir: Path) -> Path:
    return Path(run_dir) / FOLDER


def list_checkpoints(run_dir: Path) -> list[Path]:
    """Checkpoint files of a run, oldest (lowest step) first."""
    d = folder(run_dir)
    if not d.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in d.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


# ---- write ------------------------------------------------------------------------------------------

def save(run_dir: Path, arrays: Mapping[str, np.ndarray], meta: dict[str, Any], keep: int = 2) -> Path:
    """Write the conserved ``arrays`` and the JSON ``meta`` (must hold ``steps``) atomically as a checkpoint;
    keep the newest ``keep`` checkpoints.  ``meta`` gets ``format``, ``laserdrop`` and ``written`` added."""
    meta = {"format": FORMAT, "laserdrop": __version__, "written": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **meta}
    d = folder(run_dir)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"checkpoint_{int(meta['steps']):09d}.npz"
    payload = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    payload["meta"] = np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **payload)
            fh.flush()
            os.fsync(fh.fileno())
    for old in list_checkpoints(run_dir)[:-keep]:
        if old != path:
            old.unlink(missing_ok=True)
    return path


# ---- read -------------------------------------------------------------------------------------------

def load(path: Path) -> Checkpoint:
    """Read one checkpoint file (OutputError if it is damaged or not a laserdrop checkpoint)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.array(z[k]) for k in z.files if k != "meta"}
            meta = json.loads(bytes(z["meta"]).decode("utf-8"))
    except Exception as exc:  # zip, json, missing key: all "damaged"
        raise OutputError(f"checkpoint {str(path)!r} cannot be read ({type(exc).__name__}: {exc})") from None
    if meta.get("format") != FORMAT:
        raise OutputError(f"checkpoint {str(path)!r} has format {meta.get('format')!r}; this laserdrop "
                          f"reads format {FORMAT}")
    return Checkpoint(Path(path), meta, arrays)


def latest(run_dir: Path, warn=None) -> Checkpoint:
    """The newest readable checkpoint of a run (older ones are tried if the newest is damaged)."""
    paths = list_checkpoints(run_dir)
    if not paths:
        raise OutputError(f"run directory {str(run_dir)!r} has no checkpoint to resume from; checkpoints "
                          f"are written every checkpoint.every_steps steps / checkpoint.every_minutes minutes "
                          f"and on Ctrl-C or SIGTERM (use --overwrite to start again)")
    errors = []
    for p in reversed(paths):
        try:
            return load(p)
        except OutputError as exc:
            errors.append(str(exc))
            if warn is not None:
                warn(f"{exc}; trying an older checkpoint")
    raise OutputError(f"no readable checkpoint in {str(folder(run_dir))!r}: {errors[0]}")


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[prefix + k] = v
    return out


def _free(key: str) -> bool:
    return any(key == f or (f.endswith(".") and key.startswith(f)) for f in RESUME_FREE)


def differences(old: dict[str, Any], new: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """(key, checkpoint value, new value) for every key that differs and must not."""
    a, b = _flat(old), _flat(new)
    out = []
    for k in sorted(set(a) | set(b)):
        if _free(k):
            continue
        va, vb = a.get(k, "<absent>"), b.get(k, "<absent>")
        if isinstance(va, list):
            va = [float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x for x in va]
        if isinstance(vb, list):
            vb = [float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x for x in vb]
        if va != vb:
            out.append((k, va, vb))
    return out


def free_changes(old: dict[str, Any], new: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """Keys that may change on resume and did (written to run.log)."""
    a, b = _flat(old), _flat(new)
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if _free(k) and a.get(k) != b.get(k)]


def compatible(ck: Checkpoint, cfg: dict[str, Any], arch: str, precision: str) -> None:
    """Refuse to resume with another scene, arch or precision (one clear line each)."""
    m = ck.meta
    if (m["arch"], m["precision"]) != (arch, precision):
        raise BackendError(f"cannot resume: the checkpoint at step {ck.steps} was written with --arch {m['arch']} "
                           f"--precision {m['precision']}, not --arch {arch} --precision {precision}; "
                           f"resume with the same arch and precision")
    diff = differences(m["cfg"], cfg)
    if diff:
        shown = "; ".join(f"{k} = {fmt(a)} in the checkpoint, {fmt(b)} now" for k, a, b in diff[:3])
        more = f" (and {len(diff) - 3} more)" if len(diff) > 3 else ""
        raise ConfigError(f"cannot resume: the scene differs from the checkpoint's: {shown}{more}; resume with "
                          f"the same scene file and --set options, or use --overwrite to start again")
    if "w" not in ck.arrays or m.get("particles") not in (None, int(ck.arrays["w"].shape[0])):
        raise OutputError(f"checkpoint {str(ck.path)!r} is inconsistent (particle count)")
