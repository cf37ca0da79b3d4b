"""The pair flux of the SPH-ALE scheme is antisymmetric bitwise: F_ji = -F_ij; coincident particles.

Two particles of equal volume and smoothing length, with random states, gradients and transport
velocities (strong and weak jumps, cavitated sides): the mass and momentum rates of the two are
exact negatives of each other, so the sums conserve mass and momentum to their own round-off.  This
holds for every Riemann solver and both orders; a change of the flux pass that evaluates the two
sides of a pair differently (e.g. reconstructions in a different order under fast-math) fails here.
"""

import numpy as np
import pytest
from conftest import use_backend

from laserdrop.config import schema
from laserdrop.config.schema import RIEMANN_SOLVERS
from laserdrop.sph import kernels
from laserdrop.sph.eos import Tait
from laserdrop.sph.eos_funcs import TaitFuncs
from laserdrop.sph.neighbors import NeighborList
from laserdrop.sph.particles import ParticleSet
from laserdrop.sph.scheme import SPHALE
from laserdrop.sph.transport import Transport

TRIALS = 60
TIN = Tait.from_config(schema.defaults(schema.SCHEMA)["eos"])  # the default liquid


@pytest.mark.parametrize("arch", ["cpu", "vulkan"])
@pytest.mark.parametrize("order", ["muscl", "godunov"])
@pytest.mark.parametrize("riemann", RIEMANN_SOLVERS)
def test_pair_flux_is_antisymmetric_bitwise(arch, order, riemann):
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = TIN
    ps = ParticleSet(3, 2)
    nl = NeighborList(3, 2, 8)
    scheme = SPHALE(ps, TaitFuncs(eos), kernels.make("cubic_spline", 3), nl, riemann, "van_albada", order)
    rng = np.random.default_rng(7)
    dx, h = 1e-6, 1.3e-6
    p_cut = eos.p_floor
    for trial in range(TRIALS):
        x = np.zeros((2, 3))
        x[1] = rng.normal(size=3) * 0.6 * h
        p = rng.choice([0.0, 1e8, 5e9, 1.25e11, p_cut], size=2) * rng.uniform(0.5, 1.0, size=2)
        rho = eos.density(np.maximum(p, p_cut)) * rng.choice([1.0, 0.999], size=2)  # 0.999: below the cut-off
        u = rng.normal(size=(2, 3)) * rng.choice([1.0, 100.0, 2000.0])
        ps.set_state(x, np.full(2, dx**3), rho, u, np.full(2, h))
        scheme.primitives()
        ps.grad_p.from_numpy(rng.normal(size=(2, 3)) * 1e9 / dx)
        ps.grad_u.from_numpy(rng.normal(size=(2, 3, 3)) * 100.0 / dx)
        ps.u0.from_numpy(u + rng.normal(size=(2, 3)) * 10.0)
        ps.p_half.from_numpy(ps.p.to_numpy() * rng.uniform(0.9, 1.1, size=2))
        ps.rho_half.from_numpy(ps.rho.to_numpy() * rng.uniform(0.99, 1.01, size=2))
        ps.u_half.from_numpy(u * rng.uniform(0.9, 1.1, size=(2, 3)))
        nl.build(ps.x, ps.support, 2)
        assert nl.count.to_numpy().tolist() == [1, 1], f"trial {trial}: the two particles are not neighbours"
        scheme.fluxes()
        dm, dmom = ps.dm.to_numpy(), ps.dmom.to_numpy()
        assert dm[0] == -dm[1], f"trial {trial}: dm {dm}"
        assert np.array_equal(dmom[0], -dmom[1]), f"trial {trial}: dmom {dmom}"
        assert np.any(dmom != 0.0)


@pytest.mark.parametrize("arch", ["cpu", "vulkan"])
def test_coincident_particles_give_finite_rates(arch):
    """Two particles on one position (an f32 tube's disordered free end did this: 0 / 0 in the kernel
    gradient made the run stop with NaN) interact with nothing; the rest stays finite and conserved."""
    use_backend(arch, "f64" if arch == "cpu" else "f32")
    eos = TIN
    funcs = TaitFuncs(eos)
    ps = ParticleSet(3, 3)
    nl = NeighborList(3, 3, 8)
    transport = Transport(ps, funcs, nl, 1.0, 1.0, "normalised", True)
    scheme = SPHALE(ps, funcs, kernels.make("cubic_spline", 3), nl, "adaptive", "van_albada", "muscl", transport)
    dx, h = 1e-6, 1.3e-6
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.7 * h, 0.2 * h, 0.0]])
    rho = eos.density(np.array([1e9, 1e9, 0.0]))
    u = np.array([[10.0, 0.0, 0.0], [10.0, 0.0, 0.0], [-5.0, 3.0, 0.0]])
    ps.set_state(x, np.full(3, dx**3), rho, u, np.full(3, h))
    scheme.primitives()
    scheme.rhs(1e-12)
    dm, dmom, dw = ps.dm.to_numpy(), ps.dmom.to_numpy(), ps.dw.to_numpy()
    assert nl.count.to_numpy().tolist() == [2, 2, 2]
    for name, v in (("dm", dm), ("dmom", dmom), ("dw", dw), ("u0", ps.u0.to_numpy()),
                    ("grad_p", ps.grad_p.to_numpy())):
        assert np.all(np.isfinite(v)), f"{name} = {v}"
    assert dm[0] == dm[1] and np.array_equal(dmom[0], dmom[1])  # each sees particle 2 alike, the other not
    assert dm[2] != 0.0
    assert abs(dm.sum()) <= 1e-12 * np.abs(dm).max()
    assert np.abs(dmom.sum(axis=0)).max() <= 1e-12 * np.abs(dmom).max()
