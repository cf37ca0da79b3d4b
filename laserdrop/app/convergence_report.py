"""The ``convergence`` report of a sweep: the droplet's numbers against resolution (R/dx), per load.

The runs are grouped by every swept key but ``droplet.resolution`` (e.g. ``laser.depth``: the fixed
load and the one-particle layer); within a group each quantity of :data:`QUANTITIES` (summary.json
entries of the droplet, :func:`laserdrop.scenes.droplet_timeline.timeline_summary`) is compared with
the finest run's: the relative difference |q - q_finest| / |q_finest|, and the observed order between
the two coarsest differences, log(e_1 / e_2) / log(n_2 / n_1).  Histories (the centre pressure) and
the Fig 1 probe are compared by their relative L1 difference against the finest run on its samples.

Writes ``convergence.csv`` (one row per run), ``convergence.md`` and the figures
``convergence_values.png`` (each quantity against R/dx), ``convergence_errors.png`` (the differences,
log-log) and ``convergence_centre.png`` (the centre pressure histories).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.norms import relative_l1
from ..io.tables import markdown, write_csv
from ..viz.charts import Series, line_chart, overlay_plot
from .sweep_file import Sweep

RES = "droplet.resolution"
PROBE_FIELDS = ("density", "pressure", "speed")
#: summary.json entries compared: (name in the tables, path in the summary, scale to the table unit, unit)
QUANTITIES = (
    ("focus_time", "timeline.focus_time", 1e9, "ns"),
    ("focus_pressure", "timeline.focus_pressure", 1e-9, "GPa"),
    ("bottom_time", "timeline.bottom_time", 1e9, "ns"),
    ("bulk_onset_time", "timeline.bulk_cavitation_onset_time", 1e9, "ns"),
    ("hollow_50ns", "timeline.hollow_volume_50ns", 1e18, "µm³"),
    ("hollow_70ns", "timeline.hollow_volume_70ns", 1e18, "µm³"),
    ("v_max_end", "timeline.v_max_end", 1.0, "m/s"),
    ("v_laser_mean_max", "timeline.v_laser_mean_max", 1.0, "m/s"),
    ("v_nonlaser_out_max", "timeline.v_nonlaser_out_max_max", 1.0, "m/s"),
    ("p_tait_min", "timeline.p_tait_min_min", 1e-9, "GPa"),
    ("laser_energy", "laser_energy", 1e6, "µJ"),
)


def _get(summary: dict[str, Any], path: str) -> float | None:
    v: Any = summary
    for part in path.split("."):
        if not isinstance(v, dict) or part not in v:
            return None
        v = v[part]
    return float(v) if isinstance(v, (int, float)) and math.isfinite(float(v)) else None


def _onset_height(summary: dict[str, Any]) -> float | None:
    """z [µm] of the first bulk cavitation's largest region (its centroid)."""
    c = (summary.get("timeline") or {}).get("bulk_cavitation_onset_centroid")
    return float(str(c).split()[-1]) * 1e6 if c else None


def _history(run, key: str, scale: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([float(r["time"]) for r in run.timeline])
    y = np.array([float(r[key]) if r.get(key) not in (None, "") else np.nan for r in run.timeline])
    return t, y * scale


def _history_l1(run, ref, key: str) -> float:
    """Relative L1 difference of a timeline column against ``ref``'s, on ref's times (finite samples)."""
    t_ref, y_ref = _history(ref, key, 1.0)
    t, y = _history(run, key, 1.0)
    ok = np.isfinite(y)
    if ok.sum() < 2:
        return float("nan")
    v = np.interp(t_ref, t[ok], y[ok])
    keep = np.isfinite(y_ref)
    return relative_l1(v[keep], y_ref[keep]) if keep.any() else float("nan")


def probe_l1(run, ref) -> dict[str, float]:
    """Relative L1 difference of each probe profile of ``run`` against ``ref``'s (on ref's points, finite
    samples; the runs of a sweep, :class:`laserdrop.app.study_report.RunData`)."""
    axis = next(k for k in ref.probe[0] if k not in PROBE_FIELDS)
    s_ref = np.array([p[axis] for p in ref.probe], dtype=float)
    s = np.array([p[axis] for p in run.probe], dtype=float)
    out = {}
    for f in PROBE_FIELDS:
        e = np.array([p[f] for p in ref.probe], dtype=float)
        v = np.interp(s_ref, s, np.array([p[f] for p in run.probe], dtype=float))
        ok = np.isfinite(e) & np.isfinite(v)
        out[f] = relative_l1(v[ok], e[ok]) if ok.any() else float("nan")
    return out


def _group_key(values: dict[str, Any]) -> str:
    rest = {k: v for k, v in values.items() if k != RES}
    return ", ".join(f"{k.rsplit('.', 1)[-1]} = {v}" for k, v in rest.items()) or "all"


def convergence_report(sweep: Sweep, runs: list, out: Path, say) -> tuple[list[str], list[Path]]:
    """The tables and figures of a ``convergence`` sweep; returns (report lines, files)."""
    done = [r for r in runs if r.status == "done" and RES in r.variant.values]
    groups: dict[str, list] = {}
    for r in done:
        groups.setdefault(_group_key(r.variant.values), []).append(r)
    rows, lines, files = [], ["## Convergence with resolution", ""], []
    errs: dict[str, list[Series]] = {}
    vals: dict[str, list[Series]] = {}
    centre = []
    for name, rs in groups.items():
        rs.sort(key=lambda r: float(r.variant.values[RES]))
        ref = rs[-1]
        n = [float(r.variant.values[RES]) for r in rs]
        for r in rs:
            row: dict[str, Any] = {"load": name, "R/dx": float(r.variant.values[RES]), "particles": r.particles,
                                   "steps": r.summary.get("steps"), "wall_s": r.summary.get("wall_time")}
            for q, path, scale, _ in QUANTITIES:
                v = _get(r.summary, path)
                row[q] = None if v is None else v * scale
            row["bulk_onset_z_um"] = _onset_height(r.summary)
            row["centre_l1_vs_finest"] = _history_l1(r, ref, "p_center") if r is not ref else 0.0
            if r.probe and ref.probe:
                row.update({f"probe_{k}_l1": v for k, v in probe_l1(r, ref).items()} if r is not ref else
                           {"probe_density_l1": 0.0, "probe_pressure_l1": 0.0, "probe_speed_l1": 0.0})
            rows.append(row)
        mine = [row for row in rows if row["load"] == name]
        for q, _, _, unit in (*QUANTITIES, ("bulk_onset_z_um", "", 1.0, "µm")):
            ys = [row.get(q) for row in mine]
            if ys[-1] in (None, 0.0) or any(y is None for y in ys):
                continue
            e = [abs(y - ys[-1]) / abs(ys[-1]) for y in ys[:-1]]
            vals.setdefault(f"{q} [{unit}]", []).append(Series(n, ys, name))
            if any(x > 0 for x in e):
                errs.setdefault(q, []).append(Series(n[:-1], [max(x, 1e-6) for x in e], name))
            order = (math.log(e[0] / e[1]) / math.log(n[1] / n[0]) if len(e) >= 2 and e[0] > 0 and e[1] > 0
                     else None)
            for row, x in zip(mine, [*e, 0.0]):
                row[f"{q}_diff"] = x
            mine[-1][f"{q}_order"] = order
        t, y = _history(ref, "p_center", 1e-9)
        centre += [(f"{name}, R/dx = {r.variant.values[RES]:g}", *_history(r, "p_center", 1e-9)) for r in rs]
        del t, y
    if not rows:
        return ["No finished runs with droplet.resolution: nothing to compare."], []
    write_csv(out / "convergence.csv", rows, precise=False)
    files.append(out / "convergence.csv")
    cols = ["load", "R/dx", "particles", "steps", "wall_s", *(q for q, *_ in QUANTITIES), "bulk_onset_z_um",
            "centre_l1_vs_finest", "probe_pressure_l1", "probe_density_l1", "probe_speed_l1"]
    cols = [c for c in cols if any(c in r for r in rows)]
    table = markdown(rows, cols, {c: ".4g" for c in cols if c not in ("load",)})
    (out / "convergence.md").write_text(table, encoding="utf-8")
    files.append(out / "convergence.md")
    lines += [table, "", "Relative differences against each load's finest run:", ""]
    diff_cols = ["load", "R/dx", *(f"{q}_diff" for q, *_ in QUANTITIES), "bulk_onset_z_um_diff"]
    diff_cols = [c for c in diff_cols if any(c in r for r in rows)]
    lines += [markdown(rows, diff_cols, {c: ".3g" for c in diff_cols if c != "load"}), ""]
    orders = [{"load": r["load"], **{q: r.get(f"{q}_order") for q, *_ in QUANTITIES}} for r in rows
              if any(f"{q}_order" in r for q, *_ in QUANTITIES)]
    if orders:
        lines += ["Observed order between the two coarsest differences, log(e_1 / e_2) / log(n_2 / n_1):", "",
                  markdown(orders, list(orders[0]), {c: ".2f" for c in orders[0] if c != "load"}), ""]
    for title, series, logy, fname in (("relative difference to the finest run", errs, True, "errors"),
                                       ("value", vals, False, "values")):
        if not series:
            continue
        panels = list(series.items())
        path = out / f"convergence_{fname}.png"
        _panels(path, panels, title, logy)
        files.append(path)
        lines.append(f"![{fname}]({path.name})")
    if centre:
        path = out / "convergence_centre.png"
        overlay_plot(path, [("centre pressure [GPa]", [(lab, t * 1e9, y) for lab, t, y in centre])], "t [ns]",
                     sweep.title)
        files.append(path)
        lines.append(f"![centre pressure]({path.name})")
    say(f"convergence: {len(rows)} runs in {len(groups)} group(s)")
    return lines, files


def _panels(path: Path, panels: list[tuple[str, list[Series]]], title: str, logy: bool) -> None:
    """One chart per quantity, tiled into one PNG (log R/dx; log y for the differences)."""
    import tempfile

    from ..viz.charts import image_grid

    with tempfile.TemporaryDirectory() as tmp:
        pngs = []
        for k, (name, series) in enumerate(panels):
            p = Path(tmp) / f"{k}.png"
            line_chart(p, series, "R/dx", name if not logy else f"{name}: {title}", logx=True, logy=logy,
                       size_px=(560, 420))
            pngs.append((name, p))
        image_grid(path, pngs, title, cols=3)
