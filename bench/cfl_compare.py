"""Compare droplet runs at different CFL numbers (written by bench/cfl_study.sh).

    python bench/cfl_compare.py REFERENCE_PROBE OUT.md RUN_DIR [RUN_DIR ...]

For each run: the CFL number, steps, wall time (/usr/bin/time -v, RUN_DIR.time), the L1 pressure
difference of the 9 ns line probe against REFERENCE_PROBE (relative to the reference's L1 norm, as
``laserdrop bench`` does), the mass drift, and the timeline of each column (all but the counts and the place of
p_max) against the first run: the largest difference over the common frame times as a fraction of
the column's largest magnitude, with the column where it is largest.  Also the scene summary's event times and volumes.
"""

import json
import re
import sys
from pathlib import Path

import numpy as np
import tomllib

from laserdrop.io.tables import read_csv

# not compared as values: the frame time, the conserved totals (drift column) and the place of the
# largest pressure (it jumps between particles of nearly equal pressure), nor the counts of cavities
# (integers: one pocket more or less is a jump of 1; the event columns show what they mean)
SKIP = ("time", "mass", "momentum_x", "momentum_y", "momentum_z", "p_max_x", "p_max_y", "p_max_z",
        "bulk_cavitation_count", "spall_count", "hollow_count", "pocket_count", "center_empty")
EVENTS = ("bulk_cavitation_onset_time", "spall_onset_time", "hollow_onset_time", "bulk_cavitation_volume_max",
          "hollow_volume_max", "hollow_volume_70ns", "v_max_end")


def wall(run: Path) -> float:
    """Wall time of the process from RUN_DIR.time, else the run's own from summary.json."""
    f = Path(str(run) + ".time")
    if not f.exists():
        return json.loads((run / "summary.json").read_text())["wall_time"]
    t = f.read_text()
    h, m, s = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", t).group(1).split(":"))[-3:]
    return int(h) * 3600 + int(m) * 60 + float(s)


def columns(path: Path) -> dict[str, np.ndarray]:
    """The numeric columns of a CSV written by laserdrop (``laserdrop.io.tables.write_csv``)."""
    rows = read_csv(path)
    return {k: np.array([r[k] for r in rows], dtype=np.float64) for k in rows[0]
            if all(isinstance(r[k], (int, float)) and not isinstance(r[k], bool) for r in rows)}


def main() -> None:
    ref_path, out, runs = Path(sys.argv[1]), Path(sys.argv[2]), [Path(a) for a in sys.argv[3:]]
    ref = np.nan_to_num(columns(ref_path)["pressure"])
    base = columns(runs[0] / "timeline.csv")
    rows = []
    for run in runs:
        s = json.loads((run / "summary.json").read_text())
        cfl = tomllib.loads((run / "scene.toml").read_text())["time"]["cfl"]
        p = np.nan_to_num(columns(run / "probe_line.csv")["pressure"])
        err = float(np.abs(p - ref).sum() / np.abs(ref).sum())
        tl = columns(run / "timeline.csv")
        n = min(len(tl["time"]), len(base["time"]))
        assert np.allclose(tl["time"][:n], base["time"][:n]), f"{run}: frame times differ from {runs[0]}"
        worst, col = 0.0, ""
        for k in base:
            if k in SKIP or k not in tl:
                continue
            scale = np.abs(base[k][:n]).max()
            if scale > 0:
                d = float(np.abs(tl[k][:n] - base[k][:n]).max() / scale)
                if d > worst:
                    worst, col = d, k
        m = tl["mass"]
        drift = float(np.abs(m - m[0]).max() / m[0])
        ev = s["timeline"]
        rows.append([f"{cfl:g}", str(s["steps"]), f"{wall(run):.1f}", f"{s['step_time']:.1f}", f"{err:.4f}",
                     f"{worst:.3g} ({col})" if col else "0", f"{drift:.1e}"]
                    + [f"{ev[e]:.4g}" if isinstance(ev.get(e), float) else str(ev.get(e)) for e in EVENTS])
    head = ["cfl", "steps", "wall [s]", "stepping [s]", "9 ns probe: L1 pressure vs reference",
            f"timeline vs cfl {rows[0][0]}: largest difference / column max", "mass drift"] + list(EVENTS)
    lines = [f"Reference probe: `{ref_path}`.", "", "| " + " | ".join(head) + " |",
             "|" + "---|" * len(head)] + ["| " + " | ".join(r) + " |" for r in rows]
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
