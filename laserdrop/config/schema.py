"""Scene schema: every common key declared once with its default, type, range and a comment.

A :class:`Key` declares one value; a schema is a nested dict of Keys (a section is a dict).
:func:`check_value` type- and range-checks one value and raises :class:`~laserdrop.errors.ConfigError`
with one line naming the key, the value and what is allowed.  :data:`SCHEMA` holds the sections
every scene has; each scene declares its own sections next to its class (``Scene.sections``), so
this module knows no scene.  It imports neither Taichi nor the solvers: the names of the
solvers, limiters and kernels are listed here (:data:`RIEMANN_SOLVERS`, ...; the registries in
``laserdrop.sph`` are keyed by the same names, which a test checks).
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from ..errors import ConfigError

#: Riemann solvers of ``laserdrop.sph.riemann.RIEMANN``, by name.
RIEMANN_SOLVERS = {
    "adaptive": "acoustic for weak jumps, two-rarefaction + one Newton step on the Tait curves for strong ones",
    "exact": "iterative (Newton) solution of the Tait Riemann problem",
    "acoustic": "linearised (PVRS, Toro 9.3)",
    "hll": "Harten-Lax-van Leer average state",
    "zhang": "Zhang-Hu-Adams low-dissipation linearised solver",
}
#: Slope limiters of ``laserdrop.sph.limiters.LIMITERS``.
LIMITERS = {"minmod": "most dissipative", "van_leer": "harmonic mean", "van_albada": "smooth",
            "unlimited": "no limiting (smooth convergence studies)"}
#: Kernels of ``laserdrop.sph.kernels.KERNELS`` (support 2h).
KERNELS = {"cubic_spline": "M4 cubic B-spline", "wendland_c2": "Wendland C2"}
ORDERS = ("godunov", "muscl")
SMOOTHING = {"volume": "h follows the particle volume", "fixed": "h stays at its set-up value"}


@dataclass(frozen=True)
class Key:
    """One scene key: default value, type, comment and constraints."""

    default: Any
    type: type | tuple[type, ...]
    doc: str
    choices: Callable[[], Iterable[str]] | tuple | None = None
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    optional: bool = False  # None allowed (key may be absent)
    item_type: type | None = None  # for lists
    extra: Callable[[Any], str | None] | None = field(default=None)  # returns an error text or None


def _sorted_times(v):
    if any(b <= a for a, b in zip(v, v[1:])):
        return "times must be strictly increasing"
    if any(t < 0 for t in v):
        return "times must be >= 0"
    return None


def range_pair(v: list[float]) -> str | None:
    """Check of a colour-range key: empty (automatic) or [lo, hi] with lo < hi."""
    if v and (len(v) != 2 or not v[0] < v[1]):
        return "expected [lo, hi] with lo < hi (or [] for automatic)"
    return None


F = (int, float)


def _axes(v: list[str]) -> str | None:
    """Check of ``domain.symmetry``: distinct axis names."""
    if any(a not in ("x", "y", "z") for a in v):
        return "axes are 'x', 'y' or 'z'"
    if len(set(v)) != len(v):
        return "each axis at most once"
    return None

# Sections every scene has.  Scene-specific sections are declared by the scene classes.
SCHEMA: dict[str, Any] = {
    "scene": Key("shock_tube", str, "scene class, see `laserdrop scenes` (choices: the scenes given to resolve)"),
    "dim": Key(1, int, "spatial dimension (fixed by most scenes)", choices=(1, 2, 3)),
    "title": Key("", str, "free text shown in the summary"),
    "eos": {
        "rho0": Key(7300.0, F, "reference density [kg/m^3] (tin)", gt=0),
        "c0": Key(2000.0, F, "reference speed of sound [m/s] (tin)", gt=0),
        "n": Key(7.15, F, "Tait exponent [-]", gt=1),
        "B": Key(None, F, "Tait stiffness [Pa]; absent: rho0*c0^2/n (4.084 GPa for tin; the paper quotes 4.36)",
                 gt=0, optional=True),
        "p_cut": Key(-50e6, F, "cavitation cut-off pressure [Pa]: no tension below it", le=0),
    },
    "scheme": {
        "order": Key("muscl", str, "godunov (1st order) | muscl (MUSCL-Hancock, 2nd order)",
                     choices=ORDERS),
        "riemann": Key("adaptive", str, "Riemann solver, by name", choices=tuple(RIEMANN_SOLVERS)),
        "limiter": Key("van_albada", str, "slope limiter for MUSCL, by name", choices=tuple(LIMITERS)),
        "kernel": Key("wendland_c2", str, "SPH kernel, by name (support 2h)", choices=tuple(KERNELS)),
        "h_factor": Key(1.3, F, "smoothing length h = h_factor * initial spacing (volume^(1/dim))",
                        gt=0.5, le=4.0),
        "smoothing": Key("volume", str, "volume: h follows the particle volume (keeps h/dx fixed, consistent); "
                         "fixed: h stays at its set-up value", choices=tuple(SMOOTHING)),
        "h_min_ratio": Key(0.5, F, "lower bound of h / h0 with smoothing = volume", gt=0, le=1),
        "h_max_ratio": Key(1.5, F, "upper bound of h / h0 with smoothing = volume (stretched, cavitating "
                           "liquid loses neighbours beyond it and breaks up)", ge=1, le=4),
        "shift": Key(1.0, F, "particle shifting against spurious fracture under tension (quasi-Lagrangian ALE, "
                     "Oger et al. 2016): transport velocity u0 = u - shift h c grad(sum_j w_j W_ij), off next to "
                     "free surfaces and at the edge of cavitated liquid; the ALE fluxes keep mass and momentum "
                     "conserved; 0: Lagrangian (u0 = u)", ge=0, le=10),
        "shift_xsph": Key(1.0, F, "XSPH-type part of the transport velocity: u0 += shift_xsph sum_j w_j W_ij "
                          "(u_j - u_i) (particles follow the kernel-smoothed velocity; same gates as shift); 0: off",
                          ge=0, le=1),
        "volume_rate": Key("normalised", str, "normalised: the SPH divergence in dw/dt divided by "
                           "lam = sum_j w_j (x_j - x_i).grad W_ij / dim inside the liquid (keeps volumes consistent "
                           "with the spacing); sph: Vila's plain sum", choices=("normalised", "sph")),
        "void_wall_clip": Key(True, bool, "a free-surface (void-wall) particle keeps at most the volume "
                              "m / rho(p_cut): torn liquid holds its void between particles, not inside them"),
        "max_neighbors": Key(0, int, "neighbour-list width per particle; 0: chosen from dim and h_factor",
                             ge=0, le=4096),
    },
    "domain": {
        "geometry": Key("cartesian", str, "cartesian: particles fill the body in dim dimensions; axisymmetric: a 3D "
                        "body of revolution about z (dim = 3) modelled by rings in its (r, z) half-plane (the scene "
                        "must be axisymmetric; the planes x = 0 and y = 0 are then symmetries by themselves, "
                        "domain.symmetry may add z = 0)", choices=("cartesian", "axisymmetric")),
        "symmetry": Key([], list, "mirror planes through the origin, named by their normal axes (e.g. [\"x\", "
                        "\"y\"]: the quarter x > 0, y > 0 is simulated, the rest are mirror ghosts); only for set-ups "
                        "that are mirror-symmetric about them", item_type=str, extra=_axes),
    },
    "time": {
        "end": Key(50e-9, F, "end time [s]", gt=0),
        "cfl": Key(0.4, F, "CFL number: dt = cfl * min h / (c + |u - u0|); above 1 the scheme is unstable (allowed up "
                   "to 4 to test the watchdog)", gt=0, le=4),
        "max_steps": Key(10_000_000, int, "stop after this many steps", gt=0),
    },
    "output": {
        "dir": Key("runs", str, "output root; the run directory is <dir>/<scene file stem>"),
        "frames": Key(10, int, "number of output frames after t = 0 (evenly spaced); ignored if times given",
                      ge=0, le=100_000),
        "times": Key([], list, "output times [s] (strictly increasing); empty: use frames", item_type=F,
                     extra=_sorted_times),
        "vtu": Key(True, bool, "write particles_NNNN.vtu per frame"),
        "revolved": Key(False, bool, "with domain.geometry = axisymmetric and output.vtu: also write "
                        "revolved_NNNN.vtu / revolved.pvd, the rings revolved about z into 3D particles (each ring "
                        "into round(2 pi r / spacing) pieces sharing its volume and mass)"),
        "render": Key(True, bool, "write images per frame (slice/profile/3D view)"),
        "mirror": Key(True, bool, "with domain.symmetry: frames, measures and images of the whole body (the kept "
                      "part mirrored); false: the VTU frames hold the kept part only (the planes in their field "
                      "data); measures and images still see the whole body"),
        "background": Key(True, bool, "write the frames (VTU, measures, images) in a second process while the "
                          "stepping goes on (the same files; Taichi holds the GIL, so a thread could not); "
                          "false: in the run's own process"),
    },
    "perturb": {
        "jitter": Key(0.0, F, "random displacement of every particle at t = 0, uniform in +-jitter x spacing per "
                      "axis (in 1D the volumes follow the new spacing)", ge=0, lt=0.5),
        "seed": Key(0, int, "seed of the jitter", ge=0),
        "velocity": Key([], list, "uniform velocity [m/s] added to every particle at t = 0 (dim components; "
                        "empty: none), e.g. a Galilean-invariance check", item_type=F),
    },
    "checkpoint": {
        "every_steps": Key(0, int, "write a checkpoint every this many steps (0: off)", ge=0),
        "every_minutes": Key(10.0, F, "write a checkpoint every this many wall-clock minutes (0: off)", ge=0),
        "keep": Key(2, int, "number of newest checkpoints kept in <run dir>/checkpoints", ge=1, le=1000),
    },
}


def check_common(cfg: dict[str, Any]) -> None:
    """Cross-key checks of the common sections of a resolved scene (raise ConfigError)."""
    v = cfg["perturb"]["velocity"]
    if v and len(v) != cfg["dim"]:
        raise ConfigError(f"perturb.velocity={fmt(v)} is not allowed; it needs {cfg['dim']} component(s) for this "
                          f"{cfg['dim']}D scene (or [] for none)")
    sym = cfg["domain"]["symmetry"]
    if cfg["domain"]["geometry"] == "axisymmetric":
        _check_axisymmetric(cfg)
    elif cfg["output"]["revolved"]:
        raise ConfigError("output.revolved=true is not allowed with domain.geometry='cartesian'; it revolves the "
                          "rings of an axisymmetric run (domain.geometry = \"axisymmetric\")")
    if not sym:
        return
    axes = "xyz"[: cfg["dim"]]
    bad = [a for a in sym if a not in axes]
    if bad:
        raise ConfigError(f"domain.symmetry={fmt(sym)} is not allowed; a {cfg['dim']}D scene has the axes "
                          f"{', '.join(repr(a) for a in axes)}")
    if cfg["perturb"]["jitter"] > 0:
        raise ConfigError(f"perturb.jitter={fmt(cfg['perturb']['jitter'])} is not allowed with domain.symmetry="
                          f"{fmt(sym)}: a jittered set-up is not mirror-symmetric (use domain.symmetry = [])")
    normal = [a for a in sym if v and v[axes.index(a)] != 0]
    if normal:
        raise ConfigError(f"perturb.velocity={fmt(v)} is not allowed with domain.symmetry={fmt(sym)}: its "
                          f"{normal[0]} component crosses the mirror plane {normal[0]} = 0 (set it to 0, or drop "
                          "the plane)")


def _check_axisymmetric(cfg: dict[str, Any]) -> None:
    """``domain.geometry = "axisymmetric"``: a 3D scene without anything that breaks the symmetry about z."""
    if cfg["dim"] != 3:
        raise ConfigError(f"domain.geometry='axisymmetric' is not allowed with dim={cfg['dim']}; it models a 3D body "
                          "of revolution (dim = 3)")
    if cfg["perturb"]["jitter"] > 0:
        raise ConfigError(f"perturb.jitter={fmt(cfg['perturb']['jitter'])} is not allowed with domain.geometry="
                          "'axisymmetric': a jittered set-up is not axisymmetric")
    v = cfg["perturb"]["velocity"]
    if v and (v[0] != 0 or v[1] != 0):
        raise ConfigError(f"perturb.velocity={fmt(v)} is not allowed with domain.geometry='axisymmetric': only a "
                          "velocity along z keeps the body axisymmetric (e.g. [0.0, 0.0, 500.0])")


def defaults(schema: dict[str, Any]) -> dict[str, Any]:
    """The default values of a schema as a nested dict (optional keys without default left out)."""
    out = {}
    for k, v in schema.items():
        if isinstance(v, dict):
            out[k] = defaults(v)
        elif v.default is not None:
            out[k] = list(v.default) if isinstance(v.default, list) else v.default
    return out


def fmt(v: Any) -> str:
    """A value as the user would write it (floats short but still floats: 1000.0, 5e-09)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        s = f"{v:.6g}"
        if s not in ("nan", "inf", "-inf") and float(s) != v:
            s = repr(v)
        return s if any(c in s for c in ".einf") else s + ".0"
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, (int, type(None))):
        return repr(v)
    if isinstance(v, list):
        text = "[" + ", ".join(fmt(x) for x in v[:6]) + (", ...]" if len(v) > 6 else "]")
    elif isinstance(v, dict):
        items = list(v.items())
        text = "{" + ", ".join(f"{_key(k)} = {fmt(x)}" for k, x in items[:6]) + (", ...}" if len(items) > 6 else "}")
    else:  # TOML dates and times
        text = str(v)
    return text if len(text) <= 80 else text[:77] + "..."


def _key(k: Any) -> str:
    return k if isinstance(k, str) and re.fullmatch(r"[A-Za-z0-9_-]+", k) else repr(k)


_TYPE_NAMES = {float: "number", int: "integer", bool: "boolean (true or false)", str: "string",
               list: "list", dict: "table"}


def _type_text(want: tuple[type, ...]) -> str:
    names = [_TYPE_NAMES.get(t, t.__name__) for t in want if not (t is int and float in want)]
    text = " or ".join(names)
    return ("an " if text[0] in "aeiou" else "a ") + text


def suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_value(path: str, key: Key, v: Any) -> Any:
    """Type- and range-check one value; return it (ints promoted to float where a float is declared)."""
    if v is None and key.optional:
        return None
    want = key.type if isinstance(key.type, tuple) else (key.type,)
    if (isinstance(v, bool) and bool not in want) or not isinstance(v, want):
        hint = ""
        if int in want and float not in want and isinstance(v, float) and math.isfinite(v) and v == int(v):
            hint = f" (write {int(v)} without a decimal point or exponent)"
        raise ConfigError(f"{path}={fmt(v)} is not allowed; expected {_type_text(want)}{hint}")
    if float in want and not isinstance(v, bool):
        v = float(v)
        if not math.isfinite(v):
            raise ConfigError(f"{path}={fmt(v)} is not allowed; expected a finite number")
    if key.item_type is str:
        for i, item in enumerate(v):
            if not isinstance(item, str):
                raise ConfigError(f"{path}[{i}]={fmt(item)} is not allowed; expected a string "
                                  "(a list of strings, e.g. [\"x\", \"y\"])")
    elif key.item_type is not None:
        items = []
        for i, item in enumerate(v):
            if isinstance(item, bool) or not isinstance(item, key.item_type):
                raise ConfigError(f"{path}[{i}]={fmt(item)} is not allowed; expected a number "
                                  f"(a list of numbers, e.g. [1e-9, 2e-9])")
            if not math.isfinite(float(item)):
                raise ConfigError(f"{path}[{i}]={fmt(item)} is not allowed; expected a finite number")
            items.append(float(item))
        v = items
    for bound, op, text in ((key.gt, lambda a, b: a > b, ">"), (key.ge, lambda a, b: a >= b, ">="),
                            (key.lt, lambda a, b: a < b, "<"), (key.le, lambda a, b: a <= b, "<=")):
        if bound is not None and not op(v, bound):
            raise ConfigError(f"{path}={fmt(v)} is not allowed; it must be {text} {fmt(bound)}")
    if key.choices is not None:
        options = tuple(key.choices() if callable(key.choices) else key.choices)
        if v not in options:
            raise ConfigError(f"{path}={fmt(v)} is not allowed; choose one of "
                              f"{', '.join(map(str, options))}{suggest(v, map(str, options))}")
    if key.extra is not None:
        msg = key.extra(v)
        if msg:
            raise ConfigError(f"{path}={fmt(v)} is not allowed; {msg}")
    return v


def merge(schema: dict[str, Any], base: dict[str, Any], over: dict[str, Any], prefix: str = "",
          elsewhere: dict[str, Iterable[str]] | None = None) -> None:
    """Validate ``over`` against ``schema`` and merge it into ``base`` in place.

    ``elsewhere`` maps other scenes' names to their section names, for the error that names the
    scene a misplaced section belongs to.
    """
    if not isinstance(over, dict):
        raise ConfigError(f"{prefix.rstrip('.')} must be a table")
    for k, v in over.items():
        path = prefix + k
        if k not in schema:
            owners = [name for name, sections in (elsewhere or {}).items() if k in sections] if not prefix else []
            if owners:
                raise ConfigError(f"section [{k}] is not allowed for this scene; it belongs to scene "
                                  f"{' / '.join(map(repr, owners))} (set scene = ...)")
            where = f" in [{prefix.rstrip('.')}]" if prefix else ""
            raise ConfigError(f"unknown key {path!r}; allowed{where}: {', '.join(schema)}{suggest(k, schema)}")
        spec = schema[k]
        if isinstance(spec, dict):
            if not isinstance(v, dict):
                raise ConfigError(f"{path}={fmt(v)} is not allowed; {path} is a table of keys "
                                  f"({', '.join(spec)})")
            base.setdefault(k, {})
            merge(spec, base[k], v, path + ".", elsewhere)
        else:
            val = check_value(path, spec, v)
            if val is None:  # an optional key set to None is absent (TOML has no null)
                base.pop(k, None)
            else:
                base[k] = val


def describe(schema: dict[str, Any] | None = None, prefix: str = "") -> list[str]:
    """Lines ``key = default  # comment`` for docs and ``laserdrop scenes --keys``."""
    schema = SCHEMA if schema is None else schema
    lines = []
    for k, v in schema.items():
        if isinstance(v, dict):
            lines.extend(describe(v, f"{prefix}{k}."))
        else:
            lines.append(f"{prefix}{k} = {v.default!r}  # {v.doc}")
    return lines
