"""The frame outputs in a worker process (``output.background``): the same files as in the run's own
process, and what goes wrong in the worker (an error, its death) reaches the run as one clear error."""

import json
import os
import signal
import socket
import threading
import types
from pathlib import Path

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app import cli
from laserdrop.app.output_worker import Background, recv_message, send_message
from laserdrop.app.runner import run
from laserdrop.app.simulation import Simulation
from laserdrop.errors import OutputError

ROOT = Path(__file__).resolve().parents[2]
DROPLET = ["droplet.preset='custom'", "droplet.resolution=4.0", "time.end=2e-9", "output.frames=2",
           "droplet.probe_time=1e-9"]
OWN = {"run.log", "summary.json", "scene.toml"}  # times, and the key itself


@pytest.mark.slow
def test_background_writes_the_same_files_as_the_run_itself(tmp_path):
    use_backend("cpu", "f64", threads=1)
    for bg in ("true", "false"):
        run(scenes.resolve({"scene": "droplet"}, DROPLET + [f"output.background={bg}"]), tmp_path / bg, quiet=True)
    names = sorted(p.name for p in (tmp_path / "true").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "false").iterdir())
    assert {"particles_0002.vtu", "timeline.csv", "probe_line.csv", "slice_0002.png", "slice.gif"} <= set(names)
    for name in sorted(set(names) - OWN):
        assert (tmp_path / "true" / name).read_bytes() == (tmp_path / "false" / name).read_bytes(), name
    s_bg, s_fg = (json.loads((tmp_path / bg / "summary.json").read_text()) for bg in ("true", "false"))
    assert s_bg["timeline"] == s_fg["timeline"] and s_bg["steps"] == s_fg["steps"]
    assert s_bg["output_worker_time"] > 0 and "output_worker_time" not in s_fg
    assert s_bg["output_time"] < s_bg["output_worker_time"]  # the run did not wait for all of it


@pytest.fixture
def tube(tmp_path):
    """A small shock tube, and a stand-in for its run whose directory is ``tmp_path / 'run'``."""
    use_backend("cpu", "f64", threads=1)
    cfg = scenes.resolve({"scene": "shock_tube"}, ["tube.particles=100", "output.render=false"])
    sim = Simulation(cfg)
    (tmp_path / "run").mkdir()
    return types.SimpleNamespace(dir=tmp_path / "run", cfg=cfg, sim=sim)


def test_an_error_in_the_worker_is_raised_by_the_run(tube):
    bad = tube.dir / "not_a_directory"
    bad.write_text("")
    tube.dir = bad  # every file of a frame goes below a regular file: the worker's writes fail
    bg = Background(tube.cfg)
    try:
        bg.start(tube)
        bg.frame(tube, 0, 0.0, tube.sim.fields())  # does not wait for the worker
        with pytest.raises(NotADirectoryError, match="not_a_directory"):
            bg.finish(tube, tube.sim.fields())
        with pytest.raises(NotADirectoryError, match="not_a_directory"):  # and stays failed
            bg.states()
    finally:
        bg.close()
    assert bg.proc.poll() == 0


def test_the_worker_ignores_ctrl_c_and_its_death_is_reported(tube):
    bg = Background(tube.cfg)
    try:
        bg.start(tube)
        os.kill(bg.proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group: the run handles it
        os.kill(bg.proc.pid, signal.SIGTERM)
        bg.frame(tube, 0, 0.0, tube.sim.fields())
        assert set(bg.states()) == {"vtu", "timeline", "probe"}
        assert (tube.dir / "particles_0000.vtu").is_file()
        bg.proc.kill()
        bg.proc.wait()
        with pytest.raises(OutputError, match=r"the output worker \(pid \d+\) ended with exit code -9 before the run"):
            bg.frame(tube, 1, 1e-9, tube.sim.fields())
            bg.states()
    finally:
        bg.close()


WORKER_PATCH = '''
import warnings
from laserdrop.scenes.shock_tube import ShockTube

_measure = ShockTube.measure


def measure(self, index, t, fields):
    warnings.warn(f"a worker warning at frame {index}", UserWarning)
    if index == FAIL_AT:
        raise OSError(28, "No space left on device", "timeline.csv")
    return _measure(self, index, t, fields)


ShockTube.measure = measure
'''


@pytest.mark.parametrize("fail_at", [-1, 1])
def test_worker_warnings_reach_run_log_and_its_os_error_is_one_line(tmp_path, monkeypatch, capsys, fail_at):
    """The worker's scene measure is patched through a ``sitecustomize`` that only the worker imports
    (its PYTHONPATH): its warnings reach run.log with file and line, a full disk ends the run with one
    line and exit code 2."""
    use_backend("cpu", "f64")
    site = tmp_path / "site"
    site.mkdir()
    text = f"FAIL_AT = {fail_at}\n{WORKER_PATCH}"
    (site / "sitecustomize.py").write_text(text)
    where = f"sitecustomize.py:{text.splitlines().index(WORKER_PATCH.splitlines()[8]) + 1}"  # the warn line
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(site), *filter(None, [os.environ.get("PYTHONPATH")])]))
    out = tmp_path / "run"
    argv = ["run", str(ROOT / "scenes" / "shock_tube.toml"), "--out", str(out), "--no-render", "--quiet",
            "--set", "tube.particles=100", "--set", "time.end=4e-9", "--set", "output.frames=2"]
    with pytest.warns(UserWarning, match="a worker warning at frame 0"):
        rc = cli.main(argv)
    err = capsys.readouterr().err
    log = (out / "run.log").read_text()
    assert f"warning: UserWarning: a worker warning at frame 0 ({where})" in log
    if fail_at < 0:
        assert rc == 0 and "finished:" in log
        summary = json.loads((out / "summary.json").read_text())
        assert f"UserWarning: a worker warning at frame 2 ({where})" in summary["warnings"]
    else:
        assert rc == 2 and err.strip() == "laserdrop: error: timeline.csv: No space left on device", err
        assert "error: OSError" in log and not (out / "summary.json").exists()


def test_messages_carry_arrays_out_of_band_unchanged():
    """Every kind of array a frame holds arrives equal, with its dtype and shape, and writable."""
    from multiprocessing.connection import Connection

    a, b = (Connection(s.detach()) for s in socket.socketpair())
    x = np.random.default_rng(1).normal(size=(50_000, 3))  # larger than the socket's buffer
    fields = {"x": x, "col": x[:, 1], "empty": np.zeros((0, 3)), "flag": x[:, 0] > 0,
              "f32": x[:, 2].astype(np.float32), "n": 7, "name": "frame"}
    sender = threading.Thread(target=send_message, args=(a, ("frame", 3, 1.5e-9, fields)))
    sender.start()
    op, index, t, got = recv_message(b)
    sender.join()
    assert (op, index, t) == ("frame", 3, 1.5e-9) and got.keys() == fields.keys()
    for k, v in fields.items():
        if isinstance(v, np.ndarray):
            assert got[k].dtype == v.dtype and got[k].shape == v.shape and np.array_equal(got[k], v)
            assert got[k].flags.writeable
        else:
            assert got[k] == v
    a.close()
    b.close()
