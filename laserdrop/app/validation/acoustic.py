"""The acoustic suite: the droplet under a weak load against the linear acoustics of a liquid sphere.

A load of P = 10 MPa (0.25% of B: the sound speed moves by (n + 1) P / (2 rho0 c0^2) = 1.4e-3, well
inside the linear regime) in the shell of depth d = 5 um above z = 0, at rest, with the cut-off out of
the way (p_cut = -3 GPa: the focus reaches about +-20 P); the pressure history on the axis at
z = +R/2, 0 and -R/2 to 20 ns (the inward wave focuses at about 11 ns and reaches the far side by 20)
against :class:`~laserdrop.reference.acoustic_sphere.AcousticSphere` of the same load, smoothed by the
kernel's own width sigma = 0.516 h (the SPH interpolation of a field is that field smoothed about so).
The criterion: at z = +R/2 (the arrivals from the loaded cap above it and their reflections) the
compression and the tension impulses, int max(p, 0) dt and int min(p, 0) dt to 18 ns (the reference is
quiet there from 17 ns), within 5% of the reference's.  They measure the pulses' strength and do not
depend on how sharp a front is (the reference's pulses are square: the SPH fronts are spread over a
few h and overshoot by a fraction of the jump, so the L1 difference of the histories, reported with
the peaks, falls only at first order with R/dx).  The centre, where the waves focus, and z = -R/2,
whose lobes run past any window's end, are reported, not checked.  In rings (axisymmetric,
R/dx = 150: 35.3k rings) and in 3D (the lattice droplet quartered by its mirror planes, R/dx = 30:
28k particles in the quarter).  Writes ``acoustic/acoustic.{csv,md}`` and ``acoustic/acoustic.png``.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Any

import numpy as np

from ... import scenes
from ...analysis.kernels_np import SUPPORT
from ...errors import OutputError
from ...io import checkpoint, tables
from ...reference.acoustic_sphere import KERNEL_SIGMA, AcousticSphere, compare_history
from ...scenes import symmetry
from ...viz.charts import overlay_plot
from ..runner import Stop
from ..simulation import Simulation
from .common import Check

S = "acoustic"
P_LOAD, DEPTH, T_END, DT_PROBE, WINDOW = 1e7, 5e-6, 20e-9, 0.05e-9, 18e-9
WEAK = [f"laser.pressure={P_LOAD}", f"laser.depth={DEPTH}", "laser.partial='density'", "eos.p_cut=-3e9",
        "output.render=false"]
GEOMETRY = {"rz": ['domain.geometry="axisymmetric"'], "3d": ['domain.symmetry=["x", "y"]']}  # rings, 3D quarter


def setup(geometry: str, resolution: float) -> list[str]:
    """The scene keys of a case: ``geometry`` ("rz" or "3d") at R/dx = ``resolution``."""
    return [*GEOMETRY[geometry], "droplet.preset='custom'", f"droplet.resolution={float(resolution)}"]


CASES = {"rz": setup("rz", 150), "3d": setup("3d", 30)}
QUICK = {"rz": setup("rz", 40), "3d": setup("3d", 16)}
TOL = 0.05


def axis_fields(sim: Simulation) -> dict[str, np.ndarray]:
    """The fields a probe on the z axis sees.  With mirror planes in 3D: the kept part's particles within
    a kernel support (2 h) of the axis, unfolded (the whole body's other particles are out of its reach;
    unfolding and searching all of them at every probe time would cost more than the steps)."""
    if sim.axisymmetric or not sim.planes:
        return sim.fields()
    f = sim.fields(whole=False)
    near = np.hypot(f["x"][:, 0], f["x"][:, 1]) <= SUPPORT * f["h"].max()
    return symmetry.unfold({k: v[near] for k, v in f.items()}, sim.planes, sim.dim)


def histories(over: list[str], work: Path | None = None, every_minutes: float = 10.0
              ) -> tuple[Simulation, np.ndarray, np.ndarray, np.ndarray]:
    """Run the weak-load droplet of ``over``; (simulation, times [s], probe z [m], pressure (times, z)).

    With ``work`` (a folder), a case too long for one sitting: the state and the histories so far are
    saved there every ``every_minutes`` of wall time and on SIGINT (Ctrl-C) or SIGTERM, taken at the next
    probe time (then KeyboardInterrupt stops the call; a second signal stops at once, unsaved), and a
    call with the same ``over`` and ``work`` goes on from the newest (bitwise, with one thread); the
    checkpoints are removed when the case ends."""
    cfg = scenes.resolve({"scene": "droplet"}, [*WEAK, *over, f"time.end={T_END}"])
    sim = Simulation(cfg)
    z = np.array([0.5, 0.0, -0.5]) * sim.scene.radius
    pts = np.stack([np.zeros(3), np.zeros(3), z], axis=1)
    times, rows = [0.0], [sim.scene._interpolate(axis_fields(sim), pts)["pressure"]]
    if work is not None and checkpoint.list_checkpoints(work):
        times, rows = _resume(sim, work, over)
    saved = time.monotonic()
    t = times[-1]
    # with a work folder, SIGINT / SIGTERM set a flag, acted on between probe times (a consistent state)
    with Stop() if work is not None else contextlib.nullcontext() as stop:
        try:
            while t < T_END * (1 - 1e-9):
                t = min(t + DT_PROBE, T_END)
                sim.advance_to(t)
                times.append(sim.t)
                rows.append(sim.scene._interpolate(axis_fields(sim), pts)["pressure"])
                if stop is not None and stop.signum:
                    raise KeyboardInterrupt
                if work is not None and time.monotonic() - saved > 60.0 * every_minutes:
                    path = _save(sim, work, over, times, rows)
                    print(f"  acoustic: t = {sim.t * 1e9:.2f} of {T_END * 1e9:g} ns, step {sim.steps}; saved {path}",
                          flush=True)
                    saved = time.monotonic()
        except KeyboardInterrupt:
            if work is not None:
                print(f"  acoustic: stopped at t = {times[-1]:.4g} s; the same call goes on from "
                      f"{_save(sim, work, over, times, rows)}", flush=True)
            raise
    if work is not None:
        for p in checkpoint.list_checkpoints(work):
            p.unlink()
        if checkpoint.folder(work).is_dir() and not any(checkpoint.folder(work).iterdir()):
            checkpoint.folder(work).rmdir()
    return sim, np.array(times), z, np.array(rows)


def _save(sim: Simulation, work: Path, over: list[str], times: list[float], rows: list[np.ndarray]) -> Path:
    st = sim.state()
    arrays = {**{f"state_{k}": v for k, v in st.pop("arrays").items()}, "probe_t": np.array(times),
              "probe_p": np.array(rows)}
    return checkpoint.save(work, arrays, {"steps": sim.steps, "over": list(over), "sim": st})


def _resume(sim: Simulation, work: Path, over: list[str]) -> tuple[list[float], list[np.ndarray]]:
    ck = checkpoint.latest(work)
    if ck.meta.get("over") != list(over):
        raise OutputError(f"acoustic: the checkpoint in {str(work)!r} is of the case {ck.meta.get('over')!r}, "
                          f"not {list(over)!r}; choose another folder")
    sim.load_state({**ck.meta["sim"], "arrays": {k[6:]: v for k, v in ck.arrays.items() if k.startswith("state_")}})
    print(f"  acoustic: resumed from {ck.path} (t = {sim.t:.4g} s)")
    return list(ck.arrays["probe_t"]), list(ck.arrays["probe_p"])


def case(name: str, over: list[str], work: Path | None = None) -> tuple[list[dict[str, Any]], Check, tuple]:
    """One geometry of the suite (``work``: see :func:`histories`); (rows, check, the figure's lines)."""
    sim, t, z, p = histories(over, work)
    h = sim.cfg["scheme"]["h_factor"] * sim.initial.spacing
    sigma = KERNEL_SIGMA[sim.cfg["scheme"]["kernel"]] * h
    ref = AcousticSphere.shell(sim.scene.radius, sim.eos.c0, sim.eos.rho0, P_LOAD, DEPTH, 0.0, smooth=sigma)
    q = ref.on_axis(z[None, :], t[:, None])  # (times, z), evaluated once for the checks and the figure
    rows = []
    win = t <= WINDOW * (1 + 1e-9)
    for k, zk in enumerate(z):
        c = compare_history(t[win], p[win, k], q[win, k])
        rows.append({"case": name, "z_um": zk * 1e6, "particles": sim.n_body, "simulated": sim.n,
                     "sigma_um": sigma * 1e6, **c})
    top = [r for r in rows if r["z_um"] > 0.0]
    worst = max(abs(r[k] - 1.0) for r in top for k in ("compression_ratio", "tension_ratio"))
    print(f"  acoustic {name} N={sim.n_body} ({sim.n} simulated), {sim.steps} steps: impulses at z = +R/2 "
          f"{top[0]['compression_ratio']:.4f} / {top[0]['tension_ratio']:.4f} of the reference")
    check = Check(S, f"acoustic_{name}", f"{'rings' if name == 'rz' else '3D quarter'}, {sim.n_body} particles, "
                  f"0.01 GPa load: compression and tension impulses on the axis at z = +R/2 within {TOL:.0%} of "
                  "linear acoustics (to 18 ns)", worst, worst < TOL, {"rows": rows})
    lines = [(f"{name} z = {zk * 1e6:+.1f} µm", t * 1e9, p[:, k] * 1e-6) for k, zk in enumerate(z)]
    lines += [(f"reference z = {zk * 1e6:+.1f} µm", t * 1e9, q[:, k] * 1e-6) for k, zk in enumerate(z)]
    return rows, check, lines


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    out.mkdir(parents=True, exist_ok=True)
    rows, checks, panels = [], [], []
    for name, over in (QUICK if quick else CASES).items():
        r, c, lines = case(name, over)
        rows += r
        checks.append(c)
        panels.append((f"{name}: pressure [MPa]", lines))
    tables.write_csv(out / "acoustic.csv", rows, precise=False)
    cols = ["case", "z_um", "particles", "sigma_um", "l1", "peak_ratio", "peak_time_shift", "compression_ratio",
            "tension_ratio"]
    (out / "acoustic.md").write_text(tables.markdown(rows, cols, dict.fromkeys(cols[1:], ".4g")))
    overlay_plot(out / "acoustic.png", panels, "t [ns]", "weak-load droplet against linear acoustics")
    return checks
