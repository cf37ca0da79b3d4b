"""The stable step is the ALE Courant condition cfl h / (c + |u - u0|): the same in every frame."""

from __future__ import annotations

import numpy as np
from conftest import use_backend

from laserdrop import scenes
from laserdrop.app.simulation import Simulation

SMALL = ["droplet.preset='custom'", "droplet.resolution=5.0", "output.render=false"]


def _steps(extra: list[str], n: int = 12) -> tuple[list[float], Simulation]:
    sim = Simulation(scenes.resolve({"scene": "droplet"}, [*SMALL, *extra]))
    dts = []
    for _ in range(n):
        dts.append(sim.stable_dt())
        sim.step(dts[-1])
    return dts, sim


def test_a_translating_droplet_takes_the_steps_of_one_at_rest():
    """At 500 m/s the steps with c + |u| were up to 9% shorter (measured on that step); with the slip
    |u - u0| of the transport velocity they are those of the droplet at rest to round-off, and so is
    its pressure."""
    use_backend("cpu", "f64")
    rest, a = _steps([])
    moving, b = _steps(["perturb.velocity=[500.0, 0.0, 0.0]"])
    np.testing.assert_allclose(moving, rest, rtol=1e-9)
    fa, fb = a.fields(), b.fields()
    scale = np.abs(fa["pressure"]).max()
    assert np.abs(fa["pressure"] - fb["pressure"]).max() < 1e-6 * scale
    assert fb["slip"].max() < 0.2 * a.eos.c0  # the slip is the shifting velocity and the half-step
