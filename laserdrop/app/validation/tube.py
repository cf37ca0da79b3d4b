"""The shock-tube suite: tin 10 GPa | 0 Pa at rest against the exact barotropic Tait solution.

MUSCL-Hancock and Godunov at 500/1000/2000/4000 particles (relative L1 errors of density, velocity
and pressure over the region the free-end waves have not reached, observed order, wall time), the
star state, the 125 GPa laser-layer jump, and conservation drift in f64 and f32.  Writes
``shock_tube/convergence.{csv,md,png}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ... import backend
from ...analysis.norms import observed_order
from ...io import tables
from ...viz.charts import Series, line_chart
from .common import Check, finite, rel, simulate

TUBE = {"scene": "shock_tube"}


def convergence(ns: list[int], orders=("muscl", "godunov"), extra: list[str] | None = None) -> list[dict[str, Any]]:
    """Rows (order, particles, L1 errors, steps, wall time) for the default shock tube."""
    rows = []
    for order in orders:
        for n in ns:
            sim, wall = simulate(TUBE, [f"tube.particles={n}", f"scheme.order='{order}'", *(extra or [])])
            e = sim.scene.errors(sim.fields(), sim.t)
            rows.append({"order": order, "particles": n, "l1_density": e["l1_density"],
                         "l1_velocity": e["l1_velocity_rel_max"], "l1_pressure": e["l1_pressure_rel_jump"],
                         "steps": sim.steps, "wall_s": wall, "step_s": sim.step_wall,
                         "particle_steps_per_s": n * sim.steps / max(sim.step_wall, 1e-12)})
            print(f"  {order:8s} N={n:5d}  L1(rho)={e['l1_density']:.3e}  steps={sim.steps}  {wall:.1f} s")
    return rows


def _star(sim) -> tuple[float, float]:
    """Mean pressure and velocity [Pa, m/s] in the star plateau (away from the contact start-up blip)."""
    f = sim.fields()
    x = f["x"][:, 0]
    st = sim.scene.reference(np.array([0.0]), sim.t)
    plateau = (np.abs(x) < 0.08e-3) & (np.abs(x - st[1][0] * sim.t) > 0.01e-3)
    return float(f["pressure"][plateau].mean()), float(f["velocity"][plateau, 0].mean())


def _drift(precision: str) -> dict[str, float]:
    b = backend.current()
    backend.init(b.arch, precision, threads=b.threads)
    try:
        sim, _ = simulate(TUBE, ["tube.particles=500", "time.end=30e-9", "tube.right.velocity=-100.0"])
        f = sim.fields()
        m0 = sim.initial.volumes * sim.initial.density
        mom0 = float((m0 * sim.initial.velocity[:, 0]).sum())
        return {"mass": abs(float(f["mass"].sum()) - m0.sum()) / m0.sum(),
                "momentum": abs(float(f["momentum"].sum()) - mom0) / float(np.abs(f["momentum"]).sum())}
    finally:
        backend.init(b.arch, b.precision, threads=b.threads)


def _write(out: Path, rows: list[dict[str, Any]]) -> None:
    tables.write_csv(out / "convergence.csv", rows, precise=False)
    (out / "convergence.md").write_text(tables.markdown(rows, list(rows[0]), {
        "l1_density": ".3e", "l1_velocity": ".3e", "l1_pressure": ".3e", "wall_s": ".2f", "step_s": ".2f",
        "particle_steps_per_s": ".3g"}))
    series = [Series([r["particles"] for r in rows if r["order"] == o],
                     [r["l1_density"] for r in rows if r["order"] == o], o, fmt)
              for o, fmt in (("muscl", "o-"), ("godunov", "s--"))]
    line_chart(out / "convergence.png", series, "particles", "relative L1 density error",
               "tin shock tube 10 GPa | 0 Pa, t = 50 ns", logx=True, logy=True)


def _convergence_checks(out: Path, quick: bool) -> list[Check]:
    rows = convergence([250, 500, 1000] if quick else [500, 1000, 2000, 4000])
    _write(out, rows)
    order = {o: observed_order(np.array([r["particles"] for r in rows if r["order"] == o]),
                               np.array([r["l1_density"] for r in rows if r["order"] == o]))
             for o in ("muscl", "godunov")}
    m = next(r for r in rows if r["order"] == "muscl" and r["particles"] == 1000)
    g = next(r for r in rows if r["order"] == "godunov" and r["particles"] == 1000)
    S = "shock_tube"
    return [
        Check(S, "muscl_1000", "L1 density (MUSCL, 1000 particles, 50 ns) < 0.5%", m["l1_density"],
              m["l1_density"] < 5e-3, m),
        Check(S, "muscl_better_than_godunov", "L1 Godunov / L1 MUSCL at 1000 particles > 1.5",
              g["l1_density"] / m["l1_density"], g["l1_density"] > 1.5 * m["l1_density"]),
        Check(S, "observed_order_muscl", "observed order of L1 density (MUSCL) > 0.5", order["muscl"],
              order["muscl"] > 0.5, {"godunov": order["godunov"]}),
    ]


def _state_checks() -> list[Check]:
    sim, _ = simulate(TUBE, ["tube.particles=1000"])
    p_s, u_s = _star(sim)
    hard, _ = simulate(TUBE, ["tube.particles=1000", "tube.left.pressure=1.25e11", "time.end=20e-9"])
    fh = hard.fields()
    e_h = hard.scene.errors(fh, hard.t)["l1_density"]
    drift = {p: _drift(p) for p in ("f64", "f32")}
    S = "shock_tube"
    return [
        Check(S, "star_pressure", "plateau pressure within 1% of p* = 4.127 GPa", rel(p_s, 4.127e9),
              rel(p_s, 4.127e9) < 0.01, {"p": p_s, "u": u_s, "u_rel_err": rel(u_s, 229.38)}),
        Check(S, "jump_125GPa", "125 GPa | 0 Pa: finite, density > 0, L1 density < 1%", e_h,
              finite(fh) and bool(fh["density"].min() > 0) and e_h < 0.01, {"rho_min": float(fh["density"].min())}),
        Check(S, "conservation_f64", "mass and momentum drift (f64) < 1e-13", max(drift["f64"].values()),
              max(drift["f64"].values()) < 1e-13, drift["f64"]),
        Check(S, "conservation_f32", "mass and momentum drift (f32) < 1e-5", max(drift["f32"].values()),
              max(drift["f32"].values()) < 1e-5, drift["f32"]),
    ]


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    """The shock-tube checks; tables and the convergence plot go into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    return _convergence_checks(out, quick) + _state_checks()
