"""The droplet's timeline table of docs/droplet.md from a run's timeline.csv (ns, GPa, µm, µm³).

    python bench/droplet_timeline.py RUN_DIR

Rows at the paper's frames (0.2, 1, 3, 5, 7, 9, 11, 15, 24, 40, 50, 70 ns) where the run has them:
p_max and the distance of its particle from the centre, the pressure at the centre (empty: no liquid
there; 0 below 0.1 MPa), the bulk cavitation, spall and hollow volumes.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

FRAMES_NS = (0.2, 1, 3, 5, 7, 9, 11, 15, 24, 40, 50, 70)


def _f(row: dict, key: str) -> float | None:
    v = row.get(key, "")
    return None if v in ("", None) else float(v)


def table(run: Path) -> str:
    rows = list(csv.DictReader(open(run / "timeline.csv", encoding="utf-8")))
    out = ["| t | p_max | r of p_max | p at centre | bulk cavitation | spall | hollow |",
           "|---|---|---|---|---|---|---|"]
    for ns in FRAMES_NS:
        near = [r for r in rows if abs(float(r["time"]) * 1e9 - ns) < 1e-6]
        if not near:
            continue
        r = near[0]
        rad = math.sqrt(sum(_f(r, f"p_max_{c}") ** 2 for c in "xyz")) * 1e6
        pc = _f(r, "p_center")
        cells = [f"{ns:g}", f"{_f(r, 'p_max') * 1e-9:.3g}", f"{rad:.0f}",
                 "(empty)" if pc is None else "0" if abs(pc) < 1e5 else f"{pc * 1e-9:.3g}"]
        for k in ("bulk_cavitation_volume", "spall_volume", "hollow_volume"):
            v = _f(r, k)
            cells.append("" if v is None else f"{v * 1e18:.0f}")
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(Path(sys.argv[1])))
