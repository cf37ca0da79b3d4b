"""Sweep files: the ``[sweep]`` and ``[report]`` tables, the variants and their names.

The format (TOML), every key checked like a scene key (unknown keys are refused)::

    [sweep]
    title = "Particle independence"
    scene = "../droplet.toml"      # base scene file, relative to the sweep file
    mode = "product"               # every combination of the lists; "zip": the i-th values together
    set = ["output.vtu=false"]     # overrides for every variant, like --set (optional)
    [sweep.values]
    "droplet.preset" = ["coarser", "coarse", "fine", "finer"]
    [report]
    kind = "resolution"            # resolution | cutoff | table: which tables and figures
    times = [50e-9, 70e-9]         # cutoff: cavity count / volume and slice grids at these times [s]
    columns = ["timeline.hollow_volume_70ns"]  # summary.json entries added to the variants table

A variant's scene is: base file < ``sweep.set`` < command-line ``--set`` < the variant's values.
:func:`load_sweep` resolves every variant, so a bad value in the last one is reported before the
first runs.  A variant's run directory is named ``<key>=<value>[,<key>=<value>...]`` (the key's last
part where that is unique in the sweep), e.g. ``p_cut=-1.9e9``.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from ..config.load import STUDY_DIR, load_file, parse_override, scene_path
from ..config.schema import F, Key, defaults, fmt, merge
from ..errors import ConfigError

MODES = ("product", "zip")
REPORTS = ("table", "resolution", "cutoff", "convergence")
STATE = "sweep.json"  # the sweep folder's record: variants, their values and how each ended


def _strings(v: list) -> str | None:
    if not all(isinstance(x, str) for x in v):
        return 'expected a list of key=value strings, e.g. ["output.render=false"]'
    return None


def _names(v: list) -> str | None:
    if not all(isinstance(x, str) and x and all(x.split(".")) for x in v):
        return 'expected a list of dotted names, e.g. ["timeline.hollow_volume_70ns"]'
    return None


def _increasing(v: list[float]) -> str | None:
    return "times must be strictly increasing and >= 0" if any(b <= a for a, b in zip(v, v[1:])) or \
        any(t < 0 for t in v) else None


SCHEMA: dict[str, Any] = {
    "sweep": {
        "title": Key("", str, "free text, the report's heading"),
        "scene": Key(None, str, "base scene file, relative to the sweep file", optional=True),
        "mode": Key("product", str, "product: every combination of the value lists; zip: the i-th values "
                    "of every list together (lists of one length)", choices=MODES),
        "set": Key([], list, "overrides for every variant (key=value, TOML values, like --set)", extra=_strings),
        "values": Key({}, dict, "dotted scene key -> list of values; one variant per combination"),
    },
    "report": {
        "kind": Key("table", str, "resolution: line probes and timelines against the finest; cutoff: cavities "
                    "and slice grids; convergence: the droplet's numbers against droplet.resolution per load, "
                    "differences to the finest and observed orders; table: the variants table only",
                    choices=REPORTS),
        "times": Key([], list, "cutoff: times [s] of the cavity table and the slice-image grids (a frame's time)",
                     item_type=F, extra=_increasing),
        "view": Key("slice", str, "the run images shown in the grids (<view>_NNNN.png)"),
        "columns": Key([], list, "entries of each run's summary.json added to the variants table, dotted "
                       "(e.g. timeline.hollow_volume_70ns, step_time)", extra=_names),
    },
}


@dataclass(frozen=True)
class Variant:
    """One point of the sweep: its values, its ``--set`` items and its resolved scene."""

    name: str  # the run directory's name, e.g. "preset=coarse"
    values: dict[str, Any]  # dotted key -> value
    overrides: tuple[str, ...]  # every override applied to the base file, in order
    cfg: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file with every variant resolved."""

    path: Path
    title: str
    scene: Path
    mode: str
    keys: tuple[str, ...]
    variants: tuple[Variant, ...]
    report: dict[str, Any]
    common: tuple[str, ...]  # sweep.set and the command line's --set: the overrides of every variant
    base: dict[str, Any] = field(repr=False)  # the resolved base scene (no variant values)


# ---- the sweep file ---------------------------------------------------------------------------
def read_sweep(path: str | Path) -> dict[str, Any]:
    """Parse and check a sweep file's keys (a path, or the name of a bundled study such as ``cutoff``);
    returns the table with defaults filled in."""
    path = scene_path(path, STUDY_DIR)
    raw = load_file(path, STUDY_DIR)
    out = defaults(SCHEMA)
    try:
        merge(SCHEMA, out, raw)
        if "scene" not in out["sweep"]:
            raise ConfigError("sweep.scene is missing: the base scene file, e.g. scene = \"../droplet.toml\"")
        _check_values(out["sweep"]["values"], out["sweep"]["mode"])
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return out


def _check_values(values: dict[str, Any], mode: str) -> None:
    if not values:
        raise ConfigError("[sweep.values] is empty: give lists of values, e.g. \"eos.p_cut\" = [-1e9, -5e7]")
    for key, vals in values.items():
        if isinstance(vals, dict):
            raise ConfigError(f"sweep.values: {key!r} is a table; quote dotted keys: \"{key}.{next(iter(vals), '')}"
                              f"\" = [...]")
        if not isinstance(vals, list) or not vals:
            raise ConfigError(f"sweep.values.{key!r}={fmt(vals)} is not allowed; expected a non-empty list of values")
        if any(not part for part in key.split(".")):
            raise ConfigError(f"sweep.values: {key!r} is not allowed; keys are dotted names like \"eos.p_cut\"")
        if any(isinstance(v, dict) for v in vals):
            raise ConfigError(f"sweep.values.{key!r} holds a table; expected plain values")
    lengths = {len(v) for v in values.values()}
    if mode == "zip" and len(lengths) > 1:
        raise ConfigError(f"mode = \"zip\" needs value lists of one length; they have "
                          f"{', '.join(f'{k}: {len(v)}' for k, v in values.items())}")


def toml_value(v: Any) -> str:
    """A value as TOML text for a ``key=value`` override (strings quoted)."""
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


def value_text(v: Any) -> str:
    """A value for a directory name: short floats (-1.9e9, 5e-8), plain strings, lists joined by '-'."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        s = f"{v:.6g}"
        return re.sub(r"e([+-])0*(\d)", lambda m: "e" + ("-" if m.group(1) == "-" else "") + m.group(2), s)
    if isinstance(v, list):
        return "-".join(value_text(x) for x in v)
    return re.sub(r"[^A-Za-z0-9._+-]", "_", str(v))


def variant_name(values: dict[str, Any]) -> str:
    """``key=value`` pairs joined by commas; the key's last part when that is unique in the sweep."""
    last = [k.rsplit(".", 1)[-1] for k in values]
    return ",".join(f"{short if last.count(short) == 1 else key}={value_text(v)}"
                    for (key, v), short in zip(values.items(), last))


def combinations(values: dict[str, list[Any]], mode: str) -> list[dict[str, Any]]:
    """The variants' values: the cartesian product (the last key varies fastest) or the zipped lists."""
    keys = list(values)
    rows = itertools.product(*values.values()) if mode == "product" else zip(*values.values())
    return [dict(zip(keys, row)) for row in rows]


def load_sweep(path: str | Path, overrides: list[str] = ()) -> Sweep:
    """Read a sweep file and resolve every variant (``overrides``: the command line's ``--set``)."""
    from .. import scenes

    path = scene_path(path, STUDY_DIR)
    table = read_sweep(path)
    sw = table["sweep"]
    scene = (path.parent / sw["scene"]) if not Path(sw["scene"]).is_absolute() else Path(sw["scene"])
    raw = load_file(scene)
    for item in overrides:
        key = ".".join(p.strip() for p in parse_override(item)[0])
        if key in sw["values"]:
            raise ConfigError(f"--set {item!r} is not allowed: {key} is swept by {path} "
                              f"(values {fmt(sw['values'][key])})")
    common = [*sw["set"], *overrides]
    try:
        base = scenes.resolve(raw, common)
    except ConfigError as exc:
        raise ConfigError(f"{path}: base scene {scene} with sweep.set and --set: {exc}") from None
    combos = combinations(sw["values"], sw["mode"])
    variants = []
    for i, values in enumerate(combos):
        name = variant_name(values)
        items = (*common, *(f"{k}={toml_value(v)}" for k, v in values.items()))
        try:
            cfg = scenes.resolve(raw, items)
        except ConfigError as exc:
            raise ConfigError(f"{path}: variant {i + 1} of {len(combos)} ({name}): {exc}") from None
        variants.append(Variant(name, values, items, cfg))
    names = [v.name for v in variants]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise ConfigError(f"{path}: two variants are both named {dup!r}; the value lists repeat a value")
    return Sweep(path, sw["title"], scene, sw["mode"], tuple(sw["values"]), tuple(variants), table["report"],
                 tuple(common), base)


__all__ = ["MODES", "REPORTS", "SCHEMA", "STATE", "Sweep", "Variant", "combinations", "load_sweep", "read_sweep",
           "toml_value", "value_text", "variant_name"]
