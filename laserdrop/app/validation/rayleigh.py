"""The Rayleigh-Plesset suite: why the droplet leaves surface tension and viscosity out (paper S3).

A cavity in liquid tin driven by the pressure history the droplet shows at its centre (read from a
run's ``timeline.csv`` if one is given, else the stated default: +10 GPa focus at 8 ns, tension at
the cut-off from 11 ns), integrated with the Keller-Miksis equation (the compressible form: the
nucleus collapses at wall speeds near the sound speed during the compression) with and without
surface tension and viscosity (:mod:`laserdrop.reference.rayleigh_plesset`).  Reported: the radius
histories, their relative difference at 70 ns for the cavities that grow (at least double), the
nuclei that do not grow (below the Blake radius, ~2 sigma / |p|, surface tension holds them), the
Weber and Reynolds numbers of the droplet.
Writes ``rayleigh-plesset/rayleigh_plesset.{csv,md,png}``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import OutputError
from ...io import tables
from ...reference import rayleigh_plesset as rp
from ...viz.charts import overlay_plot
from .common import Check

S = "rayleigh-plesset"


def _history(timeline: str | None) -> tuple[rp.PressureHistory, str]:
    if timeline:
        if not Path(timeline).is_file():
            raise OutputError(f"--timeline {timeline!r}: no such file (a run's timeline.csv)")
        return rp.PressureHistory.from_csv(timeline, "time", "p_center"), f"p_center of {timeline}"
    return rp.PressureHistory.droplet_default(), "default history (+10 GPa at 8 ns, -50 MPa from 11 ns)"


def suite(out: Path, quick: bool = False, timeline: str | None = None, **options) -> list[Check]:
    """Cavity radius with and without surface tension and viscosity; We and Re of the droplet.

    ``timeline``: a droplet run's timeline.csv whose centre pressure drives the cavity."""
    out.mkdir(parents=True, exist_ok=True)
    history, source = _history(timeline)
    rows = rp.droplet_table(history, radii=(50e-9,) if quick else (10e-9, 50e-9, 100e-9))
    nums = rp.dimensionless_numbers()
    tables.write_csv(out / "rayleigh_plesset.csv", rows, precise=False)
    (out / "rayleigh_plesset.md").write_text(
        f"driving pressure: {source}\n\n" + tables.markdown(rows, ["R0", "scenario", "R_end_with", "R_end_without",
                                                                   "rel_diff_end", "laplace_over_dp",
                                                                   "viscous_over_dp", "collapsed"],
                                                            {"R0": ".3g", "R_end_with": ".4g",
                                                             "R_end_without": ".4g", "rel_diff_end": ".3g",
                                                             "laplace_over_dp": ".2e", "viscous_over_dp": ".2e"})
        + f"\nWe = {nums['We']:.3g}, Re = {nums['Re']:.3g} (U = 1000 m/s, L = 50 um, tin)\n")
    c = rp.compare(history, 70e-9, rp.TIN, rp.Nucleus(50e-9), "keller_miksis", 0.0)
    lines = [("with sigma, mu", c["with"].t * 1e9, c["with"].R * 1e6),
             ("without", c["without"].t * 1e9, c["without"].R * 1e6)]
    tt = np.linspace(0.0, 70e-9, 400)
    overlay_plot(out / "rayleigh_plesset.png", [("R [um]", lines), ("p_inf [GPa]", [("", tt * 1e9, [
        history(x) * 1e-9 for x in tt])])], "t [ns]", "cavity of 50 nm in liquid tin (Keller-Miksis)")
    # growing: the cavity with sigma and mu has at least doubled by 70 ns.  A nucleus below the Blake
    # radius (~2 sigma / |p|: 22 nm at -50 MPa) is held by its surface tension and does not grow; it is
    # reported, not compared (the droplet's cavities are micrometres: far above it)
    growing = [r for r in rows if not r["collapsed"] and r["R_end_with"] > 2.0 * r["R0"]]
    held = sorted({r["R0"] for r in rows if r not in growing})
    worst = max(r["rel_diff_end"] for r in growing) if growing else float("nan")
    return [Check(S, "sigma_mu_effect", "growing cavities: R(70 ns) with and without sigma, mu differ < 5%", worst,
                  bool(growing) and worst < 0.05, {"rows": rows, "source": source, "not_growing_R0": held}),
            Check(S, "weber", "We = rho U^2 L / sigma of the droplet >> 1 (U 1000 m/s, L 50 um)", nums["We"],
                  nums["We"] > 1e4, nums),
            Check(S, "reynolds", "Re = rho U L / mu of the droplet >> 1", nums["Re"], nums["Re"] > 1e4, nums)]
