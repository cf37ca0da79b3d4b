"""The implosion suite: cylindrical (2D disc) and spherical (3D ball) waves against the 1D radial
reference of the same liquid (:mod:`laserdrop.reference.radial`), in compression and in tension.

* implosion: a 10 GPa ring / shell at 0.5-0.6 R converges on the centre; at three resolutions
  (full: 2D R/dx = 57, 80, 113 -> about 10k, 20k, 40k particles; 3D R/dx = 41, 58, 73 -> about 0.29M,
  0.82M, 1.6M particles in the whole ball), each run as a quadrant / octant with mirror planes
  (``domain.symmetry``: the same answer as the whole body to round-off, a quarter / an eighth of the
  work): the L1 error of the pressure in r < 0.8 R before the focus (0.75 t_focus) and after it
  (1.5 t_focus), relative to the ring's pressure jump as in the shock tube (mean |p - p_ref| / 10 GPa;
  the error relative to the reference's own L1 norm, sum |p - p_ref| / sum |p_ref|, is reported next
  to it: the pulse is thin, so that norm is small and the relative error large), the observed rate,
  the focus time against the reference (the SPH centre pressure sampled at 121 times within +-15% of
  the reference's focus time: the focal spike is much narrower than the frame interval, and a
  parabola through frames 0.25 ns apart put the peak 5% late at every resolution);
* expansion: u = U r / R at 0 Pa.  U = 30 m/s with p_cut = -1.9 GPa: the tension is held, the centre
  pressure against the reference until the free surface's rarefaction reaches the centre ((R - 2 h) / c0:
  the SPH front is spread over the kernel support);
  U = 2 m/s with p_cut = -50 MPa: the core cavitates, its largest radius against the reference's.
Writes ``implosion/implosion.{csv,md}`` and ``implosion/expansion.{csv,md}``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ... import scenes
from ...analysis.norms import observed_order
from ...io import tables
from ...scenes.implosion import peak_time
from ..simulation import Simulation
from .common import Check, rel

S = "implosion"
IMPLOSION = {"scene": "implosion"}
SYMMETRY = {2: 'domain.symmetry=["x", "y"]', 3: 'domain.symmetry=["x", "y", "z"]'}


def planes(dim: int, extra: list[str]) -> list[str]:
    """The mirror planes of a run: every axis plane (axisymmetric: the plane z = 0)."""
    if any(e.startswith("domain.geometry") and "axisymmetric" in e for e in extra):
        return ['domain.symmetry=["z"]']
    return [SYMMETRY[dim]]
FOCUS_SPAN = 0.15  # dense centre-pressure samples within +-15% of the reference's focus time
FOCUS_SAMPLES = 121  # 0.25% of the focus time apart


def history(dim: int, resolution: float, extra: list[str], frames: int, t_end: float,
            focus_samples: int = 0) -> tuple[Simulation, list, list]:
    """Run one implosion scene in memory; every frame measured against the reference.

    ``focus_samples`` > 0: also the centre pressure at that many times evenly in (1 -+ FOCUS_SPAN)
    t_focus of the reference (the focus is a spike far narrower than the frame interval), returned as
    the third item, a list of (time [s], centre pressure [Pa]).
    """
    cfg = scenes.resolve(IMPLOSION, [f"dim={dim}", f"implosion.resolution={resolution}", f"time.end={t_end}",
                                     f"output.frames={frames}", "output.render=false", *planes(dim, extra), *extra])
    sim = Simulation(cfg)
    rows = [{"time": 0.0, **sim.scene.measure(0, 0.0, sim.fields())}]
    frame_times = [t_end * k / frames for k in range(1, frames + 1)]
    dense: list[float] = []
    if focus_samples:
        t_ref = sim.scene.reference_solution().focus()[0]
        dense = list(np.linspace(1.0 - FOCUS_SPAN, 1.0 + FOCUS_SPAN, focus_samples) * t_ref)
    samples = []
    for t, is_frame in sorted([(t, True) for t in frame_times] + [(t, False) for t in dense if 0 < t < t_end]):
        sim.advance_to(t)
        fields = sim.fields()
        if is_frame:
            rows.append({"time": sim.t, **sim.scene.measure(len(rows), sim.t, fields)})
        else:
            samples.append((sim.t, sim.scene.centre_pressure(fields)))
    return sim, rows, samples


def _nearest(rows: list[dict[str, Any]], t: float) -> dict[str, Any]:
    return min(rows, key=lambda r: abs(r["time"] - t))


Rows = list[dict[str, Any]]


def implosion_row(dim: int, res: float, frames: int, t_end: float, extra: list[str] = ()) -> dict[str, Any]:
    """One resolution of the implosion: its errors before and after the focus and its focus time
    (``extra``: more overrides, e.g. the axisymmetric geometry)."""
    sim, rows, samples = history(dim, res, list(extra), frames, t_end, FOCUS_SAMPLES)
    summ = sim.scene.finish(sim.t, sim.fields(), rows)
    t_f = summ["focus"]["time_reference"]
    ts, pcs = np.array([t for t, _ in samples]), np.array([p for _, p in samples])
    t_sph = peak_time(ts, pcs, int(np.argmax(pcs)))
    before, after = _nearest(rows, 0.75 * t_f), _nearest(rows, 1.5 * t_f)
    r = {"dim": dim, "resolution": res, "particles": sim.n_body, "simulated": sim.n, "steps": sim.steps,
         "l1_p_before": before["l1_pressure_jump"], "t_before": before["time"],
         "l1_p_after": after["l1_pressure_jump"], "t_after": after["time"],
         "l1_p_rel_before": before["l1_pressure"], "l1_p_rel_after": after["l1_pressure"],
         "focus_time": t_sph, "focus_time_reference": t_f, "focus_time_rel_err": abs(t_sph - t_f) / t_f,
         "focus_time_frames": summ["focus"]["time"], "focus_p_center": float(pcs.max()),
         "focus_p_center_reference": summ["focus"]["p_center_reference"],
         "isotropy_max": summ["errors"]["isotropy_max"]}
    print(f"  implosion {dim}D R/dx={res:g} N={sim.n_body} ({sim.n} simulated): L1 p {r['l1_p_before']:.3f} / "
          f"{r['l1_p_after']:.3f}, focus {r['focus_time'] * 1e9:.3f} ns (ref {t_f * 1e9:.3f})")
    return r


def implosion_checks(dim: int, out: Rows, suite: str = S, tag: str = "", label: str = "") -> list[Check]:
    """The checks of rows of :func:`implosion_row` (ascending resolution): the finest one's errors and
    the observed rate over all (named ``implosion_{tag or dim + "d"}_...``, described as ``label``)."""
    fine = out[-1]
    tag, label = tag or f"{dim}d", label or f"{dim}D"
    n = np.array([r["resolution"] for r in out])
    rate = {k: observed_order(n, np.array([r[k] for r in out])) for k in ("l1_p_before", "l1_p_after")}
    extra = {"rate": rate, "l1_p_rel_before": fine["l1_p_rel_before"], "l1_p_rel_after": fine["l1_p_rel_after"]}
    n = f"{fine['particles']} {'rings' if 'ring' in label else 'particles'}"
    return [Check(suite, f"implosion_{tag}_before", f"{label}, {n}: L1 pressure (r < 0.8 R, "
                  "/ ring jump) before the focus < 3%", fine["l1_p_before"], fine["l1_p_before"] < 0.03, extra),
            Check(suite, f"implosion_{tag}_after", f"{label}, {n}: L1 pressure (r < 0.8 R, "
                  "/ ring jump) after the focus < 3%", fine["l1_p_after"], fine["l1_p_after"] < 0.03, extra),
            Check(suite, f"implosion_{tag}_focus", f"{label}: focus time within 3% of the reference",
                  fine["focus_time_rel_err"], fine["focus_time_rel_err"] < 0.03),
            Check(suite, f"implosion_{tag}_rate", f"{label}: L1 pressure falls with resolution (observed rate > 0)",
                  min(rate.values()), min(rate.values()) > 0, rate)]


def implosion(dim: int, resolutions: list[float], frames: int, t_end: float) -> tuple[Rows, list[Check]]:
    out = [implosion_row(dim, res, frames, t_end) for res in resolutions]
    return out, implosion_checks(dim, out)


def expansion(dim: int, resolution: float, frames: int, t_end: float, extra: list[str] = (), suite: str = S,
              tag: str = "", label: str = "", held_tol: float = 0.03) -> tuple[Rows, list[Check]]:
    """U = 30 m/s at p_cut = -1.9 GPa (tension held) and U = 2 m/s at -50 MPa (the core cavitates);
    ``extra`` more overrides (the axisymmetric geometry), checks named ``expansion_{tag}_...``."""
    tag, label = tag or f"{dim}d", label or f"{dim}D"
    base = ["implosion.pressure=0.0", *extra]
    held_sim, held, _ = history(dim, resolution, [*base, "implosion.expansion_velocity=30.0", "eos.p_cut=-1.9e9"],
                             frames, t_end)
    torn_sim, torn, _ = history(dim, resolution, [*base, "implosion.expansion_velocity=2.0", "eos.p_cut=-50e6"],
                             frames, t_end)
    # the held phase: until the rarefaction from the free surface reaches the centre, after which the
    # centre sees its focus, a singular event like the shock's focus.  The SPH front is spread over the
    # kernel support (2 h), so its foot arrives 2 h / c0 before the reference's sharp front at R / c0:
    # the frames compared end there (as the tube compares where the free-end waves have not reached)
    h = held_sim.cfg["scheme"]["h_factor"] * held_sim.initial.spacing
    t_wave = (held_sim.scene.radius - 2.0 * h) / held_sim.eos.c0
    phase = [r for r in held[1:] if r["time"] < t_wave and abs(r["p_center_reference"]) > 1e8]
    worst = max((rel(r["p_center"], r["p_center_reference"]) for r in phase), default=float("nan"))
    late = [r for r in held[1:] if r["time"] < held_sim.scene.radius / held_sim.eos.c0]
    worst_to_r_over_c0 = max((rel(r["p_center"], r["p_center_reference"]) for r in late), default=float("nan"))
    peak = max(torn, key=lambda r: r["r_cavity"])
    peak_ref = max(torn, key=lambda r: r["r_cavity_reference"])
    core = rel(peak["r_cavity"], peak_ref["r_cavity_reference"]) if peak_ref["r_cavity_reference"] > 0 else float("nan")
    rows = [{"case": "held", "dim": dim, **r} for r in held] + [{"case": "torn", "dim": dim, **r} for r in torn]
    checks = [Check(suite, f"expansion_{tag}_held", f"{label}, U = 30 m/s, p_cut = -1.9 GPa: centre pressure within "
                    f"{held_tol:.0%} of the reference while the tension is held (t < (R - 2h) / c0 = "
                    f"{t_wave * 1e9:.1f} ns)", worst, bool(np.isfinite(worst) and worst < held_tol),
                    {"particles": held_sim.n_body, "p_min": min(r["p_center"] for r in held), "frames": len(phase),
                     "worst_to_R_over_c0": worst_to_r_over_c0}),
              Check(suite, f"expansion_{tag}_core", f"{label}, U = 2 m/s, p_cut = -50 MPa: largest cavitated core "
                    "radius within 25% of the reference's", core, bool(np.isfinite(core) and core < 0.25),
                    {"r_cavity_max": peak["r_cavity"], "t": peak["time"],
                     "r_cavity_reference_max": peak_ref["r_cavity_reference"], "t_reference": peak_ref["time"],
                     "particles": torn_sim.n_body})]
    return rows, checks


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    out.mkdir(parents=True, exist_ok=True)
    plan = {2: [20.0, 28.0, 40.0], 3: [8.0, 10.0, 12.0]} if quick else {2: [57.0, 80.0, 113.0], 3: [41.0, 58.0, 73.0]}
    rows, exp_rows, checks = [], [], []
    for dim, res in plan.items():
        r, c = implosion(dim, res, 40 if not quick else 24, 10e-9 if dim == 2 else 9e-9)
        rows += r
        checks += c
        e, c = expansion(dim, res[-1] if dim == 2 else res[-2], 30, 15e-9)  # 3D: the middle ball (0.8M)
        exp_rows += e
        checks += c
    tables.write_csv(out / "implosion.csv", rows, precise=False)
    (out / "implosion.md").write_text(tables.markdown(rows, list(rows[0]), {k: ".4g" for k in rows[0]}))
    tables.write_csv(out / "expansion.csv", exp_rows, precise=False)
    (out / "expansion.md").write_text(tables.markdown(exp_rows, ["case", "dim", "time", "p_center",
                                                                 "p_center_reference", "r_cavity",
                                                                 "r_cavity_reference"], {"time": ".3g",
                                                                                         "p_center": ".4g",
                                                                                         "p_center_reference": ".4g",
                                                                                         "r_cavity": ".3g",
                                                                                         "r_cavity_reference": ".3g"}))
    return checks
