"""Command line: ``laserdrop run|validate|bench|render|scenes``.

User errors (bad scene keys, missing files, unavailable backends, existing output) print one line
``laserdrop: error: ...`` and exit with code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import LaserdropError


def _backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--arch", default="cpu", choices=("cpu", "vulkan", "cuda"),
                   help="Taichi backend (no silent fallback; default cpu)")
    p.add_argument("--precision", default="f64", choices=("f32", "f64"), help="float precision (default f64)")
    p.add_argument("--threads", type=int, default=None, help="CPU threads (default: all cores)")
    p.add_argument("--debug", action="store_true", help="show tracebacks; Taichi bounds checks on cpu")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="laserdrop", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)

    r = sub.add_parser("run", help="run a scene file")
    r.add_argument("scene", help="scene file (TOML), e.g. scenes/shock_tube.toml")
    r.add_argument("--out", default=None, help="run directory (default: <output.dir>/<scene file stem>)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (TOML value), e.g. --set eos.p_cut=-1e8")
    r.add_argument("--overwrite", action="store_true", help="replace an existing run directory")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    _backend_args(r)

    v = sub.add_parser("validate", help="convergence and reference checks; writes tables and plots")
    v.add_argument("case", nargs="?", default="shock_tube", choices=("shock_tube",))
    v.add_argument("--out", default="runs/validate", help="output folder")
    v.add_argument("--quick", action="store_true", help="fewer resolutions")
    _backend_args(v)

    b = sub.add_parser("bench", help="speed next to error (particle-steps/s, pairs/s)")
    b.add_argument("--out", default="runs/bench", help="output folder")
    b.add_argument("--steps", type=int, default=50, help="timed steps per case")
    _backend_args(b)

    s = sub.add_parser("scenes", help="list scene classes, preset files and all scene keys")
    s.add_argument("--keys", action="store_true", help="print every key with its default and comment")

    re = sub.add_parser("render", help="re-render images and animations of a finished run")
    re.add_argument("run_dir")
    re.add_argument("--field", default="pressure", help="scalar for the 2D/3D views")
    re.add_argument("--no-animations", action="store_true")
    return ap


def cmd_run(a) -> int:
    from . import backend, config
    from .runner import prepare_run_dir, run

    cfg = config.load(a.scene, a.overrides)
    out = Path(a.out) if a.out else Path(cfg["output"]["dir"]) / Path(a.scene).stem
    prepare_run_dir(out, a.overwrite)  # before any computation
    b = backend.init(a.arch, a.precision, threads=a.threads, debug=a.debug)
    if not a.quiet:
        print(f"laserdrop: {cfg['scene']} on {b.describe()} -> {out}", file=sys.stderr)
    summary = run(cfg, out, overwrite=a.overwrite, quiet=a.quiet, command=" ".join(sys.argv))
    print(f"laserdrop: done: {summary['particles']} particles, {summary['steps']} steps, "
          f"t = {summary['sim_time']:.4g} s in {summary['wall_time']:.1f} s wall "
          f"({summary['particle_steps_per_second']:.3g} particle-steps/s); {out}/summary.json")
    if "errors" in summary:
        e = summary["errors"]
        print(f"laserdrop: L1 density error vs exact: {e['l1_density']:.3e}")
    return 0


def cmd_scenes(a) -> int:
    from . import config
    from .scenes import SCENES

    for name, cls in SCENES.items():
        print(f"{name:14s} {cls.doc}")
    root = Path(__file__).resolve().parent.parent / "scenes"
    if root.is_dir():
        print("\npreset scene files:")
        for f in sorted(root.glob("*.toml")):
            print(f"  {f}")
    if a.keys:
        print()
        print("\n".join(config.describe()))
        for sec, schema in config.SCENE_SECTIONS.items():
            print("\n".join(config.describe(schema, f"{sec}.")))
    return 0


def cmd_validate(a) -> int:
    from . import backend
    from .validate import shock_tube_convergence

    backend.init(a.arch, a.precision, threads=a.threads, debug=a.debug)
    shock_tube_convergence(Path(a.out), quick=a.quick)
    return 0


def cmd_bench(a) -> int:
    from . import backend
    from .bench import run_bench

    backend.init(a.arch, a.precision, threads=a.threads, debug=a.debug)
    run_bench(Path(a.out), steps=a.steps)
    return 0


def cmd_render(a) -> int:
    from .render import render_run

    rd = Path(a.run_dir)
    if not (rd / "particles.pvd").is_file():
        raise LaserdropError(f"{str(rd)!r} is not a run directory (no particles.pvd)")
    for p in render_run(rd, field=a.field, animations=not a.no_animations):
        print(p)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    debug = getattr(a, "debug", False)
    try:
        return {"run": cmd_run, "scenes": cmd_scenes, "validate": cmd_validate, "bench": cmd_bench,
                "render": cmd_render}[a.cmd](a)
    except LaserdropError as exc:
        if debug:
            raise
        print(f"laserdrop: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("laserdrop: interrupted", file=sys.stderr)
        return 130
