"""The acoustic sphere: Bessel zeros, the radial limit against d'Alembert, mode convergence, symmetry,
the velocity."""

from __future__ import annotations

import math

import numpy as np
from scipy.special import spherical_jn

from laserdrop.reference import acoustic_sphere as ac
from laserdrop.reference.acoustic_sphere import AcousticSphere, radial_exact

R, C, RHO, P, D = 25e-6, 2000.0, 7300.0, 1e8, 5e-6


def _bump(r):
    """A smooth radial load in the outer 5 um: P sin^4 (pi (r - R + d) / d)."""
    return np.where((r > R - D) & (r < R), P * np.sin(np.pi * (r - (R - D)) / D) ** 4, 0.0)


def _shell(r):
    return np.where((r > R - D) & (r < R), P, 0.0)


def test_zeros_of_the_spherical_bessel_functions():
    z = ac.spherical_bessel_zeros(40.0)
    np.testing.assert_allclose(z[0], math.pi * np.arange(1, 13), rtol=1e-15)
    np.testing.assert_allclose(z[1][:3], [4.493409457909064, 7.725251836937707, 10.904121659428899], rtol=1e-13)
    np.testing.assert_allclose(z[2][:2], [5.763459196894550, 9.095011330476355], rtol=1e-13)
    grid = np.linspace(0.5, 40.0, 40_001)
    for l, al in enumerate(z):
        assert np.all(al <= 40.0) and np.all(np.diff(al) > math.pi * (1.0 - 1e-12))
        assert np.abs(spherical_jn(l, al)).max() < 1e-14
        if l % 4 == 1 or l == len(z) - 1:  # no zero missed: as many sign changes on a fine grid
            f = spherical_jn(l, grid)
            assert np.count_nonzero(np.sign(f[1:]) != np.sign(f[:-1])) == al.size, l
    assert len(z) == 34 and ac.spherical_bessel_zeros(40.0, l_max=3)[-1].size == z[3].size


def test_uniform_load_is_radial_only():
    """A load the same in every direction projects on l = 0 alone: exactly with the shell's closed-form
    angular integral, to round-off with the general quadrature."""
    s = AcousticSphere.shell(R, C, RHO, P, D, z_min=-R, alpha_max=40.0)
    assert np.all(s.coef[s.l > 0] == 0.0) and np.abs(s.coef[s.l == 0]).max() > 0.1 * P
    g = AcousticSphere.general(R, C, RHO, lambda r, mu: _shell(r) + 0.0 * mu, alpha_max=40.0, r_breaks=[R - D])
    assert np.abs(g.coef[g.l > 0]).max() < 1e-12 * P
    np.testing.assert_allclose(g.coef[g.l == 0], s.coef[s.l == 0], rtol=1e-10)


def test_radial_modes_match_dalembert():
    """r p solves the 1D wave equation on [0, R] with r p = 0 at both ends (images about 0 and R).  A
    smooth load converges fast (2e-5, 6e-7, 3e-8 P with 127, 254, 509 modes); the uniform shell's
    jumps make the series converge as 1/N off the moving jumps (3e-3 P with 1018 modes)."""
    r = np.linspace(0.5e-6, 24.5e-6, 49)
    smooth = AcousticSphere.general(R, C, RHO, lambda r, mu: _bump(r) + 0.0 * mu, alpha_max=1600.0,
                                    r_breaks=[R - D], l_max=0)
    assert smooth.modes == 509
    for t in (0.0, 3.1e-9, 7.7e-9, 16.2e-9, 31.0e-9):
        np.testing.assert_allclose(smooth.pressure(r, 0.4, t), radial_exact(r, t, _bump, R, C), rtol=0, atol=1e-7 * P)
    shell = AcousticSphere.shell(R, C, RHO, P, D, z_min=-R, alpha_max=3200.0, l_max=0)
    t = 4.3e-9  # jumps at r + c0 t = 20, 25 um and the image 30 um of 20 um about R: r = 11.4, 16.4, 21.4 um
    far = np.all(np.abs(r[:, None] - np.array([11.4e-6, 16.4e-6, 21.4e-6])) > 2e-6, axis=1)
    err = shell.pressure(r[far], 1.0, t) - radial_exact(r[far], t, _shell, R, C)
    assert np.abs(err).max() < 3e-3 * P


def test_convergence_with_the_number_of_modes():
    """The upper hemispherical shell (4 um deep): the share of int p0^2 dV the modes miss (Bessel's
    inequality, equality in the limit) falls as 1/alpha_max (the jumps), below 10 % at alpha_max =
    12 R / d; smoothed (sigma = 4 um), the on-axis pressure at the focus has converged to 1e-8 P by
    alpha_max = 6 R / sigma (37.5)."""
    d = 4e-6
    exact = P * P * 2.0 / 3.0 * math.pi * (R**3 - (R - d) ** 3)
    missing = []
    for am in (3.0 * R / d, 6.0 * R / d, 12.0 * R / d):
        s = AcousticSphere.shell(R, C, RHO, P, d, alpha_max=am)
        captured = float(np.sum(s.coef**2 * ac._norm(s.l, s.alpha, R))) * 2.0 * math.pi
        missing.append(1.0 - captured / exact)
    assert 0.0 < missing[2] < missing[1] < missing[0] and missing[2] < 0.1
    assert 1.7 < missing[1] / missing[2] < 2.3  # ~ 1 / alpha_max
    z = np.linspace(-R, R, 11)
    p = [AcousticSphere.shell(R, C, RHO, P, d, smooth=4e-6, alpha_max=am).on_axis(z, 9e-9)
         for am in (20.0, 37.5, 55.0)]
    assert np.abs(p[2]).max() > 0.1 * P
    assert np.abs(p[1] - p[2]).max() < 1e-8 * P < 1e-4 * np.abs(p[0] - p[2]).max()


def test_mirror_and_linearity():
    """The lower hemisphere's load is the upper one's mirror image: its pressure at theta is the upper's
    at pi - theta; the two together are the uniform load (radial only)."""
    up = AcousticSphere.shell(R, C, RHO, P, D, alpha_max=40.0)
    low = AcousticSphere.general(R, C, RHO, lambda r, mu: np.where(mu < 0.0, _shell(r), 0.0), alpha_max=40.0,
                                 r_breaks=[R - D], mu_breaks=[0.0])
    whole = AcousticSphere.shell(R, C, RHO, P, D, z_min=-R, alpha_max=40.0, l_max=0)
    assert np.all(up.coef[(up.l % 2 == 0) & (up.l > 0)] == 0.0)  # even l > 0: int_0^1 P_l = 0
    r = np.array([2e-6, 9e-6, 17e-6, 23e-6])
    th = np.array([0.0, 0.7, 1.9, math.pi])
    for t in (0.0, 5e-9, 12e-9):
        a, b = up.pressure(r, th, t), low.pressure(r, math.pi - th, t)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * P)
        np.testing.assert_allclose(a + low.pressure(r, th, t), whole.pressure(r, th, t), rtol=0, atol=1e-9 * P)
    np.testing.assert_allclose(up.on_axis(-r, 5e-9), up.pressure(r, math.pi, 5e-9), rtol=0, atol=1e-9 * P)


def test_kink_in_the_shell_and_the_general_load_agree():
    """z_min inside the shell's radial range: the shell's split quadrature (exact angular integral) and
    the general one (whose panels cannot follow the jump along r cos theta = z_min: it converges as
    1.5e-3, 3e-4, 1.4e-5 with 400, 1600, 6400 points) agree."""
    zm = 22e-6
    s = AcousticSphere.shell(R, C, RHO, P, D, z_min=zm, alpha_max=30.0)

    def load(r, mu):
        return np.where(r * mu > zm, _shell(r), 0.0)

    g = AcousticSphere.general(R, C, RHO, load, alpha_max=30.0, r_breaks=[R - D, zm], points=1600)
    np.testing.assert_allclose(g.coef, s.coef, rtol=0, atol=1e-3 * np.abs(s.coef).max())  # measured 3e-4


def test_velocity_is_the_pressure_gradient():
    """rho0 du/dt = -grad p (centred differences) and zero velocity at t = 0."""
    s = AcousticSphere.shell(R, C, RHO, P, 3e-6, smooth=3e-6)
    r, th, t = np.array([6e-6, 14e-6, 20e-6]), np.array([0.3, 1.2, 2.5]), 6e-9
    ur0, ut0 = s.velocity(r, th, 0.0)
    assert np.all(ur0 == 0.0) and np.all(ut0 == 0.0)
    dt, dr, dth = 1e-12, 1e-9, 1e-4
    ur1, ut1 = s.velocity(r, th, t + dt)
    ur2, ut2 = s.velocity(r, th, t - dt)
    dp_dr = (s.pressure(r + dr, th, t) - s.pressure(r - dr, th, t)) / (2 * dr)
    dp_dth = (s.pressure(r, th + dth, t) - s.pressure(r, th - dth, t)) / (2 * dth * r)
    scale = np.abs(dp_dr).max() / RHO
    np.testing.assert_allclose(RHO * (ur1 - ur2) / (2 * dt), -dp_dr, rtol=0, atol=1e-4 * scale * RHO)
    np.testing.assert_allclose(RHO * (ut1 - ut2) / (2 * dt), -dp_dth, rtol=0, atol=1e-4 * scale * RHO)
    z = np.array([-10e-6, 10e-6])
    axial = [-s.velocity(10e-6, math.pi, t)[0], s.velocity(10e-6, 0.0, t)[0]]  # u_z = u_r cos(theta)
    np.testing.assert_allclose(s.on_axis_velocity(z, t), axial)
