"""One case of the acoustic suite at any resolution, resumable: for the 3D quarter at the R/dx where the
rings pass (100-150), which runs for hours on a few cores.

    python bench/acoustic_case.py rz|3d R_DX WORK [THREADS]      (default: 1 thread)

The weak-load droplet of :mod:`laserdrop.app.validation.acoustic` (rings, or the 3D quarter), cpu, f64.
The state and the histories so far are saved in the folder WORK every 10 minutes and on Ctrl-C or
SIGTERM; the same command goes on from there (one thread: bitwise).  At the end: the suite's rows
(impulses, L1, peaks at z = +R/2, 0, -R/2) and its check, printed and written to WORK/result.json.
"""

import json
import sys
import time
from pathlib import Path

from laserdrop import backend
from laserdrop.app.runner import Interrupted
from laserdrop.app.validation import acoustic


def main() -> None:
    geometry, res, work = sys.argv[1], float(sys.argv[2]), Path(sys.argv[3])
    threads = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    backend.init("cpu", "f64", threads=threads)
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        rows, check, _ = acoustic.case(geometry, acoustic.setup(geometry, res), work)
    except (KeyboardInterrupt, Interrupted):
        sys.exit(130)
    out = {"geometry": geometry, "resolution": res, "threads": threads, "wall_s_this_call": time.perf_counter() - t0,
           "worst": check.value, "passed": check.passed, "rows": rows}
    (work / "result.json").write_text(json.dumps(out, indent=1, default=float))
    for r in rows:
        print(f"z = {r['z_um']:+.1f} um: compression {r['compression_ratio']:.4f}, tension {r['tension_ratio']:.4f}, "
              f"L1 {r['l1']:.3f}, peak {r['peak_ratio']:.3f}")
    print(f"check {check.name}: {check.value:.4f} ({'passes' if check.passed else 'fails'}); {work / 'result.json'}")


if __name__ == "__main__":
    main()
