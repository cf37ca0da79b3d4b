"""ParticleSet: the Taichi fields that hold the particle state (structure of arrays).

Conserved per-particle quantities of SPH-ALE (paper eqs 4-6): position x [m], volume w [m^3],
mass m = w rho [kg] and momentum m u [kg m/s].  Primitive values (rho, u, p, c) are derived from
them once per step; MUSCL gradients and half-step predicted values live here too, so every pass of
the scheme reads one place.  The smoothing length h [m] follows the particle volume,
h = h_factor w^(1/dim), within [h_min_ratio, h_max_ratio] times its set-up value h0 (see integrator.py).

With ``axisymmetric`` each particle is a ring of the (r, z) half-plane (:mod:`laserdrop.sph.axisymmetric`):
w is the ring's volume, m its mass, and ``area`` = w / (2 pi r) its meridional area, the weight of
the 2D kernel sums.

The fields hold ``capacity >= n`` slots: the passes of the scheme loop over the ``n`` real particles,
the slots past them hold mirror ghosts (:mod:`laserdrop.sph.mirror`), which are read as neighbours
and never integrated.
"""


import numpy as np
import taichi as ti

from . import axisymmetric as rz
from .kernels import SUPPORT

# the per-particle arrays a step starts from: the conserved ones, h, and the slip of the last step
# (it sets the stable step); everything else is derived from them
STATE = ("x", "w", "m", "mom", "h", "h0", "slip")


@ti.data_oriented
class ParticleSet:
    """Fields for ``n`` particles in ``dim`` dimensions (the backend's default float precision), with
    room for ``capacity - n`` ghosts after them."""

    def __init__(self, dim: int, n: int, capacity: int | None = None, axisymmetric: bool = False):
        if n < 1:
            raise ValueError("a ParticleSet needs at least one particle")
        capacity = n if capacity is None else int(capacity)
        if capacity < n:
            raise ValueError(f"capacity={capacity} is below n={n}")
        if axisymmetric and dim != 2:
            raise ValueError("an axisymmetric particle set is 2D (r, z)")
        self.dim, self.n, self.capacity = dim, n, capacity
        self.axisymmetric = bool(axisymmetric)
        vec = lambda: ti.Vector.field(dim, float, shape=capacity, layout=ti.Layout.SOA)  # noqa: E731
        sca = lambda: ti.field(float, shape=capacity)  # noqa: E731
        # conserved state
        self.x, self.w, self.m, self.mom = vec(), sca(), sca(), vec()
        self.h, self.h0, self.support = sca(), sca(), sca()  # smoothing length now / at set-up, 2h
        self.area = sca() if axisymmetric else self.w  # the weight of the kernel sums
        # primitives, derived each step
        self.rho, self.u, self.p, self.c = sca(), vec(), sca(), sca()
        # MUSCL: gradients and half-step predicted values (equal to the primitives for Godunov)
        self.grad_p = vec()
        self.grad_u = ti.Matrix.field(dim, dim, float, shape=capacity, layout=ti.Layout.SOA)
        self.rho_half, self.p_half, self.u_half = sca(), sca(), vec()
        # transport velocity u0 = dx/dt (u_half plus the shifting velocity, transport.py) and the kernel
        # moment lam = sum_j w_j (x_j - x_i) . grad_i W_ij / dim (about 1 inside, 1/2 at a free surface)
        self.u0, self.lam = vec(), sca()
        self.du = vec()  # the shifting part of u0 (u0 = u_half + du)
        self.slip = sca()  # |u0 - u| [m/s] of the last step, u the velocity it ended with (integrator.py)
        # right-hand sides
        self.dw, self.dm, self.dmom = sca(), sca(), vec()

    @ti.func
    def derive(self, i, eos):
        """Primitives of particle i from its conserved state: rho = m / w, u = mom / m, p(rho), c(rho);
        the half-step values start equal to them (``eos``: :class:`~laserdrop.sph.eos_funcs.TaitFuncs`)."""
        rho = self.m[i] / self.w[i]
        self.rho[i] = rho
        if ti.static(self.axisymmetric):
            self.area[i] = rz.area(self.w[i], self.x[i])
        self.u[i] = self.mom[i] / self.m[i]
        self.p[i] = eos.pressure(rho)
        self.c[i] = eos.sound_speed(rho)
        self.rho_half[i] = rho
        self.p_half[i] = self.p[i]
        self.u_half[i] = self.u[i]
        self.u0[i] = self.u[i]
        self.du[i] = ti.Vector.zero(float, self.dim)

    def _np(self, a) -> np.ndarray:
        """numpy array in the fields' float type (from_numpy would warn on f64 -> f32), padded with zeros
        from n to the capacity."""
        a = np.ascontiguousarray(a, dtype=np.float32 if self.w.dtype == ti.f32 else np.float64)
        if self.capacity > a.shape[0]:
            a = np.concatenate([a, np.zeros((self.capacity - a.shape[0], *a.shape[1:]), dtype=a.dtype)])
        return a

    def _get(self, f) -> np.ndarray:
        """The real particles' part of field ``f`` as numpy (the fields' own dtype)."""
        a = f.to_numpy()
        return a if self.capacity == self.n else a[: self.n]

    def set_state(self, positions: np.ndarray, volumes: np.ndarray, density: np.ndarray,
                  velocity: np.ndarray, h: np.ndarray) -> None:
        """Initial state from numpy arrays (SI units): x (n, dim), w, rho, u (n, dim), h."""
        n, dim = self.n, self.dim
        x = np.asarray(positions, dtype=np.float64).reshape(n, dim)
        u = np.asarray(velocity, dtype=np.float64).reshape(n, dim)
        w = np.asarray(volumes, dtype=np.float64).reshape(n)
        rho = np.asarray(density, dtype=np.float64).reshape(n)
        m = w * rho
        hh = np.broadcast_to(np.asarray(h, dtype=np.float64), (n,))
        self.load_state({"x": x, "w": w, "m": m, "mom": m[:, None] * u, "h": hh, "h0": hh, "slip": np.zeros(n)})

    def state(self) -> dict[str, np.ndarray]:
        """The state a step starts from (:data:`STATE`) in the fields' own dtype, so a checkpoint resumes
        bitwise."""
        return {k: self._get(getattr(self, k)) for k in STATE}

    def load_state(self, st: dict[str, np.ndarray]) -> None:
        """Restore what :meth:`state` returned."""
        for k in STATE:  # (a checkpoint from before the slip was kept resumes with slip 0)
            getattr(self, k).from_numpy(self._np(st.get(k, np.zeros(self.n)) if k == "slip" else st[k]))
        self.support.from_numpy(self._np(SUPPORT * np.asarray(st["h"])))

    def fields(self) -> dict[str, np.ndarray]:
        """Output arrays: positions, density, pressure, velocity, volume, mass, momentum, h, sound speed,
        slip |u - u0| of the last step (float64)."""
        get = lambda f: self._get(f).astype(np.float64, copy=False)  # noqa: E731  (f64: no second copy)
        out = {"x": get(self.x), "density": get(self.rho), "pressure": get(self.p), "velocity": get(self.u),
               "volume": get(self.w), "mass": get(self.m), "momentum": get(self.mom), "h": get(self.h),
               "sound_speed": get(self.c), "slip": get(self.slip)}
        if self.axisymmetric:
            out["area"] = get(self.area)
        return out
