"""Exact solutions used as test oracles, written independently of ``wosmanip.green``.

Convention (as in wosmanip): -Δu + c·u = f, μ = √c, ν = n/2 - 1. Every Bessel function is used in
its exponentially scaled form (``ive``, ``kve``) so that the oracles stay finite for large μr.
``tests/walk/test_estimators_exact.py`` checks each oracle against its PDE and boundary values
(finite differences), so that a failing estimator test points at the engine, not at the oracle.
"""

from __future__ import annotations

import numpy as np
from scipy import special


def sphere_area(n: int) -> float:
    """ω_n = 2 π^{n/2} / Γ(n/2)."""
    return float(2.0 * np.pi ** (n / 2) / special.gamma(n / 2))


# --------------------------------------------------------------------------- Laplace (c = 0)
def phi(r, n):
    """Free-space Laplace Green's function: -ln r/(2π) in 2-D, r^{2-n}/((n-2)ω_n) for n ≥ 3."""
    r = np.asarray(r, float)
    if n == 2:
        return -np.log(r) / (2 * np.pi)
    return r ** (2 - n) / ((n - 2) * sphere_area(n))


def dphi(r, n):
    """dΦ/dr = -r^{1-n}/ω_n (every n ≥ 2)."""
    return -(np.asarray(r, float) ** (1 - n)) / sphere_area(n)


def kelvin_green(x, z, center, radius):
    """Green's function G(x, z) of the fixed ball B(center, radius) at c = 0 (Kelvin image).

    G(x, z) = Φ(|x - z|) - (R/|z - x_c|)^{n-2} Φ(|x - z*|), z* = x_c + R²(z - x_c)/|z - x_c|²;
    in 2-D G = (1/2π)[ln(1/|x - z|) - ln(R/(|z - x_c| |x - z*|))]. For z = x_c it is the centred
    Green's function. x has shape (..., n); z, center shape (n,).
    """
    x = np.asarray(x, float)
    z = np.asarray(z, float)
    xc = np.asarray(center, float)
    n = z.shape[0]
    dz = z - xc
    rz = float(np.linalg.norm(dz))
    rx = np.linalg.norm(x - z, axis=-1)
    if rz == 0.0:
        return phi(rx, n) - phi(radius, n)
    zs = xc + radius**2 * dz / rz**2
    rs = np.linalg.norm(x - zs, axis=-1)
    if n == 2:
        return (np.log(1 / rx) - np.log(radius / (rz * rs))) / (2 * np.pi)
    return phi(rx, n) - (radius / rz) ** (n - 2) * phi(rs, n)


def kelvin_green_grad(x, z, center, radius):
    """∇_x of ``kelvin_green``, shape (..., n)."""
    x = np.asarray(x, float)
    z = np.asarray(z, float)
    xc = np.asarray(center, float)
    n = z.shape[0]
    dz = z - xc
    rz = float(np.linalg.norm(dz))
    dx = x - z
    rx = np.linalg.norm(dx, axis=-1)[..., None]
    grad = dphi(rx, n) * dx / rx
    if rz == 0.0:
        return grad
    zs = xc + radius**2 * dz / rz**2
    ds = x - zs
    rs = np.linalg.norm(ds, axis=-1)[..., None]
    factor = 1.0 if n == 2 else (radius / rz) ** (n - 2)
    return grad - factor * dphi(rs, n) * ds / rs


def kelvin_boundary_flux(z, center, radius, n):
    """max over the sphere of |∂_n G(·, z)| (the Poisson kernel's maximum), for bias bounds."""
    rz = float(np.linalg.norm(np.asarray(z, float) - np.asarray(center, float)))
    return (radius + rz) / (sphere_area(n) * radius * (radius - rz) ** (n - 1))


# --------------------------------------------------------------------------- screened radial
def _fi(r, n, mu):
    """r^{-ν} I_ν(μr) e^{-μr} (scaled)."""
    nu = n / 2 - 1
    return np.asarray(r, float) ** (-nu) * special.ive(nu, mu * np.asarray(r, float))


def _fk(r, n, mu):
    """r^{-ν} K_ν(μr) e^{+μr} (scaled)."""
    nu = n / 2 - 1
    return np.asarray(r, float) ** (-nu) * special.kve(nu, mu * np.asarray(r, float))


def green_centered(r, radius, n, c):
    """Green's function of the ball B(0, R) with pole at the centre, as a function of r = |x|."""
    r = np.asarray(r, float)
    if c == 0.0:
        return phi(r, n) - phi(radius, n)
    mu, nu = np.sqrt(c), n / 2 - 1
    k_r = special.kve(nu, mu * r) * np.exp(-mu * r)
    corr = (
        special.ive(nu, mu * r)
        * special.kve(nu, mu * radius)
        / special.ive(nu, mu * radius)
        * np.exp(mu * r - 2 * mu * radius)
    )
    return (2 * np.pi) ** (-n / 2) * mu**nu * r ** (-nu) * (k_r - corr)


def green_centered_dr(r, radius, n, c):
    """d/dr of ``green_centered``.

    G' = -(2π)^{-n/2} μ^{ν+1} r^{-ν}[K_{ν+1}(μr) + I_{ν+1}(μr)K_ν(μR)/I_ν(μR)].
    """
    r = np.asarray(r, float)
    if c == 0.0:
        return dphi(r, n)
    mu, nu = np.sqrt(c), n / 2 - 1
    k1 = special.kve(nu + 1, mu * r) * np.exp(-mu * r)
    corr = (
        special.ive(nu + 1, mu * r)
        * special.kve(nu, mu * radius)
        / special.ive(nu, mu * radius)
        * np.exp(mu * r - 2 * mu * radius)
    )
    return -((2 * np.pi) ** (-n / 2)) * mu ** (nu + 1) * r ** (-nu) * (k1 + corr)


def annulus(r, rho, radius, n, c):
    """(u, du/dr) of -Δu + cu = 0 for ρ < r < R, u(ρ) = 1, u(R) = 0 (radial)."""
    r = np.asarray(r, float)
    if c == 0.0:
        if n == 2:
            den = np.log(radius / rho)
            return np.log(radius / r) / den, -1.0 / (r * den)
        p = 2 - n
        den = rho**p - radius**p
        return (r**p - radius**p) / den, p * r ** (p - 1) / den
    mu, nu = np.sqrt(c), n / 2 - 1

    # N(s) = (sR)^{-ν}[I_ν(μs)K_ν(μR) - K_ν(μs)I_ν(μR)], all with e^{±μ(...)} factored exactly.
    def num(s):
        return _fi(s, n, mu) * _fk(radius, n, mu) * np.exp(mu * (s - radius)) - _fk(s, n, mu) * _fi(
            radius, n, mu
        ) * np.exp(mu * (radius - s))

    def dnum(s):
        s = np.asarray(s, float)
        a = special.ive(nu + 1, mu * s) * _fk(radius, n, mu) * np.exp(mu * (s - radius))
        b = special.kve(nu + 1, mu * s) * _fi(radius, n, mu) * np.exp(mu * (radius - s))
        return mu * s ** (-nu) * (a + b)

    den = num(rho)
    return num(r) / den, dnum(r) / den


def exterior_goal(r, rho, n, c):
    """(u, du/dr) of -Δu + cu = 0 for r > ρ, u(ρ) = 1, u → 0 at infinity (n ≥ 3 if c = 0)."""
    r = np.asarray(r, float)
    if c == 0.0:
        if n == 2:
            raise ValueError("no decaying harmonic solution in 2-D")
        return (rho / r) ** (n - 2), -(n - 2) * rho ** (n - 2) * r ** (1 - n)
    mu, nu = np.sqrt(c), n / 2 - 1
    den = _fk(rho, n, mu)
    scale = np.exp(-mu * (r - rho))
    u = _fk(r, n, mu) / den * scale
    du = -mu * r ** (-nu) * special.kve(nu + 1, mu * r) / den * scale
    return u, du


def radial_field(points, du):
    """Gradient du(r)·x/|x| of a radial function at points (m, n)."""
    points = np.asarray(points, float)
    r = np.linalg.norm(points, axis=-1)[..., None]
    return np.asarray(du)[..., None] * points / r


# --------------------------------------------------------------------------- 3-D screened series
def screened_ball_green_3d(x, y, radius, c, l_max=60):
    """Green's function of the fixed ball B(0, R) in 3-D for -Δ + c, c > 0, by its Legendre series.

    G(x, y) = (μ/(2π²)) Σ_l (2l+1) i_l(μ r_<) [k_l(μ r_>) - k_l(μR) i_l(μ r_>)/i_l(μR)] P_l(cos γ),
    with scipy's modified spherical Bessel functions (k_0(z) = π e^{-z}/(2z)); the free part of the
    sum is e^{-μ|x-y|}/(4π|x-y|). ``x`` and ``y`` have shape (3,).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    mu = np.sqrt(c)
    rx, ry = float(np.linalg.norm(x)), float(np.linalg.norm(y))
    r_lo, r_hi = min(rx, ry), max(rx, ry)
    cos_g = 0.0 if r_lo == 0.0 else float(np.dot(x, y) / (rx * ry))
    ls = np.arange(l_max + 1)
    i_lo = special.spherical_in(ls, mu * r_lo)
    k_hi = special.spherical_kn(ls, mu * r_hi)
    i_hi = special.spherical_in(ls, mu * r_hi)
    k_b = special.spherical_kn(ls, mu * radius)
    i_b = special.spherical_in(ls, mu * radius)
    p_l = special.eval_legendre(ls, cos_g)
    terms = (2 * ls + 1) * i_lo * (k_hi - k_b * i_hi / i_b) * p_l
    return float(mu / (2 * np.pi**2) * np.sum(terms))


def screened_free_space_series_3d(x, y, c, l_max=60):
    """The free part of ``screened_ball_green_3d`` alone (sanity check of its normalisation)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    mu = np.sqrt(c)
    rx, ry = float(np.linalg.norm(x)), float(np.linalg.norm(y))
    r_lo, r_hi = min(rx, ry), max(rx, ry)
    cos_g = float(np.dot(x, y) / (rx * ry))
    ls = np.arange(l_max + 1)
    terms = (
        (2 * ls + 1)
        * special.spherical_in(ls, mu * r_lo)
        * special.spherical_kn(ls, mu * r_hi)
        * special.eval_legendre(ls, cos_g)
    )
    return float(mu / (2 * np.pi**2) * np.sum(terms))


def fd_gradient(f, x, h=1e-5):
    """Central finite-difference gradient of a scalar function f at x."""
    x = np.asarray(x, float)
    g = np.zeros_like(x)
    for a in range(x.shape[0]):
        e = np.zeros_like(x)
        e[a] = h
        g[a] = (f(x + e) - f(x - e)) / (2 * h)
    return g


def fd_laplacian(f, x, h=1e-4):
    """Central finite-difference Laplacian of a scalar function f at x."""
    x = np.asarray(x, float)
    f0 = f(x)
    total = 0.0
    for a in range(x.shape[0]):
        e = np.zeros_like(x)
        e[a] = h
        total += (f(x + e) - 2 * f0 + f(x - e)) / h**2
    return total


def directions_fixed(n: int, seed: int = 0) -> np.ndarray:
    """One fixed, non-axis-aligned unit vector in R^n."""
    v = np.random.default_rng(seed).standard_normal(n)
    return v / np.linalg.norm(v)
