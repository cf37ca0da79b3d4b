"""Checkpoint and resume, SIGINT / SIGTERM, and the watchdog.

An interrupted-then-resumed shock tube equals an uninterrupted one: bitwise on cpu with one thread
(f64 and f32), within round-off with all threads; a real ``python -m laserdrop run`` is stopped with
SIGTERM and resumed; the watchdog stops a poisoned run naming step, time, particle and position and
keeps the last good checkpoint and frames.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app import cli, outputs
from laserdrop.app.progress import Progress
from laserdrop.app.runner import Interrupted, run
from laserdrop.app.simulation import Simulation
from laserdrop.errors import BackendError, ConfigError, OutputError, PhysicsError
from laserdrop.io import checkpoint
from laserdrop.io.vtk import read_pvd, read_vtu
from laserdrop.sph.integrator import Integrator

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(ROOT / "scenes" / "shock_tube.toml")
BASE = ["tube.particles=200", "time.end=60e-9", "output.frames=4", "output.render=false"]


def tube(extra=()):
    return scenes.resolve({"scene": "shock_tube"}, BASE + list(extra))


def signal_at(monkeypatch, *steps, sig=signal.SIGTERM):
    """Make the run send ``sig`` to this process after each of the given steps."""
    class P(Progress):
        def update(self, t, n):
            if n in steps:
                os.kill(os.getpid(), sig)
            super().update(t, n)

    monkeypatch.setattr(outputs, "Progress", P)


def frames(d: Path):
    pvd = read_pvd(d / "particles.pvd")
    return pvd, [read_vtu(d / name) for _, name in pvd]


def assert_same_run(a: Path, b: Path, rtol: float = 0.0) -> None:
    pvd_a, fa = frames(a)
    pvd_b, fb = frames(b)
    assert [n for _, n in pvd_a] == [n for _, n in pvd_b]
    assert np.allclose([t for t, _ in pvd_a], [t for t, _ in pvd_b], rtol=rtol, atol=0)
    for (xa, da), (xb, db) in zip(fa, fb):
        assert set(da) == set(db)
        for key, ref, got in [("x", xa, xb)] + [(k, da[k], db[k]) for k in da]:
            assert ref.dtype == got.dtype, key
            if rtol == 0:
                assert np.array_equal(ref, got), key
            else:
                np.testing.assert_allclose(got, ref, rtol=rtol, atol=rtol * np.abs(ref).max(), err_msg=key)
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sa["steps"] == sb["steps"] and sa["frames"] == sb["frames"]
    for k in ("start", "end"):
        ta, tb = sa[k], sb[k]
        if rtol == 0:
            assert ta == tb, k
        else:
            assert np.allclose(ta["mass"], tb["mass"], rtol=rtol)
            assert np.allclose(ta["momentum"], tb["momentum"], rtol=0, atol=rtol * max(ta["momentum_scale"], 1e-30))
    assert np.isclose(sa["sim_time"], sb["sim_time"], rtol=rtol, atol=0)
    assert sa["errors"] == sb["errors"] if rtol == 0 else np.isclose(sa["errors"]["l1_density"],
                                                                     sb["errors"]["l1_density"], rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_interrupted_twice_and_resumed_equals_uninterrupted_bitwise(tmp_path, monkeypatch, precision):
    use_backend("cpu", precision, threads=1)
    cfg = tube(["checkpoint.every_steps=7"])
    run(cfg, tmp_path / "full", quiet=True)
    cut = tmp_path / "cut"

    signal_at(monkeypatch, 10)
    with pytest.raises(Interrupted) as e:
        run(cfg, cut, quiet=True)
    assert (e.value.signum, e.value.exit_code, e.value.steps) == (signal.SIGTERM, 143, 10)
    assert [p.name for p in checkpoint.list_checkpoints(cut)] == ["checkpoint_000000007.npz",
                                                                  "checkpoint_000000010.npz"]
    assert checkpoint.load(e.value.checkpoint).arrays["x"].dtype == np.dtype("float32" if precision == "f32"
                                                                              else "float64")
    assert not (cut / "summary.json").exists() and not list(cut.glob(".*tmp*"))
    frame0 = (cut / "particles_0000.vtu").stat().st_mtime_ns

    signal_at(monkeypatch, 30, sig=signal.SIGINT)  # the resumed run is interrupted again (Ctrl-C)
    with pytest.raises(Interrupted) as e:
        run(cfg, cut, quiet=True, resume=True)
    assert (e.value.exit_code, e.value.steps) == (130, 30)
    assert len(read_pvd(cut / "particles.pvd")) >= 2  # frame 1 was written before step 30
    frame1 = (cut / "particles_0001.vtu").stat().st_mtime_ns

    monkeypatch.setattr(outputs, "Progress", Progress)
    summary = run(cfg, cut, quiet=True, resume=True)
    assert summary["resumed_at_steps"] == [10, 30]
    assert_same_run(tmp_path / "full", cut)
    # frames written before an interruption are kept, not rewritten
    assert (cut / "particles_0000.vtu").stat().st_mtime_ns == frame0
    assert (cut / "particles_0001.vtu").stat().st_mtime_ns == frame1
    assert not (cut / "checkpoints").exists()  # removed once the run is complete
    log = (cut / "run.log").read_text()
    assert log.count("==== laserdrop run") == 3 and "resume from checkpoint_000000010.npz" in log
    assert "stopped: interrupted by SIGTERM" in log and "stopped: interrupted by SIGINT" in log
    assert "finished:" in log


@pytest.mark.slow
def test_resume_with_all_threads_agrees_to_round_off(tmp_path, monkeypatch):
    use_backend("cpu", "f64")
    cfg = tube(["checkpoint.every_minutes=1e-9", "checkpoint.keep=1"])  # a checkpoint after every step
    run(cfg, tmp_path / "full", quiet=True)
    signal_at(monkeypatch, 23)
    with pytest.raises(Interrupted):
        run(cfg, tmp_path / "cut", quiet=True)
    assert [p.name for p in checkpoint.list_checkpoints(tmp_path / "cut")] == ["checkpoint_000000023.npz"]
    assert (tmp_path / "cut" / "run.log").read_text().count("checkpoint (every_minutes)") == 22
    monkeypatch.setattr(outputs, "Progress", Progress)
    run(cfg, tmp_path / "cut", quiet=True, resume=True)
    assert_same_run(tmp_path / "full", tmp_path / "cut", rtol=1e-12)


@pytest.mark.slow
def test_resume_refuses_another_scene_arch_precision_and_wrong_directories(tmp_path, monkeypatch):
    use_backend("cpu", "f64")
    cfg = tube()
    d = tmp_path / "run"
    signal_at(monkeypatch, 3)
    with pytest.raises(Interrupted):
        run(cfg, d, quiet=True)
    monkeypatch.setattr(outputs, "Progress", Progress)
    with pytest.raises(ConfigError, match=r"cannot resume: the scene differs from the checkpoint's: "
                                          r"tube.left.pressure = 1e\+10 in the checkpoint, 5e\+09 now"):
        run(tube(["tube.left.pressure=5e9"]), d, quiet=True, resume=True)
    ck = checkpoint.latest(d)
    with pytest.raises(BackendError, match="written with --arch cpu --precision f64, not --arch cpu --precision f32"):
        checkpoint.compatible(ck, cfg, "cpu", "f32")
    checkpoint.compatible(ck, tube(["checkpoint.every_steps=3", "time.cfl=0.3"]), "cpu", "f64")  # allowed
    with pytest.raises(OutputError, match="is not empty; pass --overwrite to replace it or --resume to continue"):
        run(cfg, d, quiet=True)
    with pytest.raises(OutputError, match="nothing to resume: run directory .* does not exist or is empty"):
        run(cfg, tmp_path / "empty", quiet=True, resume=True)
    with pytest.raises(OutputError, match="--overwrite and --resume exclude each other"):
        run(cfg, d, quiet=True, resume=True, overwrite=True)
    # a damaged newest checkpoint: the older one is used (and the problem logged)
    cks = checkpoint.list_checkpoints(d)
    (d / "checkpoints" / "checkpoint_000000099.npz").write_bytes(b"not a zip")
    assert checkpoint.latest(d).path == cks[-1]
    run(cfg, d, quiet=True, resume=True)
    assert "cannot be read" in (d / "run.log").read_text()
    with pytest.raises(OutputError, match="is complete"):
        run(cfg, d, quiet=True, resume=True)
    other = tmp_path / "plain"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="has no checkpoint to resume from"):
        run(cfg, other, quiet=True, resume=True)
    assert (other / "notes.txt").read_text() == "mine"


def _poison(monkeypatch, at_step: int, particle: int = 5):
    """NaN mass for one particle right after step ``at_step`` (test-only, through the scheme)."""
    orig = Simulation.step
    count = {"n": 0}

    def step(self, dt):
        orig(self, dt)
        count["n"] += 1
        if count["n"] == at_step:
            self.ps.m[particle] = float("nan")
            self.scheme.primitives()

    monkeypatch.setattr(Simulation, "step", step)


@pytest.mark.slow
def test_watchdog_stops_names_where_and_keeps_last_good_checkpoint(tmp_path, monkeypatch, capsys):
    use_backend("cpu", "f64")
    d = tmp_path / "run"
    args = ["run", SCENE, "--out", str(d), "--quiet", "--no-render"] + sum(
        (["--set", s] for s in BASE + ["checkpoint.every_steps=5"]), [])
    _poison(monkeypatch, at_step=20)  # a checkpoint step: the invalid state must not be checkpointed
    assert cli.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert re.match(r"laserdrop: error: invalid state at step 20, t=\S+ s: particle 5 at x=\[\S+\] has density nan",
                    err), err
    assert f"kept in {str(d)!r}: frames 0-1 and the checkpoint at step 15" in err
    assert [p.name for p in checkpoint.list_checkpoints(d)] == ["checkpoint_000000010.npz",
                                                                "checkpoint_000000015.npz"]
    ck = checkpoint.latest(d)
    assert all(np.isfinite(a).all() for a in ck.arrays.values())
    assert [n for _, n in read_pvd(d / "particles.pvd")] == ["particles_0000.vtu", "particles_0001.vtu"]
    assert "error: PhysicsError: invalid state at step 20" in (d / "run.log").read_text()
    assert not (d / "summary.json").exists()
    # the kept checkpoint is good: the run continues from it (here without the poison)
    monkeypatch.undo()
    assert cli.main(args + ["--resume"]) == 0
    assert (d / "summary.json").is_file()


def test_watchdog_on_collapsing_time_step(monkeypatch):
    use_backend("cpu", "f64")
    sim = Simulation(tube())
    sim.advance_to(3e-9)
    orig = Integrator.stable_dt
    monkeypatch.setattr(Integrator, "stable_dt", lambda self: (orig(self)[0] * 1e-15, -1))
    with pytest.raises(PhysicsError, match=r"time step collapsed to \S+ s at step \d+, t=3e-09 s: particle \d+ "
                                           r"at x=\[\S+\] has h"):
        sim.advance_to(4e-9)


@pytest.mark.slow
def test_step_limit_keeps_a_checkpoint_and_resume_may_raise_it(tmp_path):
    use_backend("cpu", "f64")
    d = tmp_path / "run"
    with pytest.raises(PhysicsError, match=r"time.max_steps=12 reached at step 12, t=\S+ s; kept in .*: frame 0 "
                                           r"and the checkpoint at step 12"):
        run(tube(["time.max_steps=12"]), d, quiet=True)
    summary = run(tube(), d, quiet=True, resume=True)  # time.max_steps may change on resume
    assert summary["resumed_at_steps"] == [12] and summary["sim_time"] == 60e-9
    assert "changed on resume: time.max_steps = 12 -> 10000000" in (d / "run.log").read_text()


@pytest.mark.slow
def test_droplet_resume_continues_timeline_and_probe(tmp_path, monkeypatch):
    """The run's outputs keep per-frame state (timeline rows, probe flag): a checkpoint carries it (JSON,
    no pickle), so the resumed timeline.csv equals the uninterrupted one."""
    use_backend("cpu", "f64", threads=1)
    cfg = scenes.resolve({"scene": "droplet"}, ["droplet.preset='custom'", "droplet.resolution=4.0",
                                                "output.render=false", "time.end=3e-9", "output.times=[1e-9, 3e-9]",
                                                "droplet.probe_time=1e-9", "droplet.cavity_every=0"])
    run(cfg, tmp_path / "full", quiet=True)
    full_steps = json.loads((tmp_path / "full" / "summary.json").read_text())["steps"]
    signal_at(monkeypatch, full_steps - 1)  # after frame 1 and the probe
    with pytest.raises(Interrupted):
        run(cfg, tmp_path / "cut", quiet=True)
    ck = checkpoint.latest(tmp_path / "cut")
    state = ck.meta["outputs"]
    assert ck.meta["next_index"] == 2 and len(state["timeline"]["rows"]) == 2 and state["probe"]["done"] is True
    monkeypatch.setattr(outputs, "Progress", Progress)
    run(cfg, tmp_path / "cut", quiet=True, resume=True)
    for name in ("timeline.csv", "probe_line.csv", "particles_0002.vtu", "particles.pvd"):
        assert (tmp_path / "full" / name).read_bytes() == (tmp_path / "cut" / name).read_bytes(), name


@pytest.mark.slow
def test_sigterm_to_a_running_process_then_resume(tmp_path):
    use_backend("cpu", "f64", threads=1)
    sets = ["tube.particles=300", "time.end=40e-9", "time.cfl=0.1", "output.frames=3", "checkpoint.every_steps=5"]
    d = tmp_path / "run"
    cmd = [sys.executable, "-m", "laserdrop", "run", SCENE, "--out", str(d), "--no-render", "--threads", "1",
           "--quiet"] + sum((["--set", s] for s in sets), [])
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        t0 = time.monotonic()
        while not checkpoint.list_checkpoints(d):
            assert p.poll() is None, p.communicate()
            assert time.monotonic() - t0 < 120
            time.sleep(0.002)
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=120)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 143, err
    m = re.search(r"^laserdrop: interrupted at t=(\S+) s, step (\d+); resume with: (laserdrop run .* --resume.*)$",
                  err, re.M)
    assert m, err
    assert "Traceback" not in err
    assert not (d / "summary.json").exists()
    step = int(m.group(2))
    assert checkpoint.latest(d).steps == step
    resume = m.group(3).split()
    assert resume[:6] == ["laserdrop", "run", SCENE, "--out", str(d), "--resume"]
    r = subprocess.run([sys.executable, "-m", *resume, "--quiet"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    assert "laserdrop: done:" in r.stdout
    run(scenes.load(SCENE, sets + ["output.render=false"]), tmp_path / "full", quiet=True)
    assert_same_run(tmp_path / "full", d)
    log = (d / "run.log").read_text()
    assert "checkpoint (SIGTERM)" in log and "resume from" in log
