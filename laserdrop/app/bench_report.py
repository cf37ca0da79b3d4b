"""The tables and charts of ``laserdrop bench`` (:mod:`laserdrop.app.bench` runs the cases): ``bench.csv``,
``bench.json``, ``bench.md`` with the passes of one step, the roofline note and the implosion's observed
order; one chart of error against wall time per error measure; ``backends.md`` with several archs."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

from ..io import tables
from ..viz.charts import Series, line_chart

FLOPS_PER_PAIR = {"muscl": 200, "godunov": 110}  # hand count of the flux pass (docs/performance.md, roofline)
BYTES_PER_PAIR = 23  # values read of the neighbour j per pair in the flux pass (x, h, w, state, gradients)


def device_name(arch: str) -> str:
    """What runs the kernels: the CPU model, the NVIDIA GPU (nvidia-smi), or the Vulkan device."""
    if arch == "cpu":
        try:
            for line in Path("/proc/cpuinfo").read_text().splitlines():
                if line.startswith("model name"):
                    return f"{line.split(':', 1)[1].strip()} ({os.cpu_count()} cores)"
        except OSError:
            pass
        return f"{platform.processor() or platform.machine()} ({os.cpu_count()} cores)"
    cmd = {"cuda": ["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
           "vulkan": ["vulkaninfo", "--summary"]}[arch]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if arch == "vulkan":
        names = [ln.split("=", 1)[1].strip() for ln in out.splitlines() if "deviceName" in ln]
        return names[0] if names else "unknown"
    return out.strip().splitlines()[0] if out.strip() else "unknown"


def backend_table(rows: list[dict[str, Any]], results: dict[tuple[str, str], dict[str, np.ndarray]],
                  archs: list[str]) -> str:
    """Speed ratio of every arch against the first, and the largest density difference between them: at
    the same precision, and at each arch's default precision (cpu f64 against cuda f32: what a run gets
    without --precision)."""
    from ..backend import DEFAULT_PRECISION

    lines = [f"| case | precision | arch | wall / {archs[0]} wall | max relative density difference vs {archs[0]} |",
             "|---|---|---|---|---|"]
    base = [r for r in rows if r["arch"] == archs[0] and np.isfinite(r.get("wall_s", float("nan")))]
    for r in rows:
        if r["arch"] == archs[0] or not np.isfinite(r.get("wall_s", float("nan"))):
            continue
        for b in base:
            if (b["case"], b["order"], b["riemann"]) != (r["case"], r["order"], r["riemann"]):
                continue
            defaults = (r["precision"] == DEFAULT_PRECISION.get(r["arch"])
                        and b["precision"] == DEFAULT_PRECISION.get(b["arch"]))
            if b["precision"] != r["precision"] and not defaults:
                continue
            name = f"{r['case']}/{r['order']}/{r['riemann']}"
            x = results.get((b["arch"], b["precision"]), {}).get(name)
            y = results.get((r["arch"], r["precision"]), {}).get(name)
            ok = x is not None and y is not None and x.shape == y.shape
            diff = float(np.abs(x - y).max() / np.abs(x).max()) if ok else float("nan")
            prec = r["precision"] if b["precision"] == r["precision"] else f"{r['precision']} vs {b['precision']}"
            lines.append(f"| {name} | {prec} | {r['arch']} | {r['wall_s'] / b['wall_s']:.2f} | {diff:.2e} |")
    return "\n".join(lines) + "\n"


def cpu_peak(cpuinfo: str | None = None) -> tuple[str, int, float]:
    """(widest vector unit, f64 lanes in it, clock [Hz]) of this CPU from /proc/cpuinfo (its flags and
    ``cpu MHz``; 2.5 GHz and SSE2 where they cannot be read)."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
    flags, mhz = set(), 2500.0
    for line in cpuinfo.splitlines():
        key, _, val = line.partition(":")
        if key.strip() == "flags" and not flags:
            flags = set(val.split())
        elif key.strip() == "cpu MHz" and mhz == 2500.0:
            mhz = float(val)
    units = (("avx512f", "AVX-512", 8), ("avx2", "AVX2", 4), ("avx", "AVX", 4))
    name, lanes = next(((name, n) for flag, name, n in units if flag in flags), ("SSE2", 2))
    return name, lanes, mhz * 1e6


def roofline(rows: list[dict[str, Any]]) -> str:
    """Estimated flops and bytes per pair of the flux pass and the fraction of this CPU's peak reached."""
    out = []
    unit, lanes, hz = cpu_peak()
    for r in rows:
        if "flux_pairs_per_s" not in r or r["arch"] != "cpu":
            continue
        flops = FLOPS_PER_PAIR[r["order"]]
        nbytes = BYTES_PER_PAIR * (8 if r["precision"] == "f64" else 4)
        cores = os.cpu_count() or 1
        # two FMA units a core, each lanes x 2 flop a cycle (f32: twice the lanes)
        peak = cores * hz * 2 * 2 * lanes * (1 if r["precision"] == "f64" else 2)
        gf = r["flux_pairs_per_s"] * flops / 1e9
        out.append(f"- {r['case']} {r['precision']}: flux pass {r['flux_pairs_per_s']:.3g} pairs/s x ~{flops} flop "
                   f"= {gf:.1f} GFLOP/s, {100 * gf * 1e9 / peak:.1f}% of an assumed peak of {peak / 1e9:.0f} GFLOP/s "
                   f"({cores} cores, {unit}, 2 FMA/cycle at {hz / 1e9:.2f} GHz); {nbytes} B of neighbour data per pair "
                   f"= {r['flux_pairs_per_s'] * nbytes / 1e9:.1f} GB/s if nothing were cached; the particle "
                   "arrays fit in the caches, so the pass is bound by the instructions, not by memory")
    return "\n".join(out) + ("\n" if out else "")


# one chart per error measure: (case prefix, file name)
CHARTS = (("shock_tube", "speed_vs_error.png"), ("droplet", "speed_vs_error_droplet.png"),
          ("implosion_2d", "speed_vs_error_implosion_2d.png"), ("implosion_3d", "speed_vs_error_implosion_3d.png"))


def implosion_orders(rows: list[dict[str, Any]]) -> list[str]:
    """``- implosion_2d cpu f64: order 0.31 (R/dx 20-40)`` per dim, arch and precision with >= 2 resolutions."""
    from ..analysis.norms import observed_order

    groups: dict[tuple[str, str, str], list[tuple[float, float]]] = {}
    for r in rows:
        if r["case"].startswith("implosion_") and np.isfinite(r["error"]) and r["error"] > 0:
            fam, res = r["case"].rsplit("_", 1)
            groups.setdefault((fam, r["arch"], r["precision"]), []).append((float(res), r["error"]))
    out = []
    for (fam, arch, prec), pts in groups.items():
        if len(pts) >= 2:
            res, err = np.array(pts).T
            out.append(f"- {fam} {arch} {prec}: order {observed_order(res, err):.2f} "
                       f"(R/dx {res.min():g}-{res.max():g}, L1 {err[np.argmin(res)]:.3g} -> {err[np.argmax(res)]:.3g})")
    return out


def write_report(out: Path, rows: list[dict[str, Any]], results, archs: list[str]) -> None:
    cols = ["case", "arch", "device", "precision", "particles", "order", "riemann", "steps", "wall_s",
            "particle_steps_per_s", "pair_interactions_per_s", "host_reads_per_step", "compile_s", "error",
            "error_name"]
    extra = ["ms_per_step", "neighbors_ms", "gradients_ms", "fluxes_ms", "update_ms", "stable_dt_ms", "summation_ms",
             "flux_pairs_per_s", "flux_over_summation"]
    tables.write_csv(out / "bench.csv", rows, cols + extra, precise=False)
    tables.write_json(out / "bench.json", {"machine": platform.node(), "rows": rows})
    fmt = {"wall_s": ".3g", "particle_steps_per_s": ".3g", "pair_interactions_per_s": ".3g", "compile_s": ".2f",
           "host_reads_per_step": ".3g",
           "error": ".2e", "ms_per_step": ".1f", "neighbors_ms": ".1f", "gradients_ms": ".1f", "fluxes_ms": ".1f",
           "update_ms": ".1f", "stable_dt_ms": ".2f", "summation_ms": ".1f", "flux_pairs_per_s": ".3g",
           "flux_over_summation": ".1f"}
    md = [f"machine: {platform.node()}, {device_name('cpu')}", "", tables.markdown(rows, cols, fmt)]
    steps = [r for r in rows if "ms_per_step" in r]
    if steps:
        md += ["", "passes of one step:", "", tables.markdown(steps, ["case", "arch", "precision"] + extra, fmt),
               "", "roofline:", "", roofline(steps)]
    orders = implosion_orders(rows)
    if orders:
        md += ["", "implosion, observed order of the L1 pressure error in R/dx (least squares over the "
               "resolutions):", "", *orders]
    if len(archs) > 1:
        table = backend_table(rows, results, archs)
        (out / "backends.md").write_text(table)
        md += ["", "backends:", "", table]
    (out / "bench.md").write_text("\n".join(md))
    # one chart per error measure (the tube's L1 density, the droplet's probe): a Pareto front across
    # different measures would mean nothing; the reference run itself (error 0) is no point on it
    for family, name in CHARTS:
        fam = [r for r in rows if r["case"].startswith(family) and np.isfinite(r["error"]) and r["error"] > 0]
        series = []
        for arch in archs:
            for prec, fmt_ in (("f64", "o"), ("f32", "s")):
                sel = [r for r in fam if r["arch"] == arch and r["precision"] == prec]
                if sel:
                    series.append(Series([r["wall_s"] for r in sel], [r["error"] for r in sel], f"{arch} {prec}",
                                         fmt_))
        if series:
            line_chart(out / name, series, "wall time [s] (after compilation)", fam[0]["error_name"],
                       f"{family.replace('_', ' ')}: speed against error (one marker per configuration)",
                       logx=True, logy=True, pareto=True)
    print("\n".join(md))
