"""Time each pass of one step on a droplet state part-way through the run (not at t = 0, where there
is no ablated layer and no cavitation yet).

    python bench/passes.py [THREADS] [PRESET] [TIME_S]     (defaults: 2, coarser, 20e-9)

Advances the default droplet (cpu, f64) to TIME_S, then times every pass after ``ti.sync()``, the
median of 10 calls after one untimed call: the mirror ghosts and the neighbour list, the gradients, the transport
velocity, the flux pass, a plain density summation over the same list (the floor of a pair loop),
the update, the stable step, and a whole step of dt = 0.
"""

import statistics
import sys
import time

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation
from laserdrop.sph import kernels
from laserdrop.sph.summation import DensitySummation


def timed(fn, reps: int = 10) -> float:
    """Median wall time of ``fn`` [ms] after one untimed call, each call followed by ``ti.sync()``."""
    fn()
    backend.sync()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        backend.sync()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def main() -> None:
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    preset = sys.argv[2] if len(sys.argv) > 2 else "coarser"
    t_state = float(sys.argv[3]) if len(sys.argv) > 3 else 20e-9
    backend.init("cpu", "f64", threads)
    cfg = scenes.resolve({"scene": "droplet"}, [f"droplet.preset='{preset}'"])
    sim = Simulation(cfg)
    sim.advance_to(t_state)
    ps, sch, nl = sim.ps, sim.scheme, sim.nl
    summation = DensitySummation(ps, kernels.make(cfg["scheme"]["kernel"], 3), nl)
    passes = {"ghosts, neighbour list": sim.prepare, "gradients": lambda: sch.gradients(0.0),
              "transport velocity": sch.transport.complete if sch.shifting else (lambda: None),
              "flux pass": sch.fluxes,
              "density summation": summation.run, "update (dt = 0)": lambda: sim.integrator.update(0.0),
              "stable step": sim.stable_dt, "whole step (dt = 0)": lambda: sim.step(0.0)}
    print(f"droplet {preset}, {sim.n} particles, t = {sim.t:.3g} s after {sim.steps} steps, "
          f"{nl.pairs()} list entries; cpu, f64, {threads} threads")
    for name, fn in passes.items():
        print(f"{name:22s} {timed(fn):8.2f} ms")


if __name__ == "__main__":
    main()
