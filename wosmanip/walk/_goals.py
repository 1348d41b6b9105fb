"""Goal models in the hot loop: the compiled half of ``wosmanip.goals``.

Each goal model of ``wosmanip.goals`` names a kernel here (its ``kernel`` attribute) and packs its
own parameter block ``gp`` (float64, shape (N_GP,), layout below) and its centres ``goals``
(k, n). The walk engine (``_engine._advance``) asks a goal model these things, through the
functions below, which dispatch on the kernel id:

- ``goal_distance``: distance from x to the set where u is prescribed (+inf: there is none);
- ``goal_value``: u on that set;
- ``source_term`` and ``source_strength``: the source's contribution at a step, per unit walk
  weight, is their product (0: no source);
- ``log_h`` and ``sample_importance``: the importance-sampling density H and a draw from it
  (the engine multiplies the weight by H(x)/H(y) and the draw's own correction).

A goal model whose goal set is a union of rounded boxes needs no code here: it packs its rows for
the ``rounded_boxes`` kernel (below). A model with another kind of goal set or source is a class
in ``wosmanip.goals`` and a branch of each function here.

Kernels (see ``wosmanip.green`` for the sign convention):

- ``point_source``: f = strength·δ_z. A walk at x_k in a ball of radius R_k gains
  w_k · strength · G_B(|x_k - z|, R_k) when z lies in the ball (the first step's term is
  deterministic and added by ``PointSource.first_ball``); no goal set, no importance sampling.
- ``balls``: u = value on a union of balls of one radius about the centres. With importance
  sampling the next point is drawn with density ∝ H(y), the sum of free-space Green's functions
  of the centres, and the weight is multiplied by H(x_k)/H(y) (the factors C cancel exactly).
- ``rounded_boxes``: u = value on a union of rounded boxes, the points within ρ of an
  axis-aligned box {|x_a - c_a| <= h_a}. Each row of ``goals`` is (c_0..c_{n-1}, h_0..h_{n-1}),
  shape (k, 2n); an h_a may be +inf (a slab) and ρ may be 0 (a sharp box). Its signed distance
  is exact: |max(|x - c| - h, 0)| + min(max_a(|x_a - c_a| - h_a), 0) - ρ. No importance sampling.
"""
# numba-stamp: walk/_random.py=5b81ce100f2a walk/_tables.py=e033d1e951ea

from __future__ import annotations

import math

import numba
import numpy as np

from ..errors import InvalidInputError
from ._random import next_uniform, uniform_direction
from ._tables import log_mass, log_psi

POINT_SOURCE, BALLS, ROUNDED_BOXES = 0, 1, 2
#: Kernel id of each goal model's ``kernel`` name.
KERNELS = {"point_source": POINT_SOURCE, "balls": BALLS, "rounded_boxes": ROUNDED_BOXES}

# Parameter blocks ``gp``: point source [strength], balls [radius, value], rounded boxes
# [rounding radius ρ, value].
GP_STRENGTH = 0
GP_RADIUS, GP_VALUE = 0, 1
N_GP = 2

# Box axis kinds (the same codes as ``Box.axis_kinds``).
AXIS_FREE, AXIS_ABSORBING, AXIS_REFLECTING = 0, 1, 2

# Rejection tries of the screened importance sampler before the exact fallback correction.
_IS_TRIES = 64


def kernel_id(name: str) -> int:
    """The id of a goal model's kernel; raises InvalidInputError for an unknown name."""
    if name not in KERNELS:
        raise InvalidInputError(
            f"goal kernel {name!r} is not compiled; the walk engine knows {sorted(KERNELS)}",
            name="kernel",
            value=name,
        )
    return KERNELS[name]


# --------------------------------------------------------------------------- the five questions
@numba.njit(cache=True, inline="always")
def goal_distance(gk, x, goals, gp, n):
    """Distance from x to the goal set (negative inside); +inf for a point source."""
    d_goal = np.inf
    if gk == BALLS:
        for j in range(goals.shape[0]):
            d2 = 0.0
            for a in range(n):
                diff = x[a] - goals[j, a]
                d2 += diff * diff
            d_goal = min(d_goal, np.sqrt(d2) - gp[GP_RADIUS])
    elif gk == ROUNDED_BOXES:
        d_goal = _rounded_boxes_distance(x, goals, gp[GP_RADIUS], n)
    return d_goal


@numba.njit(cache=True, inline="always")
def _rounded_boxes_distance(x, rows, rounding, n):
    """Signed distance from x to the union of rounded boxes ``rows`` (k, 2n) (module docstring)."""
    best = np.inf
    for j in range(rows.shape[0]):
        out2 = 0.0
        inner = -np.inf
        for a in range(n):
            excess = abs(x[a] - rows[j, a]) - rows[j, n + a]
            if excess > 0.0:
                out2 += excess * excess
            inner = max(inner, excess)
        best = min(best, np.sqrt(out2) + min(inner, 0.0) - rounding)
    return best


@numba.njit(cache=True, inline="always")
def goal_value(gk, gp):
    """u on the goal set."""
    if gk == BALLS or gk == ROUNDED_BOXES:
        return gp[GP_VALUE]
    return 0.0


@numba.njit(cache=True, inline="always")
def source_term(gk, x, goals, gp, radius, lo, hi, kind, reflecting, n, mu, near, tab_mass, tab_psi):
    """The source's Green's-function term at x for a ball of radius ``radius`` (0: none).

    ``reflecting``: whether any box axis reflects (the source then has mirror images).
    """
    if gk == POINT_SOURCE:
        return _point_source_term(x, goals[0], radius, lo, hi, kind, reflecting, n, mu, near,
                                  tab_mass, tab_psi)  # fmt: skip
    return 0.0


@numba.njit(cache=True, inline="always")
def source_strength(gk, gp):
    """The factor of ``source_term``: the source strength."""
    if gk == POINT_SOURCE:
        return gp[GP_STRENGTH]
    return 0.0


@numba.njit(cache=True, inline="always")
def log_h(gk, x, goals, gp, mu, nu, tab_psi):
    """ln H(x) of the importance-sampling density (up to a constant); 0 without one."""
    if gk == BALLS:
        return _log_h_centres(x, goals, mu, nu, tab_psi)
    return 0.0


@numba.njit(cache=True, inline="always")
def sample_importance(gk, rng, i, x, hx, full, goals, gp, n, mu, nu, ybuf, udir, tab_mass, tab_psi):
    """Draw the next point y (into ``ybuf``) on the sphere |y - x| = full with density ∝ H.

    It advances walk i's stream ``rng[i]`` in place and returns the log correction of the
    weight beyond ln H(x)/H(y) (0 for an exact draw). It returns one float, not a tuple: a tuple
    returned from a branch of this inlined dispatcher made the importance-sampled step 2x slower
    (7-D box, demos/step_time_before_after.py).
    """
    if gk == BALLS:
        return _sample_balls(rng, i, x, hx, full, goals, n, mu, nu, ybuf, udir, tab_mass, tab_psi)
    return 0.0


# --------------------------------------------------------------------------- point source
@numba.njit(cache=True)
def green_ball_scalar(r, radius, n, mu, tab_mass, tab_psi):
    """G_B at distance r from the centre of a ball of radius ``radius`` (see kernels.green_ball).

    For c > 0 it uses I_ν(μr)/I_ν(μR) = (r/R)^ν C(μR)/C(μr) and K_ν = ψ(z)/z^ν from the tables,
    so the walk never calls a Bessel routine.
    """
    if r >= radius:
        return 0.0
    nu = 0.5 * n - 1.0
    if mu * radius <= 1e-7:
        if n == 2:
            return np.log(radius / r) / (2.0 * np.pi)
        area = 2.0 * np.pi ** (0.5 * n) / math.gamma(0.5 * n)
        return (r ** (2.0 - n) - radius ** (2.0 - n)) / ((n - 2.0) * area)
    zr = mu * r
    zb = mu * radius
    k_r = np.exp(log_psi(tab_psi, zr) - nu * np.log(zr))
    k_b = np.exp(log_psi(tab_psi, zb) - nu * np.log(zb))
    ratio = (r / radius) ** nu * np.exp(log_mass(tab_mass, zb) - log_mass(tab_mass, zr))
    return (2.0 * np.pi) ** (-0.5 * n) * (mu / r) ** nu * (k_r - k_b * ratio)


@numba.njit(cache=True, inline="always")
def _point_source_term(x, z, radius, lo, hi, kind, reflecting, n, mu, near, tab_mass, tab_psi):
    """Σ G_B(|x - z'|, R) over z and its mirror images across reflecting faces within the ball."""
    m = 0
    # Only when an axis reflects: scanning the axes at every step made the RR walk step
    # (absorbing limits only) about 8% slower in a lab copy of the engine.
    if reflecting:
        for a in range(n):
            if kind[a] == AXIS_REFLECTING and (x[a] - lo[a] < radius or hi[a] - x[a] < radius):
                near[m] = a
                m += 1
    if m > 0:
        return _mirrored_source_term(x, z, radius, lo, hi, n, mu, near, m, tab_mass, tab_psi)
    d2 = 0.0
    for a in range(n):
        diff = x[a] - z[a]
        d2 += diff * diff
    if d2 >= radius * radius:
        return 0.0
    return green_ball_scalar(np.sqrt(d2), radius, n, mu, tab_mass, tab_psi)


@numba.njit(cache=True)
def _mirrored_source_term(x, z, radius, lo, hi, n, mu, near, m, tab_mass, tab_psi):
    # Each near axis a offers z_a, 2 lo_a - z_a or 2 hi_a - z_a: enumerate the 3^m images.
    # The ball is capped at the narrowest reflecting width, so no image needs two reflections.
    total = 0.0
    img = np.empty(n)
    for comb in range(3**m):
        img[:] = z
        code = comb
        for b in range(m):
            a = near[b]
            choice = code % 3
            code //= 3
            if choice == 1:
                img[a] = 2.0 * lo[a] - z[a]
            elif choice == 2:
                img[a] = 2.0 * hi[a] - z[a]
        d2 = 0.0
        for a in range(n):
            diff = x[a] - img[a]
            d2 += diff * diff
        if d2 < radius * radius:
            total += green_ball_scalar(np.sqrt(d2), radius, n, mu, tab_mass, tab_psi)
    return total


# --------------------------------------------------------------------------- goal balls
@numba.njit(cache=True, inline="always")
def _log_green_free(r, mu, nu, tab_psi):
    """ln Φ(r) up to an additive constant: -2ν ln r at c = 0, -2ν ln(μr) + ln[(μr)^ν K_ν(μr)]."""
    if mu == 0.0:
        return -2.0 * nu * np.log(r)
    z = mu * r
    return -2.0 * nu * np.log(z) + log_psi(tab_psi, z)


@numba.njit(cache=True, inline="always")
def _log_h_centres(x, goals, mu, nu, tab_psi):
    """ln H(x) = ln Σ_j Φ(|x - z_j|) (log-sum-exp), up to the same constant as _log_green_free."""
    k, n = goals.shape
    best = -np.inf
    vals = np.empty(k)
    for j in range(k):
        d2 = 0.0
        for a in range(n):
            diff = x[a] - goals[j, a]
            d2 += diff * diff
        vals[j] = _log_green_free(np.sqrt(d2), mu, nu, tab_psi)
        if vals[j] > best:
            best = vals[j]
    s = 0.0
    for j in range(k):
        s += np.exp(vals[j] - best)
    return best + np.log(s)


@numba.njit(cache=True, inline="always")
def _sample_toward(state, x, zc, radius, n, out, udir):
    """Point y on the sphere |y - x| = R with density ∝ |y - zc|^{2-n}, for |x - zc| > R, n ≥ 3.

    With a = R/D and κ² = (1 - a²)/a², the variable σ has density ∝ (1-σ²)^{(n-3)/2}(1 + σ/√(κ²+σ²))
    on [-1, 1]: its symmetric part is the first coordinate of a uniform direction, and the odd part
    is drawn exactly by choosing the sign (no rejection). Then |y - zc|/D = aσ + √(1 - a²(1-σ²)) and
    the cosine to the goal direction is s = a(1-σ²) - σ√(1 - a²(1-σ²)).
    Returns the new stream state; writes y into ``out``.
    """
    d2 = 0.0
    for k in range(n):
        diff = zc[k] - x[k]
        d2 += diff * diff
    dist = np.sqrt(d2)
    a = radius / dist
    state = uniform_direction(state, udir)
    sig = 0.0
    for k in range(n):
        sig += udir[k] * (zc[k] - x[k]) / dist
    # perpendicular unit vector w = (u - σ ẑ)/√(1 - σ²)
    perp = np.sqrt(max(0.0, 1.0 - sig * sig))
    m = abs(sig)
    q = np.sqrt(1.0 - a * a * (1.0 - m * m))
    state, u = next_uniform(state)
    sgn = 1.0 if u < 0.5 * (1.0 + a * m / q) else -1.0
    s_sig = sgn * m
    tau = 1.0 - m * m
    if s_sig >= 0.0:
        t = a * s_sig + q
    else:
        t = (1.0 - a * a) / (q - a * s_sig)
    s = a * tau - s_sig * q
    lateral = t * np.sqrt(tau)
    for k in range(n):
        zhat = (zc[k] - x[k]) / dist
        w = (udir[k] - sig * zhat) / perp if perp > 1e-300 else 0.0
        out[k] = x[k] + radius * (s * zhat + lateral * w)
    return state


@numba.njit(cache=True, inline="always")
def _sample_balls(rng, i, x, hx, full, goals, n, mu, nu, ybuf, udir, tab_mass, tab_psi):
    # Choose a goal centre with probability h_j(x)/H(x), then draw y ∝ h_j on the sphere.
    k_goals = goals.shape[0]
    j = 0
    if k_goals > 1:
        state, u = next_uniform(rng[i])
        rng[i] = state
        target = u
        cum = 0.0
        for jj in range(k_goals):
            d2 = 0.0
            for a in range(n):
                diff = x[a] - goals[jj, a]
                d2 += diff * diff
            cum += np.exp(_log_green_free(np.sqrt(d2), mu, nu, tab_psi) - hx)
            if target < cum:
                j = jj
                break
            j = jj
    zc = goals[j]
    correction = 0.0
    if mu == 0.0:
        rng[i] = _sample_toward(rng[i], x, zc, full, n, ybuf, udir)
    else:
        d2 = 0.0
        for a in range(n):
            diff = x[a] - zc[a]
            d2 += diff * diff
        dist = np.sqrt(d2)
        psi_max = log_psi(tab_psi, mu * (dist - full))
        accepted = False
        rho = 0.0
        for _ in range(_IS_TRIES):
            rng[i] = _sample_toward(rng[i], x, zc, full, n, ybuf, udir)
            d2 = 0.0
            for a in range(n):
                diff = ybuf[a] - zc[a]
                d2 += diff * diff
            rho = np.exp(log_psi(tab_psi, mu * np.sqrt(d2)) - psi_max)
            state, u = next_uniform(rng[i])
            rng[i] = state
            if u < rho:
                accepted = True
                break
        # The output law is q = p0[ρ S + (1-A)^{K-1}(1-ρ)], not p0 ρ/A: weight by p/q exactly.
        log_acc = log_psi(tab_psi, mu * dist) - log_mass(tab_mass, mu * full) - psi_max
        acc_rate = min(1.0, np.exp(log_acc))
        miss = (1.0 - acc_rate) ** (_IS_TRIES - 1)
        if miss * (1.0 - acc_rate) > 1e-16 or not accepted:
            series = (1.0 - (1.0 - acc_rate) ** _IS_TRIES) / acc_rate
            correction = np.log((rho / acc_rate) / (rho * series + miss * (1.0 - rho)))
    return correction
