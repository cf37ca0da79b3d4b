"""Stepping time of a full run against its mirrored part (the droplet's quarter, the 3D implosion's
octant), alternating in one process after warm-up steps: ms per step after ``ti.sync()``, the median
of the rounds, and the ratio full / mirrored.

    python bench/mirror_cost.py CASE [ROUNDS] [STEPS] [THREADS]     (CASE: droplet | implosion_3d)

The droplet is stepped to 10 ns first (a state with the shock inside), the implosion 3 steps; one
JSON line on stdout.
"""

import json
import statistics
import sys
import time

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation

CASES = {"droplet": ({"scene": "droplet"}, [], '["x", "y"]'),
         "implosion_3d": ({"scene": "implosion"}, ["dim=3", "implosion.resolution=29.0"], '["x", "y", "z"]')}


def main() -> None:
    case = sys.argv[1]
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    steps = int(sys.argv[3]) if len(sys.argv) > 3 else 20
    backend.init("cpu", "f64", threads=int(sys.argv[4]) if len(sys.argv) > 4 else 2)
    raw, over, planes = CASES[case]
    sims = {}
    for tag, sym in (("full", "[]"), ("mirrored", planes)):
        sim = Simulation(scenes.resolve(raw, [*over, f"domain.symmetry={sym}", "output.render=false"]))
        if case == "droplet":
            sim.advance_to(10e-9)
        else:
            sim.advance_steps(3)
        sims[tag] = sim
    ms: dict[str, list[float]] = {"full": [], "mirrored": []}
    for _ in range(rounds):
        for tag, sim in sims.items():
            backend.sync()
            t0 = time.perf_counter()
            sim.advance_steps(steps)
            backend.sync()
            ms[tag].append((time.perf_counter() - t0) / steps * 1e3)
    med = {k: statistics.median(v) for k, v in ms.items()}
    print(json.dumps({"case": case, "particles": {k: s.n for k, s in sims.items()}, "ms_per_step": ms,
                      "median_ms": med, "ratio": med["full"] / med["mirrored"]}))


if __name__ == "__main__":
    main()
