"""Tabulated radial Bessel factors for the walk loop.

A call to scipy's Bessel routines costs about 300 ns, more than a whole walk step, so the two factors
that the loop needs at every step are tabulated once per order ν on a uniform grid in t = ln(1 + z)
and evaluated by 4-point Lagrange interpolation (relative error below 1e-10, checked in the tests).
Beyond the table (z > 1e4) the four-term Hankel asymptotics are exact to rounding.

- ``log_mass``: ln C_ν(z) = ln[(z/2)^ν / (Γ(ν+1) I_ν(z))], the log survival weight at z = μR.
- ``log_psi``: ln[z^ν K_ν(z)], the screened-to-Laplace ratio of free-space Green's functions,
  used by importance sampling and, with ``log_mass``, by the screened ball Green's function.
"""

from __future__ import annotations

from functools import lru_cache

import numba
import numpy as np
from numpy.typing import NDArray
from scipy import special

from ..errors import InvalidInputError

_Z_MAX = 1.0e4
_N_NODES = 8192
_T_MAX = float(np.log1p(_Z_MAX))
_DT = _T_MAX / (_N_NODES - 1)
# Header layout of every table: [nu, ln Γ(ν+1), dt, t_max]; node values follow (with 2 guard nodes).
_HEADER = 4


def _grid() -> NDArray[np.float64]:
    t = np.arange(-1, _N_NODES + 2) * _DT
    return np.expm1(t)


def _exact_log_mass(nu: float, z: NDArray[np.float64]) -> NDArray[np.float64]:
    z = np.asarray(z, dtype=float)
    out = np.zeros_like(z)
    pos = z > 1e-8
    zp = z[pos]
    out[pos] = nu * np.log(zp / 2) - special.gammaln(nu + 1) - np.log(special.ive(nu, zp)) - zp
    # Series ln C ≈ -z²/(4(ν+1)) for tiny z.
    out[~pos] = -(z[~pos] ** 2) / (4 * (nu + 1))
    return out


def _exact_log_psi(nu: float, z: NDArray[np.float64]) -> NDArray[np.float64]:
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    pos = z > 1e-12
    zp = z[pos]
    out[pos] = nu * np.log(zp) + np.log(special.kve(nu, zp)) - zp
    out[~pos] = special.gammaln(nu) + (nu - 1) * np.log(2.0)  # z^ν K_ν(z) → Γ(ν) 2^{ν-1}
    return out


def _build(values: NDArray[np.float64], nu: float) -> NDArray[np.float64]:
    header = np.array([nu, special.gammaln(nu + 1), _DT, _T_MAX])
    return np.concatenate([header, values])


@lru_cache(maxsize=32)
def log_mass_table(nu: float) -> NDArray[np.float64]:
    """Table of ln C_ν(z) for the walk loop. ν = n/2 - 1 (or n/2 for the gradient weight)."""
    # C_ν is even in z, so the guard node at t = -dt (z < 0) is exact with |z|.
    values = _exact_log_mass(nu, np.abs(_grid()))
    tab = _build(values, nu)
    tab.flags.writeable = False
    return tab


# ν = 0 (n = 2): ln K_0 is singular at 0, so below this z ``log_psi`` uses the series instead and
# the table nodes there only need to be finite.
_K0_SERIES_BELOW = 1.0


@lru_cache(maxsize=32)
def log_psi_table(nu: float) -> NDArray[np.float64]:
    """Table of ln[z^ν K_ν(z)] (ν ≥ 0); at ν = 0 it is ln K_0, used for z ≥ 1 only."""
    if nu < 0:
        raise InvalidInputError(f"log_psi_table needs nu >= 0, got nu={nu}")
    z = np.abs(_grid())
    if nu == 0:
        z = np.maximum(z, 0.25 * _K0_SERIES_BELOW)
    values = _exact_log_psi(nu, z)
    # ln ψ is not even in z (ν = 1/2 gives const - z), so the guard node at t = -dt is the cubic
    # extrapolation of the next four nodes rather than a mirror image.
    values[0] = 4 * values[1] - 6 * values[2] + 4 * values[3] - values[4]
    tab = _build(values, nu)
    tab.flags.writeable = False
    return tab


@numba.njit(cache=True, inline="always")
def _interp(tab, t):
    dt = tab[2]
    s = t / dt + 1.0  # +1 for the guard node at index 0
    i = int(s)
    if i < 1:
        i = 1
    f = s - i
    base = _HEADER + i - 1
    y0, y1, y2, y3 = tab[base], tab[base + 1], tab[base + 2], tab[base + 3]
    # 4-point Lagrange on nodes -1, 0, 1, 2 at offset f.
    return (
        -f * (f - 1.0) * (f - 2.0) / 6.0 * y0
        + (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0 * y1
        - (f + 1.0) * f * (f - 2.0) / 2.0 * y2
        + (f + 1.0) * f * (f - 1.0) / 6.0 * y3
    )


@numba.njit(cache=True, inline="always")
def _hankel_series(nu, z, sign):
    """1 + Σ_k sign^k a_k(ν)/z^k, the large-z series of K_ν (sign +1) or I_ν (sign -1), 4 terms.

    a_k = Π_{j=1..k} (4ν² - (2j-1)²) / (k! 8^k); at z ≥ 1e4 the next term is below 1e-16.
    """
    mu4 = 4.0 * nu * nu
    term = 1.0
    total = 1.0
    for k in range(1, 5):
        term *= sign * (mu4 - (2.0 * k - 1.0) ** 2) / (k * 8.0 * z)
        total += term
    return total


@numba.njit(cache=True, inline="always")
def log_mass(tab, z):
    """ln C_ν(z) for z ≥ 0, from a ``log_mass_table``."""
    t = np.log1p(z)
    if t < tab[3]:
        return _interp(tab, t)
    log_i = z - 0.5 * np.log(2.0 * np.pi * z) + np.log(_hankel_series(tab[0], z, -1.0))
    return tab[0] * np.log(0.5 * z) - tab[1] - log_i


@numba.njit(cache=True, inline="always")
def _log_k0_series(z):
    """ln K_0(z) for 0 < z < 1: K_0 = -(ln(z/2) + γ) I_0 + Σ_k H_k (z²/4)^k/(k!)², 12 terms."""
    q = 0.25 * z * z
    term = 1.0
    i0 = 1.0
    tail = 0.0
    harmonic = 0.0
    for k in range(1, 13):
        term *= q / (k * k)
        harmonic += 1.0 / k
        i0 += term
        tail += harmonic * term
    return np.log(-(np.log(0.5 * z) + 0.5772156649015329) * i0 + tail)


@numba.njit(cache=True, inline="always")
def log_psi(tab, z):
    """ln[z^ν K_ν(z)] for z ≥ 0 (z > 0 at ν = 0), from a ``log_psi_table``."""
    if tab[0] == 0.0 and z < _K0_SERIES_BELOW:
        return _log_k0_series(z)
    t = np.log1p(z)
    if t < tab[3]:
        return _interp(tab, t)
    log_k = 0.5 * np.log(np.pi / (2.0 * z)) - z + np.log(_hankel_series(tab[0], z, 1.0))
    return tab[0] * np.log(z) + log_k
