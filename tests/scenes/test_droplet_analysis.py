"""The droplet's analysis: the pseudo-grid droplet at rest, the timeline columns (never NaN), the summary."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation
from laserdrop.scenes import droplet_timeline as dr

SMALL = ["droplet.preset='custom'", "output.render=false"]


def _sim(extra: list[str]) -> Simulation:
    use_backend("cpu", "f64")
    return Simulation(scenes.resolve({"scene": "droplet"}, [*SMALL, *extra]))


def test_pseudo_grid_droplet_at_rest_stays_at_rest():
    """Variable volumes alone must not set the liquid moving: with a 1 Pa 'laser' the largest speed
    after 40 steps stays at the acoustic response p / (rho0 c0) (7e-8 m/s), far below 1e-4 c0.  The
    particle shifting rearranges the particles inside (their transport velocity), but the liquid stays
    at rest and its surface where it was."""
    sim = _sim(["droplet.packing='pseudo_grid'", "droplet.resolution=6", "laser.pressure=1.0"])
    for _ in range(40):
        sim.step(sim.stable_dt())
    f = sim.fields()
    v = np.linalg.norm(f["velocity"], axis=1).max()
    c0 = sim.eos.c0
    assert v < 1e-4 * c0
    assert v < 10.0 * 1.0 / (sim.eos.rho0 * c0)
    assert np.abs(f["pressure"]).max() < 10.0  # Pa: no pressure from the rearrangement
    radius = np.linalg.norm(f["x"], axis=1).max() - np.linalg.norm(sim.initial.positions, axis=1).max()
    assert abs(radius) < 0.1 * sim.initial.spacing


def test_timeline_columns_are_never_nan():
    # 7 spacings across the radius (3.6 um): a hollow can be at most ~7 sizes deep, so ask for 2 (7 um)
    sim = _sim(["droplet.resolution=7.0", "time.end=2e-9", "droplet.bulk_depth=7e-6"])
    sim.advance_to(2e-9)
    f = sim.fields()
    row = sim.scene.measure(1, sim.t, f)
    for col in (*dr.CAVITY_COLUMNS, "p_center", "center_empty", "center_gap"):
        assert col in row
    for k, v in row.items():
        assert not (isinstance(v, float) and math.isnan(v)), k
    assert row["center_empty"] == 0 and row["p_center"] is not None
    assert row["hollow_volume"] == 0.0 and row["hollow_count"] == 0
    # an emptied centre: no pressure, a flag and the distance to the nearest particle
    r = np.linalg.norm(f["x"], axis=1)
    keep = r > 10e-6
    empty = {k: (v[keep] if isinstance(v, np.ndarray) and v.shape[:1] == r.shape else v) for k, v in f.items()}
    row = sim.scene.measure(1, sim.t, empty)
    assert row["center_empty"] == 1 and row["p_center"] is None
    assert row["center_gap"] == pytest.approx(r[keep].min())
    assert row["hollow_count"] == 1 and row["hollow_volume"] > 0.5 * 4.0 / 3.0 * math.pi * 10e-6**3
    # frames without the cavity measures: empty cells, not NaN
    assert set(dr.cavity_columns(None).values()) == {None}


def _row(t_ns: float, bulk: float, hollow: float, nb: int, nh: int, spall: int) -> dict:
    cells = dict.fromkeys(dr.CAVITY_COLUMNS, "")
    cells.update({"time": t_ns * 1e-9, "p_max": 1.0, "v_max": 2.0, "center_empty": 0,
                  "bulk_cavitation_volume": bulk, "bulk_cavitation_count": nb, "hollow_volume": hollow,
                  "hollow_count": nh, "spall_count": spall, "spall_volume": float(spall),
                  "bulk_cavitation_centroids": "0 0 1e-06" if nb else "", "hollow_centroids": "0 0 0" if nh else ""})
    return cells


def test_timeline_summary():
    rows = [_row(0, 0, 0, 0, 0, 0), _row(3, 0, 0, 0, 0, 2), _row(9, 1e-16, 0, 1, 0, 2),
            _row(40, 2e-15, 1e-15, 1, 1, 2), _row(50, 3e-15, 2e-15, 2, 1, 2), _row(70, 1e-15, 4e-15, 1, 1, 2)]
    rows.insert(2, {**_row(5, 0, 0, 0, 0, 0), **dict.fromkeys(dr.CAVITY_COLUMNS)})  # a frame not measured
    s = dr.timeline_summary(rows)
    assert s["spall_onset_time"] == pytest.approx(3e-9)
    assert s["bulk_cavitation_onset_time"] == pytest.approx(9e-9)
    assert s["bulk_cavitation_onset_centroid"] == "0 0 1e-06" and s["bulk_cavitation_onset_volume"] == 1e-16
    assert s["hollow_onset_time"] == pytest.approx(40e-9)
    assert s["hollow_volume_50ns"] == 2e-15 and s["hollow_volume_70ns"] == 4e-15
    assert s["bulk_cavitation_volume_50ns"] == 3e-15 and s["bulk_cavitation_count_50ns"] == 2
    assert s["bulk_cavitation_volume_max"] == 3e-15 and s["hollow_volume_max"] == 4e-15
    short = dr.timeline_summary(rows[:3])
    assert short["hollow_volume_70ns"] is None and short["hollow_onset_time"] is None
    assert short["hollow_onset_volume"] is None
