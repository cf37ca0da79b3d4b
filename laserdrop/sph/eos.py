"""Tait equation of state with a cavitation cut-off (paper eq. 9), numpy float64.

    p_Tait(rho) = B ((rho / rho0)^n - 1),      c^2 = n (p_Tait + B) / rho,
    p(rho)      = max(p_Tait(rho), p_cut)     (the liquid carries no tension below p_cut).

``B`` defaults to rho0 c0^2 / n (4.084 GPa for tin), not the paper's quoted 4.36 GPa; see docs/method.md.
This module is plain numpy (set-up, references, tests, analysis import it without Taichi); the same
formulas as ``ti.func`` for the kernels are in :mod:`laserdrop.sph.eos_funcs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Tait:
    """Barotropic Tait liquid. Units: rho0 [kg/m^3], c0 [m/s], B and p_cut [Pa], n [-].

    ``B = None`` derives B = rho0 c0^2 / n.  ``p_floor`` = max(p_cut, -B) is the lowest pressure the
    liquid reaches (the vacuum limit -B when there is no finite cut-off).
    """

    rho0: float
    c0: float
    n: float
    B: float | None = None
    p_cut: float = -math.inf
    p_floor: float = field(init=False)

    def __post_init__(self):
        for name in ("rho0", "c0", "n", "p_cut"):
            object.__setattr__(self, name, float(getattr(self, name)))
        b = self.rho0 * self.c0**2 / self.n if self.B is None else float(self.B)
        object.__setattr__(self, "B", b)
        object.__setattr__(self, "p_floor", max(self.p_cut, -b))

    @classmethod
    def from_config(cls, eos: dict) -> Tait:
        """Build from the ``[eos]`` table of a resolved scene."""
        return cls(eos["rho0"], eos["c0"], eos["n"], eos.get("B"), eos["p_cut"])

    def pressure_tait(self, rho):
        """Tait pressure without the cut-off [Pa]."""
        return self.B * ((np.asarray(rho, dtype=np.float64) / self.rho0) ** self.n - 1.0)

    def pressure(self, rho):
        """Pressure with the cavitation cut-off [Pa]."""
        return np.maximum(self.pressure_tait(rho), self.p_cut)

    def sound_speed(self, rho):
        """Tait sound speed c(rho) [m/s] (from the Tait branch, also below the cut-off)."""
        rho = np.asarray(rho, dtype=np.float64)
        return np.sqrt(self.n * self.B * (rho / self.rho0) ** self.n / rho)

    def density(self, p):
        """Inverse of the Tait branch: rho(p) for p > -B [kg/m^3]."""
        p = np.asarray(p, dtype=np.float64)
        if np.any(p <= -self.B):
            raise ValueError(f"pressure {p.min():g} Pa is at or below -B = {-self.B:g} Pa: no liquid state")
        return self.rho0 * (p / self.B + 1.0) ** (1.0 / self.n)

    def specific_energy(self, rho):
        """Elastic energy per unit mass [J/kg] stored by compressing or stretching from rho0:
        e(rho) = int_rho0^rho p(r) / r^2 dr, with the cut-off (below rho(p_cut) the liquid stretches at
        p_cut).  For the Tait branch, with F(r) = B ((r / rho0)^n / ((n - 1) r) + 1 / r),
        e = F(rho) - F(rho0); below the cut-off e = F(rho_c) - F(rho0) + p_cut (1 / rho_c - 1 / rho)."""
        rho = np.asarray(rho, dtype=np.float64)

        def f(r):
            return self.B * ((r / self.rho0) ** self.n / ((self.n - 1.0) * r) + 1.0 / r)

        e = f(rho) - f(self.rho0)
        if math.isfinite(self.p_cut) and self.p_cut > -self.B:
            rc = float(self.density(self.p_cut))
            e = np.where(rho < rc, f(rc) - f(self.rho0) + self.p_cut * (1.0 / rc - 1.0 / rho), e)
        return e

    def cut_off_density(self) -> float:
        """Liquid density at the cut-off pressure, rho(max(p_cut, -0.999 B)) [kg/m^3]."""
        return float(self.density(max(self.p_cut, -0.999 * self.B)))
