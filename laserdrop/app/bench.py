"""``laserdrop bench``: speed next to error, per backend and precision.

Every row is one configuration: arch, device, precision, particles, steps, wall time, particle-steps
per second, pair interactions per second (neighbour-list entries evaluated, each pair counted from
both sides), compile time and an error.  Timings are taken after ``ti.sync()``; the first
(compiling) step is timed apart as the compile time.  Cases:

* ``shock_tube``: 10 GPa | 0 Pa over particle counts x order x Riemann solver x precision, each run
  to its end time; error = relative L1 density against the exact solution.
* ``droplet``: the resolution presets of ``scenes/droplet.toml`` (the mirrored quarter); timed steps
  with the time of each pass (ghosts and neighbours, gradients, fluxes, update, the step's report)
  and of a plain density-summation pass over the same neighbour list (the floor of any pair loop); in
  the full mode each preset is also run to the probe time (9 ns) and its error is the L1 difference
  of the line probe against the finest preset run.  ``big``: the quarter at R/dx = 124, about 2
  million simulated particles (8 million in the body), for the pair rate of a GPU.
* ``implosion``: the default implosion (a 10 GPa ring converging on the centre of a tin disc, 3D: a
  ball) at three resolutions (quick: 2D R/dx = 20, 28, 40; full: 2D 57, 80, 113 and 3D 15, 20, 29, as
  ``laserdrop validate``), each run to 0.75 of the radial reference's focus time; error = L1 pressure
  (r < 0.8 R, relative to the ring's jump) against the 1D radial reference, with the observed order.

A case whose run stops (the watchdog's PhysicsError) stays in the tables as a row marked ``FAILED``
with the message, without numbers, and the bench goes on.  Every row carries ``host_reads_per_step``,
the device-to-host reads of its time loop (:func:`laserdrop.backend.read`), measured.  ``bench/gpu.sh``
runs the cases one process each (:mod:`laserdrop.app.bench_worker`), so that one case that hangs or
crashes cannot take the others with it.

Writes (:mod:`laserdrop.app.bench_report`) ``bench.csv``, ``bench.json``, ``bench.md``, one chart of
error against wall time per error measure (one marker per configuration, the Pareto front drawn):
``speed_vs_error.png`` (the shock tube), ``speed_vs_error_implosion_2d.png`` (and ``_3d`` in the full
mode), in the full mode ``speed_vs_error_droplet.png`` (the presets' probe error, the finest run being
the reference); and, with several archs, ``backends.md``.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import backend, scenes
from ..errors import BackendError, PhysicsError
from .bench_report import device_name, write_report
from .simulation import Simulation


def _timed(fn, reps: int) -> float:
    backend.sync()
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    backend.sync()
    return (time.perf_counter() - t0) / reps


def _row_head(case: str, particles: int, order: str, riemann: str) -> dict[str, Any]:
    """What names a row: the case, the backend it ran on, its size and scheme."""
    b = backend.current()
    return {"case": case, "arch": b.arch, "device": device_name(b.arch), "precision": b.precision,
            "threads": b.threads, "particles": particles, "order": order, "riemann": riemann}


def _base_row(sim: Simulation, case: str) -> dict[str, Any]:
    sch = sim.cfg["scheme"]
    return _row_head(case, sim.n, sch["order"], sch["riemann"])


def _failed_row(case: str, n: int, order: str, riemann: str, exc: Exception) -> dict[str, Any]:
    """The row of a case whose run stopped (the watchdog's message as its error name, no numbers)."""
    nan = float("nan")
    return {**_row_head(case, n, order, riemann), "steps": 0, "wall_s": nan, "particle_steps_per_s": nan,
            "pair_interactions_per_s": nan, "compile_s": nan, "error": nan, "error_name": f"FAILED: {exc}"}


def _first_and_steady(sim: Simulation, t_end: float) -> tuple[float, float]:
    """Advance to ``t_end``: (wall time of the first, compiling step [s], steady time per later step [s])."""
    t0 = time.perf_counter()
    sim.advance_steps(1)
    first, inside = time.perf_counter() - t0, sim.step_wall
    sim.advance_to(t_end)
    return first, (sim.step_wall - inside) / max(sim.steps - 1, 1)


def tube_row(n: int, order: str, riemann: str) -> tuple[dict[str, Any], np.ndarray]:
    """One shock tube run to its end time: wall time after compilation, compile time, L1 error."""
    cfg = scenes.resolve({"scene": "shock_tube"}, [f"tube.particles={n}", f"scheme.order='{order}'",
                                                   f"scheme.riemann='{riemann}'", "output.render=false"])
    sim = Simulation(cfg)
    first, steady = _first_and_steady(sim, cfg["time"]["end"])
    wall = steady * sim.steps
    f = sim.fields()
    row = _base_row(sim, f"shock_tube_{n}")
    row.update({"steps": sim.steps, "wall_s": wall, "compile_s": max(first - steady, 0.0),
                "particle_steps_per_s": sim.n * sim.steps / wall, "pair_interactions_per_s": sim.pairs / wall,
                "host_reads_per_step": sim.host_reads_per_step,
                "error": sim.scene.errors(f, sim.t)["l1_density"], "error_name": "L1 density vs exact"})
    return row, f["density"]


def _passes(sim: Simulation, steps: int) -> dict[str, Any]:
    """Time each pass of a step on the current state (5 calls each), then ``steps`` whole steps of a
    quarter of the stable step: ms per step, pair rates, host reads per step."""
    from ..sph import kernels
    from ..sph.summation import DensitySummation

    sch, ps, integ = sim.scheme, sim.ps, sim.integrator
    summ = DensitySummation(ps, kernels.make(sim.cfg["scheme"]["kernel"], sim.dim), sim.nl)
    sim.stable_dt()  # ghosts and neighbours of this state
    summ.run()
    passes = {"neighbors_ms": _timed(sim.prepare, 5) * 1e3,  # mirror ghosts and the neighbour list, on the device
              "gradients_ms": _timed(lambda: sch.gradients(0.0), 5) * 1e3 if sch.muscl else 0.0,
              "fluxes_ms": _timed(sch.fluxes, 5) * 1e3, "summation_ms": _timed(summ.run, 5) * 1e3,
              "update_ms": _timed(lambda: integ.update(0.0), 5) * 1e3,
              "stable_dt_ms": _timed(integ.stable_dt, 5) * 1e3}  # the step's report, with its one read
    sim.stable_dt()
    pairs = sim.integrator.last["pairs"]
    reads = backend.host_reads()
    step = _timed(lambda: sim.step(0.25 * sim.stable_dt()), steps)
    return {"timed_steps": steps, "ms_per_step": step * 1e3, "timed_particle_steps_per_s": sim.n / step,
            "timed_pair_interactions_per_s": pairs / step,
            "timed_host_reads_per_step": (backend.host_reads() - reads) / steps,
            "pairs_per_step": pairs, "flux_pairs_per_s": pairs / (passes["fluxes_ms"] * 1e-3),
            "flux_over_summation": passes["fluxes_ms"] / passes["summation_ms"], **passes}


def droplet_row(preset: str, steps: int) -> tuple[dict[str, Any], np.ndarray]:
    """Timed steps of a droplet preset from its set-up, with the time of each pass and the density-summation
    floor; the density of the simulated particles after them (for the backend table)."""
    sim = Simulation(scenes.load("droplet", _preset_overrides(preset)))
    t0 = time.perf_counter()
    sim.step(0.25 * sim.stable_dt())
    backend.sync()
    first = time.perf_counter() - t0
    p = _passes(sim, steps)
    step = p["ms_per_step"] * 1e-3
    row = _base_row(sim, f"droplet_{preset}")
    row.update({"steps": steps, "wall_s": step * steps, "compile_s": max(first - step, 0.0),
                "particle_steps_per_s": p["timed_particle_steps_per_s"],
                "pair_interactions_per_s": p["timed_pair_interactions_per_s"],
                "host_reads_per_step": p["timed_host_reads_per_step"], **p, "error": float("nan"), "error_name": ""})
    return row, sim.fields(whole=False)["density"]


def droplet_case(preset: str, steps: int) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A droplet preset run to its probe time (9 ns: wall time, pair rate, the line probe for the error),
    then its passes and ``steps`` timed steps on that state (shocks and cavities present)."""
    row, vals, sim = droplet_probe(preset, with_sim=True)
    row.update(_passes(sim, steps))
    vals["density"] = sim.fields(whole=False)["density"]
    return row, vals


def droplet_probe(preset: str, to_end: bool = False, budget: float | None = None, with_sim: bool = False):
    """A droplet preset run to its probe time (9 ns), or with ``to_end`` to 70 ns: wall time and the
    line probe (for the error); ``with_sim``: the simulation too.  With ``budget`` [s] of stepping, a run
    to the end that would take longer stops there and its wall time to 70 ns is extrapolated (said so in
    the row)."""
    from ..analysis.probes import line_probe

    cfg = scenes.load("droplet", _preset_overrides(preset))
    sim = Simulation(cfg)
    spec = sim.scene.probe()
    t_end = cfg["time"]["end"] if to_end else spec.time
    if budget is None:
        first, steady = _first_and_steady(sim, t_end)
    else:
        first, steady = _first_and_steady_within(sim, t_end, budget)
    f = sim.fields()
    vals = line_probe(spec.points, f["x"], f["volume"], f["h"], {"pressure": f["pressure"],
                                                                 "density": f["density"]},
                      kernel=cfg["scheme"]["kernel"])
    row = _base_row(sim, f"droplet_{preset}_to_{t_end * 1e9:.0f}ns")
    row.update({"steps": sim.steps, "wall_s": steady * sim.steps, "compile_s": max(first - steady, 0.0),
                "particle_steps_per_s": sim.n * sim.steps / (steady * sim.steps),
                "pair_interactions_per_s": sim.pairs / (steady * sim.steps),
                "host_reads_per_step": sim.host_reads_per_step, "sim_time_ns": sim.t * 1e9})
    if sim.t < t_end * (1 - 1e-9):  # stopped by the budget: the wall time to t_end in proportion
        row["wall_s"] = steady * sim.steps * t_end / sim.t
        row["error_name"] = (f"wall_s extrapolated to {t_end * 1e9:.0f} ns from {sim.t * 1e9:.1f} ns "
                             f"({sim.steps} steps in {steady * sim.steps:.1f} s)")
    return (row, vals, sim) if with_sim else (row, vals)


def _first_and_steady_within(sim: Simulation, t_end: float, budget: float) -> tuple[float, float]:
    """As :func:`_first_and_steady`, but stepping stops after ``budget`` [s] of steady stepping."""
    class _Spent(Exception):
        pass

    def check(s: Simulation) -> None:
        if s.step_wall - inside > budget:
            raise _Spent

    t0 = time.perf_counter()
    sim.advance_steps(1)
    first, inside = time.perf_counter() - t0, sim.step_wall
    try:
        sim.advance_to(t_end, on_step=check)  # the steps of a whole run, stopped after any of them
    except _Spent:
        backend.sync()
    return first, (sim.step_wall - inside) / max(sim.steps - 1, 1)


IMPLOSION_BEFORE = 0.75  # the implosion's error is measured at this fraction of the reference's focus time


def _before_focus(dim: int) -> float:
    """``IMPLOSION_BEFORE`` times the radial reference's focus time of the default implosion in ``dim`` [s]
    (the instant of ``laserdrop validate``'s error before the focus)."""
    from ..scenes.implosion import Implosion
    from ..sph.eos import Tait

    cfg = scenes.resolve({"scene": "implosion"}, [f"dim={dim}", "output.frames=1", "output.render=false"])
    return IMPLOSION_BEFORE * Implosion(cfg, Tait.from_config(cfg["eos"])).reference_solution().focus()[0]


def _implosion_cfg(dim: int, resolution: float, t_end: float) -> dict[str, Any]:
    return scenes.resolve({"scene": "implosion"}, [f"dim={dim}", f"implosion.resolution={resolution}",
                                                   f"time.end={t_end}", "output.frames=1", "output.render=false"])


def implosion_row(dim: int, resolution: float, t_end: float) -> tuple[dict[str, Any], np.ndarray]:
    """The default implosion (10 GPa ring, ``scenes/implosion.py``) at R/dx = ``resolution`` run to ``t_end``:
    wall time after compilation, compile time, L1 pressure (/ ring jump, r < 0.8 R) against the radial
    reference at t_end."""
    sim = Simulation(_implosion_cfg(dim, resolution, t_end))
    first, steady = _first_and_steady(sim, t_end)
    wall = steady * sim.steps
    f = sim.fields()
    row = _base_row(sim, f"implosion_{dim}d_{resolution:g}")
    row.update({"steps": sim.steps, "wall_s": wall, "compile_s": max(first - steady, 0.0),
                "particle_steps_per_s": sim.n * sim.steps / wall, "pair_interactions_per_s": sim.pairs / wall,
                "host_reads_per_step": sim.host_reads_per_step,
                "error": sim.scene.errors(sim.t, f)["l1_pressure_jump"],
                "error_name": f"L1 pressure / ring jump vs radial reference at {IMPLOSION_BEFORE:g} t_focus"})
    return row, f["density"]


def _probe_errors(rows: list[dict[str, Any]], probes: list[dict[str, np.ndarray]]) -> None:
    """Error of each preset's 9 ns probe: relative L1 pressure difference against the finest one."""
    finest = int(np.argmax([r["particles"] for r in rows]))
    ref = np.nan_to_num(probes[finest]["pressure"])
    for r, p in zip(rows, probes):
        r["error"] = float(np.abs(np.nan_to_num(p["pressure"]) - ref).sum() / max(np.abs(ref).sum(), 1e-300))
        r["error_name"] = f"L1 pressure of the 9 ns probe vs {rows[finest]['case'].split('_')[1]}"


MODES = ("quick", "full", "gpu")
BIG_RESOLUTION = 124.0  # droplet.resolution (R / dx) of the gpu mode's big case: the quarter has ~2.0M particles


def _plan(mode: str) -> dict[str, Any]:
    """What each mode runs: tube counts x orders x solvers, droplet presets (timed steps), probe runs."""
    from ..config.schema import RIEMANN_SOLVERS

    if mode == "quick":
        return {"counts": [500, 2000], "orders": ["muscl", "godunov"], "riemann": ["acoustic", "exact"],
                "precisions": ["f64", "f32"], "presets": ["coarser"], "steps": 20, "probes": [], "to_end": [],
                "implosions": {2: [20.0, 28.0, 40.0]}}
    if mode == "gpu":
        return {"counts": [], "orders": [], "riemann": [], "precisions": ["f32", "f64"],
                "presets": ["coarser", "coarse", "fine", "finer", "big"], "steps": 30, "probes": [],
                "to_end": ["finer"], "implosions": {}}
    return {"counts": [250, 500, 1000, 2000, 4000, 8000], "orders": ["muscl", "godunov"],
            "riemann": list(RIEMANN_SOLVERS), "precisions": ["f64", "f32"],
            "presets": ["coarser", "coarse", "fine", "finer"], "steps": 30,
            "probes": ["coarser", "coarse", "fine", "finer"], "to_end": [],
            "implosions": {2: [57.0, 80.0, 113.0], 3: [15.0, 20.0, 29.0]}}  # as laserdrop validate


def _preset_overrides(preset: str) -> list[str]:
    if preset == "big":
        return ["droplet.preset='custom'", f"droplet.resolution={BIG_RESOLUTION}", "output.render=false"]
    return [f"droplet.preset='{preset}'", "output.render=false"]


def _run_case(rows: list[dict[str, Any]], results: dict[str, np.ndarray], names: tuple[str, int, str, str],
              run) -> dict[str, Any] | None:
    """Append the row of ``run()`` (a row and its density, kept for the backend table) and return it; a run
    that stops (PhysicsError) is a FAILED row named by ``names`` (case, particles, order, riemann) instead:
    one case that goes wrong is a result, not the end of the bench."""
    try:
        row, rho = run()
    except PhysicsError as exc:
        rows.append(_failed_row(*names, exc))
        print(f"  {names[0]:18s} {names[2]:8s} {names[3]:9s} {rows[-1]['precision']}  FAILED: {exc}")
        return None
    rows.append(row)
    results[f"{row['case']}/{row['order']}/{row['riemann']}"] = rho
    return row


def _cases(plan: dict[str, Any]) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    rows, results = [], {}
    for n in plan["counts"]:
        for order in plan["orders"]:
            for riemann in plan["riemann"]:
                if riemann == "exact" and n > 2000:
                    continue  # the iterative solver is for reference: small cases only
                row = _run_case(rows, results, (f"shock_tube_{n}", n, order, riemann),
                                partial(tube_row, n, order, riemann))
                if row:
                    print(f"  {row['case']:18s} {order:8s} {riemann:9s} {row['precision']}  "
                          f"{row['wall_s']:7.3f} s  L1 {row['error']:.2e}")
    for dim, resolutions in plan.get("implosions", {}).items():
        t_end = _before_focus(dim)
        for res in resolutions:
            sch = _implosion_cfg(dim, res, t_end)["scheme"]
            row = _run_case(rows, results, (f"implosion_{dim}d_{res:g}", 0, sch["order"], sch["riemann"]),
                            partial(implosion_row, dim, res, t_end))
            if row:
                print(f"  {row['case']:18s} {row['particles']:7d} particles {row['wall_s']:7.3f} s  "
                      f"L1 p {row['error']:.3e}")
    for preset in plan["presets"]:
        sch = scenes.load("droplet", _preset_overrides(preset))["scheme"]
        r = _run_case(rows, results, (f"droplet_{preset}", 0, sch["order"], sch["riemann"]),
                      partial(droplet_row, preset, plan["steps"]))
        if r:
            print(f"  {r['case']:18s} {r['ms_per_step']:.1f} ms/step  {r['pair_interactions_per_s']:.3g} pairs/s  "
                  f"flux/summation {r['flux_over_summation']:.1f}  {r['host_reads_per_step']:g} host reads/step")
    probe_rows, probes = [], []
    for preset in plan["probes"]:
        row, vals = droplet_probe(preset)
        probe_rows.append(row)
        probes.append(vals)
    if probe_rows:
        _probe_errors(probe_rows, probes)
        rows += probe_rows
    for preset in plan["to_end"]:
        row, _ = droplet_probe(preset, to_end=True)
        row["error"] = float("nan")
        row.setdefault("error_name", "")
        rows.append(row)
        print(f"  {row['case']:18s} {row['wall_s']:.2f} s ({row['steps']} steps)")
    return rows, results


def run_bench(out: Path, archs: list[str], mode: str = "full", threads: int | None = None) -> list[dict[str, Any]]:
    """Run the benchmark cases of ``mode`` on every available arch in ``archs``, both precisions; write the
    tables."""
    out.mkdir(parents=True, exist_ok=True)
    plan = _plan(mode)
    rows: list[dict[str, Any]] = []
    results: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    ran: list[str] = []
    for arch in archs:
        for precision in plan["precisions"]:
            try:
                backend.init(arch, precision, threads=threads if arch == "cpu" else None)
            except BackendError as exc:
                print(f"laserdrop bench: skipping {arch} {precision}: {exc}")
                continue
            if arch not in ran:
                ran.append(arch)
            print(f"laserdrop bench on {backend.current().describe()} ({device_name(arch)})")
            r, res = _cases(plan)
            rows += r
            results[(arch, precision)] = res
    if not rows:
        raise BackendError(f"no backend of {', '.join(archs)} is available here")
    write_report(out, rows, results, ran)
    return rows

