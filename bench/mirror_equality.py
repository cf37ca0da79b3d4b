"""Full runs against mirrored ones through the command line (f64, the same thread count): every
numeric timeline column and the last frame's particle fields, matched by position.

    python bench/mirror_equality.py OUT_DIR

Cases: the droplet (coarser) to 20 ns as a quarter, the 2D implosion (R/dx 57) and the 3D implosion
(R/dx 20) past the focus as a quadrant / octant, the two-rarefaction tube (4000 particles, +-50 m/s,
p_cut -1.9 GPa) to 200 ns as a half.  Per case: the largest difference of a timeline column relative
to the column's largest value (momentum: to the momentum scale), the largest field difference
relative to the field's largest value, and the columns that hold places (p_max_x/y/z, r_p_max),
compared only up to the lattice's symmetries: where several particles hold the same largest
pressure, the full and the mirrored run may name different ones.  ``OUT_DIR/mirror_equality.json``.
"""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from laserdrop.io.vtk import frame_fields

CASES = {
    "droplet": ("droplet", ["time.end=20e-9",
                            "output.times=[1e-9, 3e-9, 5e-9, 7e-9, 9e-9, 11e-9, 15e-9, 20e-9]"], '["x", "y"]', 3),
    "implosion_2d": ("implosion", ["implosion.resolution=57.0", "time.end=7e-9", "output.frames=14"],
                     '["x", "y"]', 2),
    "implosion_3d": ("implosion", ["dim=3", "implosion.resolution=20.0", "time.end=7e-9", "output.frames=14"],
                     '["x", "y", "z"]', 3),
    "tube_half": ("shock_tube", ["tube.particles=4000", "tube.length=8e-3", "tube.left.pressure=0.0",
                                 "tube.right.pressure=0.0", "tube.left.velocity=-50.0", "tube.right.velocity=50.0",
                                 "eos.p_cut=-1.9e9", "time.end=200e-9", "output.frames=8"], '["x"]', 1),
}
PLACES = {"p_max_x", "p_max_y", "p_max_z", "r_p_max", "time"}
FIELDS = ("x", "density", "pressure", "velocity", "volume", "mass", "h")


def run(out: Path, name: str, scene: str, over: list[str], sym: str, tag: str) -> Path:
    d = out / f"{name}_{tag}"
    cmd = ["laserdrop", "run", scene, "--out", str(d), "--overwrite", "--threads", "2", "--no-render",
           "--precision", "f64", "--set", f"domain.symmetry={sym}"]
    for o in over:
        cmd += ["--set", o]
    subprocess.run(cmd, check=True, capture_output=True)
    return d


def column(rows: list[dict[str, str]], col: str) -> np.ndarray:
    return np.array([float(r[col]) if r[col] != "" else np.nan for r in rows])


def timeline_worst(a: Path, b: Path) -> tuple[float, str]:
    ra = list(csv.DictReader(open(a / "timeline.csv", encoding="utf-8")))
    rb = list(csv.DictReader(open(b / "timeline.csv", encoding="utf-8")))
    mom = json.load(open(a / "summary.json", encoding="utf-8"))["end"]["momentum_scale"]
    worst, where = 0.0, ""
    for col in ra[0]:
        if col in PLACES:
            continue
        try:
            va, vb = column(ra, col), column(rb, col)
        except ValueError:  # the regions' lists: their order among mirror images is free
            continue
        if not np.array_equal(np.isnan(va), np.isnan(vb)):
            return float("inf"), col
        m = ~np.isnan(va)
        if not m.any():
            continue
        scale = mom if col.startswith("momentum") else float(np.abs(va[m]).max())
        d = float(np.abs(va[m] - vb[m]).max()) / scale if scale > 0 else float(np.abs(vb[m]).max())
        if d > worst:
            worst, where = d, col
    return worst, where


def order(x: np.ndarray) -> np.ndarray:
    q = np.round(x / 1e-12).astype(np.int64)
    return np.lexsort(q.T[::-1])


def fields_worst(a: Path, b: Path, dim: int) -> tuple[float, str]:
    last = sorted(a.glob("particles_*.vtu"))[-1].name
    fa, fb = frame_fields(a / last, dim), frame_fields(b / last, dim)
    oa, ob = order(fa["x"]), order(fb["x"])
    worst, where = 0.0, ""
    for k in FIELDS:
        va, vb = fa[k][oa], fb[k][ob]
        d = float(np.abs(va - vb).max() / max(np.abs(va).max(), 1e-300))
        if d > worst:
            worst, where = d, k
    return worst, where


def main() -> None:
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    res = {}
    for name, (scene, over, sym, dim) in CASES.items():
        a, b = run(out, name, scene, over, "[]", "full"), run(out, name, scene, over, sym, "mirrored")
        sa = json.load(open(a / "summary.json", encoding="utf-8"))
        sb = json.load(open(b / "summary.json", encoding="utf-8"))
        tw, tc = timeline_worst(a, b)
        fw, fc = fields_worst(a, b, dim)
        res[name] = {"particles": sa["particles"], "simulated": sb["particles_simulated"],
                     "steps": [sa["steps"], sb["steps"]], "timeline_worst": tw, "timeline_column": tc,
                     "fields_worst": fw, "fields_field": fc, "step_time_s": [sa["step_time"], sb["step_time"]]}
        print(name, json.dumps(res[name]), flush=True)
    json.dump(res, open(out / "mirror_equality.json", "w", encoding="utf-8"), indent=1)


if __name__ == "__main__":
    main()
