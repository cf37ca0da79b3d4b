"""Tait equation of state with a cavitation cut-off (paper eq. 9; DESIGN.md).

    p_Tait(rho) = B ((rho / rho0)^n - 1),      c^2 = n (p_Tait + B) / rho,
    p(rho)      = max(p_Tait(rho), p_cut)     (the liquid carries no tension below p_cut).

``B`` defaults to rho0 c0^2 / n (4.084 GPa for tin), not the paper's quoted 4.36 GPa; see README.
Every function exists twice: numpy (float64, for set-up, tests and the exact solver) and ``ti.func``
(inside kernels; the parameters are compile-time constants of the :class:`Tait` instance).
"""


import numpy as np
import taichi as ti


@ti.data_oriented
class Tait:
    """Barotropic Tait liquid. Units: rho0 [kg/m^3], c0 [m/s], B and p_cut [Pa], n [-]."""

    def __init__(self, rho0: float, c0: float, n: float, B: float | None = None, p_cut: float = -np.inf):
        self.rho0 = float(rho0)
        self.c0 = float(c0)
        self.n = float(n)
        self.B = float(B) if B is not None else self.rho0 * self.c0**2 / self.n
        self.p_cut = float(p_cut)
        # ti.func code cannot hold -inf as a literal on every backend: use the vacuum limit -B.
        self.p_floor = max(self.p_cut, -self.B)

    @classmethod
    def from_config(cls, eos: dict) -> "Tait":
        """Build from the ``[eos]`` table of a resolved scene."""
        return cls(eos["rho0"], eos["c0"], eos["n"], eos.get("B"), eos["p_cut"])

    def __repr__(self) -> str:
        return (f"Tait(rho0={self.rho0:g}, c0={self.c0:g}, n={self.n:g}, B={self.B:.6g}, "
                f"p_cut={self.p_cut:g})")

    # ---- numpy (float64) -------------------------------------------------------------------------
    def pressure_tait_np(self, rho):
        """Tait pressure without the cut-off [Pa]."""
        return self.B * ((np.asarray(rho, dtype=np.float64) / self.rho0) ** self.n - 1.0)

    def pressure_np(self, rho):
        """Pressure with the cavitation cut-off [Pa]."""
        return np.maximum(self.pressure_tait_np(rho), self.p_cut)

    def sound_speed_np(self, rho):
        """Tait sound speed c(rho) [m/s] (from the Tait branch, also below the cut-off)."""
        rho = np.asarray(rho, dtype=np.float64)
        return np.sqrt(self.n * self.B * (rho / self.rho0) ** self.n / rho)

    def density_np(self, p):
        """Inverse of the Tait branch: rho(p) for p > -B [kg/m^3]."""
        p = np.asarray(p, dtype=np.float64)
        if np.any(p <= -self.B):
            raise ValueError(f"pressure {p.min():g} Pa is at or below -B = {-self.B:g} Pa: no liquid state")
        return self.rho0 * (p / self.B + 1.0) ** (1.0 / self.n)

    # ---- Taichi ----------------------------------------------------------------------------------
    @ti.func
    def pressure_tait(self, rho):
        return self.B * (ti.pow(rho / self.rho0, self.n) - 1.0)

    @ti.func
    def pressure(self, rho):
        return ti.max(self.pressure_tait(rho), self.p_floor)

    @ti.func
    def sound_speed(self, rho):
        return ti.sqrt(self.n * self.B * ti.pow(rho / self.rho0, self.n) / rho)

    @ti.func
    def density(self, p):
        """rho(p) on the Tait branch; p is clamped above the vacuum limit -B."""
        q = ti.max(p / self.B + 1.0, 1e-6)
        return self.rho0 * ti.pow(q, 1.0 / self.n)


TIN = dict(rho0=7300.0, c0=2000.0, n=7.15, p_cut=-50e6)
"""Liquid tin of the paper (B derived: 4.084 GPa)."""
