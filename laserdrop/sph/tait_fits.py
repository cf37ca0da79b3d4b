"""Fitted Tait wave curves for the ``adaptive`` Riemann solver (numpy, evaluated at compile time).

For a Tait liquid, p + B = P_K (rho / rho_K)^n and c^2 = n (p + B) / rho, the wave curves through
a state K are one curve scaled by that state.  With xi = c / c_K (star sound speed over the sound
speed of K), y = xi - 1, a = 2 / (n - 1), A = xi^(2 + a) - 1 = (p - p_K) / (p_K + B) and
B' = 1 - xi^(-a) = 1 - rho_K / rho (Toro 2009, ch. 4, written for the barotropic Tait liquid as in
Ivings, Causon & Toro 1998):

    rarefaction (y <= 0):  f_K = c_K a y                     (exact: u +- 2 c / (n - 1) invariants)
    shock       (y >  0):  f_K = c_K sqrt(A B' / n) = c_K y R(y)          (Rankine-Hugoniot)
                           df_K/dc = T(y),  mass flux Q_K = rho_K c_K Phi(y),  Phi = sqrt(A / (n B'))
    both:                  (p - p_K) / (p_K + B) = n y W(xi),  W = A / (n y)

f_K is the velocity jump across the wave of side K.  R, T, W -> a and Phi -> 1 as y -> 0 (the
acoustic limit).  The solver needs them at every particle pair, where pow/log/exp would stop LLVM
from vectorising the loop (an order of magnitude per flux pass on cpu), so each is replaced by a fit
made here once per exponent n:

    R = a + y^2 / Q(y),  T = a + y^2 (3 Q - y Q') / Q^2,  Q cubic     (shock_fit; rational: the
                                                          shock - rarefaction difference y^3 / Q)
    Phi = 1 + y (m0 + m1 y + m2 y^2)                                   (mass_flux_fit)
    W = sum_k w_k u^k,  u = sqrt(xi) - 1,  degree 6                    (pressure_fit)
    deep rarefactions, xi < XI_DEEP:  (p + B) / (p_K + B) = xi^(2 + a) = s^4 H(s),  s = sqrt(xi),
    H = s^(2 a) = sum_k h_k (s - s_c)^k,  degree 6                     (rarefaction_fit)

Ranges: shocks y in [0, 7] (xi = 8 is (p + B) / (p_K + B) = 8^(2 + a) = 125, 510 GPa from 0 Pa for
tin); W for xi in [0.1, 8] (xi = 0.1 is 0.5% of p_K + B, below any cut-off in use: the star
pressure is clipped there anyway).  Outside them the fits extrapolate smoothly (less accurate).
Relative errors for n = 7.15 (:func:`max_fit_error`): R 4e-5, T 4e-4, Phi 4e-4, W 6e-5, H 1.3e-6.

Why H: W carries the relative error of p - p_K, so where p + B is a small part of p_K + B (a deep
rarefaction, as from the 125 GPa laser layer to near 0 Pa) it becomes ~1e-5 / xi^(2 + a) of p + B,
1-2 MPa from 100 GPa, while p* is of the tens of MPa there: random pairs found p* 20% off.  H is
fitted for the relative error of p + B itself on xi in [XI_MIN, XI_DEEP] (s^(2 a) is smooth and
away from its branch point at 0 there); an exact pow in the pair loop instead makes the flux pass
slower on cpu (LLVM does not vectorise a loop that calls libm).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numpy.polynomial import chebyshev as cheb
from numpy.polynomial import polynomial as poly

XI_MIN = 0.1
XI_DEEP = 0.7
XI_MAX = 8.0
Y_MAX = XI_MAX - 1.0


def exact_functions(xi, n: float) -> dict[str, np.ndarray]:
    """R, T, W, Phi of the module docstring at xi (numpy float64, xi != 1)."""
    xi = np.asarray(xi, dtype=np.float64)
    a = 2.0 / (n - 1.0)
    lx = np.log(xi)
    A, Bp = np.expm1((2.0 + a) * lx), -np.expm1(-a * lx)  # no cancellation near xi = 1
    f = np.sqrt(np.maximum(A * Bp, 0.0) / n)
    dA = (2.0 + a) * xi ** (1.0 + a)
    dB = a * xi ** (-a - 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return {"R": f / (xi - 1.0), "T": (dA * Bp + A * dB) / (2.0 * n * f), "W": A / (n * (xi - 1.0)),
                "Phi": np.sqrt(A / (n * Bp))}


@cache
def shock_fit(n: float, degree: int = 3, iterations: int = 30) -> tuple[float, ...]:
    """Coefficients (low to high) of Q(y) in R = a + y^2 / Q(y) for y in [0, Y_MAX].

    Least squares on y^2 / (R - a), reweighted towards the largest relative error of R and T / 10.
    """
    a = 2.0 / (n - 1.0)
    y = np.linspace(5e-4, Y_MAX, 6000)
    ref = exact_functions(1.0 + y, n)
    target = y ** 2 / (ref["R"] - a)
    w = np.ones_like(y)
    v = np.vander(y, degree + 1, increasing=True)
    for _ in range(iterations):
        c = np.linalg.lstsq(v * w[:, None], target * w, rcond=None)[0]
        r, t = shock_eval(tuple(c), y, n)
        err = np.maximum(np.abs(r / ref["R"] - 1.0), 0.1 * np.abs(t / ref["T"] - 1.0))
        w *= 1.0 + err / err.max()
    return tuple(float(x) for x in c)


def shock_eval(coef: tuple, y, n: float) -> tuple[np.ndarray, np.ndarray]:
    """(R, T) of the rational shock fit at y (clamped at 0: the rarefaction values a, a)."""
    a = 2.0 / (n - 1.0)
    y = np.maximum(np.asarray(y, dtype=np.float64), 0.0)
    q = poly.polyval(y, coef)
    dq = poly.polyval(y, poly.polyder(coef))
    e = y ** 2 / q
    return a + e, a + e * (3.0 - y * dq / q)


@cache
def mass_flux_fit(n: float, degree: int = 2) -> tuple[float, ...]:
    """Coefficients m_k of Phi = 1 + y sum_k m_k y^k on [0, Y_MAX] (least squares, relative error)."""
    y = np.linspace(5e-4, Y_MAX, 6000)
    phi = exact_functions(1.0 + y, n)["Phi"]
    v = np.vander(y, degree + 1, increasing=True) * (y / phi)[:, None]
    return tuple(float(x) for x in np.linalg.lstsq(v, (phi - 1.0) / phi, rcond=None)[0])


@cache
def pressure_fit(n: float, degree: int = 5, nodes: int = 400) -> tuple[float, ...]:
    """Coefficients w_k (low to high) of W = sum_k w_k u^k, u = sqrt(xi) - 1, xi in [XI_MIN, XI_MAX].

    Written as W = a + u g(u) with g a Chebyshev fit of the given degree, so that W = a exactly
    at xi = 1 (the acoustic limit); returned as monomials in u (degree + 1).
    """
    a = 2.0 / (n - 1.0)
    lo, hi = np.sqrt(XI_MIN), np.sqrt(XI_MAX)
    t = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)  # Chebyshev nodes, never eta = 1 exactly
    eta = 0.5 * (hi + lo) + 0.5 * (hi - lo) * t
    eta = eta[np.abs(eta - 1.0) > 1e-4]
    g = (exact_functions(eta ** 2, n)["W"] - a) / (eta - 1.0)
    series = cheb.Chebyshev.fit(eta, g, degree, domain=[lo, hi])
    coef = series.convert(kind=np.polynomial.Polynomial, domain=[lo, hi], window=[lo - 1.0, hi - 1.0]).coef
    return (float(a),) + tuple(float(c) for c in coef)


@cache
def rarefaction_fit(n: float, degree: int = 6, nodes: int = 400) -> tuple[float, tuple[float, ...]]:
    """(s_c, h_k) of H(s) = s^(2 a) = sum_k h_k (s - s_c)^k for s = sqrt(xi), xi in [XI_MIN, XI_DEEP]:
    a Chebyshev least-squares fit weighted for relative error, centred at the interval's middle s_c."""
    a = 2.0 / (n - 1.0)
    lo, hi = np.sqrt(XI_MIN), np.sqrt(XI_DEEP)
    centre = 0.5 * (hi + lo)
    t = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    s = centre + 0.5 * (hi - lo) * t
    series = cheb.Chebyshev.fit(s, s ** (2.0 * a), degree, domain=[lo, hi], w=s ** (-2.0 * a))
    coef = series.convert(kind=np.polynomial.Polynomial, domain=[lo, hi], window=[lo - centre, hi - centre]).coef
    return float(centre), tuple(float(c) for c in coef)


def max_fit_error(n: float) -> dict[str, float]:
    """Largest relative error of each fit over its range (dense sampling)."""
    y = np.linspace(1e-3, Y_MAX, 5001)
    ref = exact_functions(1.0 + y, n)
    r, t = shock_eval(shock_fit(n), y, n)
    phi = 1.0 + y * poly.polyval(y, mass_flux_fit(n))
    xi = np.linspace(XI_MIN, XI_MAX, 5001)
    xi = xi[np.abs(xi - 1.0) > 1e-3]
    w = poly.polyval(np.sqrt(xi) - 1.0, pressure_fit(n))
    s = np.sqrt(np.linspace(XI_MIN, XI_DEEP, 5001))
    centre, hc = rarefaction_fit(n)
    h_err = float(np.max(np.abs(poly.polyval(s - centre, hc) / s ** (4.0 / (n - 1.0)) - 1.0)))
    return {"H": h_err, "R": float(np.max(np.abs(r / ref["R"] - 1.0))), "T": float(np.max(np.abs(t / ref["T"] - 1.0))),
            "Phi": float(np.max(np.abs(phi / ref["Phi"] - 1.0))),
            "W": float(np.max(np.abs(w / exact_functions(xi, n)["W"] - 1.0)))}
