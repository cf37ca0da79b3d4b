"""Scene files: TOML parsing, ``--set`` overrides and resolution against the schema.

:func:`resolve` merges the defaults of :data:`~laserdrop.config.schema.SCHEMA` and of the scene's own
sections, the scene file's table and the ``--set`` overrides, checks every key, and returns the
resolved scene: a plain nested dict (:func:`dumps` writes it as TOML, saved as ``scene.toml`` in each
run).  The scene classes are passed in (``scenes``: name -> class with ``sections``, ``defaults``
and ``check``), so that configuration knows no scene module.
"""

from __future__ import annotations

import copy
import difflib
import re
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

import tomli_w

from ..errors import ConfigError
from .schema import SCHEMA, Key, check_common, check_value, defaults, fmt, merge

# The bundled scene files: ``scenes/`` of the repository, installed with the package as
# ``laserdrop/presets`` (a link to ``../scenes`` in the source tree, package data in a wheel), so
# ``laserdrop run droplet`` finds them from any folder.  Resolved: in a checkout the repository's path.
PRESET_DIR = (Path(__file__).resolve().parents[1] / "presets").resolve()
STUDY_DIR = PRESET_DIR / "studies"  # the bundled sweep files


def bundled(folder: Path = PRESET_DIR) -> dict[str, Path]:
    """The bundled files of ``folder`` by name (file stem), e.g. ``{"droplet": .../droplet.toml}``."""
    return {f.stem: f for f in sorted(folder.glob("*.toml"))} if folder.is_dir() else {}


def scene_path(text: str | Path, folder: Path = PRESET_DIR) -> Path:
    """A scene (or sweep) file given as a path, or by the name of a bundled one (``droplet``).

    A path that exists is taken as it is; a bare name (no folder, no ``.toml``) that is not a file
    here is looked up in ``folder``; anything else is returned unchanged (:func:`load_file` then
    reports it missing).
    """
    p = Path(text)
    if p.exists() or p.suffix or len(p.parts) != 1:
        return p
    return bundled(folder).get(p.name, p)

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


def load_file(path: str | Path, folder: Path = PRESET_DIR) -> dict[str, Any]:
    """Read a scene file, or the bundled file of ``folder`` named ``path`` (:func:`scene_path`);
    missing, unreadable or non-UTF-8 files raise ConfigError."""
    p = scene_path(path, folder)
    if p.is_dir():
        raise ConfigError(f"scene file {str(p)!r} is a directory; give a .toml file, e.g. scenes/shock_tube.toml")
    if not p.is_file():
        stems = list(bundled(folder))
        close = difflib.get_close_matches(p.stem, stems, n=1)
        if not p.suffix and len(p.parts) == 1:  # a name: the bundled names
            hint = f" (did you mean {close[0]!r}?)" if close else \
                f" (the bundled ones: {', '.join(stems)})" if stems else ""
            raise ConfigError(f"no scene file {str(p)!r} here and no bundled one of that name{hint}")
        hint = f" (did you mean {str(folder / close[0]) + '.toml'!r}?)" if close else \
            f" (bundled scenes in {str(folder)!r}: {', '.join(s + '.toml' for s in stems)})" if stems else ""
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


def resolve(raw: dict[str, Any], overrides: Iterable[str] = (), scenes: Mapping[str, Any] | None = None,
            ) -> dict[str, Any]:
    """Defaults + scene-file table + ``--set`` overrides -> validated, complete scene dict.

    ``scenes`` maps scene names to scene classes (default: :data:`laserdrop.scenes.SCENES` must be
    passed by the caller; config imports no scene).  Every problem raises :class:`ConfigError`;
    ``raw`` is not modified.
    """
    if scenes is None:
        raise TypeError("resolve() needs the scene registry: resolve(raw, overrides, scenes=SCENES)")
    if not isinstance(raw, dict):
        raise ConfigError(f"a scene must be a table of keys, not {fmt(raw)}")
    merged: dict[str, Any] = {}
    _deep_update(merged, copy.deepcopy(raw))
    for item in overrides:
        parts, value = parse_override(item)
        _deep_update(merged, _nest(parts, value))
    scene_key = Key(SCHEMA["scene"].default, str, SCHEMA["scene"].doc, choices=tuple(scenes))
    scene_name = check_value("scene", scene_key, merged.get("scene", scene_key.default))
    scene_cls = scenes[scene_name]
    schema = {**SCHEMA, **scene_cls.sections}
    resolved = defaults(schema)
    for k, v in scene_cls.defaults.items():  # scene-class defaults (e.g. dim, end time)
        _deep_update(resolved, {k: copy.deepcopy(v)})
    elsewhere = {name: tuple(cls.sections) for name, cls in scenes.items() if name != scene_name}
    merge(schema, resolved, merged, "", elsewhere)
    check_common(resolved)
    scene_cls.check(resolved)
    check_domain = getattr(scene_cls, "check_domain", None)  # the scene's symmetry and geometry
    if check_domain is not None:
        check_domain(resolved)
    return resolved


def load(path: str | Path | None, overrides: Iterable[str] = (), scenes: Mapping[str, Any] | None = None,
         ) -> dict[str, Any]:
    """Resolve a scene file (or only defaults and overrides when ``path`` is None)."""
    raw = load_file(path) if path is not None else {}
    return resolve(raw, overrides, scenes)


def dumps(cfg: dict[str, Any]) -> str:
    """The resolved scene as TOML text (round-trips through :func:`resolve`)."""
    return tomli_w.dumps(cfg)
