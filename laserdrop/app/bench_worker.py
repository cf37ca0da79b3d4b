"""One bench case per process, and the report of a folder of them (what ``bench/gpu.sh`` runs).

    python -m laserdrop.app.bench_worker case   OUT ARCH PRECISION KIND ARG...
    python -m laserdrop.app.bench_worker failed OUT ARCH PRECISION REASON KIND ARG...
    python -m laserdrop.app.bench_worker report OUT ARCH...

Kinds (:mod:`laserdrop.app.bench`): ``preset NAME STEPS`` a droplet preset of ``scenes/droplet.toml``
run to its 9 ns probe (wall time, pair rate, the probe for the error against the finest preset of the
same backend), then its passes and STEPS timed steps on that state; ``big STEPS`` the ~2-million-particle
quarter, STEPS timed steps from its set-up; ``to_end NAME BUDGET`` a preset to 70 ns, stepping for at
most BUDGET seconds (beyond it the wall time to 70 ns is extrapolated, and the row says so).

``case`` writes ``OUT/rows/<case>_<arch>_<precision>.json`` (the row) and ``.npz`` (density, probe);
``failed`` writes the row of a case that did not finish (timeout, crash: REASON), marked FAILED.  A
watchdog stop inside a case is a FAILED row too.  ``report`` reads every row of ``OUT/rows`` and writes
the tables (:func:`laserdrop.app.bench_report.write_report`), comparing each arch with the first named.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np


def _name(kind: str, args: list[str]) -> str:
    """The row's case name, as the bench functions name it."""
    if kind == "preset":
        return f"droplet_{args[0]}_to_9ns"
    if kind == "big":
        return "droplet_big"
    if kind == "to_end":
        return f"droplet_{args[0]}_to_70ns"
    raise SystemExit(f"bench_worker: unknown case kind {kind!r} (preset, big, to_end)")


def _file(out: Path, kind: str, args: list[str], arch: str, precision: str) -> Path:
    return out / "rows" / f"{_name(kind, args)}_{arch}_{precision}"


def _failed(out: Path, arch: str, precision: str, reason: str, kind: str, args: list[str]) -> dict[str, Any]:
    from .bench_report import device_name

    nan = float("nan")
    row = {"case": _name(kind, args), "arch": arch, "device": device_name(arch), "precision": precision,
           "threads": None, "particles": 0, "order": "muscl", "riemann": "adaptive", "steps": 0, "wall_s": nan,
           "particle_steps_per_s": nan, "pair_interactions_per_s": nan, "compile_s": nan, "error": nan,
           "error_name": f"FAILED: {reason}"}
    path = _file(out, kind, args, arch, precision)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.with_suffix(".json").write_text(json.dumps(row, default=float) + "\n")
    return row


def run_case(out: Path, arch: str, precision: str, kind: str, args: list[str]) -> dict[str, Any]:
    """Run one case on ``arch`` / ``precision`` and write its row and arrays."""
    from .. import backend
    from ..errors import PhysicsError
    from . import bench

    backend.init(arch, precision)
    try:
        if kind == "preset":
            row, vals = bench.droplet_case(args[0], int(args[1]))
        elif kind == "big":
            row, rho = bench.droplet_row("big", int(args[0]))
            vals = {"density": rho}
        elif kind == "to_end":
            row, vals = bench.droplet_probe(args[0], to_end=True, budget=float(args[1]))
            row.setdefault("error_name", "")
            row["error"] = float("nan")
        else:
            raise SystemExit(f"bench_worker: unknown case kind {kind!r} (preset, big, to_end)")
    except PhysicsError as exc:  # the watchdog stopped it: a result, not the end of the bench
        return _failed(out, arch, precision, str(exc), kind, args)
    row.setdefault("error", float("nan"))
    row.setdefault("error_name", "")
    path = _file(out, kind, args, arch, precision)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path.with_suffix(".npz"), **{k: np.asarray(v) for k, v in vals.items()})
    path.with_suffix(".json").write_text(json.dumps(row, default=float) + "\n")
    return row


def report(out: Path, archs: list[str]) -> list[dict[str, Any]]:
    """The tables of every row in ``out/rows`` (probe errors against the finest preset of each backend)."""
    from .bench import _probe_errors
    from .bench_report import write_report

    rows, arrays = [], []
    for path in sorted((out / "rows").glob("*.json")):
        rows.append(json.loads(path.read_text()))
        npz = path.with_suffix(".npz")
        arrays.append(dict(np.load(npz)) if npz.exists() else {})
    if not rows:
        raise SystemExit(f"bench_worker: no rows in {out / 'rows'}")
    for arch in {r["arch"] for r in rows}:
        for prec in {r["precision"] for r in rows}:
            sel = [(r, a) for r, a in zip(rows, arrays, strict=True) if r["arch"] == arch and r["precision"] == prec
                   and r["case"].endswith("_to_9ns") and "pressure" in a]
            if len(sel) >= 2:
                _probe_errors([r for r, _ in sel], [a for _, a in sel])
    results: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    for r, a in zip(rows, arrays, strict=True):
        if "density" in a:
            key = f"{r['case']}/{r['order']}/{r['riemann']}"
            results.setdefault((r["arch"], r["precision"]), {})[key] = a["density"]
    ran = [a for a in archs if any(r["arch"] == a for r in rows)] or sorted({r["arch"] for r in rows})
    write_report(out, rows, results, ran)
    return rows


def main(argv: list[str]) -> int:
    if len(argv) >= 5 and argv[0] == "case":
        row = run_case(Path(argv[1]), argv[2], argv[3], argv[4], argv[5:])
        print(json.dumps({k: row.get(k) for k in ("case", "arch", "precision", "particles", "steps", "wall_s",
                                                    "pair_interactions_per_s", "host_reads_per_step", "error_name")},
                         default=float))
        return 0
    if len(argv) >= 6 and argv[0] == "failed":
        _failed(Path(argv[1]), argv[2], argv[3], argv[4], argv[5], argv[6:])
        return 0
    if len(argv) >= 2 and argv[0] == "report":
        report(Path(argv[1]), argv[2:])
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
