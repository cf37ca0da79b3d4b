"""The numpy kernels of post-processing (laserdrop.analysis.kernels_np) are the solver's kernels:
the same values and derivatives as laserdrop.sph.kernels, unit integral, support 2h."""

from __future__ import annotations

import math

import numpy as np
import pytest

from laserdrop.analysis import kernels_np

CASES = [(k, d) for k in kernels_np.KERNELS for d in (1, 2, 3)]


@pytest.mark.parametrize("kernel, dim", CASES)
def test_same_values_as_the_solver_kernels(kernel, dim):
    from laserdrop.sph import kernels  # imports Taichi: only this test needs it

    ref = kernels.make(kernel, dim)
    h = np.array([0.7e-6, 1.3e-6, 2.9e-6])
    r = np.linspace(0.0, 6e-6, 301)[:, None]
    np.testing.assert_allclose(kernels_np.w(r, h, kernel, dim), ref.w_np(r, h), rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(kernels_np.dw(r, h, kernel, dim), ref.dw_np(r, h), rtol=1e-12,
                               atol=1e-14 * abs(ref.dw_np(0.6e-6, 0.7e-6)))
    assert kernels_np.SUPPORT == kernels.SUPPORT


@pytest.mark.parametrize("kernel, dim", CASES)
def test_unit_integral_and_support(kernel, dim):
    h = 1.7
    r = np.linspace(0.0, 2.0 * h, 200_001)
    shell = {1: 2.0, 2: 2.0 * math.pi * r, 3: 4.0 * math.pi * r * r}[dim]
    y = kernels_np.w(r, h, kernel, dim) * shell
    assert float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(r))) == pytest.approx(1.0, rel=1e-8)  # trapezoids
    assert kernels_np.w(2.0 * h, h, kernel, dim) == 0.0 and kernels_np.dw(2.5 * h, h, kernel, dim) == 0.0
    assert np.all(kernels_np.dw(r, h, kernel, dim) <= 0.0)
    fd = (kernels_np.w(r[1:-1] + 1e-6, h, kernel, dim) - kernels_np.w(r[1:-1] - 1e-6, h, kernel, dim)) / 2e-6
    np.testing.assert_allclose(kernels_np.dw(r[1:-1], h, kernel, dim), fd, atol=1e-6)


def test_unknown_kernel_and_dimension():
    with pytest.raises(KeyError, match="unknown kernel 'gaussian'"):
        kernels_np.w(1.0, 1.0, "gaussian")
    with pytest.raises(ValueError, match="dim=4"):
        kernels_np.w(1.0, 1.0, "wendland_c2", 4)
