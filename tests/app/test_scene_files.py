"""Every bundled scene file runs as a user runs it: ``laserdrop run FILE`` in a fresh process, shrunk to
a few steps, ends with exit code 0, a summary.json and no traceback; the bundled ones run by name
from any folder; every sweep file of scenes/studies resolves all its variants (``--dry-run``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from laserdrop.config.load import PRESET_DIR, STUDY_DIR, bundled, load_file, scene_path

ROOT = Path(__file__).resolve().parents[2]
SCENE_FILES = sorted((ROOT / "scenes").glob("*.toml"))
STUDY_FILES = sorted((ROOT / "scenes" / "studies").glob("*.toml"))
# a few steps of each scene class (the time step is about 0.3-0.4 h / c: 4e-11 s for the droplet,
# 6e-11 s for the 2D implosion, 4e-10 s for the tube)
FEW_STEPS = {"shock_tube": 2e-9, "droplet": 1.5e-10, "implosion": 2.5e-10}


def _laserdrop(*argv: str, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "laserdrop", *argv], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=timeout)


def test_the_scene_files_are_the_bundled_ones():
    assert PRESET_DIR == (ROOT / "scenes").resolve() and STUDY_DIR == PRESET_DIR / "studies"
    assert sorted(bundled()) == [f.stem for f in SCENE_FILES] and len(SCENE_FILES) >= 3
    assert sorted(bundled(STUDY_DIR)) == [f.stem for f in STUDY_FILES]
    assert scene_path("droplet") == PRESET_DIR / "droplet.toml"
    assert scene_path("cutoff", STUDY_DIR) == STUDY_DIR / "cutoff.toml"
    assert scene_path("droplet.toml") == Path("droplet.toml")  # a file name is a path, not a name
    assert scene_path("no_such_scene") == Path("no_such_scene")


@pytest.mark.parametrize("path", SCENE_FILES, ids=[f.name for f in SCENE_FILES])
def test_every_scene_file_runs_from_the_command_line(path, tmp_path):
    scene = load_file(path)["scene"]
    out = tmp_path / "run"
    by_name = path.stem  # from a folder without scenes/: the bundled file by its name
    r = _laserdrop("run", by_name, "--out", str(out), "--no-render", "--quiet", "--set", f"time.end={FEW_STEPS[scene]}",
                   "--set", "output.frames=1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr and "Error" not in r.stderr, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] >= 2 and summary["particles"] > 0
    assert "laserdrop: done:" in r.stdout
    if "errors" in summary:  # the scene's own error table is printed, whatever its names
        assert "laserdrop: errors against the scene's reference:" in r.stdout
    assert (out / "scene.toml").is_file() and (out / "timeline.csv").is_file() and (out / "particles.pvd").is_file()


@pytest.mark.parametrize("path", STUDY_FILES, ids=[f.name for f in STUDY_FILES])
def test_every_study_resolves_its_variants(path, tmp_path):
    r = _laserdrop("sweep", path.stem, "--dry-run", "--out", str(tmp_path / "sweep"), cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "sweep").exists() or not any((tmp_path / "sweep").iterdir())  # nothing run
