"""Closed-form kernels of the screened Poisson equation on an n-ball.

Sign convention: wosmanip solves

    -Δu + c·u = f   in Ω,        u = g on ∂Ω,

so a positive source f gives a positive u. The paper writes ``Δu - c·u = f``; its source is the
negative of ours, and its screening ``c`` is the same number (``c = 1/t`` in its heat-method form).

Notation: ``n`` is the dimension, ``c = screening ≥ 0``, ``μ = √c`` and ``ν = n/2 - 1``. All functions
accept arrays and broadcast. Every Bessel function is evaluated in its exponentially scaled form
(``ive``, ``kve``) so that ``μR`` up to several thousand stays finite; the kernels are therefore
stable from ``μR = 0`` (where they reduce to the Laplace kernels) to beyond ``μR = 700``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

from .errors import InvalidInputError

__all__ = [
    "free_space_green",
    "gradient_weight",
    "green_ball",
    "green_ball_gradient",
    "poisson_kernel_mass",
    "unit_sphere_area",
]

# Below this μR the Laplace (c = 0) limits are used: their relative error is O((μR)²) ≈ 1e-14,
# well below the rounding error of the Bessel route at such small arguments.
_SMALL_MU_R = 1e-7


def _check_dim(n: int) -> int:
    if int(n) != n or n < 2:
        raise InvalidInputError(f"dimension n must be an integer >= 2, got {n!r}")
    return int(n)


def _check_screening(screening: float) -> float:
    c = float(screening)
    if not np.isfinite(c) or c < 0.0:
        raise InvalidInputError(f"screening must be a finite number >= 0, got {screening!r}")
    return c


def unit_sphere_area(n: int) -> float:
    """Surface area ω_n = 2 π^{n/2} / Γ(n/2) of the unit sphere in R^n."""
    n = _check_dim(n)
    return float(2.0 * np.pi ** (n / 2) / special.gamma(n / 2))


def _scaled_mass(nu: float, z: NDArray[np.float64]) -> NDArray[np.float64]:
    """(z/2)^ν / (Γ(ν+1) I_ν(z)), with the z → 0 limit 1, for z ≥ 0."""
    z = np.asarray(z, dtype=float)
    out = np.ones_like(z)
    big = z > _SMALL_MU_R
    zb = z[big]
    log_val = nu * np.log(zb / 2.0) - special.gammaln(nu + 1.0) - np.log(special.ive(nu, zb)) - zb
    out[big] = np.exp(log_val)
    return out


def poisson_kernel_mass(radius: ArrayLike, n: int, screening: float) -> NDArray[np.float64]:
    """Total mass C(R) of the centred Poisson kernel of an n-ball: the walk's survival weight.

    C(R) = (μR/2)^ν / (Γ(ν+1) I_ν(μR)); it is 1 at c = 0 and decays like e^{-μR} for large μR.

    Args:
        radius: ball radius R, any shape, [length].
        n: dimension.
        screening: c ≥ 0, [1/length²].

    Returns:
        C(R), same shape as ``radius``, in (0, 1].
    """
    n, c = _check_dim(n), _check_screening(screening)
    r = np.asarray(radius, dtype=float)
    return _scaled_mass(n / 2 - 1, np.sqrt(c) * r)


def gradient_weight(radius: ArrayLike, n: int, screening: float) -> NDArray[np.float64]:
    """Weight W(R) of the boundary term of the gradient estimator, ∇u(x) = W(R)·E[u(y)·v] + ….

    W(R) = (n/R)·(μR/2)^{ν+1} / (Γ(ν+2) I_{ν+1}(μR)); it is n/R at c = 0. The boundary value it
    multiplies is u(y) itself, not C(R)·u(y).

    Args:
        radius: ball radius R > 0, any shape, [length].
        n: dimension.
        screening: c ≥ 0, [1/length²].

    Returns:
        W(R), same shape as ``radius``, [1/length].
    """
    n, c = _check_dim(n), _check_screening(screening)
    r = np.asarray(radius, dtype=float)
    return (n / r) * _scaled_mass(n / 2, np.sqrt(c) * r)


def free_space_green(r: ArrayLike, n: int, screening: float) -> NDArray[np.float64]:
    """Free-space Green's function Φ(r) of -Δ + c in R^n (solution for a unit point source).

    c > 0: (2π)^{-n/2} (μ/r)^ν K_ν(μr). c = 0, n ≥ 3: r^{2-n} / ((n-2) ω_n). c = 0, n = 2 has no
    decaying fundamental solution; -ln(r)/(2π) is returned.

    Args:
        r: distance to the source, any shape, > 0, [length].
        n: dimension.
        screening: c ≥ 0, [1/length²].

    Returns:
        Φ(r), same shape as ``r``.
    """
    n, c = _check_dim(n), _check_screening(screening)
    r = np.asarray(r, dtype=float)
    nu, mu = n / 2 - 1, np.sqrt(c)
    if c == 0.0:
        if n == 2:
            return -np.log(r) / (2 * np.pi)
        return r ** (2 - n) / ((n - 2) * unit_sphere_area(n))
    z = mu * r
    return (2 * np.pi) ** (-n / 2) * (mu / r) ** nu * special.kve(nu, z) * np.exp(-z)


def green_ball(r: ArrayLike, radius: ArrayLike, n: int, screening: float) -> NDArray[np.float64]:
    """Green's function G_B(x, y) of the ball B(x, R) with its first point x at the centre.

    It solves (-Δ_y + c) G = δ_x in the ball with G = 0 on the sphere, and depends on r = |y - x|:

    - c = 0, n = 2: ln(R/r) / (2π);
    - c = 0, n ≥ 3: (r^{2-n} - R^{2-n}) / ((n-2) ω_n);
    - c > 0: (2π)^{-n/2} (μ/r)^ν [K_ν(μr) - I_ν(μr) K_ν(μR)/I_ν(μR)].

    Args:
        r: distance |y - x| from the centre, any shape, in (0, R], [length].
        radius: ball radius R, broadcastable with ``r``, [length].
        n: dimension.
        screening: c ≥ 0, [1/length²].

    Returns:
        G_B, broadcast shape, ≥ 0, zero for r ≥ R.
    """
    n, c = _check_dim(n), _check_screening(screening)
    r, big_r = np.broadcast_arrays(np.asarray(r, float), np.asarray(radius, float))
    nu, mu = n / 2 - 1, np.sqrt(c)
    out = np.zeros(r.shape)
    inside = r < big_r
    ri, bi = r[inside], big_r[inside]
    laplace = mu * bi <= _SMALL_MU_R
    if n == 2:
        lap_val = np.log(bi / ri) / (2 * np.pi)
    else:
        lap_val = (ri ** (2 - n) - bi ** (2 - n)) / ((n - 2) * unit_sphere_area(n))
    if c > 0.0:
        zr, zb = mu * ri, mu * bi
        # I_ν(zr) K_ν(zb) / I_ν(zb) = ive(zr) kve(zb) / ive(zb) · e^{zr - 2 zb}: no overflow.
        ratio = (
            special.ive(nu, zr) * special.kve(nu, zb) / special.ive(nu, zb) * np.exp(zr - 2 * zb)
        )
        scr_val = (
            (2 * np.pi) ** (-n / 2) * (mu / ri) ** nu * (special.kve(nu, zr) * np.exp(-zr) - ratio)
        )
        val = np.where(laplace, lap_val, scr_val)
    else:
        val = lap_val
    out[inside] = val
    return out


def green_ball_gradient(
    offset: ArrayLike, radius: ArrayLike, n: int | None = None, screening: float = 0.0
) -> NDArray[np.float64]:
    """Gradient of G_B(x, y) with respect to the centre x, with the ball B(x, R) held fixed.

    This is the l = 1 term of the Bessel expansion of the ball's Green's function,

        ∇_x G_B = (y - x) μ^{ν+1} r^{-ν-1} (2π)^{-n/2} [K_{ν+1}(μr) - I_{ν+1}(μr) K_{ν+1}(μR)/I_{ν+1}(μR)],

    which at c = 0 is (y - x)(r^{-n} - R^{-n}) / ω_n. It is *not* the radial derivative of the centred
    G_B (that one moves the ball with x).

    Args:
        offset: y - x, shape (..., n), [length].
        radius: ball radius R, broadcastable with offset[..., 0], [length].
        n: dimension; defaults to offset.shape[-1].
        screening: c ≥ 0, [1/length²].

    Returns:
        ∇_x G_B, shape (..., n), zero where r ≥ R.
    """
    d = np.asarray(offset, dtype=float)
    n = _check_dim(d.shape[-1] if n is None else n)
    if d.shape[-1] != n:
        raise InvalidInputError(f"offset has {d.shape[-1]} components, expected n = {n}")
    c = _check_screening(screening)
    r = np.linalg.norm(d, axis=-1)
    r, big_r = np.broadcast_arrays(r, np.asarray(radius, float))
    nu, mu = n / 2 - 1, np.sqrt(c)
    scale = np.zeros(r.shape)
    inside = (r < big_r) & (r > 0)
    ri, bi = r[inside], big_r[inside]
    lap = (ri ** (-n) - bi ** (-n)) / unit_sphere_area(n)
    if c > 0.0:
        zr, zb = mu * ri, mu * bi
        ratio = (
            special.ive(nu + 1, zr)
            * special.kve(nu + 1, zb)
            / special.ive(nu + 1, zb)
            * np.exp(zr - 2 * zb)
        )
        scr = (
            mu ** (nu + 1)
            * ri ** (-nu - 1)
            * (2 * np.pi) ** (-n / 2)
            * (special.kve(nu + 1, zr) * np.exp(-zr) - ratio)
        )
        val = np.where(mu * bi <= _SMALL_MU_R, lap, scr)
    else:
        val = lap
    scale[inside] = val
    return d * scale[..., None]
