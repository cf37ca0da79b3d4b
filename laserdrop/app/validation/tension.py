"""The tension suite: liquid held in tension, and torn where the model says it tears.

Two rarefactions (the two halves of a tin column pulled apart at +-U, 0 Pa) to 250 ns in a tube
long enough that the free-end waves do not reach the compared region (8 mm, 4000 particles; quick:
2 mm, 1000 particles, 100 ns).  The centre pressure is the mean over |x| < min(20 um, c* t / 2), the
largest spacing is taken in the star plateau |x| < 0.8 c* t.  With p_cut = -1.9 GPa the
exact solution holds the liquid in tension: a uniform centre state at p*(U) (-0.693 GPa at 50 m/s);
checked at every frame: the centre pressure within 2% of p*, the largest spacing in the centre at
most 1.1 initial spacings (the exact stretched spacing is rho0 / rho(p*): 1.027 at 50 m/s; the
figure draws both), the relative L1 density error at most 0.5%.  With p_cut = -50 MPa the
column tears: the gap between the two liquid columns at 250 ns against the exact
(u_right - u_left) t.  Writes ``tension/tension.{csv,md,png}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ... import scenes
from ...io import tables
from ...reference.tait_riemann import star_state
from ...viz.charts import Series, line_chart
from ..simulation import Simulation
from .common import Check, rel

TUBE = {"scene": "shock_tube"}


def pull(u: float, p_cut: float, particles: int, length: float, t_end: float) -> list[str]:
    """Overrides of a tube whose halves move apart at -u | +u [m/s] from 0 Pa."""
    return [f"tube.particles={particles}", f"tube.length={length}", f"time.end={t_end}", "output.render=false",
            "tube.left.pressure=0.0", "tube.right.pressure=0.0", f"tube.left.velocity={-u}",
            f"tube.right.velocity={u}", f"eos.p_cut={p_cut}"]


def _regions(sim: Simulation, f: dict[str, np.ndarray], p_star: float) -> tuple[np.ndarray, np.ndarray]:
    """(the centre |x| < min(20 um, c* t / 2), where the centre pressure is averaged; the star plateau
    |x| < 0.8 c* t, where the spacing is checked) of the held tube at time sim.t."""
    c_s = float(sim.eos.sound_speed(sim.eos.density(p_star)))
    x = np.abs(f["x"][:, 0])
    return x < min(20e-6, 0.5 * c_s * sim.t), x < max(0.8 * c_s * sim.t, 3 * sim.initial.spacing)


def held_frames(u: float, particles: int, length: float, t_end: float, frames: int) -> list[dict[str, Any]]:
    """Per frame of the held case (p_cut = -1.9 GPa): centre pressure, largest spacing, L1 density."""
    cfg = scenes.resolve(TUBE, pull(u, -1.9e9, particles, length, t_end))
    sim = Simulation(cfg)
    p_star = star_state(sim.eos.rho0, -u, sim.eos.rho0, u, sim.eos).p
    rows = []
    for k in range(1, frames + 1):
        sim.advance_to(t_end * k / frames)
        f = sim.fields()
        c, plateau = _regions(sim, f, p_star)
        xs = np.sort(f["x"][plateau, 0])
        rows.append({"u": u, "time": sim.t, "p_centre": float(f["pressure"][c].mean()), "p_exact": p_star,
                     "p_rel_err": rel(float(f["pressure"][c].mean()), p_star),
                     "max_spacing_over_dx": float(np.diff(xs).max() / sim.initial.spacing),
                     "spacing_exact_over_dx": float(sim.eos.rho0 / sim.eos.density(p_star)),  # 1D: dx rho0 / rho*
                     "l1_density": sim.scene.errors(f, sim.t)["l1_density"]})
    return rows


def torn_gap(u: float, particles: int, length: float, t_end: float) -> dict[str, float]:
    """The gap between the two liquid columns (largest spacing minus one spacing) against the exact one."""
    sim = Simulation(scenes.resolve(TUBE, pull(u, -50e6, particles, length, t_end)))
    sim.advance_to(t_end)
    x = np.sort(sim.fields()["x"][:, 0])
    st = star_state(sim.eos.rho0, -u, sim.eos.rho0, u, sim.eos)
    gap, exact = float(np.diff(x).max() - sim.initial.spacing), (st.u_right - st.u_left) * sim.t
    return {"u": u, "gap_m": gap, "gap_exact_m": exact, "gap_rel_err": rel(gap, exact)}


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    """Held tension at +-20, +-50, +-100 m/s to 250 ns, and the torn column at +-50 m/s."""
    out.mkdir(parents=True, exist_ok=True)
    n, length, t_end, frames = (1000, 2e-3, 100e-9, 4) if quick else (4000, 8e-3, 250e-9, 10)
    rows = [r for u in (20.0, 50.0, 100.0) for r in held_frames(u, n, length, t_end, frames)]
    gap = torn_gap(50.0, n, length, t_end)
    tables.write_csv(out / "tension.csv", rows, precise=False)
    (out / "tension.md").write_text(tables.markdown(rows, list(rows[0]), {
        "time": ".3g", "p_centre": ".5g", "p_exact": ".5g", "p_rel_err": ".2e", "max_spacing_over_dx": ".3f",
        "spacing_exact_over_dx": ".3f", "l1_density": ".2e"}) + f"\ntorn column (p_cut = -50 MPa, +-50 m/s): {gap}\n")
    series = []
    for k, u in enumerate((20.0, 50.0, 100.0)):
        r = [x for x in rows if x["u"] == u]
        t = [x["time"] * 1e9 for x in r]
        series += [Series(t, [x["max_spacing_over_dx"] for x in r], f"\u00b1{u:g} m/s: largest spacing", f"C{k}o-"),
                   Series(t, [x["spacing_exact_over_dx"] for x in r], f"\u00b1{u:g} m/s: exact rho0 / rho(p*)",
                          f"C{k}--")]
    line_chart(out / "tension.png", series, "t [ns]", "spacing in the centre / initial spacing dx",
               "two rarefactions, p_cut = -1.9 GPa: the stretched liquid against the exact star state")
    S = "tension"
    checks = []
    for u in (20.0, 50.0, 100.0):
        r = [x for x in rows if x["u"] == u]
        worst = max(x["p_rel_err"] for x in r)
        checks += [
            Check(S, f"held_{u:g}_pressure", f"+-{u:g} m/s: centre pressure within 2% of p* at every frame", worst,
                  worst <= 0.02, {"p_exact": r[0]["p_exact"]}),
            Check(S, f"held_{u:g}_spacing", f"+-{u:g} m/s: largest centre spacing <= 1.1 dx at every frame",
                  max(x["max_spacing_over_dx"] for x in r), max(x["max_spacing_over_dx"] for x in r) <= 1.1),
            Check(S, f"held_{u:g}_l1", f"+-{u:g} m/s: L1 density <= 0.5% at every frame",
                  max(x["l1_density"] for x in r), max(x["l1_density"] for x in r) <= 5e-3),
        ]
    checks.append(Check(S, "torn_50_gap", "p_cut -50 MPa, +-50 m/s: gap within 10% of the exact gap",
                        gap["gap_rel_err"], gap["gap_rel_err"] <= 0.1, gap))
    return checks
