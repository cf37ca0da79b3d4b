"""The line-probe plot (paper Fig 1): density, pressure and velocity magnitude along a line."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .charts import overlay_plot
from .style import time_label

PathLike = str | os.PathLike
PANELS = (("density", "density [kg/m$^3$]", 1.0), ("pressure", "pressure [GPa]", 1e-9),
          ("speed", "velocity magnitude [m/s]", 1.0))


def probe_plot(path: PathLike, s: np.ndarray, values: Mapping[str, np.ndarray], time: float, title: str,
               axis_label: str = "y [µm]", p_cut: float | None = None) -> Path:
    """Line probe (paper Fig 1): density, pressure and velocity magnitude against the line coordinate
    ``s`` [m] (shown in µm), titled ``title`` and the time [s].

    The pressure axis always shows 0 and, when given, the cut-off pressure ``p_cut`` [Pa] (a dotted
    line): liquid at the cut-off reads as such, and a few MPa of acoustic noise on it are not
    stretched over the panel's height.
    """
    x = np.asarray(s) * 1e6
    panels = [(label, [("", x, np.asarray(values[name]) * scale)]) for name, label, scale in PANELS]
    k = [name for name, _, _ in PANELS].index("pressure")
    keep = [0.0] + ([p_cut * 1e-9] if p_cut is not None else [])
    marks = {k: [(p_cut * 1e-9, f"p_cut = {p_cut * 1e-9:g} GPa")]} if p_cut is not None else {}
    return overlay_plot(path, panels, axis_label, f"{title}, {time_label(time)}", size_px=(700, 800),
                        hlines=marks, include={k: keep})
