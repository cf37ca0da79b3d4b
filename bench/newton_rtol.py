"""The ``exact`` Riemann solver's Newton stop per float precision: speed and accuracy of the star state.

    python bench/newton_rtol.py [PAIRS]          (default 200,000 random pairs; cpu, one thread)

Each configuration runs in its own process (the tolerance is read when the kernel compiles): f32 with
the f64 tolerance (1e-10), f32 with ``NEWTON_RTOL['f32']``, and f64.  Pairs: tin states with p uniform
in [0, 20] GPa and u in [-300, 300] m/s on each side.  Printed:
the best of three walls of :func:`~laserdrop.sph.riemann.evaluate` (after a compiling call) and the
largest |p* - p*_exact| / (|p*_exact| + B) over every 1000th pair against
:mod:`laserdrop.reference.tait_riemann`.
"""

import subprocess
import sys
import time

import numpy as np

TIN = dict(rho0=7300.0, c0=2000.0, n=7.15)


def measure(precision: str, rtol: float, pairs: int) -> str:
    from laserdrop import backend

    backend.init("cpu", precision, threads=1)
    from laserdrop.reference import tait_riemann as exact
    from laserdrop.sph import riemann
    from laserdrop.sph.eos import Tait
    from laserdrop.sph.eos_funcs import TaitFuncs

    riemann.NEWTON_RTOL[precision] = rtol
    eos, ref_eos = Tait(**TIN, p_cut=-1.9e9), Tait(**TIN, p_cut=-np.inf)
    rng = np.random.default_rng(1)
    p, u = rng.uniform(0, 2e10, (pairs, 2)), rng.uniform(-300, 300, (pairs, 2))
    rho = eos.density(p)
    rows = np.stack([rho[:, 0], u[:, 0], eos.pressure_tait(rho[:, 0]), eos.sound_speed(rho[:, 0]),
                     rho[:, 1], u[:, 1], eos.pressure_tait(rho[:, 1]), eos.sound_speed(rho[:, 1])], axis=1)
    funcs = TaitFuncs(eos)
    riemann.evaluate("exact", funcs, rows[:8])
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        got = riemann.evaluate("exact", funcs, rows)
        walls.append(time.perf_counter() - t0)
    err = 0.0
    for k in range(0, pairs, 1000):
        ps = exact.star_state(rho[k, 0], u[k, 0], rho[k, 1], u[k, 1], ref_eos).p
        err = max(err, abs(got[k, 2] - ps) / (abs(ps) + eos.B))
    return f"| {precision} | {rtol:g} | {min(walls):.3f} | {err:.2g} |"


def main() -> None:
    if len(sys.argv) == 4:  # one configuration, in a process of its own
        print(measure(sys.argv[1], float(sys.argv[2]), int(sys.argv[3])))
        return
    pairs = sys.argv[1] if len(sys.argv) > 1 else "200000"
    from laserdrop.sph.riemann import NEWTON_RTOL

    print(f"`exact` on {int(pairs):,} random pairs, cpu, one thread\n")
    print("| precision | Newton stop (relative to abs(p) + B) | wall [s] | largest error of p* over abs(p*) + B |")
    print("|---|---|---|---|")
    for prec, rtol in (("f32", NEWTON_RTOL["f64"]), ("f32", NEWTON_RTOL["f32"]), ("f64", NEWTON_RTOL["f64"])):
        out = subprocess.run([sys.executable, __file__, prec, repr(rtol), pairs], capture_output=True, text=True,
                             check=True).stdout
        print(out.strip().splitlines()[-1], flush=True)


if __name__ == "__main__":
    main()
