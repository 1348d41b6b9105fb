"""The compiled walk loop for two joints: ``_engine.run_compiled`` with the walk in registers.

Both of the paper's test cases have two joints (the planar environment and the RR arm). There a
walk step costs little more than its distance query, and the generic loop's bookkeeping (the walk
state read from and written back to per-walk arrays at every step, loops over n axes) is about a
fifth of the step: on the RR arm at the paper's start, one thread, this loop takes 54 ns per step
and the generic one 69 (one 2-core AMD EPYC machine).

``run_compiled_2d`` takes the arguments of ``run_compiled`` and returns the same block sums, bit
for bit: each walk does the same floating-point operations in the same order, on scalars
(``tests/walk/test_engine2d.py`` compares the two). It runs the problems that ``applies``
accepts. Importance sampling needs n ≥ 3 (``GoalModel.check_importance``), and reflecting axes
stay in the generic loop: they are rare with two joints, and their folds and mirror images,
even behind a flag that is false, cost the RR step a few per cent.
"""
# numba-stamp: walk/_engine.py=263064b8a0c8 walk/_goals.py=9f4a8e93a0f5 walk/_random.py=5b81ce100f2a walk/_tables.py=e033d1e951ea

from __future__ import annotations

import numba
import numpy as np

from . import _engine as E
from . import _goals as G
from ._random import stream_seed, uniform_direction_2d
from ._tables import log_mass


def applies(problem_args: tuple) -> bool:
    """Whether ``run_compiled_2d`` runs this problem tuple: two joints, no reflecting axis and
    no importance sampling."""
    fp, ip = problem_args[E.P_FP], problem_args[E.P_IP]
    no_reflection = (
        fp[E.FP_REFLECT_CAP] == np.inf
    )  # the cap is finite exactly when an axis reflects
    return bool(ip[E.IP_DIM] == 2 and ip[E.IP_IMPORTANCE] == 0 and no_reflection)


@numba.njit(cache=True, inline="always")
def _absorbing_limits(lo, hi, kind, a):
    # A face that is not absorbing is no boundary: infinite limits leave the radius's min alone
    # (x - (-inf) = inf - x = inf).
    if kind[a] == E.AXIS_ABSORBING:
        return lo[a], hi[a]
    return -np.inf, np.inf


# No division here has a zero divisor (radii exceed eps > 0, the polar pair's r² > 0), so numpy's
# error model only drops Python's zero checks from the loop.
@numba.njit(E.RUN_SIGNATURE, cache=True, parallel=True, nogil=True, error_model="numpy")
def run_compiled_2d(dist_fn, dist_data, x0, n_walks, block, seed, walk_offset, problem, stop,
                    memo):  # fmt: skip
    """``_engine.run_compiled`` for a problem that ``applies`` (its distance keeps no memo:
    ``memo`` is not used, and the shared data's move slot, -1, keeps the distance plain)."""
    n = 2
    n_blocks = (n_walks + block - 1) // block
    out = np.zeros((n_blocks, E.block_width(n)))
    fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi = problem
    eps, mu, max_radius = fp[E.FP_EPS], fp[E.FP_MU], fp[E.FP_MAX_RADIUS]
    max_steps, gk = ip[E.IP_MAX_STEPS], ip[E.IP_GOAL_KIND]
    strength, goal_value = G.source_strength(gk, gp), G.goal_value(gk, gp)
    lo0, hi0 = _absorbing_limits(lo, hi, kind, 0)
    lo1, hi1 = _absorbing_limits(lo, hi, kind, 1)
    r0 = dist_fn(x0, dist_data)
    for b in numba.prange(n_blocks):
        m = min(block, n_walks - b * block)
        acc = np.empty(m)
        steps = np.empty(m, dtype=np.int64)
        status = np.empty(m, dtype=np.int8)
        first_dir = np.zeros((m, n))
        omega = np.zeros(m)
        xb = np.empty(n)  # the walk's point, for the distance and the goal kernels
        near = np.empty(n, dtype=np.int64)
        for i in range(m):
            rng = stream_seed(seed, walk_offset + b * block + i)
            x_0, x_1 = x0[0], x0[1]
            xb[0], xb[1] = x_0, x_1
            lw = 0.0
            value = 0.0
            k = 0
            outcome = E.ACTIVE
            r_obs = r0
            while stop[0] == 0:
                if np.isnan(r_obs):
                    outcome = E.BAD_DISTANCE
                    break
                radius = min(min(r_obs, x_0 - lo0, hi0 - x_0), x_1 - lo1, hi1 - x_1)
                d_goal = G.goal_distance(gk, xb, goals, gp, n)
                full = min(radius, d_goal)
                if full <= eps:
                    if d_goal <= radius:
                        value += goal_value * E.walk_weight(lw)
                        outcome = E.GOAL
                    else:
                        outcome = E.BOUNDARY
                    break
                if k >= max_steps:
                    outcome = E.TRUNCATED
                    break
                if full > max_radius:
                    outcome = E.ESCAPED
                    break
                if k > 0:
                    term = G.source_term(gk, xb, goals, gp, full, lo, hi, kind, False, n, mu, near,
                                         tab_mass, tab_psi)  # fmt: skip
                    if term != 0.0:
                        value += strength * E.walk_weight(lw) * term
                rng, u_0, u_1 = uniform_direction_2d(rng)
                y_0 = x_0 + full * u_0
                y_1 = x_1 + full * u_1
                if mu > 0.0:
                    lw += log_mass(tab_mass, mu * full)
                if k == 0:
                    first_dir[i, 0] = (y_0 - x_0) / full
                    first_dir[i, 1] = (y_1 - x_1) / full
                    omega[i] = E.walk_weight(lw)
                x_0, x_1 = y_0, y_1
                xb[0], xb[1] = x_0, x_1
                k += 1
                if lw < E.LOG_UNDERFLOW:
                    outcome = E.KILLED
                    break
                r_obs = dist_fn(xb, dist_data)
            acc[i] = value
            steps[i] = k
            status[i] = outcome
        E.accumulate_walks(out[b], 0, m, acc, steps, status, first_dir, omega, n)
    return out
