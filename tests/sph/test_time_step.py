"""The stable step is the ALE Courant condition cfl h / (c + |u - u0|): the same in every frame; it comes
with the rest of the step's report in one host read."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import use_backend

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation
from laserdrop.errors import PhysicsError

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


# scenes/droplet.toml (the quarter x > 0, y > 0 with mirror ghosts), small
QUARTER = ["droplet.preset='custom'", "droplet.resolution=5.0", "output.render=false"]


def test_one_host_read_per_step_and_what_it_brings():
    """The step's report is the only device-to-host read of the time loop: stable step, first invalid
    particle, energy, pair count, neighbour status and ghosts wanted, in one small field."""
    use_backend("cpu", "f64")
    sim = Simulation(scenes.load("droplet", QUARTER))
    assert sim.mirror is not None
    reads = backend.host_reads()
    sim.advance_steps(6)
    assert backend.host_reads() - reads == 6 and sim.host_reads_per_step == 1.0
    dt = sim.stable_dt()
    rep = sim.integrator.last
    f = sim.fields(whole=False)
    assert rep["bad"] == -1 and 0.0 < dt <= sim.integrator.cfl * np.min(f["h"] / (f["sound_speed"] + f["slip"]))
    assert rep["pairs"] == sim.nl.pairs() > 0
    wanted = rep["ghosts"]
    assert sim.mirror.select() == sim.n + wanted and wanted > 0
    sim.advance_to(sim.t + 3 * dt)
    assert sim.host_reads_per_step == 1.0


def test_neighbour_errors_are_raised_from_the_report():
    """The neighbour list's status reaches the host in the report; the step raises before it changes
    anything, with the messages of the old host checks."""
    use_backend("cpu", "f64")
    sim = Simulation(scenes.load("droplet", [*QUARTER, "scheme.max_neighbors=10"]))
    with pytest.raises(PhysicsError, match=r"at step 1, t=0 s: particle \d+ has \d+ neighbours, more than "
                                           r"max_neighbors=10: raise scheme.max_neighbors"):
        sim.advance_steps(1)
    sim = Simulation(scenes.load("droplet", QUARTER))
    st = sim.state()
    st["arrays"]["x"][3, 1] = np.nan
    sim.load_state(st)
    x0 = sim.ps.x.to_numpy()[: sim.n]
    with pytest.raises(PhysicsError, match=r"at step 1, t=0 s: neighbour search: \d+ positions or support radii are "
                                           "NaN or infinite"):
        sim.advance_steps(1)
    assert np.array_equal(sim.ps.x.to_numpy()[: sim.n], x0, equal_nan=True)  # nothing was updated
