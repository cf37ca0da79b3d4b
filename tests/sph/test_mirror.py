"""Mirror symmetry planes: the kept part with ghosts gives the full run's answer to round-off.

Equality cases (small versions of the ones in docs/validation.md): a coarse lattice droplet (x, y), a
2D implosion quadrant past its focus, a 3D implosion octant, the half two-rarefaction tube.  Then the
ghosts themselves at the corners of two and three planes, the growth of the ghost slots, the
outputs of a symmetric run, and the refusal of set-ups that are not symmetric.
"""

import json

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.cli import main
from laserdrop.app.simulation import Simulation
from laserdrop.errors import ConfigError
from laserdrop.io.vtk import read_vtu
from laserdrop.sph.mirror import Mirror
from laserdrop.sph.particles import ParticleSet

FIELDS = ("x", "density", "pressure", "velocity", "volume", "mass", "h", "momentum")


def _matched(f: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Fields sorted by position (rounded to 1e-12 m: far below the spacing, far above round-off)."""
    q = np.round(f["x"] / 1e-12).astype(np.int64)
    order = np.lexsort(q.T[::-1])
    return {k: np.asarray(f[k])[order] for k in FIELDS}


def _pair(base, overrides, axes, t_end):
    """(full, symmetric) simulations of one scene advanced to ``t_end`` [s]."""
    out = []
    for sym in ([], axes):
        cfg = scenes.resolve(base, [*overrides, f"domain.symmetry={json.dumps(sym)}"])
        sim = Simulation(cfg)
        sim.advance_to(t_end)
        out.append(sim)
    return out


def _assert_equal(full: Simulation, half: Simulation, rtol: float = 1e-9) -> None:
    assert half.n_body == full.n and half.n < full.n
    assert half.steps == full.steps
    a, b = _matched(full.fields()), _matched(half.fields())
    for k in FIELDS:
        scale = max(float(np.abs(a[k]).max()), 1e-300)
        assert float(np.abs(a[k] - b[k]).max()) <= rtol * scale, k


@pytest.mark.slow
def test_quarter_droplet_equals_full_droplet():
    use_backend("cpu", "f64")
    full, quarter = _pair({"scene": "droplet"}, ["droplet.preset='custom'", "droplet.resolution=6.0"],
                          ["x", "y"], 2e-9)
    assert quarter.n_body == 4 * quarter.n
    _assert_equal(full, quarter)
    # the whole body's totals: mass as the full run's, momentum across the planes zero
    fq = quarter.fields()
    assert np.isclose(fq["mass"].sum(), full.fields()["mass"].sum(), rtol=1e-14)
    mom = fq["momentum"].sum(axis=0)
    scale = np.abs(fq["momentum"]).sum()
    assert abs(mom[0]) <= 1e-15 * scale and abs(mom[1]) <= 1e-15 * scale


def test_implosion_quadrant_and_octant_equal_full():
    use_backend("cpu", "f64")
    base = {"scene": "implosion"}
    full, quad = _pair(base, ["implosion.resolution=16.0", "output.render=false"], ["x", "y"], 6e-9)  # focus ~4.5 ns
    _assert_equal(full, quad)
    full, octant = _pair(base, ["dim=3", "implosion.resolution=6.0", "output.render=false"], ["x", "y", "z"], 3e-9)
    assert octant.n_body == 8 * octant.n
    _assert_equal(full, octant)


def test_half_two_rarefaction_tube_equals_full():
    use_backend("cpu", "f64")
    tube = ["tube.particles=400", "tube.length=1e-3", "tube.left.pressure=0.0", "tube.right.pressure=0.0",
            "tube.left.velocity=-50.0", "tube.right.velocity=50.0", "eos.p_cut=-1.9e9"]
    full, half = _pair({"scene": "shock_tube"}, tube, ["x"], 100e-9)
    _assert_equal(full, half)
    p = half.fields()["pressure"]
    assert p.min() < -0.5e9  # held in tension (the exact p* is -0.693 GPa)


def _corner_set(dim: int, axes, positions, velocity):
    use_backend("cpu", "f64")
    n = len(positions)
    ps = ParticleSet(dim, n, 8 * n)
    pos = np.asarray(positions, dtype=float)
    ps.set_state(pos, np.full(n, 1e-18), np.full(n, 7300.0), np.asarray(velocity, dtype=float), np.full(n, 1e-6))
    grad = np.arange(n * dim * dim, dtype=float).reshape(n, dim, dim) + 1.0
    ps.grad_u.from_numpy(np.concatenate([grad, np.zeros((7 * n, dim, dim))]))
    mirror = Mirror(ps, axes)
    total = mirror.select()
    g = slice(n, total)
    mom = ps.mom.to_numpy()
    return (mirror, total, ps.x.to_numpy()[g], mom[g], ps.grad_u.to_numpy()[g], mirror.src.to_numpy(), mom[:n], grad)


@pytest.mark.parametrize("dim", [2, 3])
def test_corner_ghosts(dim):
    # support 2 um (h = 1 um): particle 0 near the corner of all planes, 1 near the x plane only, 2 far
    pos = [[0.5e-6] * dim, [0.5e-6] + [10e-6] * (dim - 1), [10e-6] * dim]
    vel = [[1.0 + k for k in range(dim)], [4.0] * dim, [7.0] * dim]
    axes = tuple(range(dim))
    mirror, total, xg, mg, gg, src, mom, grad = _corner_set(dim, axes, pos, vel)
    images = 2**dim - 1
    assert mirror.count == images + 1 and total == 3 + images + 1  # all images of 0, one of 1, none of 2
    src = src[: mirror.count]
    assert sorted(src.tolist()) == [0] * images + [1]
    x0 = np.asarray(pos[0])
    got = {tuple(np.sign(x)) for x, s in zip(xg, src) if s == 0}
    want = {tuple(s) for s in np.array(np.meshgrid(*[[-1.0, 1.0]] * dim)).reshape(dim, -1).T if (s < 0).any()}
    assert got == want
    for x, m, gu, s in zip(xg, mg, gg, src):
        sign = np.sign(x) / np.sign(np.asarray(pos[s]))
        assert np.array_equal(np.abs(x), np.abs(np.asarray(pos[s])))
        assert np.array_equal(m, sign * mom[s])
        assert np.array_equal(gu, np.outer(sign, sign) * grad[s])
    assert np.all(np.linalg.norm(xg - x0, axis=1) > 0)


def test_ghost_slots_grow_and_the_step_is_redone():
    use_backend("cpu", "f64")
    over = ["implosion.resolution=16.0", "output.render=false", 'domain.symmetry=["x", "y"]']
    ref = Simulation(scenes.resolve({"scene": "implosion"}, over))
    ref.advance_steps(3)
    sim = Simulation(scenes.resolve({"scene": "implosion"}, over))
    sim._allocate(sim.n, 8)  # far too few ghost slots
    sim.advance_steps(3)
    assert sim.mirror.capacity > 8
    for k in FIELDS:
        assert np.array_equal(sim.fields()[k], ref.fields()[k]), k


def test_symmetric_run_outputs_show_the_whole_body(tmp_path):
    base = ["--set", "implosion.resolution=12.0", "--set", "time.end=1e-9", "--set", "output.frames=1",
            "--set", "output.render=false", "--set", 'domain.symmetry=["x", "y"]', "--threads", "1"]
    scene = tmp_path / "imp.toml"
    scene.write_text('scene = "implosion"\ndim = 2\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "whole"), *base]) == 0
    assert main(["run", str(scene), "--out", str(tmp_path / "kept"), *base, "--set", "output.mirror=false"]) == 0
    s = json.loads((tmp_path / "whole" / "summary.json").read_text())
    assert s["particles"] == 4 * s["particles_simulated"] and s["symmetry"] == ["x", "y"]
    assert s["mass_drift_rel"] < 1e-14
    xw, _ = read_vtu(tmp_path / "whole" / "particles_0001.vtu")
    xk, _ = read_vtu(tmp_path / "kept" / "particles_0001.vtu")
    assert len(xw) == s["particles"] and len(xk) == s["particles_simulated"]
    assert (xk[:, :2] > 0).all() and (xw[:, 0] < 0).any()
    import pyvista as pv

    assert list(pv.read(tmp_path / "kept" / "particles_0001.vtu").field_data["MirrorPlanes"]) == [0, 1]


@pytest.mark.parametrize("scene,over,text", [
    ("droplet", ["droplet.packing='pseudo_grid'", 'domain.symmetry=["x"]'], "pseudo-grid"),
    ("droplet", ['domain.symmetry=["z"]'], "laser"),
    ("droplet", ["perturb.jitter=0.1", 'domain.symmetry=["x"]'], "jitter"),
    ("droplet", ["perturb.velocity=[0.0, 5.0, 0.0]", 'domain.symmetry=["x", "y"]'], "crosses the mirror plane y"),
    ("shock_tube", ['domain.symmetry=["x"]'], "tube.left.pressure"),
    ("shock_tube", ['domain.symmetry=["y"]'], "axes 'x'"),
    ("implosion", ['domain.symmetry=["x", "x"]'], "at most once"),
])
def test_asymmetric_set_ups_are_refused(scene, over, text):
    with pytest.raises(ConfigError) as exc:
        scenes.resolve({"scene": scene}, over)
    msg = str(exc.value)
    assert "domain.symmetry" in msg or "perturb" in msg
    assert text in msg and "\n" not in msg


def test_refusal_on_the_command_line_is_one_line_and_exit_2(tmp_path, capsys):
    scene = tmp_path / "d.toml"
    scene.write_text('scene = "droplet"\n[droplet]\npacking = "pseudo_grid"\n[domain]\nsymmetry = ["x", "y"]\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "domain.symmetry" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
