"""The 3D implosion past the full validation's finest ball: does its error keep falling with resolution?

    python bench/implosion_3d.py [RESOLUTIONS] [THREADS] [OUT] [EARLIER_CSV]
        (defaults: "73,100", 2, runs/implosion_3d; EARLIER_CSV: rows of an earlier run to add)

`laserdrop validate` (full) runs the spherical implosion at R/dx = 41, 58, 73 as octants (mirror
planes x, y, z); its 3D checks are resolution-limited (docs/validation.md).  This runs the same measure
(:func:`laserdrop.app.validation.radial.implosion_row`: 40 frames to 9 ns, the focus from 121
centre-pressure samples) at the resolutions given, cpu, f64, writes
``implosion_3d.{csv,md}`` (with the earlier rows, if given) and prints the checks as validate judges
them at the finest resolution, with the rate over all rows.
"""

import csv
import sys
import time
from pathlib import Path

from laserdrop import backend
from laserdrop.app.validation.radial import implosion_checks, implosion_row
from laserdrop.io import tables


def main() -> None:
    res = [float(r) for r in (sys.argv[1] if len(sys.argv) > 1 else "73,100").split(",")]
    threads = int(sys.argv[2]) if len(sys.argv) > 2 else 2
    out = Path(sys.argv[3] if len(sys.argv) > 3 else "runs/implosion_3d")
    rows = []
    if len(sys.argv) > 4:
        with open(sys.argv[4]) as f:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    out.mkdir(parents=True, exist_ok=True)
    backend.init("cpu", "f64", threads)
    t0 = time.perf_counter()
    rows += [implosion_row(3, r, 40, 9e-9) for r in res]
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: r["resolution"])
    tables.write_csv(out / "implosion_3d.csv", rows, precise=False)
    (out / "implosion_3d.md").write_text(tables.markdown(rows, list(rows[0]), {k: ".4g" for k in rows[0]}))
    for c in implosion_checks(3, rows) if len(rows) > 1 else []:
        print(f"{c.name:22s} {c.value:.4g}  {'pass' if c.passed else 'FAIL'}  ({c.criterion})")
    print(f"{wall:.0f} s for {', '.join(f'{r:g}' for r in res)}; tables in {out}")


if __name__ == "__main__":
    main()
