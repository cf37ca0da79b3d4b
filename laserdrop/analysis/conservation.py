"""Conservation totals of a particle state (numpy float64, SI units).

Mass and momentum are conserved by the scheme to round-off.  The barotropic model has no energy
equation: the total energy, kinetic plus the elastic energy stored in the liquid
(:meth:`~laserdrop.sph.eos.Tait.specific_energy`), is not conserved but may only fall (the Riemann
solver dissipates at shocks); a growing energy is a sign of an instability.
"""

from __future__ import annotations

import numpy as np


def totals(mass: np.ndarray, velocity: np.ndarray,
           momentum: np.ndarray | None = None) -> dict[str, float | list[float]]:
    """Totals of a particle state: ``mass`` [kg], ``momentum`` (dim,) [kg m/s], ``kinetic_energy``
    0.5 sum m |u|^2 [J], and ``momentum_scale`` sum m |u| [kg m/s] (to normalise momentum errors).
    ``momentum`` (n, dim) [kg m/s]: the particles' momenta where they are not m u of the points, as
    for rings, whose radial velocity carries no net momentum (``momentum_body`` of their fields)."""
    m = np.asarray(mass, dtype=np.float64)
    u = np.asarray(velocity, dtype=np.float64).reshape(m.shape[0], -1)
    speed2 = np.einsum("ij,ij->i", u, u)
    mom = m @ u if momentum is None else np.asarray(momentum, dtype=np.float64).reshape(m.shape[0], -1).sum(axis=0)
    return {
        "mass": float(m.sum()),
        "momentum": [float(v) for v in mom],
        "kinetic_energy": float(0.5 * m @ speed2),
        "momentum_scale": float(m @ np.sqrt(speed2)),
    }


def drift(start: dict, end: dict) -> dict[str, float]:
    """Relative change of mass, and of momentum against the momentum scale, between two :func:`totals`."""
    scale = max(start["momentum_scale"], end["momentum_scale"], 1e-300)
    return {"mass": abs(end["mass"] - start["mass"]) / start["mass"],
            "momentum": float(np.max(np.abs(np.subtract(end["momentum"], start["momentum"])))) / scale}


def total_energy(mass: np.ndarray, velocity: np.ndarray, density: np.ndarray, eos) -> dict[str, float]:
    """Kinetic, elastic and total energy [J] of a particle state (``eos``: a :class:`~laserdrop.sph.eos.Tait`)."""
    m = np.asarray(mass, dtype=np.float64)
    u = np.asarray(velocity, dtype=np.float64).reshape(m.shape[0], -1)
    kin = float(0.5 * m @ np.einsum("ij,ij->i", u, u))
    elastic = float(m @ eos.specific_energy(density))
    return {"kinetic_energy": kin, "elastic_energy": elastic, "total_energy": kin + elastic}

