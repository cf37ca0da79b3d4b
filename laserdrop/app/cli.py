"""Command line: ``laserdrop run|sweep|validate|bench|render|export|scenes``.

User errors (bad scene keys, missing files, unavailable backends, existing output, a watchdog stop)
print one line ``laserdrop: error: ...`` and exit with code 2; ``--debug`` shows the traceback instead.
A run stopped by Ctrl-C (SIGINT) or SIGTERM writes a checkpoint, prints how to resume and exits with
130 / 143.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path

from ..errors import BackendError, ConfigError, LaserdropError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) instead of usage + error."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _threads(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"--threads={text!r} is not allowed; expected a positive integer")
    return n


def _backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--arch", default="cpu", choices=("cpu", "vulkan", "cuda"),
                   help="Taichi backend (no silent fallback; default cpu)")
    p.add_argument("--precision", default=None, choices=("f32", "f64"),
                   help="float precision (default: f64 on cpu, f32 on cuda and vulkan)")
    p.add_argument("--threads", type=_threads, default=None,
                   help="CPU threads (default: all cores); --threads 1 makes runs bitwise reproducible")
    p.add_argument("--debug", action="store_true", help="show tracebacks; Taichi bounds checks on cpu")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="laserdrop", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    _run_parser(sub)
    _sweep_parser(sub)
    _validate_parser(sub)
    _tool_parsers(sub)
    return ap


def _run_parser(sub) -> None:
    r = sub.add_parser("run", help="run a scene file")
    r.add_argument("scene", help="scene file (TOML), e.g. scenes/shock_tube.toml, or the name of a bundled scene: "
                   "droplet, implosion, shock_tube (laserdrop scenes lists them)")
    r.add_argument("--out", default=None, help="run directory (default: <output.dir>/<scene file stem>)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key (TOML value), e.g. --set eos.p_cut=-1e8")
    r.add_argument("--overwrite", action="store_true", help="replace an existing run directory")
    r.add_argument("--resume", action="store_true",
                   help="continue the run in --out from its last checkpoint (frames written are kept)")
    r.add_argument("--preset", default=None, metavar="NAME",
                   help="droplet resolution preset: coarser (~25k), coarse (~66k), fine (~120k), finer (~220k) "
                        "particles (= --set droplet.preset=NAME)")
    r.add_argument("--no-render", action="store_true", help="no images (= --set output.render=false)")
    r.add_argument("--live", action="store_true",
                   help="keep <run dir>/live.png updated after every frame (= --set render.live=true; "
                        "scenes with a [render] section)")
    r.add_argument("--quiet", action="store_true", help="no progress output")
    _backend_args(r)


def _validate_parser(sub) -> None:
    v = sub.add_parser("validate", help="validation suites against exact and reference solutions; tables and plots")
    v.add_argument("--suite", default="all", help="comma-separated suites (shock_tube, tension, stability, ...) or "
                   "all (default)")
    v.add_argument("--out", default="runs/validate", help="output folder")
    v.add_argument("--quick", action="store_true", help="smaller cases (minutes): fewer resolutions, shorter times")
    v.add_argument("--timeline", default=None, metavar="CSV", help="rayleigh-plesset: a droplet run's timeline.csv "
                   "whose centre pressure drives the cavity (default: a stated history)")
    _backend_args(v)


def _tool_parsers(sub) -> None:
    """bench, scenes, render, export."""
    b = sub.add_parser("bench", help="speed next to error (particle-steps/s, pairs/s), per backend and precision")
    b.add_argument("--out", default="runs/bench", help="output folder")
    b.add_argument("--mode", default="full", choices=("quick", "full", "gpu"),
                   help="quick: a few cases (minutes on 2 cores); full: every tube x solver x precision and the "
                   "droplet presets with their 9 ns probe error; gpu: the presets, a 2-million-particle droplet and "
                   "finer to 70 ns")
    b.add_argument("--arch", default="cpu", help="comma-separated backends to compare (cpu, vulkan, cuda); "
                   "absent ones are skipped with a message")
    b.add_argument("--threads", type=_threads, default=None, help="CPU threads (default: all cores)")

    s = sub.add_parser("scenes", help="list the scene classes and the bundled scene and sweep files")
    s.add_argument("--keys", action="store_true", help="print every scene key with its default and comment instead")

    re = sub.add_parser("render", help="re-render images and animations of a finished run")
    re.add_argument("run_dir")
    re.add_argument("--field", default=None, help="scalar colouring the 3D / 2D views (density, pressure, speed, "
                    "volume, ...; default: the run's own, density for the droplet as in the paper's Fig 3)")
    re.add_argument("--slab", type=float, nargs=2, metavar=("XMIN", "XMAX"), help="slice x range [m]")
    re.add_argument("--p-range", type=float, nargs=2, metavar=("LO", "HI"), help="pressure colour range [Pa]")
    re.add_argument("--v-range", type=float, nargs=2, metavar=("LO", "HI"), help="velocity colour range [m/s]")
    re.add_argument("--rho-range", type=float, nargs=2, metavar=("LO", "HI"),
                    help="colour range of the 3D / 2D view field")
    re.add_argument("--views", default=None, help="comma-separated subset of the run's views (slice, view3d, "
                    "cavity3d, profile, plot2d, radial_profile; probe: the line-probe plot); default: all of them")
    re.add_argument("--no-animations", action="store_true")

    ex = sub.add_parser("export", help="convert a run's VTU frames to another format (meshio)")
    ex.add_argument("run_dir")
    ex.add_argument("--format", default="xdmf", choices=("xdmf",),
                    help="xdmf: one XDMF/HDF5 time series (ParaView, VisIt), compact for large runs")
    ex.add_argument("--out", default=None, help="output file (default: <run_dir>/particles.xdmf)")
    ex.add_argument("--overwrite", action="store_true", help="replace an existing output file")


def _sweep_parser(sub) -> None:
    """``laserdrop sweep``: the variants of a sweep file, in parallel processes or on a Dask cluster."""
    sw = sub.add_parser("sweep", help="run every variant of a sweep file (studies: scenes/studies/*.toml), "
                        "then write its tables and figures")
    sw.add_argument("sweep", help="sweep file (TOML), e.g. scenes/studies/cutoff.toml, or the name of a bundled "
                    "study: cutoff, resolution, cfl (laserdrop scenes lists them)")
    sw.add_argument("--out", default=None, help="sweep folder (default: <output.dir>/<sweep file stem>); one run "
                    "directory per variant, named after its values")
    sw.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a key of every variant's base scene, e.g. --set time.end=5e-9 for a quick look")
    how = sw.add_mutually_exclusive_group()
    how.add_argument("--jobs", type=_threads, default=None, metavar="N",
                     help="worker processes at once (default: one per core, at most one per variant)")
    how.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="run the variants on a Dask cluster, e.g. tcp://head:8786 (pip install 'laserdrop[dask]')")
    sw.add_argument("--report", action="store_true", help="only write the report from the results in --out")
    sw.add_argument("--dry-run", action="store_true", help="list the variants and what would be done; run nothing")
    sw.add_argument("--quiet", action="store_true", help="no progress output")
    sw.add_argument("--arch", default="cpu", choices=("cpu", "vulkan", "cuda"), help="Taichi backend (default cpu)")
    sw.add_argument("--precision", default=None, choices=("f32", "f64"),
                    help="float precision (default: f64 on cpu, f32 on cuda and vulkan)")
    sw.add_argument("--threads", type=_threads, default=None,
                    help="CPU threads in all (default: all cores), split between the --jobs workers; with "
                         "--scheduler: threads of each variant (default: its machine's cores / its Dask threads)")
    sw.add_argument("--debug", action="store_true", help="show tracebacks")


def _default_precision(arch: str) -> str:
    from ..backend import DEFAULT_PRECISION

    return DEFAULT_PRECISION[arch]


def _init_backend(a):
    from .. import backend

    if a.threads is not None and a.arch != "cpu":
        raise BackendError(f"--threads={a.threads} is not allowed with --arch {a.arch}; it sets the number of "
                           "CPU threads (--arch cpu)")
    return backend.init(a.arch, a.precision, threads=a.threads, debug=a.debug)


def _run_config(a) -> dict:
    """The resolved scene of ``laserdrop run``: file, --set, --no-render, --live."""
    from .. import scenes

    overrides = list(a.overrides)
    if a.no_render:
        overrides.append("output.render=false")
    if a.preset is not None:
        overrides.append(f"droplet.preset={a.preset!r}")
    cfg = scenes.load(a.scene, overrides)
    if a.live:
        if "render" not in cfg:
            have = [n for n, c in scenes.SCENES.items() if "render" in c.sections]
            raise ConfigError(f"--live is not allowed for scene {cfg['scene']!r}: it has no [render] section "
                              f"(live images come from: {', '.join(have) or 'no scene'})")
        if not cfg["output"]["render"]:
            raise ConfigError("--live is not allowed with output.render = false (or --no-render): "
                              "live.png is the latest rendered frame")
        cfg["render"]["live"] = True
    return cfg


def _resume_command(a, out: Path) -> str:
    parts = ["laserdrop", "run", a.scene, "--out", str(out), "--resume"]
    for item in a.overrides:
        parts += ["--set", item]
    parts += ["--no-render"] * a.no_render + ["--live"] * a.live
    parts += ["--preset", a.preset] if a.preset is not None else []
    if a.arch != "cpu":
        parts += ["--arch", a.arch]
    if a.precision not in (None, _default_precision(a.arch)):
        parts += ["--precision", a.precision]
    if a.threads is not None:
        parts += ["--threads", str(a.threads)]
    return shlex.join(parts)


def cmd_run(a) -> int:
    from ..io.rundir import prepare_run_dir
    from .runner import Interrupted, run

    cfg = _run_config(a)
    out = Path(a.out) if a.out else Path(cfg["output"]["dir"]) / Path(a.scene).stem
    prepare_run_dir(out, a.overwrite, a.resume)  # before any computation
    b = _init_backend(a)
    if not a.quiet:
        what = "resuming" if a.resume else "running"
        print(f"laserdrop: {what} {cfg['scene']} on {b.describe()} -> {out}", file=sys.stderr)
    try:
        summary = run(cfg, out, overwrite=a.overwrite, quiet=a.quiet, resume=a.resume,
                      command=shlex.join(["laserdrop", *a.argv]))
    except Interrupted as exc:
        if a.debug:
            raise
        if not exc.started:
            print(f"laserdrop: {exc}", file=sys.stderr)
        elif exc.t is None:
            print(f"laserdrop: interrupted again: stopped without a new checkpoint; resume from the last one "
                  f"(if any) with: {_resume_command(a, out)}", file=sys.stderr)
        else:
            print(f"laserdrop: interrupted at t={exc.t:.6g} s, step {exc.steps}; resume with: "
                  f"{_resume_command(a, out)}", file=sys.stderr)
        return exc.exit_code
    print(f"laserdrop: done: {summary['particles']} particles, {summary['steps']} steps, "
          f"t = {summary['sim_time']:.4g} s in {summary['wall_time']:.1f} s wall "
          f"({summary['particle_steps_per_second']:.3g} particle-steps/s); {out}/summary.json")
    errors = _errors_line(summary.get("errors"))
    if errors:
        print(f"laserdrop: errors against the scene's reference: {errors}")
    return 0


def _errors_line(errors) -> str:
    """The numbers of a summary's ``errors`` table (each scene names its own), as ``name value, ...``."""
    if not isinstance(errors, dict):
        return ""
    return ", ".join(f"{k} {v}" if isinstance(v, int) else f"{k} {v:.3e}" for k, v in errors.items()
                     if isinstance(v, (int, float)) and not isinstance(v, bool))


def cmd_sweep(a) -> int:
    from .sweep import cmd_sweep as sweep

    return sweep(a)


def cmd_scenes(a) -> int:
    from ..config.load import PRESET_DIR, STUDY_DIR, bundled
    from ..config.schema import describe
    from ..scenes import SCENES

    if a.keys:  # docs/scenes.md holds this output (tests/app/test_docs_scenes.py keeps it current)
        print("# the keys of every scene: key = default  # meaning")
        print("\n".join(describe()))
        for name, cls in SCENES.items():
            for sec, schema in cls.sections.items():
                print(f"\n# [{sec}] (scene {name})")
                print("\n".join(describe(schema, f"{sec}.")))
        return 0
    print("scene classes (the key `scene`):")
    for name, cls in SCENES.items():
        print(f"  {name:14s} {cls.doc}")
    for what, folder, cmd in (("scene files", PRESET_DIR, "run"), ("studies (sweep files)", STUDY_DIR, "sweep")):
        files = bundled(folder)
        if files:
            print(f"\nbundled {what}: laserdrop {cmd} NAME")
            for stem, f in files.items():
                print(f"  {stem:14s} {f}")
    return 0


def cmd_validate(a) -> int:
    from .validate import parse_suites, run_validate

    suites = parse_suites(a.suite)
    _init_backend(a)
    checks = run_validate(Path(a.out), suites, quick=a.quick, timeline=a.timeline)
    failed = [c.name for c in checks if not c.passed]
    if failed:
        print(f"laserdrop: {len(failed)} of {len(checks)} checks failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


def cmd_bench(a) -> int:
    from .. import backend
    from .bench import run_bench

    archs = [x.strip() for x in a.arch.split(",") if x.strip()]
    bad = [x for x in archs if x not in backend.ARCHS]
    if bad or not archs:
        raise BackendError(f"--arch={a.arch!r} is not allowed; choose from {', '.join(backend.ARCHS)} "
                           "(comma-separated)")
    run_bench(Path(a.out), archs, mode=a.mode, threads=a.threads)
    return 0


def cmd_render(a) -> int:
    from .render import rerender

    rd = Path(a.run_dir)
    for name, rng in (("--slab", a.slab), ("--p-range", a.p_range), ("--v-range", a.v_range),
                      ("--rho-range", a.rho_range)):
        if rng is not None and not rng[0] < rng[1]:
            raise LaserdropError(f"{name} {rng[0]:g} {rng[1]:g} is not allowed; the first value must be the smaller")
    views = None if a.views is None else tuple(v.strip() for v in a.views.split(",") if v.strip())
    for p in rerender(rd, field=a.field, slab=a.slab, p_range=a.p_range, v_range=a.v_range,
                      value_range=a.rho_range, views=views, animations=not a.no_animations):
        print(p)
    return 0


def cmd_export(a) -> int:
    from ..io.export import export_xdmf

    rd = Path(a.run_dir)
    out = Path(a.out) if a.out else rd / "particles.xdmf"
    print(export_xdmf(rd, out, overwrite=a.overwrite))
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")  # versions go to run.log instead
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = build_parser()
    try:
        a = ap.parse_args(argv)
    except SystemExit as exc:  # --help, or a one-line usage error (exit 2)
        return int(exc.code or 0)
    a.argv = argv
    if getattr(a, "precision", "") is None:  # the backend's default (laserdrop.backend.DEFAULT_PRECISION)
        a.precision = _default_precision(a.arch)
    debug = getattr(a, "debug", False)
    try:
        return {"run": cmd_run, "scenes": cmd_scenes, "validate": cmd_validate, "bench": cmd_bench,
                "render": cmd_render, "export": cmd_export, "sweep": cmd_sweep}[a.cmd](a)
    except LaserdropError as exc:
        if debug:
            raise
        print(f"laserdrop: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a program that stopped reading (e.g. | head)
        sys.stderr.close()
        return 0
    except OSError as exc:  # disk full, permissions changed during the run, ...
        if debug or exc.errno is None:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"laserdrop: error: {where}{exc.strerror}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("laserdrop: interrupted", file=sys.stderr)
        return 130
