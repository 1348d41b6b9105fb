"""The hot loop: compiled walk-on-spheres steps for the screened Poisson equation.

Everything here is numba-compiled and works on flat arrays; ``wosmanip.walk.engine`` is the typed
Python front. One function, ``_advance``, takes one sphere step of one walk. Two drivers call it:

- ``run_compiled``: the distance function is itself compiled; each block of walks runs to completion
  inside one parallel loop iteration, with no Python call per step;
- ``advance_batch``: called once per lockstep step by the Python driver, after a batched Python
  distance function (Coal, say) has answered for all active walks.

Both give bit-identical results for the same distances, because every walk draws from its own
counter-based random stream (splitmix64 seeded by ``seed`` and the walk's global index) and block
sums are accumulated in walk order.

Walk model (see ``wosmanip.kernels`` for the sign convention): at x_k with safe radius R_k,
- a point source z contributes w_k · G_B(|x_k - z|, R_k) when z lies in the ball (step 0 excluded:
  the driver adds that deterministic term);
- without importance sampling the weight is multiplied by C(R_k) and the next point is uniform on
  the sphere;
- with importance sampling toward goal balls the next point is drawn with density ∝ H(y), the sum
  of free-space Green's functions of the goal centres, and the weight is multiplied by
  H(x_k)/H(y) (the factors C cancel exactly);
- reflecting box axes fold the sampled point back into the box.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..domains.base import DISTANCE_SIGNATURE
from ._random import next_uniform, stream_seed, uniform_direction
from ._tables import log_mass, log_psi

# Walk outcomes (codes shared with wosmanip.walk.stats.WalkOutcome).
ACTIVE, BOUNDARY, GOAL, TRUNCATED, ESCAPED, KILLED, BAD_DISTANCE = 0, 1, 2, 3, 4, 5, 6
N_OUTCOMES = 7

# Box axis kinds.
AXIS_FREE, AXIS_ABSORBING, AXIS_REFLECTING = 0, 1, 2

# Goal models.
GOAL_POINT_SOURCE, GOAL_BALLS = 0, 1

# Layout of the float parameters ``fp``.
FP_EPS, FP_MU, FP_MAX_RADIUS, FP_GOAL_RADIUS, FP_REFLECT_CAP, FP_GOAL_VALUE, FP_SOURCE = range(7)
N_FP = 7
# Layout of the integer parameters ``ip``.
IP_DIM, IP_MAX_STEPS, IP_GOAL_KIND, IP_IMPORTANCE = range(4)
N_IP = 4

# Rejection tries of the screened importance sampler before the exact fallback correction.
_IS_TRIES = 64
_LOG_UNDERFLOW = -700.0


# --------------------------------------------------------------------------- kernels (scalar)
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
def _point_source_term(x, z, radius, lo, hi, kind, n, mu, near, tab_mass, tab_psi):
    """Σ G_B(|x - z'|, R) over z and its mirror images across reflecting faces within the ball."""
    m = 0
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


@numba.njit(cache=True, inline="always")
def _log_green_free(r, mu, nu, tab_psi):
    """ln Φ(r) up to an additive constant: -2ν ln r at c = 0, -2ν ln(μr) + ln[(μr)^ν K_ν(μr)]."""
    if mu == 0.0:
        return -2.0 * nu * np.log(r)
    z = mu * r
    return -2.0 * nu * np.log(z) + log_psi(tab_psi, z)


@numba.njit(cache=True, inline="always")
def _log_h(x, goals, mu, nu, tab_psi):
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
def _fold(y, lo, hi, kind, n):
    """Mirror-fold reflecting axes of y back into [lo, hi]; returns True if anything moved."""
    moved = False
    for a in range(n):
        if kind[a] == AXIS_REFLECTING:
            width = hi[a] - lo[a]
            t = (y[a] - lo[a]) % (2.0 * width)
            if t > width:
                t = 2.0 * width - t
            nv = lo[a] + t
            if nv != y[a]:
                moved = True
                y[a] = nv
    return moved


# --------------------------------------------------------------------------- one step
@numba.njit(cache=True, inline="always")
def boundary_distances(x, r_obs, fp, ip, lo, hi, kind, goals):
    """(distance to the zero-value boundary, distance to the goal set) at x.

    The zero-value boundary is the obstacles (``r_obs``) and the absorbing box faces; reflecting
    faces are not a boundary. The goal distance is +inf for a point source.
    """
    n = ip[IP_DIM]
    radius = r_obs
    for a in range(n):
        if kind[a] == AXIS_ABSORBING:
            radius = min(radius, x[a] - lo[a], hi[a] - x[a])
    d_goal = np.inf
    if ip[IP_GOAL_KIND] == GOAL_BALLS:
        for j in range(goals.shape[0]):
            d2 = 0.0
            for a in range(n):
                diff = x[a] - goals[j, a]
                d2 += diff * diff
            d_goal = min(d_goal, np.sqrt(d2) - fp[FP_GOAL_RADIUS])
    return radius, d_goal


@numba.njit(cache=True, inline="always")
def _advance(
    i,
    r_obs,
    pos,
    lw,
    hx,
    acc,
    steps,
    status,
    rng,
    first_dir,
    omega,
    ybuf,
    udir,
    near,
    fp,
    ip,
    lo,
    hi,
    kind,
    goals,
    tab_mass,
    tab_psi,
):
    n = ip[IP_DIM]
    eps = fp[FP_EPS]
    mu = fp[FP_MU]
    nu = 0.5 * n - 1.0
    goal_kind = ip[IP_GOAL_KIND]
    x = pos[i]
    if np.isnan(r_obs):  # reported by the driver as an error, never averaged in
        status[i] = BAD_DISTANCE
        return
    radius, d_goal = boundary_distances(x, r_obs, fp, ip, lo, hi, kind, goals)
    full = min(radius, d_goal)

    if full <= eps:
        if goal_kind == GOAL_BALLS and d_goal <= radius:
            acc[i] += fp[FP_GOAL_VALUE] * np.exp(lw[i])
            status[i] = GOAL
        else:
            status[i] = BOUNDARY
        return
    if steps[i] >= ip[IP_MAX_STEPS]:
        status[i] = TRUNCATED
        return
    if full > fp[FP_MAX_RADIUS]:
        status[i] = ESCAPED
        return
    full = min(full, fp[FP_REFLECT_CAP])

    if goal_kind == GOAL_POINT_SOURCE and steps[i] > 0:
        term = _point_source_term(x, goals[0], full, lo, hi, kind, n, mu, near, tab_mass, tab_psi)
        if term != 0.0:
            acc[i] += fp[FP_SOURCE] * np.exp(lw[i]) * term

    if ip[IP_IMPORTANCE] == 1:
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
                cum += np.exp(_log_green_free(np.sqrt(d2), mu, nu, tab_psi) - hx[i])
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
        log_hy = _log_h(ybuf, goals, mu, nu, tab_psi)
        lw[i] += hx[i] - log_hy + correction
    else:
        rng[i] = uniform_direction(rng[i], udir)
        for a in range(n):
            ybuf[a] = x[a] + full * udir[a]
        if mu > 0.0:
            lw[i] += log_mass(tab_mass, mu * full)
        log_hy = 0.0

    if steps[i] == 0:
        for a in range(n):
            first_dir[i, a] = (ybuf[a] - x[a]) / full
        omega[i] = np.exp(lw[i])

    if _fold(ybuf, lo, hi, kind, n) and ip[IP_IMPORTANCE] == 1:
        log_hy = _log_h(ybuf, goals, mu, nu, tab_psi)
    hx[i] = log_hy
    for a in range(n):
        x[a] = ybuf[a]
    steps[i] += 1
    if lw[i] < _LOG_UNDERFLOW:
        status[i] = KILLED


# --------------------------------------------------------------------------- block statistics
# Row layout of the per-block sums: scalars first, then 5 vectors of length n.
S_COUNT, S_SUM_U, S_SUM_U2, S_STEPS, S_MAX_STEPS, S_CONTRIB, S_MAX_ABS_U = range(7)
S_OUTCOMES = 7
S_VEC = S_OUTCOMES + N_OUTCOMES  # then Σa, Σa², Σc, Σc², Σac, each of length n


@numba.njit(cache=True)
def block_width(n):
    return S_VEC + 5 * n


@numba.njit(cache=True)
def _accumulate(row, i0, i1, acc, steps, status, first_dir, omega, n):
    for i in range(i0, i1):
        u = acc[i]
        row[S_COUNT] += 1.0
        row[S_SUM_U] += u
        row[S_SUM_U2] += u * u
        row[S_STEPS] += steps[i]
        row[S_MAX_STEPS] = max(row[S_MAX_STEPS], steps[i])
        if u != 0.0:
            row[S_CONTRIB] += 1.0
        row[S_MAX_ABS_U] = max(row[S_MAX_ABS_U], abs(u))
        row[S_OUTCOMES + status[i]] += 1.0
        for a in range(n):
            av = u * first_dir[i, a]
            cv = omega[i] * first_dir[i, a]
            row[S_VEC + a] += av
            row[S_VEC + n + a] += av * av
            row[S_VEC + 2 * n + a] += cv
            row[S_VEC + 3 * n + a] += cv * cv
            row[S_VEC + 4 * n + a] += av * cv


@numba.njit(cache=True)
def _init_walks(i0, i1, x0, seed, walk_offset, pos, lw, hx, acc, steps, status, rng, log_h0):
    for i in range(i0, i1):
        pos[i, :] = x0
        lw[i] = 0.0
        hx[i] = log_h0
        acc[i] = 0.0
        steps[i] = 0
        status[i] = ACTIVE
        rng[i] = stream_seed(seed, walk_offset + i)


_F8 = numba.types.float64[::1]
_RUN_SIGNATURE = numba.types.float64[:, ::1](
    numba.types.FunctionType(DISTANCE_SIGNATURE),
    _F8,
    _F8,
    numba.types.int64,
    numba.types.int64,
    numba.types.uint64,
    numba.types.int64,
    numba.types.float64,
    _F8,
    numba.types.int64[::1],
    _F8,
    _F8,
    numba.types.int8[::1],
    numba.types.float64[:, ::1],
    _F8,
    _F8,
    numba.types.int64[::1],
)


@numba.njit(_RUN_SIGNATURE, cache=True, parallel=True, nogil=True)
def run_compiled(
    dist_fn,
    dist_data,
    x0,
    n_walks,
    block,
    seed,
    walk_offset,
    log_h0,
    fp,
    ip,
    lo,
    hi,
    kind,
    goals,
    tab_mass,
    tab_psi,
    stop,
):
    """Run ``n_walks`` walks from x0 with a compiled distance; returns per-block sums.

    It holds no GIL, so another thread can watch the clock and Ctrl-C: once it sets ``stop[0]``
    to nonzero every walk ends at its next step, and the sums are incomplete (to be discarded).
    """
    n = x0.shape[0]
    n_blocks = (n_walks + block - 1) // block
    out = np.zeros((n_blocks, block_width(n)))
    for b in numba.prange(n_blocks):
        m = min(block, n_walks - b * block)
        pos = np.empty((m, n))
        lw = np.empty(m)
        hx = np.empty(m)
        acc = np.empty(m)
        steps = np.empty(m, dtype=np.int64)
        status = np.empty(m, dtype=np.int8)
        rng = np.empty(m, dtype=np.uint64)
        first_dir = np.zeros((m, n))
        omega = np.zeros(m)
        ybuf = np.empty(n)
        udir = np.empty(n)
        near = np.empty(n, dtype=np.int64)
        _init_walks(
            0, m, x0, seed, walk_offset + b * block, pos, lw, hx, acc, steps, status, rng, log_h0
        )
        for i in range(m):
            while status[i] == ACTIVE:
                if stop[0] != 0:
                    break
                r_obs = dist_fn(pos[i], dist_data)
                _advance(
                    i,
                    r_obs,
                    pos,
                    lw,
                    hx,
                    acc,
                    steps,
                    status,
                    rng,
                    first_dir,
                    omega,
                    ybuf,
                    udir,
                    near,
                    fp,
                    ip,
                    lo,
                    hi,
                    kind,
                    goals,
                    tab_mass,
                    tab_psi,
                )
        _accumulate(out[b], 0, m, acc, steps, status, first_dir, omega, n)
    return out


@numba.njit(cache=True)
def init_batch(x0, seed, walk_offset, pos, lw, hx, acc, steps, status, rng, log_h0):
    _init_walks(
        0, pos.shape[0], x0, seed, walk_offset, pos, lw, hx, acc, steps, status, rng, log_h0
    )


@numba.njit(cache=True)
def advance_batch(
    active,
    radii,
    pos,
    lw,
    hx,
    acc,
    steps,
    status,
    rng,
    first_dir,
    omega,
    fp,
    ip,
    lo,
    hi,
    kind,
    goals,
    tab_mass,
    tab_psi,
):
    """One lockstep step for the walks ``active`` (indices), given their obstacle clearances."""
    n = pos.shape[1]
    ybuf = np.empty(n)
    udir = np.empty(n)
    near = np.empty(n, dtype=np.int64)
    for k in range(active.shape[0]):
        _advance(
            active[k],
            radii[k],
            pos,
            lw,
            hx,
            acc,
            steps,
            status,
            rng,
            first_dir,
            omega,
            ybuf,
            udir,
            near,
            fp,
            ip,
            lo,
            hi,
            kind,
            goals,
            tab_mass,
            tab_psi,
        )


@numba.njit(cache=True)
def accumulate_blocks(acc, steps, status, first_dir, omega, block):
    m, n = first_dir.shape
    n_blocks = (m + block - 1) // block
    out = np.zeros((n_blocks, block_width(n)))
    for b in range(n_blocks):
        _accumulate(
            out[b], b * block, min(m, (b + 1) * block), acc, steps, status, first_dir, omega, n
        )
    return out
