"""The hot loop: compiled walk-on-spheres steps for the screened Poisson equation.

Everything here is numba-compiled. The drivers take a problem tuple (and the lockstep one a
walk-state tuple) of flat arrays (layouts below), and unpack them once per block for the step;
``wosmanip.walk.walker`` is the typed Python front, and the goal models' own kernels are in
``_goals``. One function, ``_advance``, takes one sphere step of one walk. Two
drivers call it, one per backend of ``wosmanip.walk.backends``:

- ``run_compiled``: the distance function is itself compiled; each block of walks runs to completion
  inside one parallel loop iteration, with no Python call per step;
- ``advance_batch``: called once per lockstep step by the Python driver, after a batched Python
  distance function (Coal, say) has answered for all active walks.

Both give bit-identical results for the same distances, because every walk draws from its own
counter-based random stream (splitmix64 seeded by ``seed`` and the walk's global index) and block
sums are accumulated in walk order. So does ``_engine2d.run_compiled_2d``, ``run_compiled``
written out for two joints: the same operations in the same order, on scalars.

Walk model (see ``wosmanip.green`` for the sign convention): at x_k with safe radius R_k,
- the goal model's source, if any, contributes w_k times its term for the ball (step 0 excluded:
  that deterministic term is ``GoalModel.first_ball``);
- without importance sampling the weight is multiplied by C(R_k) and the next point is uniform on
  the sphere;
- with importance sampling the goal model draws the next point with density ∝ H (``_goals``)
  and the weight is multiplied by H(x_k)/H(y) and the draw's own correction;
- reflecting box axes fold the sampled point back into the box.
"""
# numba-stamp: domains/base.py=4cdefd327b8a walk/_goals.py=9f4a8e93a0f5 walk/_random.py=5b81ce100f2a walk/_tables.py=e033d1e951ea

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np

from ..domains.base import DISTANCE_SIGNATURE
from . import _goals as G
from ._random import stream_seed, uniform_direction
from ._tables import log_mass

# Walk outcomes (codes shared with wosmanip.walk.stats.WalkOutcome).
ACTIVE, BOUNDARY, GOAL, TRUNCATED, ESCAPED, KILLED, BAD_DISTANCE = 0, 1, 2, 3, 4, 5, 6
N_OUTCOMES = 7

# Box axis kinds.
AXIS_FREE, AXIS_ABSORBING, AXIS_REFLECTING = G.AXIS_FREE, G.AXIS_ABSORBING, G.AXIS_REFLECTING

# The problem is one tuple, packed once per Walker (``wosmanip.walk.walker.PackedProblem``):
#   (fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi)
# fp: float parameters, ip: integer parameters (layouts below), lo, hi, kind: the joint box
# (n,) each, goals: the goal model's centres (k, n), gp: its parameter block (``_goals``),
# tab_mass, tab_psi: the Bessel tables of ``_tables``.
P_FP, P_IP, P_LO, P_HI, P_KIND, P_GOALS, P_GP, P_TAB_MASS, P_TAB_PSI = range(9)
FP_EPS, FP_MU, FP_MAX_RADIUS, FP_REFLECT_CAP = range(4)
N_FP = 4
IP_DIM, IP_MAX_STEPS, IP_GOAL_KIND, IP_IMPORTANCE = range(4)
N_IP = 4
# The walk state is one tuple of per-walk arrays, m walks:
#   (pos (m, n), lw (m,), hx (m,), acc (m,), steps (m,) int64, status (m,) int8,
#    rng (m,) uint64, first_dir (m, n), omega (m,))
# lw: log weight, hx: ln H at the walk's point (importance sampling), acc: the walk's value
# sample, first_dir and omega: the first direction and weight (the gradient estimator).
# The scratch tuple (ybuf (n,), udir (n,), near (n,) int64) holds one walker's buffers.

LOG_UNDERFLOW = -700.0


@numba.njit(cache=True, inline="always")
def fold_reflecting(y, lo, hi, kind, n):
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


@numba.njit(cache=True, inline="always")
def walk_weight(lw):
    # exp(0) is exactly 1: an unweighted walk (no screening, no importance sampling) never
    # calls exp.
    return 1.0 if lw == 0.0 else np.exp(lw)


# --------------------------------------------------------------------------- one step
@numba.njit(cache=True, inline="always")
def _boundary_distances(x, r_obs, ip, lo, hi, kind, goals, gp):
    """(distance to the zero-value boundary, distance to the goal set) at x.

    The zero-value boundary is the obstacles (``r_obs``) and the absorbing box faces; reflecting
    faces are not a boundary. The goal distance is +inf for a goal model without a goal set.
    """
    n = ip[IP_DIM]
    radius = r_obs
    for a in range(n):
        if kind[a] == AXIS_ABSORBING:
            radius = min(radius, x[a] - lo[a], hi[a] - x[a])
    d_goal = G.goal_distance(ip[IP_GOAL_KIND], x, goals, gp, n)
    return radius, d_goal


@numba.njit(cache=True)
def boundary_distances(x, r_obs, problem):
    """``_boundary_distances`` for the problem tuple (for the Python front)."""
    return _boundary_distances(x, r_obs, problem[P_IP], problem[P_LO], problem[P_HI],
                               problem[P_KIND], problem[P_GOALS], problem[P_GP])  # fmt: skip


# The step takes the arrays themselves, unpacked from the tuples once per block of walks:
# unpacking them at every step cost numba a reference-count update per array and step, and the
# walk step 2.3x its time (planar problem, demos/step_time_before_after.py).
@numba.njit(cache=True, inline="always")
def _advance(
    i, r_obs,
    pos, lw, hx, acc, steps, status, rng, first_dir, omega,
    ybuf, udir, near,
    fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi,
):  # fmt: skip
    """One sphere step of walk i, whose obstacle clearance is ``r_obs``."""
    n = ip[IP_DIM]
    eps = fp[FP_EPS]
    mu = fp[FP_MU]
    nu = 0.5 * n - 1.0
    gk = ip[IP_GOAL_KIND]
    # The radius cap is finite exactly when an axis reflects (reflecting axes have finite limits).
    reflecting = fp[FP_REFLECT_CAP] < np.inf
    x = pos[i]
    if np.isnan(r_obs):  # reported by the driver as an error, never averaged in
        status[i] = BAD_DISTANCE
        return
    radius, d_goal = _boundary_distances(x, r_obs, ip, lo, hi, kind, goals, gp)
    full = min(radius, d_goal)

    if full <= eps:
        if d_goal <= radius:
            acc[i] += G.goal_value(gk, gp) * walk_weight(lw[i])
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

    if steps[i] > 0:  # the first ball's source term is the goal model's deterministic part
        term = G.source_term(gk, x, goals, gp, full, lo, hi, kind, reflecting, n, mu, near,
                             tab_mass, tab_psi)  # fmt: skip
        if term != 0.0:
            acc[i] += G.source_strength(gk, gp) * walk_weight(lw[i]) * term

    if ip[IP_IMPORTANCE] == 1:
        correction = G.sample_importance(
            gk, rng, i, x, hx[i], full, goals, gp, n, mu, nu, ybuf, udir, tab_mass, tab_psi
        )
        log_hy = G.log_h(gk, ybuf, goals, gp, mu, nu, tab_psi)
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
        omega[i] = walk_weight(lw[i])

    if reflecting and fold_reflecting(ybuf, lo, hi, kind, n) and ip[IP_IMPORTANCE] == 1:
        log_hy = G.log_h(gk, ybuf, goals, gp, mu, nu, tab_psi)
    hx[i] = log_hy
    for a in range(n):
        x[a] = ybuf[a]
    steps[i] += 1
    if lw[i] < LOG_UNDERFLOW:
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
def accumulate_walks(row, i0, i1, acc, steps, status, first_dir, omega, n):
    """Add the sums of walks [i0, i1) to one block row (layout above), in walk order."""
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
def _start_log_h(x0, problem):
    """ln H(x0) of the importance-sampling density (0 without importance sampling)."""
    ip = problem[P_IP]
    if ip[IP_IMPORTANCE] != 1:
        return 0.0
    n = ip[IP_DIM]
    mu = problem[P_FP][FP_MU]
    return G.log_h(ip[IP_GOAL_KIND], x0, problem[P_GOALS], problem[P_GP], mu, 0.5 * n - 1.0,
                   problem[P_TAB_PSI])  # fmt: skip


#: The state of m lockstep walks (``new_batch``; the compiled loop keeps the same arrays per
#: task): positions (m, n), log weights, ln H at the positions (importance sampling), the
#: accumulated estimates, step counts, status codes, random stream states, and the first
#: step's direction (m, n) with its weight (the gradient's terms). numba passes it as a tuple.
WalkState = namedtuple(
    "WalkState",
    ["pos", "log_weight", "log_h", "acc", "steps", "status", "rng", "first_dir", "omega"],
)
#: Per-step scratch of ``_advance``: a sphere point, a unit direction, the near-axis flags.
StepScratch = namedtuple("StepScratch", ["point", "direction", "near"])


@numba.njit(cache=True)
def _new_walks(m, n):
    walks = WalkState(
        np.empty((m, n)),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m, dtype=np.int64),
        np.empty(m, dtype=np.int8),
        np.empty(m, dtype=np.uint64),
        np.zeros((m, n)),
        np.zeros(m),
    )
    scratch = StepScratch(np.empty(n), np.empty(n), np.empty(n, dtype=np.int64))
    return walks, scratch


@numba.njit(cache=True)
def _init_walks(walks, x0, seed, walk_offset, log_h0):
    _init_arrays(walks.pos, walks.log_weight, walks.log_h, walks.acc, walks.steps, walks.status,
                 walks.rng, x0, seed, walk_offset, log_h0)  # fmt: skip


@numba.njit(cache=True)
def _init_arrays(pos, lw, hx, acc, steps, status, rng, x0, seed, walk_offset, log_h0):
    for i in range(pos.shape[0]):
        pos[i, :] = x0
        lw[i] = 0.0
        hx[i] = log_h0
        acc[i] = 0.0
        steps[i] = 0
        status[i] = ACTIVE
        rng[i] = stream_seed(seed, walk_offset + i)


_F8 = numba.types.float64[::1]
#: The problem tuple's type (layout above).
PROBLEM_TYPE = numba.types.Tuple(
    (
        _F8,
        numba.types.int64[::1],
        _F8,
        _F8,
        numba.types.int8[::1],
        numba.types.float64[:, ::1],
        _F8,
        _F8,
        _F8,
    )
)
RUN_SIGNATURE = numba.types.float64[:, ::1](
    numba.types.FunctionType(DISTANCE_SIGNATURE),
    _F8,
    _F8,
    numba.types.int64,
    numba.types.int64,
    numba.types.uint64,
    numba.types.int64,
    PROBLEM_TYPE,
    numba.types.int64[::1],
    numba.types.int64,
)


#: Walks per parallel task of ``run_compiled``: a planner's 32-walk estimate is one block of
#: 256, and a block per task left every thread but one idle; 16 keeps two threads busy.
CHUNK = 16
#: Blocks per group (``run_compiled``): the walks of a group keep their outcomes until its
#: blocks are summed, so memory stays bounded for any walk count.
GROUP_BLOCKS = 64


@numba.njit(RUN_SIGNATURE, cache=True, parallel=True, nogil=True)
def run_compiled(dist_fn, dist_data, x0, n_walks, block, seed, walk_offset, problem, stop,
                 memo):  # fmt: skip
    """Run ``n_walks`` walks from x0 with a compiled distance; returns per-block sums.

    It holds no GIL, so another thread can watch the clock and Ctrl-C: once it sets ``stop[0]``
    to nonzero every walk ends at its next step, and the sums are incomplete (to be discarded).

    Walks run in parallel tasks of ``CHUNK`` walks, a group of ``GROUP_BLOCKS`` blocks at a
    time; each walk's outcome is kept, and the group's blocks are then summed in walk order.
    Every walk draws from its own stream, so the sums have the same bits as one task per
    block, however many threads run them.

    ``memo`` > 0 (``CompiledDistance.memo``): each walk keeps its memo after its point, in
    x = [position (n), memo] given to ``dist_fn``; every walk starts from the memo recorded at
    x0, and before each call the last float says how far the walk moved since the last one.
    ``dist_data`` is shared and only read. The distances are the same, so are the bits.
    """
    n = x0.shape[0]
    n_blocks = (n_walks + block - 1) // block
    out = np.zeros((n_blocks, block_width(n)))
    log_h0 = _start_log_h(x0, problem)
    fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi = problem
    # Every walk starts at x0: its first clearance is computed once, not once per walk, and so
    # is the memo there.
    x0m = np.zeros(n + memo)
    x0m[:n] = x0
    if memo > 0:
        x0m[n + memo - 1] = np.inf
    r0 = dist_fn(x0m, dist_data)
    group = GROUP_BLOCKS * block
    for g0 in range(0, n_walks, group):
        gm = min(group, n_walks - g0)
        g_acc = np.empty(gm)
        g_steps = np.empty(gm, dtype=np.int64)
        g_status = np.empty(gm, dtype=np.int8)
        g_first_dir = np.empty((gm, n))
        g_omega = np.empty(gm)
        # The walk state is made inside the parallel loop as plain arrays, not as a tuple:
        # numba's parfor lowering lost the writes made through a tuple built there, and a
        # block run by a separate compiled function made the planar walk step 2.4x slower.
        for c in numba.prange((gm + CHUNK - 1) // CHUNK):
            i0 = c * CHUNK
            m = min(CHUNK, gm - i0)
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
            xm = np.empty(n + memo)  # the point and its memo (memo > 0)
            _init_arrays(pos, lw, hx, acc, steps, status, rng, x0, seed, walk_offset + g0 + i0,
                         log_h0)  # fmt: skip
            for i in range(m):
                r_obs = r0
                if memo > 0:
                    xm[:] = x0m
                while stop[0] == 0:
                    _advance(i, r_obs,
                             pos, lw, hx, acc, steps, status, rng, first_dir, omega, ybuf, udir,
                             near, fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi)  # fmt: skip
                    if status[i] != ACTIVE:
                        break
                    if memo > 0:
                        moved = 0.0
                        for a in range(n):
                            moved += (pos[i, a] - xm[a]) ** 2
                            xm[a] = pos[i, a]
                        xm[n + memo - 1] = np.sqrt(moved)
                        r_obs = dist_fn(xm, dist_data)
                    else:
                        r_obs = dist_fn(pos[i], dist_data)
            for i in range(m):
                g_acc[i0 + i] = acc[i]
                g_steps[i0 + i] = steps[i]
                g_status[i0 + i] = status[i]
                g_omega[i0 + i] = omega[i]
                for a in range(n):
                    g_first_dir[i0 + i, a] = first_dir[i, a]
        for b in range(g0 // block, (g0 + gm + block - 1) // block):
            i0 = b * block - g0
            accumulate_walks(out[b], i0, min(i0 + block, gm), g_acc, g_steps, g_status,
                             g_first_dir, g_omega, n)  # fmt: skip
    return out


@numba.njit(cache=True)
def new_batch(x0, m, seed, walk_offset, problem):
    """The walk state of m lockstep walks from x0, with streams from ``walk_offset`` on."""
    walks, _ = _new_walks(m, x0.shape[0])
    _init_walks(walks, x0, seed, walk_offset, _start_log_h(x0, problem))
    return walks


@numba.njit(cache=True)
def advance_batch(active, radii, walks, problem):
    """One lockstep step for the walks ``active`` (indices), given their obstacle clearances."""
    w = walks
    scratch = _new_walks(0, w.pos.shape[1])[1]
    fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi = problem
    for k in range(active.shape[0]):
        _advance(active[k], radii[k],
                 w.pos, w.log_weight, w.log_h, w.acc, w.steps, w.status, w.rng, w.first_dir,
                 w.omega, scratch.point, scratch.direction, scratch.near,
                 fp, ip, lo, hi, kind, goals, gp, tab_mass, tab_psi)  # fmt: skip


@numba.njit(cache=True)
def accumulate_blocks(walks, block):
    """Per-block sums of finished lockstep walks, in walk order."""
    m, n = walks.first_dir.shape
    n_blocks = (m + block - 1) // block
    out = np.zeros((n_blocks, block_width(n)))
    for b in range(n_blocks):
        accumulate_walks(out[b], b * block, min(m, (b + 1) * block), walks.acc, walks.steps,
                         walks.status, walks.first_dir, walks.omega, n)  # fmt: skip
    return out
