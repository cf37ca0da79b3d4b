"""The stability suite: named hard cases, each with a criterion and the number it is about.

1. rest: the droplet at rest at 0 Pa for 2000 steps stays at rest.
2. jitter: a lattice droplet perturbed by +-20% of the spacing, at rest: no NaN, no pair closer than
   0.1 spacing, the energy does not grow.
3. galilean: the droplet translating at 500 m/s gives the internal fields of the droplet at rest.
4. extreme: the 125 GPa | 0 Pa tube and the droplet with a 5e11 Pa laser layer: finite, density
   positive, energy not growing.
5. colliding: streams at +-1000 m/s, two strong shocks against the exact solution.
6. violent_tension: streams pulled apart at +-1000 m/s: pressure never below p_cut, no NaN, mass
   at round-off.
7. unstable_step: time.cfl = 2: the run stops by itself, naming the step, the time and the place,
   and writes no NaN frame.
8. riemann_states: random states for every in-kernel solver: finite, positive density, star
   pressure at or above p_cut, consistent flux for equal states.
9. adaptive_accuracy: the default solver against the exact one on random pairs over the whole range
   (p_cut .. 125 GPa, +-2000 m/s): p* within 2% (1 MPa floor), u* within 0.2% of the pair's scale.
10. irregular: the pseudo-grid droplet at rest stays at rest, and the shock tube on an irregular
   particle set keeps its error within 2x of the regular one.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ... import scenes
from ...analysis.conservation import total_energy
from ...errors import PhysicsError
from ...io.vtk import frame_fields, read_pvd
from ...sph.eos import Tait
from ...sph.eos_funcs import TaitFuncs
from ...sph.riemann import RIEMANN, evaluate
from .common import Check, finite, simulate

S = "stability"
DROP = {"scene": "droplet"}
TUBE = {"scene": "shock_tube"}
AT_REST = ["laser.z_min=1.0"]  # no particle above z = 1 m: no laser layer, 0 Pa everywhere


def _size(quick: bool) -> list[str]:
    return ["droplet.preset='custom'", "droplet.resolution=6.0"] if quick else []


def _energy(sim) -> float:
    f = sim.fields()
    return total_energy(f["mass"], f["velocity"], f["density"], sim.eos)["total_energy"]


def _energy_scale(sim) -> float:
    return float(sim.fields()["mass"].sum() * sim.eos.c0**2)


def rest(quick: bool, packing: str = "lattice") -> Check:
    sim, _ = simulate(DROP, [*_size(quick), *AT_REST, f"droplet.packing='{packing}'"], steps=200 if quick else 2000)
    f = sim.fields()
    v = float(np.linalg.norm(f["velocity"], axis=1).max())
    dr = abs(float(np.linalg.norm(f["x"], axis=1).max() - np.linalg.norm(sim.initial.positions, axis=1).max()))
    ok = finite(f) and v < 1e-4 * sim.eos.c0 and dr < 0.1 * sim.initial.spacing
    name = "rest" if packing == "lattice" else "irregular_rest"
    return Check(S, name, f"{packing} droplet at rest, {sim.steps} steps: max speed < 1e-4 c0 and radius change "
                 "< 0.1 spacing", v / sim.eos.c0, ok, {"radius_change_over_dx": dr / sim.initial.spacing})


def jitter(quick: bool) -> Check:
    sim, _ = simulate(DROP, [*_size(quick), *AT_REST, "perturb.jitter=0.2"], steps=0)
    e0, scale = _energy(sim), _energy_scale(sim)
    sim.advance_steps(200 if quick else 2000)
    f = sim.fields()
    d_min = float(cKDTree(f["x"]).query(f["x"], k=2)[0][:, 1].min()) / sim.initial.spacing
    growth = (_energy(sim) - e0) / scale
    return Check(S, "jitter", "+-20% jittered lattice at rest: no NaN, closest pair > 0.1 spacing, energy growth "
                 "< 1e-6 m c0^2", growth, finite(f) and d_min > 0.1 and growth < 1e-6, {"closest_pair_over_dx": d_min})


def galilean(quick: bool) -> Check:
    t = 2e-9 if quick else 9e-9
    a, _ = simulate(DROP, _size(quick), t_end=t)
    b, _ = simulate(DROP, [*_size(quick), "perturb.velocity=[500.0, 0.0, 0.0]"], t_end=t)
    fa, fb = a.fields(), b.fields()
    dp = float(np.abs(fa["pressure"] - fb["pressure"]).sum() / np.abs(fa["pressure"]).sum())
    drho = float(np.abs(fa["density"] - fb["density"]).max() / fa["density"].max())
    dx = float(np.abs(fb["x"] - fa["x"] - np.array([500.0 * t, 0, 0])).max() / a.initial.spacing)
    return Check(S, "galilean", f"droplet at 500 m/s vs at rest, t = {t * 1e9:g} ns: relative L1 pressure "
                 "difference < 1%", dp, dp < 0.01, {"density_max_rel": drho, "position_max_over_dx": dx,
                                                    "steps_rest": a.steps, "steps_moving": b.steps})


def extreme(quick: bool) -> list[Check]:
    out = []
    for name, raw, ov in (("extreme_tube", TUBE, ["tube.particles=1000", "tube.left.pressure=1.25e11",
                                                    "time.end=20e-9"]),
                          ("extreme_droplet", DROP, [*_size(quick), "laser.pressure=5e11",
                                                     f"time.end={2e-9 if quick else 10e-9}"])):
        sim, _ = simulate(raw, ov, steps=0)
        e0, scale = _energy(sim), _energy_scale(sim)
        sim.advance_to(sim.cfg["time"]["end"])
        f = sim.fields()
        growth = (_energy(sim) - e0) / scale
        ok = finite(f) and bool(f["density"].min() > 0) and growth < 1e-6
        out.append(Check(S, name, "finite, density > 0, energy growth < 1e-6 m c0^2", growth, ok,
                         {"rho_min": float(f["density"].min()), "energy_change_rel": (_energy(sim) - e0) / abs(e0)}))
    return out


def colliding() -> Check:
    sim, _ = simulate(TUBE, ["tube.particles=1000", "tube.left.pressure=0.0", "tube.right.pressure=0.0",
                             "tube.left.velocity=1000.0", "tube.right.velocity=-1000.0", "time.end=40e-9"])
    e = sim.scene.errors(sim.fields(), sim.t)["l1_density"]
    return Check(S, "colliding", "streams at +-1000 m/s: L1 density against the exact two shocks < 1%", e, e < 0.01)


def violent_tension() -> Check:
    sim, _ = simulate(TUBE, ["tube.particles=1000", "tube.left.pressure=0.0", "tube.right.pressure=0.0",
                             "tube.left.velocity=-1000.0", "tube.right.velocity=1000.0", "time.end=40e-9"])
    f = sim.fields()
    m0 = float((sim.initial.volumes * sim.initial.density).sum())
    dm = abs(float(f["mass"].sum()) - m0) / m0
    below = float(sim.eos.p_cut - f["pressure"].min())
    ok = finite(f) and below <= 1e-9 * sim.eos.B and dm < 1e-13
    return Check(S, "violent_tension", "pulled apart at +-1000 m/s: p >= p_cut, no NaN, mass drift < 1e-13", dm, ok,
                 {"p_min": float(f["pressure"].min()), "p_cut": sim.eos.p_cut})


def unstable_step() -> Check:
    from ..runner import run

    cfg = scenes.resolve(TUBE, ["tube.particles=400", "time.cfl=2.0", "time.end=200e-9", "output.frames=40",
                                "output.render=false"])
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "run"
        try:
            run(cfg, d, quiet=True)
            msg, stopped = "the run finished: cfl = 2 did not go unstable", False
        except PhysicsError as exc:
            msg, stopped = str(exc), True
        frames = [frame_fields(d / name, 1) for _, name in read_pvd(d / "particles.pvd")]
    named = all(w in msg for w in ("step", "t=", "x=")) if stopped else False
    clean = all(finite(f) for f in frames)
    return Check(S, "unstable_step", "time.cfl = 2: the watchdog stops the run naming step, time and place; no NaN "
                 "frame", float(len(frames)), stopped and named and clean, {"message": msg})


def _pair_rows(eos: Tait, p: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Solver input rows (rho_l, u_l, p_l, c_l, rho_r, u_r, p_r, c_r) for pressures and velocities (k, 2)."""
    rho = eos.density(p)
    c = eos.sound_speed(rho)
    return np.stack([rho[:, 0], u[:, 0], p[:, 0], c[:, 0], rho[:, 1], u[:, 1], p[:, 1], c[:, 1]], axis=1)


def riemann_states() -> Check:
    eos = Tait(7300.0, 2000.0, 7.15, p_cut=-50e6)
    rng = np.random.default_rng(0)
    k = 4000
    p = np.concatenate([rng.uniform(-50e6, 1.25e11, (k, 2)), np.full((64, 2), -50e6)])
    u = rng.uniform(-2000.0, 2000.0, p.shape)
    rows = _pair_rows(eos, p, u)
    equal = np.concatenate([rows[:, :4], rows[:, :4]], axis=1)
    funcs, bad = TaitFuncs(eos), {}
    for name in RIEMANN:
        a, e = evaluate(name, funcs, rows), evaluate(name, funcs, equal)
        n_bad = int((~np.isfinite(a).all(axis=1)).sum() + (a[:, 0] <= 0).sum()
                    + (a[:, 2] < eos.p_cut - 1e-6 * eos.B).sum())
        n_bad += int((np.abs(e[:, 2] - equal[:, 2]) > 1e-6 * eos.B).sum()
                     + (np.abs(e[:, 1] - equal[:, 1]) > 1e-6 * eos.c0).sum())
        bad[name] = n_bad
    total = sum(bad.values())
    return Check(S, "riemann_states", f"{len(rows)} random states per solver: finite, rho* > 0, p* >= p_cut, "
                 "consistent for equal states (violations)", float(total), total == 0, bad)


def adaptive_accuracy(quick: bool) -> Check:
    """The adaptive solver against the exact one on random pairs: half the pressures uniform in
    [p_cut, 125 GPa], half log-uniform in [1e-6, 125 GPa] Pa (deep double rarefactions from tens of
    GPa to near 0 Pa are where an approximate p* + B is hardest); velocities uniform in +-2000 m/s."""
    from ...reference import tait_riemann as exact

    eos = Tait(7300.0, 2000.0, 7.15, p_cut=-50e6)
    rng = np.random.default_rng(1)
    k = 20000 if quick else 200000
    p = np.where(rng.integers(0, 2, (k, 2)) == 0, rng.uniform(-50e6, 1.25e11, (k, 2)),
                 10.0 ** rng.uniform(-6.0, np.log10(1.25e11), (k, 2)))
    u = rng.uniform(-2000.0, 2000.0, (k, 2))
    rho = eos.density(p)
    p = eos.pressure_tait(rho)  # the pressure of the density the exact solver is given
    rows = _pair_rows(eos, p, u)
    got = evaluate("adaptive", TaitFuncs(eos), rows)
    z0 = eos.rho0 * eos.c0
    liq = exact.TaitLiquid.from_eos(eos)  # every pair at once, as exact.star_state solves one
    p_ex, u_ex = exact.riemann(rho[:, 0], u[:, 0], rho[:, 1], u[:, 1], liq, tol=1e-12, speed=liq.c0)
    err_p = np.abs(got[:, 2] - p_ex) / np.maximum(np.abs(p_ex), 1e6)
    err_u = np.abs(got[:, 1] - u_ex) / (np.abs(u[:, 0] - u[:, 1]) + np.abs(p[:, 0] - p[:, 1]) / z0 + 1.0)
    w = int(np.argmax(err_p))
    worst = {"p_l": float(p[w, 0]), "u_l": float(u[w, 0]), "p_r": float(p[w, 1]), "u_r": float(u[w, 1])}
    return Check(S, "adaptive_accuracy", f"adaptive against exact, {k} random pairs (p_cut..125 GPa, +-2000 m/s): "
                 "largest abs(p* - p*_exact) / max(abs(p*_exact), 1 MPa) < 2%, u* error < 0.2% of the pair's scale",
                 float(err_p.max()), bool(err_p.max() < 0.02 and err_u.max() < 2e-3),
                 {"u_error": float(err_u.max()), "pairs_over_0.5%": int((err_p > 5e-3).sum()), "worst_pair": worst})


def irregular(quick: bool) -> list[Check]:
    base = ["tube.particles=1000"]
    reg, _ = simulate(TUBE, base)
    irr, _ = simulate(TUBE, [*base, "perturb.jitter=0.25"])
    e_r = reg.scene.errors(reg.fields(), reg.t)["l1_density"]
    e_i = irr.scene.errors(irr.fields(), irr.t)["l1_density"]
    return [rest(quick, "pseudo_grid"),
            Check(S, "irregular_tube", "tube on a +-25% jittered particle set: L1 density within 2x of the regular",
                  e_i / e_r, e_i <= 2 * e_r, {"l1_regular": e_r, "l1_irregular": e_i})]


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    """Every stability case (``quick``: a smaller droplet and fewer steps)."""
    out.mkdir(parents=True, exist_ok=True)
    checks = [rest(quick), jitter(quick), galilean(quick), *extreme(quick), colliding(), violent_tension(),
              unstable_step(), riemann_states(), adaptive_accuracy(quick), *irregular(quick)]
    for c in checks:
        print(f"  {c.name:18s} {c.value:.3g}  {'pass' if c.passed else 'FAIL'}")
    return checks
