"""``laserdrop sweep``: both studies end to end at tiny size, through the process pool and a Dask
LocalCluster; a rerun skips finished variants; a failed variant is reported and the others finish;
Ctrl-C stops cleanly and a rerun resumes; the report on existing results; one-line errors before
anything runs.  Tiny droplets: ~280 particles, 2 ns (a variant is a few seconds, mostly start-up)."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from laserdrop import backend
from laserdrop.app import cli
from laserdrop.app.sweep import SweepProgress
from laserdrop.app.sweep_file import combinations, load_sweep, toml_value, variant_name

ROOT = Path(__file__).resolve().parents[2]
DROPLET = ROOT / "scenes" / "droplet.toml"
TINY = ["droplet.preset='custom'", "droplet.resolution=4.0", "time.end=2e-9", "output.times=[1e-9, 2e-9]",
        "droplet.probe_time=1e-9", "output.render=false"]


def sweep_file(path: Path, values: dict, kind: str = "table", set_=TINY, mode: str = "product", times=()) -> Path:
    vals = "\n".join(f'"{k}" = {toml_value(v)}' for k, v in values.items())
    path.write_text(f'[sweep]\ntitle = "test"\nscene = {toml_value(str(DROPLET))}\nmode = "{mode}"\n'
                    f"set = {toml_value(list(set_))}\n[sweep.values]\n{vals}\n"
                    f'[report]\nkind = "{kind}"\ntimes = {toml_value(list(times))}\n')
    return path


@pytest.fixture
def no_backend(monkeypatch):
    """The parent process must never start Taichi (the workers do)."""
    def refuse(*a, **k):
        raise AssertionError("backend.init called in the parent process")

    monkeypatch.setattr(backend, "init", refuse)


def one_line_error(capsys, argv) -> str:
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and "Traceback" not in "\n".join(err), err
    return err[-1]


def summary(d: Path) -> dict:
    return json.loads((d / "summary.json").read_text())


# ---- the sweep file ------------------------------------------------------------------------------
def test_variant_names_and_combinations():
    assert variant_name({"eos.p_cut": -1.9e9}) == "p_cut=-1.9e9"
    assert variant_name({"eos.p_cut": -5e-8, "droplet.preset": "fine"}) == "p_cut=-5e-8,preset=fine"
    assert variant_name({"eos.n": 7.0, "laser.n": 2}) == "eos.n=7,laser.n=2"  # last parts not unique
    vals = {"a.x": [1, 2], "b.y": ["p", "q"]}
    assert combinations(vals, "product") == [{"a.x": 1, "b.y": "p"}, {"a.x": 1, "b.y": "q"},
                                             {"a.x": 2, "b.y": "p"}, {"a.x": 2, "b.y": "q"}]
    assert combinations(vals, "zip") == [{"a.x": 1, "b.y": "p"}, {"a.x": 2, "b.y": "q"}]


def test_every_variant_resolved_with_overrides_in_order(tmp_path):
    sw = load_sweep(sweep_file(tmp_path / "s.toml", {"eos.p_cut": [-1e9, -1e7]}), ["time.end=3e-9"])
    assert [v.name for v in sw.variants] == ["p_cut=-1e9", "p_cut=-1e7"]
    assert [v.cfg["eos"]["p_cut"] for v in sw.variants] == [-1e9, -1e7]
    assert all(v.cfg["time"]["end"] == 3e-9 and v.cfg["droplet"]["preset"] == "custom" for v in sw.variants)


def test_studies_resolve():
    res = load_sweep(ROOT / "scenes" / "studies" / "resolution.toml")
    assert [v.cfg["droplet"]["preset"] for v in res.variants] == ["coarser", "coarse", "fine", "finer"]
    cut = load_sweep(ROOT / "scenes" / "studies" / "cutoff.toml")
    assert [v.cfg["eos"]["p_cut"] for v in cut.variants] == [-1.9e9, -1e9, -1e8, -5e7, -1e7, -1e6]
    assert {v.cfg["time"]["end"] for v in res.variants + cut.variants} == {70e-9}
    cfl = load_sweep("cfl")  # a bundled study by name
    assert [v.cfg["time"]["cfl"] for v in cfl.variants] == [0.15, 0.2, 0.3, 0.4, 0.5, 0.6]
    assert cfl.report["kind"] == "table" and "timeline.hollow_volume_70ns" in cfl.report["columns"]
    assert {v.cfg["render"]["p_range"][0] for v in cut.variants} == {-1.9e9}  # one colour scale for the grid


def test_report_columns_come_from_each_summary(tmp_path):
    from laserdrop.app.study_report import RunData, summary_entry, variant_rows

    s = {"steps": 3, "sim_time": 1e-9, "wall_time": 2.0, "timeline": {"hollow_volume_70ns": 1.5e-14}}
    assert summary_entry(s, "timeline.hollow_volume_70ns") == 1.5e-14 and summary_entry(s, "steps") == 3
    assert summary_entry(s, "timeline.nothing") is None and summary_entry(s, "steps.deeper") is None
    f = sweep_file(tmp_path / "s.toml", {"time.cfl": [0.3, 0.4]})
    f.write_text(f.read_text() + 'columns = ["timeline.hollow_volume_70ns", "steps"]\n')
    sw = load_sweep(f)
    runs = [RunData(sw.variants[0], tmp_path / "a", "done", summary=s),
            RunData(sw.variants[1], tmp_path / "b", "not run")]
    rows = variant_rows(sw, runs)
    assert rows[0]["timeline.hollow_volume_70ns"] == 1.5e-14 and rows[1]["timeline.hollow_volume_70ns"] is None
    f.write_text(f.read_text().replace('columns = ["timeline.hollow_volume_70ns", "steps"]', "columns = [3]"))
    with pytest.raises(Exception, match="dotted names"):
        load_sweep(f)


@pytest.mark.parametrize("body, values, extra, expect", [
    ("modee = 'zip'", {"eos.p_cut": [-1e9]}, [], "unknown key 'sweep.modee'"),
    ("", {"eos.p_cut": [-1e9, -5e7, 1e9]}, [],
     "variant 3 of 3 (p_cut=1e9): eos.p_cut=1e+09 is not allowed; it must be <= 0"),
    ("", {"eos.p_cutt": [-1e9]}, [], "unknown key 'eos.p_cutt'"),
    ("", {"eos.p_cut": []}, [], "expected a non-empty list"),
    ("", {"eos.p_cut": [-1e9]}, ["--set", "eos.p_cut=-1"], "eos.p_cut is swept by"),
])
def test_bad_sweeps_are_one_line_errors_before_anything_runs(tmp_path, capsys, no_backend, body, values, extra,
                                                             expect):
    f = sweep_file(tmp_path / "s.toml", values)
    if body:
        f.write_text(f.read_text().replace("[sweep]\n", f"[sweep]\n{body}\n"))
    line = one_line_error(capsys, ["sweep", str(f), "--out", str(tmp_path / "out"), *extra])
    assert line.startswith("laserdrop: error: ") and expect in line, line
    assert not (tmp_path / "out").exists()


def test_zip_needs_lists_of_one_length(tmp_path, capsys, no_backend):
    f = sweep_file(tmp_path / "s.toml", {"eos.p_cut": [-1e9, -1e7], "time.end": [1e-9]}, mode="zip")
    assert "needs value lists of one length" in one_line_error(capsys, ["sweep", str(f)])


def test_progress_line_counts_and_eta():
    p = SweepProgress(4, enabled=False)
    p.t0 -= 60.0
    p.ended({"name": "a", "status": "done"})
    p.ended({"name": "b", "status": "failed", "error": "x"})
    line = p.line(running=2)
    assert "1/4 done, 2 running, 1 failed" in line and "ETA 1m00s" in line


# ---- the resolution study through the process pool -----------------------------------------------
@pytest.fixture(scope="module")
def resolution(tmp_path_factory):
    """A two-variant resolution study run once with ``--jobs 2`` (the parent never starts Taichi)."""
    tmp = tmp_path_factory.mktemp("resolution")
    f = sweep_file(tmp / "res.toml", {"droplet.resolution": [3.0, 4.0]}, kind="resolution")
    mp = pytest.MonkeyPatch()
    mp.setattr(backend, "init", lambda *a, **k: pytest.fail("backend.init in the parent"))
    try:
        rc = cli.main(["sweep", str(f), "--out", str(tmp / "out"), "--jobs", "2", "--threads", "2"])
    finally:
        mp.undo()
    return f, tmp / "out", rc


@pytest.mark.slow
def test_resolution_study_runs_in_worker_processes(resolution):
    f, out, rc = resolution
    assert rc == 0
    small, big = out / "resolution=3", out / "resolution=4"
    assert summary(small)["particles"] < summary(big)["particles"]
    assert all(summary(d)["threads"] == 1 for d in (small, big))  # 2 threads split between 2 workers
    assert "threads 1" in (big / "run.log").read_text()
    for name in ("report.md", "variants.csv", "resolution.csv", "probe_lines.png", "timelines.png"):
        assert (out / name).is_file(), name
    rows = [ln.split(",") for ln in (out / "resolution.csv").read_text().splitlines() if not ln.startswith("#")]
    head, coarse, fine = rows
    l1 = head.index("l1_pressure")
    assert float(fine[l1]) == 0.0 and float(coarse[l1]) > 0.0  # against the finest
    report = (out / "report.md").read_text()
    assert "## Particle independence" in report and "n/a (needs three variants)" in report


def test_rerun_skips_finished_variants(resolution, capsys):
    f, out, _ = resolution
    before = {d: (d / "summary.json").stat().st_mtime_ns for d in out.glob("resolution=*")}
    assert cli.main(["sweep", str(f), "--out", str(out)]) == 0
    assert "2 finished (skipped)" in capsys.readouterr().err
    assert before == {d: (d / "summary.json").stat().st_mtime_ns for d in before}
    line = one_line_error(capsys, ["sweep", str(f), "--out", str(out), "--set", "time.end=3e-9"])
    assert "is finished but was run with time.end = 2e-09, not 3e-09; choose another --out" in line


def test_report_on_existing_results(resolution, capsys, tmp_path):
    f, out, _ = resolution
    for name in ("report.md", "resolution.csv", "probe_lines.png"):
        (out / name).unlink()
    assert cli.main(["sweep", str(f), "--out", str(out), "--report"]) == 0
    printed = capsys.readouterr().out.split()
    assert all((out / n).is_file() and str(out / n) in printed for n in ("report.md", "resolution.csv",
                                                                         "probe_lines.png"))
    cut = sweep_file(tmp_path / "cut.toml", {"droplet.resolution": [3.0, 4.0]}, kind="cutoff", times=[1e-9])
    assert cli.main(["sweep", str(cut), "--out", str(out), "--report"]) == 0
    assert "no slice grid at 1 ns: the runs were made with output.render = false" in capsys.readouterr().err
    assert (out / "cutoff.csv").is_file() and not (out / "slices_1ns.png").exists()
    assert one_line_error(capsys, ["sweep", str(f), "--out", str(tmp_path / "none"), "--report"]).endswith(
        "run the sweep first (or give --out)")


# ---- the cut-off study on a Dask cluster -----------------------------------------------------------
@pytest.mark.slow
def test_cutoff_study_on_a_dask_local_cluster(tmp_path, no_backend):
    distributed = pytest.importorskip("distributed")
    render = [*TINY[:-1], "output.render=true", "render.view3d=false", "render.animations=false"]
    f = sweep_file(tmp_path / "cut.toml", {"eos.p_cut": [-1e9, -1e7]}, kind="cutoff", set_=render,
                   times=[1e-9, 2e-9])
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0") as c:
        rc = cli.main(["sweep", str(f), "--out", str(tmp_path / "out"), "--scheduler", c.scheduler_address])
    assert rc == 0
    out = tmp_path / "out"
    assert all((out / n / "summary.json").is_file() for n in ("p_cut=-1e9", "p_cut=-1e7"))
    state = json.loads((out / "sweep.json").read_text())
    assert [v["status"] for v in state["variants"]] == ["done", "done"]
    assert all(v["worker"].startswith("inproc://") for v in state["variants"])
    for name in ("cutoff.csv", "cavities.png", "slices_1ns.png", "slices_2ns.png", "report.md"):
        assert (out / name).is_file(), name
    table = (out / "cutoff.csv").read_text()
    assert "p_cut = -1 GPa" in table and "p_cut = -0.01 GPa" in table and "volume_2ns" in table


# ---- failures and Ctrl-C ----------------------------------------------------------------------------
@pytest.mark.slow
def test_a_failed_variant_is_reported_and_the_others_finish(tmp_path, capsys):
    f = sweep_file(tmp_path / "s.toml", {"time.max_steps": [3, 100000]})
    line = one_line_error(capsys, ["sweep", str(f), "--out", str(tmp_path / "out"), "--jobs", "2"])
    assert line.startswith("laserdrop: error: 1 of 2 variants failed: max_steps=3: time.max_steps=3 reached")
    out = tmp_path / "out"
    assert (out / "max_steps=100000" / "summary.json").is_file()
    assert not (out / "max_steps=3" / "summary.json").exists()
    csv = (out / "variants.csv").read_text()
    assert "max_steps=3,3,failed" in csv and "time.max_steps=3 reached" in csv
    assert "| max_steps=3 | failed |" in (out / "report.md").read_text()


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_a_rerun_resumes(tmp_path):
    slow = ["droplet.preset='custom'", "droplet.resolution=6.0", "output.times=[]", "output.frames=2",
            "droplet.probe_time=1e-9", "output.render=false", "output.vtu=false", "checkpoint.every_steps=5"]
    f = sweep_file(tmp_path / "s.toml", {"time.end": [70e-9, 2e-9]}, set_=slow, mode="zip")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "laserdrop", "sweep", str(f), "--out", str(out), "--jobs", "1"]
    p = subprocess.Popen(cmd, start_new_session=True, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    ck = out / "end=7e-8" / "checkpoints"
    while p.poll() is None and not (ck.is_dir() and any(ck.iterdir())):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=60)[1]
    assert p.returncode == 130, err
    assert "run the same command again to go on" in err
    assert not (out / "end=7e-8" / "summary.json").exists() and any(ck.iterdir())
    assert not (out / "end=2e-9").exists()  # not started
    state = {v["name"]: v["status"] for v in json.loads((out / "sweep.json").read_text())["variants"]}
    assert state == {"end=7e-8": "interrupted", "end=2e-9": "not started"}
    r = subprocess.run([*cmd, "--jobs", "2"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "1 new, 1 to resume" in r.stderr
    assert summary(out / "end=7e-8")["resumed_at_steps"] and summary(out / "end=2e-9")["steps"] > 0
