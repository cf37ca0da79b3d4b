"""Error norms and observed convergence orders; conservation totals."""

from __future__ import annotations

import numpy as np
import pytest

from laserdrop.analysis import conservation, norms


def test_conservation():
    m = np.array([1.0, 2.0, 3.0])
    u = np.array([[1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, 0.0]])
    c = conservation.totals(m, u)
    assert c["mass"] == 6.0
    np.testing.assert_allclose(c["momentum"], [1.0, -4.0, 0.0])
    assert c["kinetic_energy"] == pytest.approx(0.5 * (1.0 + 2.0 * 4.0))
    assert c["momentum_scale"] == pytest.approx(1.0 + 4.0)


def test_l1_error_and_order():
    x = np.linspace(0.0, 1.0, 11)
    e = np.ones(11)
    v = e.copy()
    v[3] = 1.5
    assert norms.l1_error(x, v, e) == pytest.approx(0.5 / 11.0)
    assert norms.l1_error(x, v, e, x > 0.5) == 0.0
    assert norms.l1_error(x, v, e, lambda xx: xx < 0.5) == pytest.approx(0.5 / 5.0)
    with pytest.raises(ValueError):
        norms.l1_error(x, v, np.zeros(11))
    ns = np.array([50, 100, 200, 400])
    assert norms.observed_order(ns, 3.0 * ns**-2.0) == pytest.approx(2.0)
    noisy = 0.7 * ns**-1.0 * (1 + 0.01 * np.array([1, -1, 1, -1]))
    assert norms.observed_order(ns, noisy) == pytest.approx(1.0, abs=0.02)
    assert norms.observed_order(ns, 1e-3 * ns**0.5) == pytest.approx(-0.5)  # diverging: negative



def test_relative_l1():
    assert norms.relative_l1([1.0, 3.0], [1.0, 2.0]) == pytest.approx(1.0 / 3.0)
    assert norms.relative_l1([1.0, 3.0], [1.0, 2.0], scale=10.0) == pytest.approx(0.05)  # mean |v - e| / scale
