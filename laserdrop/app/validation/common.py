"""What every validation suite shares: the :class:`Check` it reports, running a scene in memory, and
the report: a summary by suite (checks passed, the headline number; README.md's validation table is a
copy of it) and one table of every check with its criterion, number and verdict, as Markdown and JSON."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ... import scenes
from ...io import tables
from ..simulation import Simulation


@dataclass
class Check:
    """One validation case: a name, a criterion, the measured number and the verdict."""

    suite: str
    name: str
    criterion: str  # e.g. "L1 density < 0.5%"
    value: float  # the measured number the criterion is about
    passed: bool
    detail: dict[str, Any] = field(default_factory=dict)  # more numbers, for validate.json

    def __post_init__(self):
        self.value, self.passed = float(self.value), bool(self.passed)

    def row(self) -> dict[str, Any]:
        return {"suite": self.suite, "case": self.name, "criterion": self.criterion, "value": self.value,
                "verdict": "pass" if self.passed else "FAIL"}


def simulate(raw: dict[str, Any], overrides: list[str], t_end: float | None = None, steps: int | None = None,
             ) -> tuple[Simulation, float]:
    """Build a scene in memory and advance it to ``t_end`` [s] (default: time.end) or by ``steps``
    steps at the stable step; returns (simulation, wall time [s])."""
    cfg = scenes.resolve(raw, [*overrides, "output.render=false"])
    t0 = time.perf_counter()
    sim = Simulation(cfg)
    if steps is not None:
        sim.advance_steps(steps)
    else:
        sim.advance_to(cfg["time"]["end"] if t_end is None else t_end)
    return sim, time.perf_counter() - t0


def rel(a: float, b: float) -> float:
    """|a - b| / |b| (|a - b| if b is 0)."""
    return abs(a - b) / abs(b) if b != 0 else abs(a - b)


def finite(fields: dict[str, np.ndarray]) -> bool:
    return all(np.isfinite(fields[k]).all() for k in ("x", "density", "pressure", "velocity", "volume", "mass"))


#: the check that heads each suite's row of the summary (the README's validation table)
HEADLINE = {"shock_tube": "muscl_1000", "tension": "held_50_pressure", "stability": "adaptive_accuracy",
            "implosion": "implosion_2d_before", "axisymmetric": "implosion_rz_before",
            "acoustic": "acoustic_rz",
            "rayleigh-plesset": "sigma_mu_effect"}


def summary(checks: list[Check]) -> str:
    """One row per suite: checks passed, the failed ones, and the headline check's criterion and number
    (Markdown, the table README.md shows)."""
    rows = []
    for suite in dict.fromkeys(c.suite for c in checks):
        mine = [c for c in checks if c.suite == suite]
        head = next((c for c in mine if c.name == HEADLINE.get(suite)), mine[0])
        failed = [c for c in mine if not c.passed]
        rows.append({"suite": f"`{suite}`", "passed": f"{len(mine) - len(failed)} of {len(mine)}",
                     "headline": f"{head.criterion}: **{head.value:.3g}**",
                     "failed": ", ".join(f"{c.name} ({c.value:.3g})" for c in failed) or "none"})
    return tables.markdown(rows, {"suite": "suite", "passed": "checks passed", "headline": "headline check: number",
                                  "failed": "failed (number)"})


def report(checks: list[Check], out: Path, info: dict[str, Any]) -> str:
    """Write ``validate.md`` (the summary by suite, then every check) and ``validate.json`` into ``out``;
    return the Markdown."""
    rows = [c.row() for c in checks]
    md = tables.markdown(rows, {"suite": "suite", "case": "case", "criterion": "criterion", "value": "value",
                                "verdict": "verdict"}, {"value": ".4g"})
    passed = sum(c.passed for c in checks)
    head = (f"backend: {info['backend']}, machine: {info['machine']}, wall {info['wall_s']:.0f} s; "
            f"{passed} of {len(checks)} checks pass\n\n")
    text = head + summary(checks) + "\n" + md
    (out / "validate.md").write_text(text)
    tables.write_json(out / "validate.json", {"info": info, "checks": [asdict(c) for c in checks]})
    return text
