"""2D: the implosion scene conserves mass and momentum, keeps the lattice's symmetry, converges."""

import numpy as np
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation


def test_implosion_2d_conservation_symmetry_and_focusing():
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "implosion"}, ["implosion.resolution=14.0", "output.render=false"])
    sim = Simulation(cfg)
    x0 = sim.initial.positions
    key = {tuple(np.round(p * 1e9).astype(np.int64)): i for i, p in enumerate(x0)}
    mir = [np.array([key[tuple(np.round(p * m * 1e9).astype(np.int64))] for p in x0])
           for m in (np.array([-1, 1]), np.array([1, -1]))]
    swap = np.array([key[tuple(np.round(p[::-1] * 1e9).astype(np.int64))] for p in x0])
    m0 = (sim.initial.volumes * sim.initial.density).sum()
    r_peak = []
    for t in (2e-9, 4e-9, 6e-9):
        sim.advance_to(t)
        f = sim.fields()
        inner = np.linalg.norm(f["x"], axis=1) < 0.8 * cfg["implosion"]["radius"]
        k = np.flatnonzero(inner)[np.argmax(f["pressure"][inner])]
        r_peak.append(np.linalg.norm(f["x"][k]))
    assert r_peak[0] > r_peak[1] > r_peak[2]  # the shock converges
    assert abs(f["mass"].sum() - m0) <= 1e-13 * m0
    scale = np.linalg.norm(f["momentum"], axis=1).sum()
    assert np.all(np.abs(f["momentum"].sum(axis=0)) <= 1e-13 * scale)
    ps = np.abs(f["pressure"]).max()
    for idx in (*mir, swap):
        assert np.allclose(f["pressure"], f["pressure"][idx], rtol=0, atol=1e-8 * ps)


def test_implosion_3d_and_expansion_against_the_radial_reference():
    """A coarse 3D ball and a 2D expansion follow the radial reference (the reference itself is tested in
    tests/reference/test_radial.py)."""
    use_backend("cpu", "f64")
    errors = []
    for res in (8.0, 12.0):  # the shell 0.5-0.6 R is only 0.8 and 1.2 spacings thick here
        cfg = scenes.resolve({"scene": "implosion"}, ["dim=3", f"implosion.resolution={res}", "output.render=false",
                                                      "implosion.reference_cells=800"])
        sim = Simulation(cfg)
        sim.advance_to(2e-9)
        errors.append(sim.scene.measure(1, sim.t, sim.fields())["l1_pressure_jump"])
    assert errors[1] < errors[0] < 0.2  # measured 0.138, 0.113
    cfg = scenes.resolve({"scene": "implosion"}, ["implosion.resolution=20.0", "implosion.pressure=0.0",
                                                  "implosion.expansion_velocity=30.0", "eos.p_cut=-1.9e9",
                                                  "output.render=false", "implosion.reference_cells=800"])
    sim = Simulation(cfg)
    sim.advance_to(6e-9)
    row = sim.scene.measure(1, sim.t, sim.fields())
    assert row["p_center_reference"] < -0.3e9  # the centre is in tension, held at -1.9 GPa
    assert abs(row["p_center"] / row["p_center_reference"] - 1) < 0.03
    assert row["r_cavity"] == 0.0 and row["r_cavity_reference"] == 0.0


def test_cavitated_core_seen_past_an_empty_centre_bin():
    """The 3D lattice has no particle at the origin: the centre bin is empty and must not hide the core."""
    use_backend("cpu", "f64")
    cfg = scenes.resolve({"scene": "implosion"}, ["dim=3", "implosion.resolution=12", "time.end=9e-9",
                                                  "output.render=false", "implosion.pressure=0.0",
                                                  "implosion.expansion_velocity=2.0", "eos.p_cut=-50e6"])
    sim = Simulation(cfg)
    sim.advance_to(9e-9)
    f = sim.fields()
    r = np.linalg.norm(f["x"], axis=1)
    assert r.min() > 0.8 * 25e-6 / 12  # the first bin (R / resolution wide) holds no particle
    ref = sim.scene.reference_solution().at(sim.t).r_cavity
    got = sim.scene.cavity_radius(f)
    assert ref > 0 and 0.5 * ref < got < 1.5 * ref, (got, ref)


def test_the_radial_reference_is_shared_by_resolutions_and_only_by_them():
    use_backend("cpu", "f64")
    base = ["time.end=1e-9", "output.frames=2", "output.render=false", "implosion.reference_cells=200"]
    a, b, c = (Simulation(scenes.resolve({"scene": "implosion"}, base + extra)).scene for extra in
               (["implosion.resolution=8.0"], ["implosion.resolution=10.0"], ["implosion.pressure=5e9"]))
    assert a.reference_solution() is b.reference_solution()  # the resolution is not an input of it
    assert c.reference_solution() is not a.reference_solution()
    assert c.reference_solution().at(1e-9).p.max() < a.reference_solution().at(1e-9).p.max()
