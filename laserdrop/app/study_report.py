"""The report of a sweep: tables (Markdown and CSV) and figures in the sweep folder, from the runs on disk.

Every sweep gets ``variants.csv`` (values, status, particles, steps, wall time, the summary.json
entries named by ``[report] columns``, error) and ``report.md``; ``[report] kind`` adds:

* ``resolution`` (particle independence, paper Fig 1): ``probe_lines.png``, the line probes
  (density, pressure, velocity magnitude) of every variant overlaid; ``timelines.png``, p_max,
  the centre pressure and the cavity volume against time; ``resolution.csv``, the relative L1
  difference of each probe profile against the variant with most particles, and the observed
  order in the resolution n = particles^(1/3) (:func:`~laserdrop.analysis.norms.observed_order`);
* ``cutoff`` (cavitation cut-off): ``cutoff.csv``, cavity onset time and cavity count / volume at
  ``[report] times``; ``cavities.png``, cavity volume and count against time; ``slices_<t>ns.png``,
  a grid of the runs' ``<view>_NNNN.png`` whose frame time is t (a run's frame index is its row in
  ``timeline.csv``).

Figures use :mod:`laserdrop.viz.style` (figure, PNG writer, field labels and units) like the run's
own images.  Units: tables SI except where the header says (ns, GPa, µm³).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.norms import observed_order
from ..io.atomic import atomic_write_text
from ..io.tables import markdown, read_csv, write_csv
from ..viz.charts import image_grid, overlay_plot, slice_grid
from ..viz.style import field_style, time_label
from .convergence_report import PROBE_FIELDS, convergence_report, probe_l1
from .sweep_file import STATE, Sweep, Variant

Say = Callable[[str], None]
UM3 = 1e18  # m^3 -> µm^3


@dataclass
class RunData:
    """One variant's run directory as found on disk."""

    variant: Variant
    dir: Path
    status: str  # done | failed | interrupted | not started | not run | incomplete
    error: str = ""
    summary: dict[str, Any] | None = None
    timeline: list[dict[str, Any]] = field(default_factory=list)
    probe: list[dict[str, Any]] = field(default_factory=list)

    @property
    def particles(self) -> int:
        return int(self.summary["particles"]) if self.summary else 0

    def at(self, t: float) -> tuple[int, dict[str, Any]] | None:
        """(frame index, timeline row) of the frame at time ``t`` [s] (1e-6 relative), or None."""
        for i, row in enumerate(self.timeline):
            if abs(row["time"] - t) <= 1e-6 * max(abs(t), 1e-12):
                return i, row
        return None


def load_runs(sweep: Sweep, out: Path, results: dict[str, dict[str, Any]] | None) -> list[RunData]:
    """Every variant's run data; status from disk, else from ``results`` or the sweep folder's record."""
    if results is None and (out / STATE).is_file():
        results = {r["name"]: r for r in json.loads((out / STATE).read_text(encoding="utf-8"))["variants"]}
    results = results or {}
    runs = []
    for v in sweep.variants:
        d = out / v.name
        rec = results.get(v.name, {})
        r = RunData(v, d, rec.get("status", "incomplete" if d.is_dir() else "not run"), rec.get("error", ""))
        if (d / "summary.json").is_file():
            r.status, r.error = "done", ""
            r.summary = json.loads((d / "summary.json").read_text(encoding="utf-8"))
            r.timeline = read_csv(d / "timeline.csv") if (d / "timeline.csv").is_file() else []
            r.probe = read_csv(d / "probe_line.csv") if (d / "probe_line.csv").is_file() else []
        elif r.status == "done":
            r.status = "incomplete"
        runs.append(r)
    return runs


def label(v: Variant) -> str:
    """A variant for a legend or panel title: pressures (keys ending in p_cut / pressure) in GPa."""
    parts = []
    for k, val in v.values.items():
        short = k.rsplit(".", 1)[-1]
        gpa = isinstance(val, (int, float)) and (short.startswith("p_") or short.endswith("pressure"))
        parts.append(f"{short} = {val * 1e-9:g} GPa" if gpa else f"{short} = {val}")
    return ", ".join(parts)


def _ylabel(name: str, what: str | None = None) -> str:
    display, unit, _, _, _ = field_style(name)
    return f"{what or display} [{unit}]" if unit else (what or display)


def _num(row: dict[str, Any], key: str, scale: float = 1.0) -> float | None:
    v = row.get(key)
    return None if v in (None, "") else float(v) * scale


def _series(r: RunData, col: str, scale: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([row["time"] for row in r.timeline], dtype=float)
    y = np.array([row.get(col, np.nan) if row.get(col, "") != "" else np.nan for row in r.timeline], dtype=float)
    return t * 1e9, y * scale


# ---- resolution ----------------------------------------------------------------------------------
def resolution_report(sweep: Sweep, runs: list[RunData], out: Path, say: Say) -> tuple[list[str], list[Path]]:
    """Particle independence: probe overlay, timelines, L1 differences against the finest, observed order."""
    done = sorted((r for r in runs if r.status == "done" and r.probe), key=lambda r: r.particles)
    if len(done) < 2:
        say("resolution report: needs two finished variants with probe_line.csv; only the variants table written")
        return ["Resolution: fewer than two finished variants with a line probe."], []
    ref = done[-1]
    rows = []
    for r in done:
        row = {"variant": r.variant.name, "particles": r.particles, "resolution": r.particles ** (1 / 3),
               **{f"l1_{f}": v for f, v in probe_l1(r, ref).items()}}
        t_probe = r.variant.cfg.get("droplet", {}).get("probe_time")
        hit = next((x for x in r.timeline if x["time"] >= t_probe * (1 - 1e-9)), None) if t_probe is not None \
            else None  # the frame the probe was taken at (app.outputs.Probe)
        if hit and "p_center" in hit:
            row.update(time_ns=hit["time"] * 1e9, p_center_gpa=hit["p_center"] * 1e-9, p_max_gpa=hit["p_max"] * 1e-9)
        rows.append(row)
    orders = _orders(done[:-1], rows[:-1])
    files = [write_csv(out / "resolution.csv", rows, comments=[
        f"relative L1 difference of the line probe against {ref.variant.name} ({ref.particles} particles); "
        "resolution = particles^(1/3); p_center, p_max at the probe time [GPa]"])]
    files += _resolution_figures(done, out)
    cols = {"variant": "variant", "particles": "particles", "resolution": "particles^(1/3)",
            "l1_density": "L1 density", "l1_pressure": "L1 pressure", "l1_speed": "L1 speed",
            "time_ns": "t [ns]", "p_center_gpa": "p centre [GPa]", "p_max_gpa": "p_max [GPa]"}
    md = ["## Particle independence", "",
          f"Line probe ({_probe_time(ref)}) of each variant against {ref.variant.name} ({ref.particles:,} "
          "particles): relative L1 difference sum|v - v_ref| / sum|v_ref|.", "",
          markdown(rows, cols, {"resolution": ".1f", "time_ns": ".3g"}),
          "Observed order in particles^(1/3) (least squares of log L1 against log n, the finest left out): "
          + ", ".join(f"{f} {o:.2f}" if o is not None else f"{f} n/a (needs three variants)"
                      for f, o in orders.items()),
          "", "![line probes](probe_lines.png)", "", "![timelines](timelines.png)", ""]
    return md, files


def _orders(runs: list[RunData], rows: list[dict[str, Any]]) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for f in PROBE_FIELDS:
        pts = [(r.particles ** (1 / 3), row[f"l1_{f}"]) for r, row in zip(runs, rows) if row[f"l1_{f}"] > 0]
        out[f] = observed_order(*zip(*pts)) if len(pts) >= 2 else None
    return out


def _probe_time(r: RunData) -> str:
    t = r.variant.cfg.get("droplet", {}).get("probe_time")
    return time_label(t) if t is not None else "line probe"


def _resolution_figures(done: list[RunData], out: Path) -> list[Path]:
    axis = next(k for k in done[-1].probe[0] if k not in PROBE_FIELDS)
    panels = []
    for f in PROBE_FIELDS:
        scale = field_style(f)[2]
        what = "velocity magnitude" if f == "speed" else None
        panels.append((_ylabel(f, what), [(f"{label(r.variant)} ({r.particles:,} particles)",
                                           [p[axis] * 1e6 for p in r.probe], [p[f] * scale for p in r.probe])
                                          for r in done]))
    p_cut = done[-1].variant.cfg.get("eos", {}).get("p_cut")
    k = PROBE_FIELDS.index("pressure")
    marks = {k: [(p_cut * 1e-9, f"p_cut = {p_cut * 1e-9:g} GPa")]} if p_cut is not None else {}
    probe = overlay_plot(out / "probe_lines.png", panels, f"{axis} [µm]", f"line probes, {_probe_time(done[-1])}",
                         hlines=marks, include={k: [0.0] + ([p_cut * 1e-9] if p_cut is not None else [])})
    tl = [(_ylabel("pressure", "p_max"), "p_max", 1e-9), (_ylabel("pressure", "p at the centre"), "p_center", 1e-9),
          ("bulk cavitation [µm$^3$]", "bulk_cavitation_volume", UM3), ("hollow [µm$^3$]", "hollow_volume", UM3)]
    panels = [(yl, [(f"{label(r.variant)} ({r.particles:,} particles)", *_series(r, col, sc)) for r in done])
              for yl, col, sc in tl]
    return [probe, overlay_plot(out / "timelines.png", panels, "t [ns]", "timelines of the variants", log=(0,),
                                sampled=True)]


# ---- cut-off -------------------------------------------------------------------------------------
def cutoff_report(sweep: Sweep, runs: list[RunData], out: Path, say: Say) -> tuple[list[str], list[Path]]:
    """Cavitation cut-off: onset, count and volume at the report times, cavity figure, slice grids."""
    done = [r for r in runs if r.status == "done"]
    if not done:
        say("cutoff report: no finished variant; only the variants table written")
        return ["Cut-off: no finished variant."], []
    times = sweep.report["times"]
    rows = []
    for r in done:
        tl = r.summary.get("timeline") or {}
        onset, hollow = tl.get("bulk_cavitation_onset_time"), tl.get("hollow_onset_time")
        row = {"variant": r.variant.name, "label": label(r.variant),
               "onset_ns": onset * 1e9 if onset is not None else None,
               "hollow_onset_ns": hollow * 1e9 if hollow is not None else None}
        for t in times:
            hit = r.at(t)
            ns = f"{t * 1e9:g}"
            row[f"count_{ns}ns"] = _num(hit[1], "hollow_count") if hit else None
            row[f"volume_{ns}ns"] = _num(hit[1], "hollow_volume", UM3) if hit else None
            row[f"bulk_{ns}ns"] = _num(hit[1], "bulk_cavitation_volume", UM3) if hit else None
        rows.append(row)
    missing = [f"{t * 1e9:g} ns" for t in times if not any(r.at(t) for r in done)]
    if missing:
        say(f"cutoff report: no frame at {', '.join(missing)} in any run (the runs end at "
            f"{max(r.summary['sim_time'] for r in done) * 1e9:g} ns)")
    files = [write_csv(out / "cutoff.csv", rows, comments=[
        "onsets [ns] of bulk cavitation and of the hollow; hollow count and volume, bulk cavitation volume [µm³] at "
        "the report times (empty: no frame at that time)"])]
    panels = [("hollow [µm$^3$]", [(label(r.variant), *_series(r, "hollow_volume", UM3)) for r in done]),
              ("bulk cavitation [µm$^3$]", [(label(r.variant), *_series(r, "bulk_cavitation_volume", UM3))
                                             for r in done]),
              ("hollows", [(label(r.variant), *_series(r, "hollow_count", 1.0)) for r in done])]
    files.append(overlay_plot(out / "cavities.png", panels, "t [ns]", "cavitation against time", (800, 700),
                              sampled=True))
    cols = {"label": "variant", "onset_ns": "bulk cavitation onset [ns]", "hollow_onset_ns": "hollow onset [ns]"}
    for t in times:
        cols.update({f"count_{t * 1e9:g}ns": f"hollows {t * 1e9:g} ns",
                     f"volume_{t * 1e9:g}ns": f"hollow {t * 1e9:g} ns [µm³]",
                     f"bulk_{t * 1e9:g}ns": f"bulk cavitation {t * 1e9:g} ns [µm³]"})
    md = ["## Cavitation cut-off", "", markdown(rows, cols, {"onset_ns": ".3g", "hollow_onset_ns": ".3g"}),
          "![cavities](cavities.png)", ""]
    for t in times:
        grid = _slice_grid(sweep, done, t, out, say)
        if grid is not None:
            files.append(grid)
            md += [f"![{t * 1e9:g} ns]({grid.name})", ""]
    return md, files


def _slice_grid(sweep: Sweep, done: list[RunData], t: float, out: Path, say: Say) -> Path | None:
    view = sweep.report["view"]
    panels: list[tuple[str, Path | None]] = []
    for r in done:
        hit = r.at(t)
        img = r.dir / f"{view}_{hit[0]:04d}.png" if hit else None
        panels.append((label(r.variant), img if img is not None and img.is_file() else None))
    if not any(p for _, p in panels):
        no_render = [r.variant.name for r in done if not r.variant.cfg["output"]["render"]]
        why = "the runs were made with output.render = false" if no_render else f"no {view}_NNNN.png at that time"
        say(f"cutoff report: no {view} grid at {t * 1e9:g} ns: {why}")
        return None
    title = f"{sweep.title or 'cut-off study'}, {time_label(t)}"
    opts = _slice_options(done[0].variant) if view == "slice" else None
    if opts is not None and all(_slice_options(r.variant) == opts for r in done):
        return slice_grid(out / f"{view}s_{t * 1e9:g}ns.png", panels, title, opts)  # one pair of colour bars
    return image_grid(out / f"{view}s_{t * 1e9:g}ns.png", panels, title)


def _slice_options(v: Variant) -> dict[str, Any] | None:
    """The slice view's options of a variant's scene when its extent and colour ranges are fixed (then
    the runs' slice images share one colour scale), else None."""
    from ..scenes import SCENES
    from ..sph.eos import Tait

    cls = SCENES.get(v.cfg.get("scene"))
    if cls is None or "render" not in v.cfg:
        return None
    opts = dict(cls(v.cfg, Tait.from_config(v.cfg["eos"])).views(0.0).get("slice") or {})
    if any(opts.get(k) is None for k in ("extent", "p_range", "v_range")):
        return None
    opts.pop("p_cut", None)  # marks the run's own cut-off: not part of the shared scale
    return opts


# ---- the report -----------------------------------------------------------------------------------
def summary_entry(summary: dict[str, Any], name: str) -> Any:
    """A dotted entry of a summary.json (``timeline.hollow_volume_70ns``), or None."""
    v: Any = summary
    for part in name.split("."):
        v = v.get(part) if isinstance(v, dict) else None
    return v


def variant_rows(sweep: Sweep, runs: list[RunData]) -> list[dict[str, Any]]:
    """One row per variant: its values, status, size, steps, times and the ``[report] columns``."""
    rows = []
    for r in runs:
        s = r.summary or {}
        rows.append({"variant": r.variant.name, **{k: r.variant.values[k] for k in sweep.keys}, "status": r.status,
                     "particles": s.get("particles"), "steps": s.get("steps"),
                     "sim_time_ns": s["sim_time"] * 1e9 if s else None, "wall_time_s": s.get("wall_time"),
                     **{c: summary_entry(s, c) for c in sweep.report.get("columns", [])},
                     "error": " ".join(r.error.replace("|", "/").split())[:300]})
    return rows


def write_report(sweep: Sweep, out: Path, results: dict[str, dict[str, Any]] | None, say: Say = print,
                 ) -> list[Path]:
    """Write ``variants.csv``, the kind's tables and figures and ``report.md``; returns the files."""
    runs = load_runs(sweep, out, results)
    rows = variant_rows(sweep, runs)
    files = [write_csv(out / "variants.csv", rows)]
    cols = {"variant": "variant", "status": "status", "particles": "particles", "steps": "steps",
            "sim_time_ns": "t end [ns]", "wall_time_s": "wall [s]",
            **{c: c for c in sweep.report.get("columns", [])}, "error": "error"}
    md = [f"# {sweep.title or sweep.path.stem}", "",
          f"Sweep file `{sweep.path}`, base scene `{sweep.scene}`: {len(runs)} variants ({sweep.mode} of "
          f"{', '.join(sweep.keys)}); {sum(r.status == 'done' for r in runs)} finished. Overrides of every "
          f"variant: {', '.join(f'`{o}`' for o in sweep.common) or 'none'}.", "",
          markdown(rows, cols, {"sim_time_ns": ".4g", "wall_time_s": ".1f"})]
    kind = sweep.report["kind"]
    if kind in ("resolution", "cutoff", "convergence"):
        report = {"resolution": resolution_report, "cutoff": cutoff_report, "convergence": convergence_report}[kind]
        part, more = report(sweep, runs, out, say)
        md += part
        files += more
    files.append(atomic_write_text(out / "report.md", "\n".join(md) + "\n"))
    return files


__all__ = ["RunData", "cutoff_report", "image_grid", "label", "load_runs", "overlay_plot", "probe_l1",
           "resolution_report", "variant_rows", "write_report"]
