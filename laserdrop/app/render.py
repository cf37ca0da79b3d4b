"""``laserdrop render RUN_DIR``: the images of a finished run, made again from its VTU frames with the
run's own views, and its line-probe plot from ``probe_line.csv``.

The run's ``scene.toml`` gives the scene, which gives its views (the same options the run used:
slab, colour ranges, extent, field); command-line options change them.  The probe plot (view name
``probe``) is redrawn with the run's cut-off pressure marked.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..errors import OutputError
from ..io.tables import read_csv
from ..io.vtk import frame_fields, read_pvd
from ..scenes import SCENES, load
from ..sph.eos import Tait
from ..viz.probe import probe_plot
from ..viz.rerender import render_run
from ..viz.views import make_renderers


def run_views(run_dir: Path) -> tuple[dict, dict[str, dict]]:
    """(resolved scene, the scene's views with their options) of a run directory."""
    run_dir = Path(run_dir)
    if not (run_dir / "particles.pvd").is_file():
        raise OutputError(f"{str(run_dir)!r} is not a run directory (no particles.pvd)")
    if not (run_dir / "scene.toml").is_file():
        raise OutputError(f"{str(run_dir)!r} has no scene.toml (not written by laserdrop run)")
    cfg = load(run_dir / "scene.toml")
    scene = SCENES[cfg["scene"]](cfg, Tait.from_config(cfg["eos"]))
    entries = read_pvd(run_dir / "particles.pvd")
    if not entries:
        raise OutputError(f"{run_dir / 'particles.pvd'}: no frames")
    f0 = frame_fields(run_dir / entries[0][1], cfg["dim"])
    spacing = float(np.median(f0["volume"]) ** (1.0 / cfg["dim"]))
    return cfg, scene.views(spacing)


def rerender(run_dir: Path, field: str | None = None, slab: Iterable[float] | None = None,
             p_range: Iterable[float] | None = None, v_range: Iterable[float] | None = None,
             value_range: Iterable[float] | None = None, views: Iterable[str] | None = None,
             animations: bool = True) -> list[str]:
    """Re-render a run; options given replace the run's own (ranges in SI units, slab [m])."""
    cfg, have = run_views(run_dir)
    probe = (Path(run_dir) / PROBE).is_file()
    if views is not None:
        views = tuple(views)
        names = [*have, *(["probe"] if probe else [])]
        bad = [v for v in views if v not in names]
        if bad or not views:
            raise OutputError(f"--views={','.join(views)!r} is not allowed; this run has the views "
                              f"{', '.join(names) or '(none)'} (comma-separated)")
        have = {k: v for k, v in have.items() if k in views}
        probe = probe and "probe" in views
    tup = lambda r: tuple(float(x) for x in r) if r is not None else None  # noqa: E731
    for name, opts in have.items():
        if name == "slice":
            opts.update({k: v for k, v in (("slab", tup(slab)), ("p_range", tup(p_range)),
                                           ("v_range", tup(v_range))) if v is not None})
        elif name in ("profile", "radial_profile"):
            ranges = {"pressure": tup(p_range), "velocity": tup(v_range), "density": tup(value_range)}
            opts["ranges"] = {k: v for k, v in ranges.items() if v is not None}
        elif "field" in opts:
            if field is not None:
                opts["field"] = field
                opts.pop("value_range", None)
            if value_range is not None and (field is not None or opts.get("field", "density") == "density"):
                opts["value_range"] = tup(value_range)  # the colour range of the view's field
    written = render_run(run_dir, make_renderers(have), cfg["dim"], animations=animations) if have else []
    if probe:
        written.append(str(probe_plot_of(Path(run_dir), cfg)))
    return written


PROBE = "probe_line.csv"


def probe_plot_of(run_dir: Path, cfg: dict) -> Path:
    """``probe_line.png`` of a run from its ``probe_line.csv`` (title and time from the CSV's comment
    line), the run's cut-off pressure marked."""
    path = run_dir / PROBE
    rows = read_csv(path)
    if not rows:
        raise OutputError(f"{path}: no rows")
    first = path.read_text(encoding="utf-8").splitlines()[0]
    m = re.match(r"#\s*(?P<title>.*), t = (?P<t>[-+0-9.eE]+) s", first)
    title, t = (m["title"], float(m["t"])) if m else ("line probe", float("nan"))
    axis = next(iter(rows[0]))
    vals = {k: np.array([r[k] for r in rows], dtype=np.float64) for k in ("density", "pressure", "speed")}
    p_cut = cfg["eos"]["p_cut"]
    return probe_plot(run_dir / "probe_line.png", np.array([r[axis] for r in rows], dtype=np.float64), vals, t,
                      title, f"{axis} [µm]", p_cut=p_cut if np.isfinite(p_cut) else None)
