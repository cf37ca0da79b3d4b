"""Implosions and expansions of a liquid-tin disc (2D) or ball (3D) against a radial reference.

The paper's S2 validation case generalised (its initial data are not published: these are ours,
stated in ``scenes/implosion.toml``): a disc (``dim = 2``) or sphere (``dim = 3``) of tin of radius
``implosion.radius``, a ring / shell between ``ring_inner`` and ``ring_outer`` (fractions of the
radius) at ``implosion.pressure``, the rest at 0 Pa; an optional homologous radial velocity
u = U r / R (``expansion_velocity`` U > 0 puts the centre into tension); free surface outside.
A shock runs inward from the ring, focuses at the centre and reflects; the ring's outer side
expands towards the free surface.

The reference is the 1D radial Lagrangian finite-volume solution of the same barotropic Tait liquid
with the same cut-off (:mod:`laserdrop.reference.radial`, cylindrical or spherical source terms,
``reference_cells`` cells), computed once per run at the output times.  Per frame
(:meth:`Implosion.measure`): the peak pressure and its radius, the pressure at the centre, the
relative L1 error of the pressure in r < 0.8 R against the reference, the angular spread of the
pressure at fixed radius (isotropy), the cavitated core radius of both.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.probes import line_probe, ring_probe
from ..config.schema import F, Key
from ..errors import ConfigError
from . import axisymmetric, geometry
from .base import Fields, Initial, Scene, output_times

GEOMETRY = {2: "cylindrical", 3: "spherical"}
COMPARED = 0.8  # the error is measured in r < 0.8 R (the free surface's own waves stay outside early on)
# what the radial reference depends on besides the liquid (a frozen dataclass), dim and the output times
REFERENCE_KEYS = ("radius", "ring_inner", "ring_outer", "pressure", "expansion_velocity", "reference_cells")
_REFERENCES: dict[tuple, Any] = {}  # the references computed in this process (read-only once made)
_REFERENCES_KEPT = 4


class Implosion(Scene):
    """Converging cylindrical / spherical shock, or homologous expansion, in a tin disc or ball."""

    name = "implosion"
    doc = "2D tin disc / 3D ball: converging shock from a pressurised ring, or expansion (paper S2, radial reference)"
    sections = {"implosion": {
        "radius": Key(25e-6, F, "disc / ball radius R [m]", gt=0),
        "resolution": Key(40.0, F, "lattice spacings across the radius (R/dx)", gt=2, le=2000),
        "ring_inner": Key(0.5, F, "inner edge of the pressurised ring / shell, fraction of R", ge=0, lt=1),
        "ring_outer": Key(0.6, F, "outer edge of the pressurised ring / shell, fraction of R", gt=0, le=1),
        "pressure": Key(10e9, F, "initial pressure of the ring [Pa] (0: no ring)", ge=0),
        "expansion_velocity": Key(0.0, F, "U of the initial radial velocity u = U r / R [m/s] (> 0: expansion, the "
                                  "centre goes into tension)"),
        "reference_cells": Key(4000, int, "cells of the 1D radial reference solution", ge=100, le=200_000),
        "bins": Key(0, int, "radial bins of the profiles and the isotropy measure (0: R/dx)", ge=0, le=10_000),
    }}
    defaults = {"dim": 2, "time": {"end": 12e-9}, "output": {"frames": 24}}

    @classmethod
    def check(cls, cfg):
        if cfg["dim"] not in GEOMETRY:
            raise ConfigError(f"dim={cfg['dim']} is not allowed for scene 'implosion'; choose 2 (disc) or 3 (ball)")
        c = cfg["implosion"]
        if not c["ring_inner"] < c["ring_outer"]:
            raise ConfigError(f"implosion.ring_inner={c['ring_inner']:g} is not allowed; it must be below "
                              f"implosion.ring_outer={c['ring_outer']:g}")

    @classmethod
    def mirror_axes(cls, cfg):
        """The lattice disc / ball and its radial data are symmetric about every axis plane."""
        return "xyz"[: cfg["dim"]]

    @classmethod
    def not_axisymmetric(cls, cfg):
        return ""  # the ball and its radial data are (dim = 3 is checked with the geometry)

    @property
    def radius(self) -> float:
        return self.cfg["implosion"]["radius"]

    def _rho_u(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Initial density [kg/m^3] and radial velocity [m/s] at radii r [m]."""
        c, R = self.cfg["implosion"], self.radius
        ring = (r > c["ring_inner"] * R) & (r < c["ring_outer"] * R)
        rho = np.where(ring, float(self.eos.density(c["pressure"])), self.eos.rho0)
        return rho, c["expansion_velocity"] * r / R

    def initial(self) -> Initial:
        c, dim = self.cfg["implosion"], self.cfg["dim"]
        make = geometry.lattice_disc if dim == 2 else geometry.lattice_sphere
        if axisymmetric.is_axisymmetric(self.cfg):  # the ball's meridional half-disc, in rings
            make = axisymmetric.half_disc
        g = make(self.radius, self.radius / c["resolution"])
        r = np.linalg.norm(g.positions, axis=1)
        rho, ur = self._rho_u(r)
        u = g.positions * (ur / np.maximum(r, 1e-300))[:, None]
        self.spacing = g.spacing
        ring = rho > self.eos.rho0
        return Initial(g.positions, g.volumes, rho, u, g.spacing, extra={"ring": ring.astype(np.uint8)})

    # ---- the reference -------------------------------------------------------------------------
    def reference_solution(self):
        """The radial reference at every output time, computed once per process for the same liquid,
        body and times: the resolutions of a study share it (15 s of the 2D implosion to 10 ns)."""
        c = self.cfg["implosion"]
        key = (self.eos, self.cfg["dim"], *(c[k] for k in REFERENCE_KEYS), tuple(output_times(self.cfg)))
        if key not in _REFERENCES:
            from ..reference.radial import solve

            if len(_REFERENCES) >= _REFERENCES_KEPT:
                _REFERENCES.pop(next(iter(_REFERENCES)))  # the oldest
            _REFERENCES[key] = solve(self.eos, GEOMETRY[self.cfg["dim"]], self.radius,
                                     lambda r: self._rho_u(r)[0], lambda r: self._rho_u(r)[1],
                                     [0.0, *output_times(self.cfg)], cells=c["reference_cells"])
        return _REFERENCES[key]

    def reference(self, x: np.ndarray, t: float):
        """Reference (rho, u_r, p) at radii ``x`` [m] (radial profiles: x is r)."""
        s = self.reference_solution().at(t).sample(np.abs(np.asarray(x, dtype=np.float64)).ravel())
        return s["rho"], s["u"], s["p"]

    # ---- per frame -----------------------------------------------------------------------------
    def _bins(self) -> int:
        b = self.cfg["implosion"]["bins"]
        return b if b > 0 else int(round(self.cfg["implosion"]["resolution"]))

    def radial(self, fields: Fields) -> dict[str, np.ndarray]:
        """Per particle: radius r [m] and radial velocity u_r [m/s]."""
        x = fields["x"]
        r = np.linalg.norm(x, axis=1)
        ur = np.einsum("ij,ij->i", fields["velocity"], x) / np.maximum(r, 1e-300)
        return {"r": r, "u_r": ur}

    def errors(self, t: float, fields: Fields) -> dict[str, float]:
        """L1 errors in r < 0.8 R against the reference (volume-weighted over the particles): relative ones,
        sum |v - e| / sum |e|, of p (``l1_pressure``), rho and (scaled by max |u_ref|) u_r; and the pressure
        error relative to the ring's pressure jump, mean |p - p_ref| / p_ring (``l1_pressure_jump``, the
        shock tube's ``L1 pressure (/jump)``).  Isotropy: the mean over radial bins of the standard
        deviation of p in the bin, relative to the largest pressure."""
        rad = self.radial(fields)
        r, w = rad["r"], fields["volume"]
        inside = r < COMPARED * self.radius
        rho_e, u_e, p_e = self.reference(r[inside], t)
        ok = np.isfinite(p_e)
        wi = w[inside][ok]

        def rel(v, e, scale=None):
            den = float((wi * np.abs(e)).sum()) if scale is None else float(wi.sum() * scale)
            return float((wi * np.abs(v[inside][ok] - e)).sum() / max(den, 1e-300))

        scale_u = max(float(np.abs(u_e[ok]).max()), 1.0)
        bins = np.linspace(0.0, COMPARED * self.radius, self._bins() + 1)
        k = np.digitize(r[inside], bins) - 1
        p_in = fields["pressure"][inside]
        spread = [p_in[k == b].std() for b in range(len(bins) - 1) if (k == b).sum() >= 8]
        jump = max(self.cfg["implosion"]["pressure"], 1.0)
        p_scale = max(jump, float(np.abs(fields["pressure"]).max()))
        p = fields["pressure"]
        return {"l1_pressure": rel(p, p_e[ok]), "l1_pressure_jump": rel(p, p_e[ok], jump),
                "l1_density": rel(fields["density"], rho_e[ok]), "l1_velocity": rel(rad["u_r"], u_e[ok], scale_u),
                "isotropy": float(np.mean(spread) / p_scale) if spread else float("nan")}

    def centre_pressure(self, fields: Fields) -> float:
        """The SPH interpolation of the pressure at the centre [Pa] (of the rings, axisymmetric)."""
        kernel = self.cfg["scheme"]["kernel"]
        if "area" in fields:
            return float(ring_probe(np.zeros((1, 3)), fields["x"], fields["area"], fields["h"],
                                    {"pressure": fields["pressure"]}, kernel=kernel)["pressure"][0])
        return float(line_probe(np.zeros((1, self.cfg["dim"])), fields["x"], fields["volume"], fields["h"],
                                {"pressure": fields["pressure"]}, kernel=kernel)["pressure"][0])

    def measure(self, index: int, t: float, fields: Fields) -> dict[str, Any]:
        p = fields["pressure"]
        k = int(np.argmax(p))
        centre = self.centre_pressure(fields)
        ref = self.reference_solution().at(t)
        row = {"p_max": float(p[k]), "r_p_max": float(np.linalg.norm(fields["x"][k])), "p_center": float(centre),
               "p_center_reference": float(ref.p[0]), "p_max_reference": float(ref.p.max())}
        row.update(self.errors(t, fields))
        row["r_cavity"] = self.cavity_radius(fields)
        row["r_cavity_reference"] = float(ref.r_cavity)
        return row

    def cavity_radius(self, fields: Fields) -> float:
        """Outer radius [m] of the cavitated core: the largest radius r such that every radial bin inside
        it holds liquid below rho(p_cut) on average (0 if the innermost occupied bin is intact).  Bins
        without a particle (the centre of a lattice with no particle at the origin) are passed over."""
        r = self.radial(fields)["r"]
        bins = np.linspace(0.0, COMPARED * self.radius, self._bins() + 1)
        k = np.digitize(r, bins) - 1
        rho_c = self.eos.cut_off_density()
        out = 0.0
        for b in range(len(bins) - 1):
            sel = k == b
            if sel.sum() == 0:
                continue
            if fields["mass"][sel].sum() / fields["volume"][sel].sum() >= rho_c * (1 - 1e-4):
                break
            out = bins[b + 1]
        return float(out)

    def views(self, spacing):
        hi = max(self.cfg["implosion"]["pressure"], 1e9)
        lim = 1.3 * self.radius
        if self.cfg["dim"] == 2:
            plane = {"plot2d": {"field": "pressure", "value_range": (-0.05e9, hi), "extent": (-lim, lim, -lim, lim)}}
        else:
            v_hi = max(abs(self.cfg["implosion"]["expansion_velocity"]), 500.0)
            plane = {"slice": {"slab": (-0.6 * spacing, 0.6 * spacing), "p_range": (-0.05e9, hi),
                               "v_range": (0.0, v_hi), "extent": (-lim, lim, -lim, lim)}}
        return {**plane, "radial_profile": {"reference": self.reference}}

    def finish(self, t, fields, rows):
        ref = self.reference_solution()
        t_ref, p_ref = ref.focus()
        times = np.array([r["time"] for r in rows])
        pc = np.array([r["p_center"] for r in rows])
        k = int(np.nanargmax(pc)) if np.isfinite(pc).any() else 0
        t_sph = peak_time(times, pc, k)
        return {"focus": {"time": t_sph, "p_center": float(pc[k]), "time_reference": t_ref,
                          "p_center_reference": p_ref, "time_rel_err": abs(t_sph - t_ref) / t_ref if t_ref else None},
                "errors": {"l1_pressure_max": max((r["l1_pressure"] for r in rows[1:]), default=None),
                           "isotropy_max": max((r["isotropy"] for r in rows[1:]), default=None)},
                "reference": {"geometry": ref.geometry, "cells": ref.cells, "steps": ref.steps}}


def peak_time(t: np.ndarray, y: np.ndarray, k: int) -> float:
    """Time of the maximum of y(t): the parabola through the largest sample and its two neighbours."""
    if 0 < k < len(t) - 1:
        t0, t1, t2 = t[k - 1: k + 2]
        y0, y1, y2 = y[k - 1: k + 2]
        den = (t0 - t1) * (t0 - t2) * (t1 - t2)
        a = (t2 * (y1 - y0) + t1 * (y0 - y2) + t0 * (y2 - y1)) / den
        b = (t2 * t2 * (y0 - y1) + t1 * t1 * (y2 - y0) + t0 * t0 * (y1 - y2)) / den
        if a < 0:
            return float(-b / (2 * a))
    return float(t[k])
