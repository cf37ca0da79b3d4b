"""Does the order of the particles in memory matter?  The issue's idea "particles reordered by cell
so that neighbours are near in memory", measured before it is built.

    python bench/order.py [THREADS] [PRESET] [TIME_S] [ROUNDS]   (defaults: 2, coarser, 20e-9, 6)

Advances the default droplet (cpu, f64) to TIME_S, then times the passes of one step with the
particles in three orders: as the run holds them (the set-up's lattice order), sorted by the
neighbour list's cells (the order a reordering would keep), and shuffled (the worst case: no
locality).  The orders are timed in turn, ``ROUNDS`` rounds, each round loading the permuted state,
one untimed step of dt = 0, then per pass one untimed call and the median of 3 after ``ti.sync()``;
printed: the median over the rounds and, for each order, the mean |i - j| of the list entries (how
far apart in memory a particle's neighbours are).
"""

import statistics
import sys

import numpy as np
from passes import timed  # bench/passes.py: median after ti.sync(), one untimed call first

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation


def main() -> None:
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    preset = sys.argv[2] if len(sys.argv) > 2 else "coarser"
    t_state = float(sys.argv[3]) if len(sys.argv) > 3 else 20e-9
    rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 6
    backend.init("cpu", "f64", threads)
    cfg = scenes.resolve({"scene": "droplet"}, [f"droplet.preset='{preset}'"])
    sim = Simulation(cfg)
    sim.advance_to(t_state)
    ps, sch, nl = sim.ps, sim.scheme, sim.nl
    base = ps.state()
    nl.build(ps.x, ps.support, ps.n)
    rng = np.random.default_rng(1)
    perms = {"as held": np.arange(ps.n), "by cell": nl.order().copy(), "shuffled": rng.permutation(ps.n)}
    passes = {"neighbour list": lambda: nl.build(ps.x, ps.support, ps.n), "gradients": lambda: sch.gradients(0.0),
              "flux pass": sch.fluxes, "whole step (dt = 0)": lambda: sim.step(0.0)}
    times = {(o, p): [] for o in perms for p in passes}
    spread = {}
    for _ in range(rounds):
        for name, perm in perms.items():
            ps.load_state({k: v[perm] for k, v in base.items()})
            sim.step(0.0)
            backend.sync()
            if name not in spread:
                cnt = nl.count.to_numpy()[: ps.n]
                nbr = nl.nbr.to_numpy()[: ps.n]
                own = np.repeat(np.arange(ps.n), cnt)
                other = np.concatenate([nbr[i, : cnt[i]] for i in range(ps.n)])
                spread[name] = float(np.abs(other - own).mean())
            for p, fn in passes.items():
                times[(name, p)].append(timed(fn, 3))
    print(f"droplet {preset}, {ps.n} particles, t = {sim.t:.3g} s, {nl.pairs()} list entries; cpu, f64, "
          f"{threads} threads; medians over {rounds} rounds [ms]")
    print(f"{'order':10s} {'mean |i-j|':>10s} " + " ".join(f"{p:>20s}" for p in passes))
    for name in perms:
        row = " ".join(f"{statistics.median(times[(name, p)]):20.2f}" for p in passes)
        print(f"{name:10s} {spread[name]:10.0f} {row}")


if __name__ == "__main__":
    main()
