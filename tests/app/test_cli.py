"""The command line: one clear line and exit code 2 for every user error (checked before any computation),
``--debug`` tracebacks, ``--no-render`` / ``--live`` / ``--threads``, ``run.log``, and nothing lost."""

import errno
import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from conftest import use_backend

from laserdrop import backend
from laserdrop.app import cli, outputs, runner
from laserdrop.errors import ConfigError
from laserdrop.scenes import ShockTube

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(ROOT / "scenes" / "shock_tube.toml")
DROPLET = str(ROOT / "scenes" / "droplet.toml")
SMALL = ["--set", "tube.particles=100", "--set", "time.end=4e-9", "--set", "output.frames=2", "--quiet"]


def one_line_error(capsys, argv) -> str:
    rc = cli.main(argv)
    cap = capsys.readouterr()
    assert rc == 2, cap
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert "Traceback" not in cap.err and cap.out == ""
    return lines[0]


@pytest.fixture
def no_backend(monkeypatch):
    """Fail if anything starts a Taichi backend: errors must come before any computation."""
    def refuse(*a, **k):
        raise AssertionError("backend.init called before the input was checked")

    monkeypatch.setattr(backend, "init", refuse)


def _files(tmp: Path):
    bad = tmp / "bad.toml"
    bad.write_text('scene = "shock_tube"\n[time]\nend = 1e-9\ncfl = \n')
    full = tmp / "full"
    full.mkdir()
    (full / "keep.txt").write_text("precious")
    afile = tmp / "afile"
    afile.write_text("x")
    return {"BAD": str(bad), "FULL": str(full), "AFILE": str(afile), "TMP": str(tmp)}


CASES = [
    (["run", "{TMP}/missing.toml"], "laserdrop: error: scene file '{TMP}/missing.toml' does not exist"),
    (["run", "{BAD}"], "laserdrop: error: {BAD}: malformed TOML at line 4, column 7: Invalid value"),
    (["run", SCENE, "--set", "eos.rho0=-1"], "laserdrop: error: eos.rho0=-1.0 is not allowed; it must be > 0"),
    (["run", SCENE, "--set", "time.cfl=5"], "laserdrop: error: time.cfl=5.0 is not allowed; it must be <= 4"),
    (["run", SCENE, "--set", "scheme.limiter=vanleer"], "laserdrop: error: scheme.limiter='vanleer' is not allowed; "
                                                        "choose one of"),
    (["run", SCENE, "--set", "scheme.limiter=vanleer"], "(did you mean 'van_leer'?)"),
    (["run", SCENE, "--set", "tim.end=1e-9"], "laserdrop: error: unknown key 'tim'; allowed: scene, dim, title, eos"),
    (["run", SCENE, "--set", "laser.pressure=1e9"], "laserdrop: error: section [laser] is not allowed for this scene"),
    (["run", SCENE, "--live"], "laserdrop: error: --live is not allowed for scene 'shock_tube': it has no [render] "
                               "section (live images come from: droplet)"),
    (["run", DROPLET, "--live", "--no-render"], "laserdrop: error: --live is not allowed with output.render = false"),
    (["run", SCENE, "--threads", "0"], "laserdrop run: error: argument --threads: --threads='0' is not allowed; "
                                       "expected a positive integer (see laserdrop run --help)"),
    (["run", SCENE, "--threads", "two"], "laserdrop run: error: argument --threads: --threads='two' is not allowed"),
    (["run", SCENE, "--arch", "vulkan", "--threads", "2", "--out", "{TMP}/o"],
     "laserdrop: error: --threads=2 is not allowed with --arch vulkan"),
    (["run", SCENE, "--arch", "gpu"], "laserdrop run: error: argument --arch: invalid choice: 'gpu'"),
    (["run", SCENE, "--out", "{FULL}"], "laserdrop: error: run directory '{FULL}' is not empty; pass --overwrite to "
                                        "replace it, or --out to choose another"),
    (["run", SCENE, "--out", "{AFILE}"], "laserdrop: error: run directory '{AFILE}' exists and is not a directory"),
    (["run", SCENE, "--out", "{AFILE}/run"], "laserdrop: error: run directory '{AFILE}/run' cannot be created: "
                                             "'{AFILE}' is a file"),
    (["run", SCENE, "--out", "{FULL}", "--resume", "--overwrite"], "--overwrite and --resume exclude each other"),
    (["run", SCENE, "--out", "{TMP}/none", "--resume"], "laserdrop: error: nothing to resume: run directory "
                                                       "'{TMP}/none' does not exist or is empty"),
    (["run", SCENE, "--out", "{FULL}", "--resume"], "laserdrop: error: run directory '{FULL}' has no checkpoint"),
    (["render", "{FULL}"], "laserdrop: error: '{FULL}' is not a run directory (no particles.pvd)"),
    (["frobnicate"], "laserdrop: error: argument cmd: invalid choice: 'frobnicate'"),
]


@pytest.mark.parametrize("argv,expect", CASES, ids=[" ".join(a.replace(SCENE, "S").replace(DROPLET, "D")
                                                                for a in c[0]) for c in CASES])
def test_user_errors_are_one_line_exit_2_before_any_computation(tmp_path, capsys, no_backend, argv, expect):
    f = _files(tmp_path)
    line = one_line_error(capsys, [a.format(**f) for a in argv])
    assert line.startswith("laserdrop") and expect.format(**f) in line, line
    assert (tmp_path / "full" / "keep.txt").read_text() == "precious"
    assert not (tmp_path / "o").exists() and not (tmp_path / "none").exists()


def test_debug_shows_the_traceback(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        cli.main(["run", str(tmp_path / "missing.toml"), "--debug"])


def test_process_prints_exactly_one_line_and_no_banner(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "ENABLE_TAICHI_HEADER_PRINT"}
    for argv in (["run", str(tmp_path / "missing.toml")], ["run", SCENE, "--set", "eos.n=0.5"]):
        r = subprocess.run([sys.executable, "-m", "laserdrop", *argv], capture_output=True, text=True, env=env,
                           cwd=tmp_path, timeout=120)
        assert r.returncode == 2 and r.stdout == ""
        assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("laserdrop: error: "), r.stderr


def test_unavailable_backend_is_refused_before_computing(tmp_path):
    """``--arch cuda`` on a machine without CUDA: Taichi would fall back to the CPU silently."""
    if Path("/dev/nvidiactl").exists():  # pragma: no cover
        pytest.skip("this machine has an NVIDIA driver")
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "laserdrop", "run", SCENE, "--arch", "cuda", "--out", str(out), *SMALL],
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith(
        "laserdrop: error: arch='cuda' is not available on this machine"), r.stderr
    assert not out.exists()


def test_no_render_and_live_flags_map_to_scene_keys():
    ap = cli.build_parser()
    cfg = cli._run_config(ap.parse_args(["run", SCENE, "--no-render"]))
    assert cfg["output"]["render"] is False
    cfg = cli._run_config(ap.parse_args(["run", DROPLET, "--live", "--set", "time.end=1e-9"]))
    assert cfg["render"]["live"] is True and cfg["output"]["render"] is True
    cfg = cli._run_config(ap.parse_args(["run", DROPLET, "--preset", "fine"]))
    assert cfg["droplet"]["preset"] == "fine"
    with pytest.raises(ConfigError, match="did you mean 'fine'"):
        cli._run_config(ap.parse_args(["run", DROPLET, "--preset", "fien"]))
    a = ap.parse_args(["run", SCENE, "--out", "d d", "--set", "eos.p_cut=-1e8", "--no-render", "--precision", "f32",
                       "--threads", "1"])
    assert cli._resume_command(a, Path("d d")) == (f"laserdrop run {SCENE} --out 'd d' --resume --set eos.p_cut=-1e8 "
                                                   "--no-render --precision f32 --threads 1")


def test_scenes_lists_checkpoint_keys(capsys):
    assert cli.main(["scenes", "--keys"]) == 0
    out = capsys.readouterr().out
    for key in ("checkpoint.every_steps = 0", "checkpoint.every_minutes = 10.0", "checkpoint.keep = 2"):
        assert key in out


def test_run_writes_run_log_with_warnings_and_never_overwrites(tmp_path, capsys, monkeypatch):
    use_backend("cpu", "f64")
    out = tmp_path / "run"
    measure = ShockTube.measure

    def noisy(self, index, t, fields):
        warnings.warn(f"a test warning at frame {index}", UserWarning, stacklevel=1)
        return measure(self, index, t, fields)

    monkeypatch.setattr(ShockTube, "measure", noisy)
    monkeypatch.setattr(ShockTube, "notes", ["a test note from the scene"], raising=False)
    # the monkeypatches reach this process only: the frame outputs run here (test_output_worker.py
    # checks the same for the worker)
    argv = ["run", SCENE, "--out", str(out), "--no-render", *SMALL, "--set", "output.background=false"]
    with pytest.warns(UserWarning, match="a test warning at frame"):
        assert cli.main(argv) == 0
    assert "laserdrop: done:" in capsys.readouterr().out
    log = (out / "run.log").read_text()
    assert f"command: laserdrop run {SCENE} --out {out} --no-render" in log
    assert "versions: laserdrop " in log and ", taichi 1.7" in log and ", numpy " in log and ", python 3." in log
    assert "backend: arch cpu (taichi x64), precision f64, threads all cores" in log
    assert "machine: " in log and "scene: shock_tube" in log
    assert "warning: scene note: a test note from the scene" in log
    assert "warning: UserWarning: a test warning at frame 0" in log
    assert "finished:" in log
    summary = json.loads((out / "summary.json").read_text())
    assert "UserWarning: a test warning at frame 2 (test_cli.py" in " ".join(summary["warnings"])
    assert not list(out.glob("*.png")) and not list(out.glob(".*"))  # --no-render; no temporary files left

    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    line = one_line_error(capsys, argv)
    assert "is not empty; pass --overwrite to replace it" in line
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before

    # --overwrite replaces the run; an OSError while writing (disk full) is one line, exit code 2
    def full_disk(path, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(outputs, "write_vtu", full_disk)
    line = one_line_error(capsys, argv + ["--overwrite"])
    assert line == f"laserdrop: error: {out / 'particles_0000.vtu'}: No space left on device"
    assert "error: OSError" in (out / "run.log").read_text()


def test_ctrl_c_while_compiling_leaves_an_overwritten_run_untouched(tmp_path, capsys, monkeypatch):
    use_backend("cpu", "f64")
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    build = runner.Simulation

    def interrupted_build(*a, **k):
        sim = build(*a, **k)
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C while the kernels compile
        return sim

    monkeypatch.setattr(runner, "Simulation", interrupted_build)
    rc = cli.main(["run", SCENE, "--out", str(out), "--overwrite", *SMALL])
    assert rc == 130
    assert capsys.readouterr().err.strip() == ("laserdrop: interrupted by SIGINT before the run started; "
                                               "nothing was written")
    assert [p.name for p in out.iterdir()] == ["summary.json"]


def test_the_error_line_prints_whatever_errors_the_scene_reports():
    """Each scene names its own errors (the tube: l1_density, ...; the implosion: l1_pressure_max, ...)."""
    assert cli._errors_line({"l1_density": 4.72e-4, "compared_particles": 900, "compared_range": [0.0, 1.0]}) == \
        "l1_density 4.720e-04, compared_particles 900"
    assert cli._errors_line({"l1_pressure_max": 0.013, "isotropy_max": None}) == "l1_pressure_max 1.300e-02"
    assert cli._errors_line(None) == "" and cli._errors_line({"ok": True}) == ""
