"""What the flux pass's parts cost, and how many pairs take the adaptive solver's strong-jump branch.

    python bench/flux_parts.py [THREADS] [TIME_S]      (defaults: 2, 20e-9)

1. The default droplet (cpu, f64) advanced to TIME_S; the flux pass of six schemes on that one state
   (one process, the same particles and list, timed in turn: medians of 12 after ``ti.sync()``):
   adaptive or acoustic solver x MUSCL with van Albada, minmod or no limiter, or Godunov (no
   reconstruction).  The differences are what the limiter, the reconstruction and the adaptive
   solver's strong-jump branch cost.
2. The default droplet from t = 0 to 70 ns: at eight times the share of list entries whose jump is
   strong (the adaptive solver's test on the reconstructed states, as in the flux pass) and of the
   particles that have at least one: what a second pass for the strong pairs only would redo.
"""

import statistics
import sys
import time

import taichi as ti

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation
from laserdrop.sph import riemann as rm
from laserdrop.sph.scheme import R_TINY, SPHALE

SCHEMES = {"adaptive, MUSCL, van_albada (default)": ("adaptive", "van_albada", "muscl"),
           "adaptive, MUSCL, minmod": ("adaptive", "minmod", "muscl"),
           "adaptive, MUSCL, unlimited": ("adaptive", "unlimited", "muscl"),
           "acoustic, MUSCL, van_albada": ("acoustic", "van_albada", "muscl"),
           "adaptive, Godunov": ("adaptive", "van_albada", "godunov"),
           "acoustic, Godunov": ("acoustic", "van_albada", "godunov")}
TIMES = (0.3e-9, 1e-9, 2e-9, 5e-9, 10e-9, 20e-9, 40e-9, 70e-9)


@ti.data_oriented
class StrongCount(SPHALE):
    """Counts the list entries the adaptive solver takes as strong (its own test, on the same states)."""

    def __init__(self, *args):
        super().__init__(*args)
        self.counts = ti.field(ti.i32, 2)  # strong entries, particles with one

    @ti.kernel
    def count(self):
        ps, nl, eos = self.ps, self.nl, self.eos
        b = ti.static(eos.B)
        c_fl = ti.static(rm._floor_state(eos)[1])
        self.counts[0] = 0
        self.counts[1] = 0
        for i in range(ps.n):
            x_i, p_i, u_i, rho_i, c_i = ps.x[i], ps.p_half[i], ps.u_half[i], ps.rho_half[i], ps.c[i]
            gp_i, gu_i = self._grads(i)
            m = 0
            for k in range(nl.count[i]):
                j = nl.nbr[i, k]
                d = ps.x[j] - x_i
                gp_j, gu_j = self._grads(j)
                s_i, v_i = self._reconstruct(0.5 * d, p_i, u_i, rho_i, c_i, gp_i, gu_i, ps.p_half[j], ps.u_half[j],
                                             ps.rho_half[j])
                s_j, v_j = self._reconstruct(-0.5 * d, ps.p_half[j], ps.u_half[j], ps.rho_half[j], ps.c[j], gp_j,
                                             gu_j, p_i, u_i, rho_i)
                e = d / ti.max(d.norm(), R_TINY)
                q_l = s_i[1] + b
                q_r = s_j[1] + b
                iq = (1.0 / eos.n) / (q_l * q_r)
                jump = ti.abs(s_i[1] - s_j[1]) + 0.5 * (s_i[0] * s_i[2] + s_j[0] * s_j[2]) * ti.abs((v_i - v_j).dot(e))
                weak = jump * iq * ti.max(q_l, q_r) < rm.ADAPTIVE_EPS
                if ti.static(c_fl > 0.0):
                    weak = weak or ti.min(s_i[2], s_j[2]) < rm.CAVITATED_C * c_fl
                if not weak:
                    m += 1
            ti.atomic_add(self.counts[0], m)
            if m > 0:
                ti.atomic_add(self.counts[1], 1)


def prepare(sim: Simulation) -> None:
    """Neighbours, gradients and transport velocity of the current state (what the flux pass reads)."""
    sim.nl.build(sim.ps.x, sim.ps.support, sim.ps.n)
    sim.scheme.gradients(0.0)
    if sim.scheme.shifting:
        sim.scheme.transport.complete()


def droplet_at(threads: int, t_state: float) -> Simulation:
    """The default droplet (cpu, f64, ``threads``) advanced to ``t_state`` [s], ready for a flux pass."""
    backend.init("cpu", "f64", threads)
    sim = Simulation(scenes.resolve({"scene": "droplet"}, []))
    sim.advance_to(t_state)
    prepare(sim)
    return sim


def main() -> None:
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    t_state = float(sys.argv[2]) if len(sys.argv) > 2 else 20e-9
    sim = droplet_at(threads, t_state)
    cfg = sim.cfg
    ps, nl, sch = sim.ps, sim.nl, sim.scheme
    variants = {name: SPHALE(ps, sch.eos, sch.kernel, nl, rs, lim, order, sim.transport)
                for name, (rs, lim, order) in SCHEMES.items()}
    ts = {k: [] for k in variants}
    for v in variants.values():
        v.fluxes()
        backend.sync()
    for _ in range(12):
        for k, v in variants.items():
            t0 = time.perf_counter()
            v.fluxes()
            backend.sync()
            ts[k].append(time.perf_counter() - t0)
    print(f"flux pass, default droplet at t = {sim.t:.3g} s ({sim.n} particles, {nl.pairs()} list entries), "
          f"cpu, f64, {threads} threads, medians of 12:")
    for k, t in ts.items():
        print(f"  {k:40s} {1e3 * statistics.median(t):7.2f} ms")
    s = cfg["scheme"]
    sim = Simulation(cfg)
    counter = StrongCount(sim.ps, sim.scheme.eos, sim.scheme.kernel, sim.nl, s["riemann"], s["limiter"], s["order"],
                          sim.transport)
    print("strong jumps (the adaptive solver's strong-jump branch) from t = 0:")
    for t in TIMES:
        sim.advance_to(t)
        prepare(sim)
        counter.count()
        strong, with_one = (int(v) for v in counter.counts.to_numpy())
        pairs = sim.nl.pairs()
        print(f"  t = {t * 1e9:5.1f} ns (step {sim.steps:3d}): {100 * strong / pairs:5.1f}% of {pairs} list entries, "
              f"{100 * with_one / sim.n:5.1f}% of the particles have one")


if __name__ == "__main__":
    main()
