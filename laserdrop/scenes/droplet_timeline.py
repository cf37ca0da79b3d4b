"""The droplet's timeline: the cavity columns of a frame and the run's summary of them (SI units).

:func:`cavity_columns` turns the cavitation and hollow reports of a frame into timeline cells;
:func:`timeline_summary` is summary.json's ``timeline``: onsets, volumes at 40, 50, 70 ns, the end
and largest speeds.
"""

from __future__ import annotations

from typing import Any

from ..analysis.cavitation import CavitationReport
from ..analysis.hollow import HollowReport
from ..analysis.regions import Regions, fmt_values, fmt_vectors

#: Timeline columns of the cavity measures (SI units; strings list one value or vector per region,
#: largest first, separated by ';').
CAVITY_COLUMNS = ("bulk_cavitation_volume", "bulk_cavitation_count", "bulk_cavitation_volumes",
                  "bulk_cavitation_centroids", "bulk_cavitation_extent", "spall_volume", "spall_count",
                  "spall_depth", "hollow_volume", "hollow_count", "hollow_volumes", "hollow_centroids",
                  "hollow_extent", "pocket_volume", "pocket_count")


def _region_columns(prefix: str, reg: Regions) -> dict[str, Any]:
    return {f"{prefix}_count": reg.count, f"{prefix}_volumes": fmt_values(reg.volumes),
            f"{prefix}_centroids": fmt_vectors(reg.centroids), f"{prefix}_extent": fmt_vectors(reg.extent)}


def cavity_columns(res: tuple[CavitationReport, HollowReport] | None) -> dict[str, Any]:
    """Timeline cells of :meth:`Droplet._cavities`; all None (empty cells) when not measured.

    bulk_cavitation_volume / spall_volume: void [m^3] of all bulk / spall cavitated particles;
    *_count: regions of at least 8 particles; spall_depth: void-weighted mean depth of the spall [m];
    hollow_*: particle-free enclosed space reaching ``bulk_depth`` below the surface (wall-corrected
    [m^3]); pocket_*: enclosed empty space nearer the surface (gaps under spalled layers).
    """
    if res is None:
        return dict.fromkeys(CAVITY_COLUMNS)
    cav, hol = res
    out = {"bulk_cavitation_volume": cav.bulk_volume, **_region_columns("bulk_cavitation", cav.bulk),
           "spall_volume": cav.spall_volume, "spall_count": cav.spall.count,
           "spall_depth": cav.spall_depth,
           "hollow_volume": hol.hollow.volume, **_region_columns("hollow", hol.hollow),
           "pocket_volume": hol.pockets.volume, "pocket_count": hol.pockets.count}
    return {c: out[c] for c in CAVITY_COLUMNS}


def _at(rows: list[dict[str, Any]], key: str, time: float, tol: float = 0.5e-9) -> Any:
    """``key`` of the measured row nearest to ``time`` [s] (within ``tol``), else None."""
    near = [r for r in rows if r.get(key) is not None and abs(r["time"] - time) <= tol]
    return min(near, key=lambda r: abs(r["time"] - time))[key] if near else None


def _onset(rows: list[dict[str, Any]], prefix: str) -> dict[str, Any]:
    """Time [s] of the first row with ``{prefix}_count`` > 0, the centroid [m] of its largest region and
    its total volume [m^3] (so that a first detection of a few um^3 reads as such)."""
    first = next((r for r in rows if (r.get(f"{prefix}_count") or 0) > 0), None)
    if first is None:
        return dict.fromkeys((f"{prefix}_onset_time", f"{prefix}_onset_centroid", f"{prefix}_onset_volume"))
    cents = first.get(f"{prefix}_centroids") or ""
    return {f"{prefix}_onset_time": first["time"], f"{prefix}_onset_centroid": cents.split(";")[0] or None,
            f"{prefix}_onset_volume": first[f"{prefix}_volume"]}


def timeline_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """summary.json "timeline": onsets of bulk cavitation, spall and the hollow; volumes at 40, 50, 70 ns."""
    meas = [r for r in rows if r.get("hollow_volume") is not None]
    out = {"p_max_initial": rows[0]["p_max"] if rows else None, **_onset(meas, "bulk_cavitation"),
           "spall_onset_time": next((r["time"] for r in meas if r["spall_count"] > 0), None),
           **_onset(meas, "hollow"),
           "bulk_cavitation_volume_max": max((r["bulk_cavitation_volume"] for r in meas), default=None),
           "hollow_volume_max": max((r["hollow_volume"] for r in meas), default=None)}
    for ns in (40, 50, 70):
        for key in ("bulk_cavitation_volume", "hollow_volume", "hollow_count", "bulk_cavitation_count"):
            out[f"{key}_{ns}ns"] = _at(meas, key, ns * 1e-9)
    out["center_empty_end"] = rows[-1].get("center_empty") if rows else None
    out.update(_peak(rows, "p_center", "focus"))
    out.update(_peak(rows, "p_bottom", "bottom"))
    for key in ("v_max", "v_laser_mean", "v_nonlaser_out_max", "momentum_z_nonlaser"):
        out[f"{key}_end"] = rows[-1].get(key) if rows else None
    for key in ("v_laser_mean", "v_nonlaser_out_max"):
        out[f"{key}_max"] = max((r[key] for r in rows if r.get(key) is not None), default=None)
    out["p_tait_min_min"] = min((r["p_tait_min"] for r in rows if r.get("p_tait_min") is not None), default=None)
    return out


def _peak(rows: list[dict[str, Any]], key: str, name: str) -> dict[str, Any]:
    """``{name}_time`` [s] and ``{name}_pressure`` [Pa]: the largest ``key`` of the rows and when (the
    parabola through the largest sample and its neighbours where they are evenly measured)."""
    pts = [(r["time"], r[key]) for r in rows if r.get(key) is not None]
    if not pts:
        return {f"{name}_time": None, f"{name}_pressure": None}
    k = max(range(len(pts)), key=lambda i: pts[i][1])
    t, p = pts[k]
    if 0 < k < len(pts) - 1:
        (t0, y0), (t1, y1), (t2, y2) = pts[k - 1: k + 2]
        den = (t0 - t1) * (t0 - t2) * (t1 - t2)
        a = (t2 * (y1 - y0) + t1 * (y0 - y2) + t0 * (y2 - y1)) / den
        b = (t2 * t2 * (y0 - y1) + t1 * t1 * (y2 - y0) + t0 * t0 * (y1 - y2)) / den
        if a < 0 and t0 < -b / (2 * a) < t2:
            t = -b / (2 * a)
    return {f"{name}_time": float(t), f"{name}_pressure": float(p)}
