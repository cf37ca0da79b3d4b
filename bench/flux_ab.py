"""Before/after of the flux pass in one process, on one droplet state: the low-noise way to compare
two versions of the pair loop (on a shared 2-core machine the same pass can differ by 1.5x between
processes, far less between two calls in one process).

    python bench/flux_ab.py BEFORE [AFTER] [THREADS] [PRESET] [TIME_S] [SOLVERS]
        (defaults: AFTER = the working tree, 2 threads, coarser, 20e-9, "adaptive,acoustic")

BEFORE (and AFTER, if a commit) is exported with ``git archive`` into a temporary directory as the
package ``laserdrop_<tag>`` (every import inside laserdrop is relative, so it runs as itself).  The
working tree advances the default droplet (cpu, f64) to TIME_S; then each version's SPHALE is built
on the same particles, neighbour list and transport velocity, and the flux passes are timed in
turn, 15 rounds after one untimed call each, every call followed by ``ti.sync()``.  Prints the
median and the minimum per version and solver, and the ratio of the medians.
"""

import importlib
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from laserdrop import backend, scenes
from laserdrop.app.simulation import Simulation

ROUNDS = 15


def export(commit: str, tag: str, into: Path):
    """The laserdrop package of ``commit`` importable as ``laserdrop_<tag>``."""
    repo = Path(__file__).resolve().parent.parent
    tar = subprocess.run(["git", "-C", str(repo), "archive", commit, "laserdrop"], check=True,
                         capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=tar, check=True)
    (into / "laserdrop").rename(into / f"laserdrop_{tag}")
    return importlib.import_module(f"laserdrop_{tag}")


def main() -> None:
    args = sys.argv[1:]
    before = args[0]
    after = args[1] if len(args) > 1 and args[1] != "-" else None
    threads = int(args[2]) if len(args) > 2 else 2
    preset = args[3] if len(args) > 3 else "coarser"
    t_state = float(args[4]) if len(args) > 4 else 20e-9
    solvers = (args[5] if len(args) > 5 else "adaptive,acoustic").split(",")
    backend.init("cpu", "f64", threads)
    cfg = scenes.resolve({"scene": "droplet"}, [f"droplet.preset='{preset}'"])
    sim = Simulation(cfg)
    sim.advance_to(t_state)
    ps, nl, sch = sim.ps, sim.nl, sim.scheme
    nl.build(ps.x, ps.support, ps.n)
    sch.gradients(0.0)
    if sch.shifting:
        sch.transport.complete()
    s = cfg["scheme"]
    tmp = Path(tempfile.mkdtemp())
    sys.path.insert(0, str(tmp))
    versions = {"before": export(before, "before", tmp)}
    versions["after"] = export(after, "after", tmp) if after else importlib.import_module("laserdrop")
    variants = {}
    for tag, pkg in versions.items():
        sph = importlib.import_module(f"{pkg.__name__}.sph")
        scheme = importlib.import_module(f"{sph.__name__}.scheme")
        kernels = importlib.import_module(f"{sph.__name__}.kernels")
        eos_funcs = importlib.import_module(f"{sph.__name__}.eos_funcs")
        for rs in solvers:
            variants[(tag, rs)] = scheme.SPHALE(ps, eos_funcs.TaitFuncs(sim.eos), kernels.make(s["kernel"], cfg["dim"]),
                                                nl, rs, s["limiter"], s["order"], sim.transport)
    ts = {k: [] for k in variants}
    for v in variants.values():
        v.fluxes()
        backend.sync()
    for _ in range(ROUNDS):
        for k, v in variants.items():
            t0 = time.perf_counter()
            v.fluxes()
            backend.sync()
            ts[k].append(time.perf_counter() - t0)
    print(f"flux pass, droplet {preset} at t = {sim.t:.3g} s ({sim.n} particles, {nl.pairs()} list entries), "
          f"cpu f64, {threads} threads; before = {before}, after = {after or 'working tree'}")
    med = {k: 1e3 * statistics.median(v) for k, v in ts.items()}
    for (tag, rs), m in med.items():
        print(f"  {tag:6s} {rs:9s} median {m:7.2f} ms  min {1e3 * min(ts[(tag, rs)]):7.2f} ms")
    for rs in solvers:
        print(f"  {rs}: after / before = {med[('after', rs)] / med[('before', rs)]:.3f}")


if __name__ == "__main__":
    main()
