"""What the acoustic case's centre shows: the focus differentiates the arriving pulse, and the waves
that have passed a focus are late.

    python bench/acoustic_focus.py [CASE ...]

CASE = rz:R_DX or 3d:R_DX, optionally with one scene override, rz:40:scheme.riemann='zhang' (default:
rz:30 rz:40 3d:20).

Each case is the weak-load droplet of :mod:`laserdrop.app.validation.acoustic` (10 MPa in a 5 um shell,
to 20 ns; rings or the 3D quarter at R/dx = R_DX; cpu, f64, one thread) against its linear-acoustics
reference (for the lags also on a time grid 20 times finer than the probe's).  Printed per case (a markdown row):

* the compression and tension impulses at the centre over the reference's (the suite's numbers);
* the total variation of the pressure history at z = +R/2 over the reference's, sum |p(t_k+1) - p(t_k)|
  to 18 ns.  At the centre of a converging wave r p = F(t + r / c0), p(0, t) = 2 F'(t) / c0: the impulse
  of each sign there is the total variation of the arriving profile F, which an oscillating front raises;
* the lag [ns] of the SPH history behind the reference's (the shift that minimises their L1 difference,
  in steps of 0.01 ns) in three windows: at z = +R/2 the direct arrival from the cap above (2-6 ns) and
  the arrivals from the load's rim at the equator, which meet on the axis (14-18 ns); at z = -R/2 the
  waves that have passed the centre (14-18 ns).  Not at the centre itself: there the reference's
  focused spikes and the SPH's lobes differ in shape (L1 about 1), so a best shift means nothing.
"""

import sys
import time

import numpy as np

from laserdrop import backend
from laserdrop.app.validation import acoustic
from laserdrop.reference.acoustic_sphere import KERNEL_SIGMA, AcousticSphere, compare_history

LAGS = {"+R/2, 2-6 ns (direct)": (0, 2e-9, 6e-9), "+R/2, 14-18 ns (from the rim, across the axis)": (0, 14e-9, 18e-9),
        "-R/2, 14-18 ns (past the centre)": (2, 14e-9, 18e-9)}
FINE = 20


def lag(t: np.ndarray, p: np.ndarray, t_ref: np.ndarray, q_ref: np.ndarray, lo: float, hi: float) -> float:
    """The shift tau [s] (|tau| <= 1 ns) minimising int |p(t) - q_ref(t - tau)| dt over lo <= t <= hi."""
    m = (t >= lo) & (t <= hi)
    taus = np.arange(-100, 101) * 1e-11
    err = [np.trapezoid(np.abs(p[m] - np.interp(t[m] - tau, t_ref, q_ref)), t[m]) for tau in taus]
    return float(taus[int(np.argmin(err))])


def total_variation(p: np.ndarray) -> float:
    return float(np.abs(np.diff(p)).sum())


def case(geometry: str, res: float, over: list[str]) -> str:
    t0 = time.perf_counter()
    sim, t, z, p = acoustic.histories([*acoustic.setup(geometry, res), *over])
    sigma = KERNEL_SIGMA[sim.cfg["scheme"]["kernel"]] * sim.cfg["scheme"]["h_factor"] * sim.initial.spacing
    ref = AcousticSphere.shell(sim.scene.radius, sim.eos.c0, sim.eos.rho0, acoustic.P_LOAD, acoustic.DEPTH, 0.0,
                               smooth=sigma)
    tf = np.linspace(0.0, t[-1], FINE * (t.size - 1) + 1)
    qf = ref.on_axis(z[None, :], tf[:, None])
    q = ref.on_axis(z[None, :], t[:, None])
    win = t <= acoustic.WINDOW * (1 + 1e-9)
    centre = compare_history(t[win], p[win, 1], q[win, 1])
    tv = total_variation(p[win, 0]) / total_variation(q[win, 0])
    lags = [lag(t, p[:, k], tf, qf[:, k], lo, hi) * 1e9 for k, lo, hi in LAGS.values()]
    label = ("rings" if geometry == "rz" else "3D quarter") + "".join(f", {o}" for o in over)
    return (f"| {label} | {res:g} | {sim.n_body} | "
            f"{centre['compression_ratio']:.3f} / {centre['tension_ratio']:.3f} | {tv:.3f} | "
            + " | ".join(f"{x:+.2f}" for x in lags) + f" | {time.perf_counter() - t0:.0f} |")


def main() -> None:
    cases = sys.argv[1:] or ["rz:30", "rz:40", "3d:20"]
    backend.init("cpu", "f64", threads=1)
    print("| geometry | R/dx | particles | centre impulses (compression / tension) over the reference's | "
          "total variation at +R/2 over the reference's | " + " | ".join(f"lag [ns], {k}" for k in LAGS)
          + " | wall [s] |")
    print("|---|---|---|---|---|" + "---|" * len(LAGS) + "---|")
    for c in cases:
        geometry, res, *over = c.split(":", 2)
        print(case(geometry, float(res), over), flush=True)


if __name__ == "__main__":
    main()
