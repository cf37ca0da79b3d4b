"""What the droplet's acoustic shortfall is made of: the acoustic suite's rings case with one scheme key
changed at a time, against the same linear-acoustics reference.

    python bench/acoustic_scheme.py [R_DX] [THREADS]      (defaults: 40, the suite's --quick rings; 1 thread)

Each variant is the weak-load droplet of :mod:`laserdrop.app.validation.acoustic` (10 MPa in a 5 um
shell, to 20 ns) in rings at R/dx = R_DX, cpu, f64; prints a markdown table of the compression and
tension impulses at z = +R/2 and at the centre over the reference's, and each variant's wall.
"""

import sys
import time

from laserdrop import backend
from laserdrop.app.validation import acoustic

VARIANTS = [
    ("the droplet's scheme (MUSCL, van_albada, adaptive)", []),
    ("limiter van_leer", ["scheme.limiter='van_leer'"]),
    ("limiter unlimited", ["scheme.limiter='unlimited'"]),
    ("Riemann exact", ["scheme.riemann='exact'"]),
    ("Riemann zhang (low dissipation)", ["scheme.riemann='zhang'"]),
    ("no transport velocity (shift = shift_xsph = 0)", ["scheme.shift=0.0", "scheme.shift_xsph=0.0"]),
    ("Godunov (first order)", ["scheme.order='godunov'"]),
]


def main() -> None:
    res = float(sys.argv[1]) if len(sys.argv) > 1 else 40.0
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    backend.init("cpu", "f64", threads=threads)
    base = acoustic.setup("rz", res)
    lines = [f"rings, R/dx {res:g}: impulses over the reference's", "",
             "| variant | compression, z = +R/2 | tension, z = +R/2 | compression, centre | wall [s] |",
             "|---|---|---|---|---|"]
    for label, over in VARIANTS:
        t0 = time.perf_counter()
        rows, _, _ = acoustic.case("rz", [*base, *over])
        top, centre = rows[0], rows[1]
        lines.append(f"| {label} | {top['compression_ratio']:.3f} | {top['tension_ratio']:.3f} | "
                     f"{centre['compression_ratio']:.3f} | {time.perf_counter() - t0:.0f} |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
