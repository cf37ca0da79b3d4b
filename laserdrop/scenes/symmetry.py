"""Mirror planes on the host side (numpy): the kept part of a set-up and the whole body of a state.

``domain.symmetry`` names planes through the origin by their normal axes.  :func:`keep` takes the
particles of a full set-up with x_k > 0 for every mirror axis k (a set-up symmetric about the planes
has none on them: lattices put particles at (i + 1/2) dx); :func:`unfold` mirrors a state of the kept
part back into the whole body (positions and vectors reflected, scalars copied), the kept part
first, then each image in the order of :func:`laserdrop.sph.mirror.images` (bit b of the image code:
reflected across the b-th mirror axis).  The simulation itself holds the ghosts on the device
(:mod:`laserdrop.sph.mirror`); this module never imports Taichi.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import ConfigError

AXES = "xyz"
# arrays of a state that are vectors (their mirror-axis components change sign)
VECTORS = ("x", "velocity", "momentum", "displacement")


def axes_of(cfg: dict[str, Any]) -> tuple[int, ...]:
    """The mirror planes of a resolved scene's body as sorted axis indices of its particles' coordinates
    (0 = x); axisymmetric: of the (r, z) plane, where x = 0 and y = 0 are symmetries by themselves and
    only z = 0 (index 1) can be a plane of the body (the axis, r = 0, is the simulation's own)."""
    sym = cfg.get("domain", {}).get("symmetry", [])
    if cfg.get("domain", {}).get("geometry") == "axisymmetric":
        return (1,) if "z" in sym else ()
    return tuple(sorted(AXES.index(a) for a in sym))


def signs(axes: tuple[int, ...], dim: int) -> list[np.ndarray]:
    """S = diag(+-1) of every image of the kept part, the kept part itself first (code 0)."""
    out = []
    for code in range(2 ** len(axes)):
        s = np.ones(dim)
        for b, a in enumerate(axes):
            if code >> b & 1:
                s[a] = -1.0
        out.append(s)
    return out


def keep(init, axes: tuple[int, ...]):
    """The particles of ``init`` (a :class:`~laserdrop.scenes.base.Initial`) on the kept side of every plane
    (x_k > 0); refuses a set-up with
    particles on a plane (they would be counted twice in the whole body)."""
    if not axes:
        return init
    x = init.positions
    on = np.zeros(len(x), dtype=bool)
    for a in axes:
        on |= x[:, a] == 0.0
    if on.any():
        raise ConfigError(f"domain.symmetry: {int(on.sum())} particles of the set-up lie on a mirror plane "
                          f"({AXES[axes[0]]} = 0, ...); it needs particles off the planes (a lattice at (i + 1/2) dx)")
    sel = np.all(x[:, list(axes)] > 0.0, axis=1)
    extra = None if init.extra is None else {k: np.asarray(v)[sel] for k, v in init.extra.items()}
    return replace(init, positions=x[sel], volumes=init.volumes[sel], density=init.density[sel],
                   velocity=init.velocity[sel], extra=extra)


def unfold(fields: dict[str, np.ndarray], axes: tuple[int, ...], dim: int) -> dict[str, np.ndarray]:
    """The whole body of a kept-part state: every array repeated for each image, the vectors
    (:data:`VECTORS`, and any other (n, dim) float array) reflected."""
    if not axes:
        return fields
    ss = signs(axes, dim)
    out: dict[str, np.ndarray] = {}
    for k, v in fields.items():
        v = np.asarray(v)
        if v.ndim == 2 and v.shape[1] == dim and (k in VECTORS or v.dtype.kind == "f"):
            out[k] = np.concatenate([v * s for s in ss])
        else:
            out[k] = np.concatenate([v] * len(ss))
    return out


def unfold_initial(init, axes: tuple[int, ...]):
    """:func:`unfold` of an initial state (so that per-particle tags line up with unfolded frames)."""
    if not axes:
        return init
    dim = init.positions.shape[1]
    f = unfold({"x": init.positions, "volumes": init.volumes, "density": init.density,
                "velocity": init.velocity}, axes, dim)
    extra = None if init.extra is None else unfold(dict(init.extra), axes, dim)
    return replace(init, positions=f["x"], volumes=f["volumes"], density=f["density"], velocity=f["velocity"],
                   extra=extra)


def check(cfg: dict[str, Any], scene_cls) -> None:
    """Refuse mirror planes the scene's set-up is not symmetric about (ConfigError, one line)."""
    sym = cfg.get("domain", {}).get("symmetry", [])
    if not sym:
        return
    allowed = scene_cls.mirror_axes(cfg)
    bad = [a for a in sym if a not in allowed]
    if bad:
        why = (f"it is symmetric about {', '.join(f'{a} = 0' for a in allowed)} only" if allowed else
               "its set-up has no mirror symmetry")
        raise ConfigError(f"domain.symmetry={sym!r} is not allowed for scene {cfg['scene']!r}: {why}"
                          f"{scene_cls.mirror_note(cfg)}")
