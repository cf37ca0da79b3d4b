"""The axisymmetric suite: the (r, z) ring model of the spherical implosion and expansion against the
1D spherical reference (:mod:`laserdrop.reference.radial`), its conservation and its rest next to
the axis.

* implosion: the ball of the implosion suite (10 GPa shell at 0.5-0.6 R) as the rings of its
  meridional quarter (r > 0, z > 0 with the mirror plane z = 0) at R/dx = 50, 100, 200 (quick: 15,
  20, 29): L1 pressure in r < 0.8 R before and after the focus relative to the ring jump (and, in
  the table, relative to the reference's own L1 norm), the focus time, the observed rate;
* expansion at R/dx = 100 (quick: 29): U = 30 m/s with p_cut = -1.9 GPa, the centre pressure within
  1% of the reference until the free surface's rarefaction arrives ((R - 2h) / c0); U = 2 m/s with
  p_cut = -50 MPa, the largest cavitated core against the reference's;
* conservation: mass and axial momentum of the finest implosion (rings in motion along z too) to
  round-off; rest: a ball in uniform motion along z keeps it next to the axis for 1000 steps.
Writes ``axisymmetric/implosion.{csv,md}`` and ``axisymmetric/expansion.{csv,md}``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...io import tables
from .common import Check, simulate
from .radial import expansion, implosion_checks, implosion_row

S = "axisymmetric"
RZ = 'domain.geometry="axisymmetric"'
IMPLOSION = {"scene": "implosion"}


def conservation(resolution: float, steps: int) -> list[Check]:
    """Mass and axial momentum over ``steps`` steps of the imploding ball moving at 300 m/s along z,
    and a ball in uniform motion (the axis keeps it)."""
    over = ["dim=3", RZ, f"implosion.resolution={resolution}", "perturb.velocity=[0.0, 0.0, 300.0]"]
    sim, _ = simulate(IMPLOSION, over, steps=0)
    f0 = sim.fields()
    sim.advance_steps(steps)
    f1 = sim.fields()
    mass = abs(f1["mass"].sum() / f0["mass"].sum() - 1.0)
    scale = float((f1["mass"] * np.linalg.norm(f1["velocity"], axis=1)).sum())
    pz = abs(f1["momentum_body"][:, 2].sum() - f0["momentum_body"][:, 2].sum()) / scale
    rest, _ = simulate(IMPLOSION, ["dim=3", RZ, "implosion.resolution=10.0", "implosion.pressure=0.0",
                                   "perturb.velocity=[0.0, 0.0, 100.0]"], steps=1000)
    u = rest.fields()["velocity"]
    dev = float(max(np.abs(u[:, 0]).max(), np.abs(u[:, 2] - 100.0).max()) / rest.eos.c0)
    return [Check(S, "mass", f"rings, {sim.n} simulated, {steps} steps of the implosion: relative mass drift < 1e-13",
                  mass, mass < 1e-13),
            Check(S, "axial_momentum", "the same run moving at 300 m/s along z: axial momentum drift / sum m |u| "
                  "< 1e-13", pz, pz < 1e-13),
            Check(S, "uniform_motion", "a ball at 100 m/s along z, 1000 steps: largest velocity deviation / c0 < 1e-12 "
                  "(next to the axis too)", dev, dev < 1e-12)]


def suite(out: Path, quick: bool = False, **options) -> list[Check]:
    out.mkdir(parents=True, exist_ok=True)
    resolutions = [15.0, 20.0, 29.0] if quick else [50.0, 100.0, 200.0]
    rows = [implosion_row(3, res, 24 if quick else 40, 9e-9, [RZ]) for res in resolutions]
    checks = implosion_checks(3, rows, suite=S, tag="rz", label="axisymmetric 3D ball (rings)")
    exp_rows, c = expansion(3, 29.0 if quick else 100.0, 30, 15e-9, [RZ], suite=S, tag="rz",
                            label="axisymmetric", held_tol=0.01)
    checks += c
    checks += conservation(resolutions[-1] if quick else 100.0, 50 if quick else 200)
    tables.write_csv(out / "implosion.csv", rows, precise=False)
    (out / "implosion.md").write_text(tables.markdown(rows, list(rows[0]), {k: ".4g" for k in rows[0]}))
    tables.write_csv(out / "expansion.csv", exp_rows, precise=False)
    cols = ["case", "time", "p_center", "p_center_reference", "r_cavity", "r_cavity_reference"]
    (out / "expansion.md").write_text(tables.markdown(exp_rows, cols, dict.fromkeys(cols[1:], ".4g")))
    return checks
