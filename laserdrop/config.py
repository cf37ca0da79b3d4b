"""Scene schema: every key declared once with its default, type, range and a comment.

A scene file (TOML) overrides the defaults; ``--set a.b=value`` overrides the file.  Unknown keys,
wrong types and out-of-range values raise :class:`~laserdrop.errors.ConfigError` with one line
naming the key, the value and what is allowed.  Sections that belong to one scene (``[tube]``,
``[droplet]``, ``[laser]``) are accepted only for scenes that declare them.  The resolved scene is
a plain nested dict; :func:`dumps` writes it back as TOML (saved as ``scene.toml`` in each run).
"""

from __future__ import annotations

import copy
import difflib
import math
import re
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import tomli_w

from .errors import ConfigError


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


def _riemann_names():
    from .riemann import RIEMANN

    return RIEMANN.keys()


def _limiter_names():
    from .limiters import LIMITERS

    return LIMITERS.keys()


def _kernel_names():
    from .kernels import KERNELS

    return KERNELS.keys()


def _scene_names():
    from .scenes import SCENES

    return SCENES.keys()


def _sorted_times(v):
    if any(b <= a for a, b in zip(v, v[1:])):
        return "times must be strictly increasing"
    if any(t < 0 for t in v):
        return "times must be >= 0"
    return None


F = (int, float)

# Sections every scene has.  Scene-specific sections live in SCENE_SECTIONS below.
SCHEMA: dict[str, Any] = {
    "scene": Key("shock_tube", str, "scene class, see `laserdrop scenes`", choices=_scene_names),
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
                     choices=("godunov", "muscl")),
        "riemann": Key("acoustic", str, "Riemann solver, by name", choices=_riemann_names),
        "limiter": Key("van_albada", str, "slope limiter for MUSCL, by name", choices=_limiter_names),
        "kernel": Key("wendland_c2", str, "SPH kernel, by name (support 2h)", choices=_kernel_names),
        "h_factor": Key(1.3, F, "smoothing length h = h_factor * initial spacing (volume^(1/dim))",
                        gt=0.5, le=4.0),
        "smoothing": Key("volume", str, "volume: h follows the particle volume (keeps h/dx fixed, consistent); "
                         "fixed: h stays at its set-up value", choices=("volume", "fixed")),
        "h_min_ratio": Key(0.5, F, "lower bound of h / h0 with smoothing = volume", gt=0, le=1),
        "h_max_ratio": Key(1.5, F, "upper bound of h / h0 with smoothing = volume (stretched, cavitating "
                           "liquid loses neighbours beyond it and breaks up)", ge=1, le=4),
        "max_neighbors": Key(0, int, "neighbour-list width per particle; 0: chosen from dim and h_factor",
                             ge=0, le=4096),
    },
    "time": {
        "end": Key(50e-9, F, "end time [s]", gt=0),
        "cfl": Key(0.4, F, "CFL number: dt = cfl * min h / (c + |u|)", gt=0, le=1),
        "max_steps": Key(10_000_000, int, "stop after this many steps", gt=0),
    },
    "output": {
        "dir": Key("runs", str, "output root; the run directory is <dir>/<scene file stem>"),
        "frames": Key(10, int, "number of output frames after t = 0 (evenly spaced); ignored if times given",
                      ge=0, le=100_000),
        "times": Key([], list, "output times [s] (strictly increasing); empty: use frames", item_type=F,
                     extra=_sorted_times),
        "vtu": Key(True, bool, "write particles_NNNN.vtu per frame"),
        "render": Key(True, bool, "write images per frame (slice/profile/3D view)"),
    },
    "checkpoint": {
        "every_steps": Key(0, int, "write a checkpoint every this many steps (0: off)", ge=0),
        "every_minutes": Key(10.0, F, "write a checkpoint every this many wall-clock minutes (0: off)", ge=0),
        "keep": Key(2, int, "number of newest checkpoints kept in <run dir>/checkpoints", ge=1, le=1000),
    },
}

SCENE_SECTIONS: dict[str, dict[str, Any]] = {
    "tube": {
        "length": Key(1.0e-3, F, "tube length [m]; the diaphragm is at x = 0", gt=0),
        "particles": Key(1000, int, "number of particles", ge=4, le=10_000_000),
        "left": {
            "pressure": Key(10e9, F, "initial pressure left of the diaphragm [Pa]"),
            "velocity": Key(0.0, F, "initial velocity left [m/s]"),
        },
        "right": {
            "pressure": Key(0.0, F, "initial pressure right of the diaphragm [Pa]"),
            "velocity": Key(0.0, F, "initial velocity right [m/s]"),
        },
    },
}


def register_section(name: str, schema: dict[str, Any]) -> None:
    """Declare a scene-specific section (called by scene modules at import)."""
    SCENE_SECTIONS[name] = schema


def _defaults(schema: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in schema.items():
        if isinstance(v, dict):
            out[k] = _defaults(v)
        elif v.default is not None:
            out[k] = list(v.default) if isinstance(v.default, list) else v.default
    return out


def _fmt(v: Any) -> str:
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
        text = "[" + ", ".join(_fmt(x) for x in v[:6]) + (", ...]" if len(v) > 6 else "]")
    elif isinstance(v, dict):
        items = list(v.items())
        text = "{" + ", ".join(f"{_key(k)} = {_fmt(x)}" for k, x in items[:6]) + (", ...}" if len(items) > 6 else "}")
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


def _suggest(word: str, options: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check(path: str, key: Key, v: Any) -> Any:
    """Type- and range-check one value; return it (ints promoted to float where a float is declared)."""
    if v is None and key.optional:
        return None
    want = key.type if isinstance(key.type, tuple) else (key.type,)
    if (isinstance(v, bool) and bool not in want) or not isinstance(v, want):
        hint = ""
        if int in want and float not in want and isinstance(v, float) and math.isfinite(v) and v == int(v):
            hint = f" (write {int(v)} without a decimal point or exponent)"
        raise ConfigError(f"{path}={_fmt(v)} is not allowed; expected {_type_text(want)}{hint}")
    if float in want and not isinstance(v, bool):
        v = float(v)
        if not math.isfinite(v):
            raise ConfigError(f"{path}={_fmt(v)} is not allowed; expected a finite number")
    if key.item_type is not None:
        items = []
        for i, item in enumerate(v):
            if isinstance(item, bool) or not isinstance(item, key.item_type):
                raise ConfigError(f"{path}[{i}]={_fmt(item)} is not allowed; expected a number "
                                  f"(a list of numbers, e.g. [1e-9, 2e-9])")
            if not math.isfinite(float(item)):
                raise ConfigError(f"{path}[{i}]={_fmt(item)} is not allowed; expected a finite number")
            items.append(float(item))
        v = items
    for bound, op, text in ((key.gt, lambda a, b: a > b, ">"), (key.ge, lambda a, b: a >= b, ">="),
                            (key.lt, lambda a, b: a < b, "<"), (key.le, lambda a, b: a <= b, "<=")):
        if bound is not None and not op(v, bound):
            raise ConfigError(f"{path}={_fmt(v)} is not allowed; it must be {text} {_fmt(bound)}")
    if key.choices is not None:
        options = tuple(key.choices() if callable(key.choices) else key.choices)
        if v not in options:
            raise ConfigError(f"{path}={_fmt(v)} is not allowed; choose one of "
                              f"{', '.join(map(str, options))}{_suggest(v, map(str, options))}")
    if key.extra is not None:
        msg = key.extra(v)
        if msg:
            raise ConfigError(f"{path}={_fmt(v)} is not allowed; {msg}")
    return v


def _merge(schema: dict[str, Any], base: dict[str, Any], over: dict[str, Any], prefix: str) -> None:
    """Validate ``over`` against ``schema`` and merge it into ``base`` in place."""
    if not isinstance(over, dict):
        raise ConfigError(f"{prefix.rstrip('.')} must be a table")
    for k, v in over.items():
        path = prefix + k
        if k not in schema:
            if not prefix and k in SCENE_SECTIONS:
                owners = [name for name, cls in _scene_classes().items() if k in cls.sections]
                raise ConfigError(f"section [{k}] is not allowed for this scene; it belongs to scene "
                                  f"{' / '.join(map(repr, owners)) or '(none)'} (set scene = ...)")
            where = f" in [{prefix.rstrip('.')}]" if prefix else ""
            raise ConfigError(f"unknown key {path!r}; allowed{where}: {', '.join(schema)}{_suggest(k, schema)}")
        spec = schema[k]
        if isinstance(spec, dict):
            if not isinstance(v, dict):
                raise ConfigError(f"{path}={_fmt(v)} is not allowed; {path} is a table of keys "
                                  f"({', '.join(spec)})")
            base.setdefault(k, {})
            _merge(spec, base[k], v, path + ".")
        else:
            val = _check(path, spec, v)
            if val is None:  # an optional key set to None is absent (TOML has no null)
                base.pop(k, None)
            else:
                base[k] = val


_AT_LINE = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def parse_toml(text: str, source: str = "<scene>") -> dict[str, Any]:
    """Parse TOML; malformed input raises ConfigError naming the line and column."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = _AT_LINE.search(msg)
        if m is None:  # "(at end of document)"
            lines = text.splitlines() or [""]
            end = re.search(r"\s*\(at end of document\)\s*$", msg)
            if end:
                msg = msg[: end.start()]
            where = f"line {len(lines)}, column {len(lines[-1]) + 1} (end of file)"
        else:
            msg = msg[: m.start()]
            where = f"line {m.group(1)}, column {m.group(2)}"
        raise ConfigError(f"{source}: malformed TOML at {where}: {msg}") from None
    except RecursionError:
        raise ConfigError(f"{source}: malformed TOML: arrays or tables nested too deeply") from None


def load_file(path: str | Path) -> dict[str, Any]:
    """Read a scene file (missing, unreadable or non-UTF-8 files raise ConfigError)."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"scene file {str(p)!r} is a directory; give a .toml file, e.g. scenes/shock_tube.toml")
    if not p.is_file():
        hint = ""
        presets = Path(__file__).resolve().parent.parent / "scenes"
        if presets.is_dir():
            stems = [f.stem for f in sorted(presets.glob("*.toml"))]
            close = difflib.get_close_matches(p.stem, stems, n=1)
            hint = f" (did you mean {str(presets / close[0]) + '.toml'!r}?)" if close else \
                f" (preset scenes in {str(presets)!r}: {', '.join(s + '.toml' for s in stems)})" if stems else ""
        raise ConfigError(f"scene file {str(p)!r} does not exist{hint}")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"scene file {str(p)!r} cannot be read: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ConfigError(f"scene file {str(p)!r} is not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line}, "
                          f"column {col}") from None
    return parse_toml(text, str(p))


def parse_override(item: str) -> tuple[list[str], Any]:
    """``a.b.c=value`` -> (["a","b","c"], value); value is TOML, a bare word is taken as a string."""
    if "=" not in item:
        raise ConfigError(f"--set {item!r} is not allowed; expected key=value, e.g. --set time.end=2e-9")
    key, text = item.split("=", 1)
    key = key.strip()
    parts = [part.strip() for part in key.split(".")]
    if not key or any(not part for part in parts):
        raise ConfigError(f"--set {item!r} is not allowed; the key must be dotted names like eos.p_cut")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"] if "\n" not in text and "\r" not in text else text
    except (tomllib.TOMLDecodeError, RecursionError):
        value = text
    return parts, value


def _nest(parts: list[str], value: Any) -> dict[str, Any]:
    out: dict[str, Any] = value
    for part in reversed(parts):
        out = {part: out}
    return out


def _deep_update(a: dict[str, Any], b: dict[str, Any]) -> None:
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            _deep_update(a[k], v)
        else:
            a[k] = v


def _scene_classes():
    from .scenes import SCENES

    return SCENES


def resolve(raw: dict[str, Any], overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Defaults + scene-file table + ``--set`` overrides -> validated, complete scene dict.

    Every problem raises :class:`ConfigError`; ``raw`` is not modified.
    """
    if not isinstance(raw, dict):
        raise ConfigError(f"a scene must be a table of keys, not {_fmt(raw)}")
    merged: dict[str, Any] = {}
    _deep_update(merged, copy.deepcopy(raw))
    for item in overrides:
        parts, value = parse_override(item)
        _deep_update(merged, _nest(parts, value))
    scene_name = merged.get("scene", SCHEMA["scene"].default)
    _check("scene", SCHEMA["scene"], scene_name)
    scene_cls = _scene_classes()[scene_name]
    schema = dict(SCHEMA)
    for sec in scene_cls.sections:
        schema[sec] = SCENE_SECTIONS[sec]
    resolved = _defaults(schema)
    for k, v in scene_cls.defaults.items():  # scene-class defaults (e.g. dim, end time)
        _deep_update(resolved, {k: v})
    _merge(schema, resolved, merged, "")
    scene_cls.check(resolved)
    return resolved


def load(path: str | Path | None, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Resolve a scene file (or only defaults and overrides when ``path`` is None)."""
    raw = load_file(path) if path is not None else {}
    return resolve(raw, overrides)


def dumps(cfg: dict[str, Any]) -> str:
    """The resolved scene as TOML text (round-trips through :func:`resolve`)."""
    return tomli_w.dumps(cfg)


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
