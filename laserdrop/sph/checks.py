"""The watchdog: stop a run with one clear line when the state leaves the model.

:func:`check_step` turns the result of :meth:`~laserdrop.sph.integrator.Integrator.stable_dt` into a
:class:`~laserdrop.errors.PhysicsError` naming the step, the time, the particle, its position and
state: a NaN, infinite or non-positive density / volume, or a time step that collapsed.

:func:`check_energy`: the model has no energy source, and the Riemann solver only dissipates, so the
total energy (kinetic plus the elastic energy of the liquid) may only fall, up to the small exchange
the particle shifting makes (it rearranges particles, and the volumes follow).  Measured at every
step at the scenes' CFL numbers: the lattice tube, droplet and implosion never rose above their
lowest value; the +-25% jittered tube rose by 0.15% at its first step, a pseudo-grid droplet at rest
by 5e-6 of sum m c0^2 in 40 steps, the cavitating tube by 0.02%.  At time.cfl = 2 the energy rose by
0.9% (tube) to 200% (droplet) in the first steps, while the volume-change limit of the step kept
every state finite.  A growth over the lowest energy so far beyond :data:`ENERGY_RTOL` of it plus
:data:`ENERGY_ATOL` of sum m c0^2 is reported as an instability.
"""

from __future__ import annotations

import numpy as np

from ..errors import PhysicsError

COLLAPSE = 1e-12  # a step below COLLAPSE x the end time is a collapse
ENERGY_RTOL = 5e-3  # allowed growth of the total energy over its lowest value so far
ENERGY_ATOL = 2e-5  # ... plus this fraction of sum m c0^2


def check_step(particles, dt: float, bad: int, steps: int, t: float, t_end: float) -> None:
    """Raise PhysicsError if particle ``bad`` (>= 0) is invalid or ``dt`` [s] has collapsed."""
    if bad >= 0:
        f = particles.fields()
        raise PhysicsError(
            f"invalid state at step {steps}, t={t:.6g} s: particle {bad} at x={f['x'][bad].tolist()} "
            f"has density {f['density'][bad]:.6g}, pressure {f['pressure'][bad]:.6g}, "
            f"volume {f['volume'][bad]:.6g}")
    if dt <= COLLAPSE * max(t_end, 1e-30):
        f = particles.fields()
        speed = f["sound_speed"] + f["slip"]
        k = int(np.argmin(f["h"] / np.maximum(speed, 1e-300)))
        raise PhysicsError(
            f"time step collapsed to {dt:.3g} s at step {steps}, t={t:.6g} s: particle {k} at "
            f"x={f['x'][k].tolist()} has h {f['h'][k]:.3g} m, speed c+|u-u0| {speed[k]:.3g} m/s, "
            f"density {f['density'][k]:.6g}")


def check_energy(particles, energy: float, energy0: float, scale: float, steps: int, t: float) -> None:
    """Raise PhysicsError if the total energy [J] grew beyond the tolerance over ``energy0`` [J], the
    lowest so far; ``scale`` [J] is sum m c0^2.  The message names the fastest particle (where an
    instability shows)."""
    if energy <= energy0 + ENERGY_RTOL * abs(energy0) + ENERGY_ATOL * scale:
        return
    f = particles.fields()
    speed = np.linalg.norm(f["velocity"], axis=1)
    k = int(np.argmax(speed))
    raise PhysicsError(
        f"unstable at step {steps}, t={t:.6g} s: the total energy grew from {energy0:.6g} J to {energy:.6g} J "
        f"(+{100 * (energy - energy0) / max(abs(energy0), 1e-300):.3g}%; it may only fall), fastest at particle {k} "
        f"x={f['x'][k].tolist()} with speed {speed[k]:.4g} m/s, pressure {f['pressure'][k]:.4g} Pa; "
        "lower time.cfl")
