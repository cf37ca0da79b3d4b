"""The validation suites in small form: the stability cases, the tension checks and the report."""

import json

import pytest
from conftest import use_backend

from laserdrop.app.validate import parse_suites, run_validate
from laserdrop.app.validation import stability, tension
from laserdrop.errors import ConfigError


@pytest.fixture(autouse=True)
def cpu():
    use_backend("cpu", "f64")


@pytest.mark.parametrize("case", [stability.colliding, stability.violent_tension, stability.unstable_step,
                                  stability.riemann_states])
@pytest.mark.slow
def test_stability_cases(case):
    check = case()
    assert check.passed, check


def test_adaptive_accuracy_on_random_pairs():
    check = stability.adaptive_accuracy(quick=True)
    assert check.passed, check
    assert check.detail["pairs_over_0.5%"] == 0, check  # measured: none of 2e4 (2e5 in the full suite)


@pytest.mark.slow
def test_droplet_at_rest_and_jittered(monkeypatch):
    monkeypatch.setattr(stability, "_size", lambda quick: ["droplet.preset='custom'", "droplet.resolution=5.0"])
    for check in (stability.rest(True), stability.jitter(True), stability.rest(True, "pseudo_grid")):
        assert check.passed, check


@pytest.mark.slow
def test_irregular_tube_within_twice_the_regular_error():
    check = stability.irregular(True)[1]
    assert check.passed, check


def test_held_tension_frames():
    rows = tension.held_frames(50.0, 500, 1.5e-3, 60e-9, 3)
    assert all(r["p_rel_err"] < 0.02 and r["max_spacing_over_dx"] < 1.1 for r in rows[1:]), rows


def test_report_and_suite_names(tmp_path):
    checks = run_validate(tmp_path, ["rayleigh-plesset"], quick=True)
    data = json.loads((tmp_path / "validate.json").read_text())
    assert [c["name"] for c in data["checks"]] == [c.name for c in checks]
    md = (tmp_path / "validate.md").read_text()
    assert "| rayleigh-plesset | weber |" in md
    assert f"{sum(c.passed for c in checks)} of 3 checks pass" in md
    assert "| `rayleigh-plesset` | " in md.split("| suite | case |")[0]  # the summary comes first


def test_summary_counts_and_names_the_failed_checks():
    from laserdrop.app.validation.common import HEADLINE, Check, summary

    checks = [Check("tension", "held_50_pressure", "centre pressure within 2%", 2.1e-3, True),
              Check("tension", "torn_50_gap", "gap within 10%", 0.25, False),
              Check("stability", "rest", "at rest", 5e-16, True)]
    rows = summary(checks).splitlines()[2:]
    assert rows[0] == "| `tension` | 1 of 2 | centre pressure within 2%: **0.0021** | torn_50_gap (0.25) |"
    assert rows[1] == "| `stability` | 1 of 1 | at rest: **5e-16** | none |"  # no headline check: the first
    assert set(HEADLINE) == set(parse_suites("all"))
    assert parse_suites("all")[0] == "shock_tube"
    with pytest.raises(ConfigError, match="--suite='tube' is not allowed"):
        parse_suites("tube")


@pytest.mark.slow
def test_focus_is_sampled_densely_around_the_reference_focus():
    from laserdrop.app.validation import radial

    sim, rows, samples = radial.history(2, 16.0, [], 3, 6e-9, focus_samples=9)
    t_ref = sim.scene.reference_solution().focus()[0]
    times = [t for t, _ in samples]
    assert len(rows) == 4 and len(samples) == 9 and times == sorted(times)
    assert times[0] == pytest.approx((1 - radial.FOCUS_SPAN) * t_ref, rel=1e-9)
    assert times[-1] == pytest.approx((1 + radial.FOCUS_SPAN) * t_ref, rel=1e-9)
    assert max(p for _, p in samples) > 1e9  # the converging pulse reaches the centre in the window


@pytest.mark.slow
def test_a_nucleus_held_by_surface_tension_is_reported_not_compared(tmp_path, monkeypatch):
    from laserdrop.app.validation import rayleigh

    table = rayleigh.rp.droplet_table
    monkeypatch.setattr(rayleigh.rp, "droplet_table", lambda h, radii: table(h, radii=(10e-9, 50e-9)))
    check = rayleigh.suite(tmp_path, quick=True)[0]
    assert check.detail["not_growing_R0"] == [10e-9]  # 2 sigma / R = 110 MPa > |p_cut|: it stays a nucleus
    assert check.passed and check.value < 0.05, check


@pytest.mark.slow
def test_the_acoustic_probe_sees_the_quarter_as_the_whole_body():
    """acoustic.axis_fields: the quarter's particles within a support of the z axis, unfolded, give the
    whole body's interpolation on the axis (through the loaded shell, where the pressure jumps)."""
    import numpy as np

    from laserdrop import scenes
    from laserdrop.app.simulation import Simulation
    from laserdrop.app.validation import acoustic

    cfg = scenes.resolve({"scene": "droplet"}, [*acoustic.WEAK, 'domain.symmetry=["x", "y"]',
                                                "droplet.preset='custom'", "droplet.resolution=12.0"])
    sim = Simulation(cfg)
    near = acoustic.axis_fields(sim)
    assert len(near["x"]) < len(sim.fields()["x"]) / 4
    z = np.linspace(-1.0, 1.0, 81) * sim.scene.radius
    pts = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
    a, b = sim.scene._interpolate(near, pts), sim.scene._interpolate(sim.fields(), pts)
    assert np.nanmax(b["pressure"]) > 0.5 * acoustic.P_LOAD  # the shell is on the axis
    for k in ("pressure", "density"):
        assert np.allclose(a[k], b[k], rtol=1e-12, atol=1e-9 * acoustic.P_LOAD, equal_nan=True), k


@pytest.mark.slow
def test_an_acoustic_case_stopped_and_resumed_is_the_uninterrupted_one(tmp_path, monkeypatch):
    """acoustic.histories with a work folder: Ctrl-C saves the state and the histories so far; the same
    call goes on from there, and the histories are the uninterrupted ones bitwise (one thread); the
    checkpoints are gone when the case ends, and another case is refused in that folder."""
    import numpy as np

    from laserdrop.app.simulation import Simulation
    from laserdrop.app.validation import acoustic
    from laserdrop.errors import OutputError
    from laserdrop.io import checkpoint

    use_backend("cpu", "f64", threads=1)
    monkeypatch.setattr(acoustic, "T_END", 1e-9)  # 20 probe times
    over = ['domain.geometry="axisymmetric"', "droplet.preset='custom'", "droplet.resolution=12.0"]
    _, t_ref, _, p_ref = acoustic.histories(over)

    calls, advance = [0], Simulation.advance_to

    def stop_at_the_8th(self, t_end, on_step=None):
        calls[0] += 1
        if calls[0] == 8:
            raise KeyboardInterrupt
        advance(self, t_end, on_step)

    work = tmp_path / "work"
    monkeypatch.setattr(Simulation, "advance_to", stop_at_the_8th)
    with pytest.raises(KeyboardInterrupt):
        acoustic.histories(over, work)
    monkeypatch.setattr(Simulation, "advance_to", advance)
    assert len(checkpoint.list_checkpoints(work)) == 1
    with pytest.raises(OutputError, match="choose another folder"):
        acoustic.histories([*over[:2], "droplet.resolution=14.0"], work)
    sim, t, _, p = acoustic.histories(over, work)
    assert sim.t == t_ref[-1] and np.array_equal(t, t_ref) and np.array_equal(p, p_ref)
    assert checkpoint.list_checkpoints(work) == [] and not checkpoint.folder(work).exists()
