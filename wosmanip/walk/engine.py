"""WoS estimates of u(x0) and ∇u(x0) for the screened Poisson equation.

``estimate`` is the single entry point. It takes a domain (anything with ``clearance(points)``, or
a bare batched function), a query point, a goal model, walk settings and optional joint limits,
and returns an ``Estimate`` with standard errors and walk statistics.

Estimators, for walks x_0 = x0, x_1, … with safe radii R_k (see ``_engine`` for the details):

    u(x0)  ≈ mean[U] + G_B(x0, z)·1{z ∈ B_0},
    ∇u(x0) ≈ (W(R_0)/C(R_0))·mean[U·v - β·ω·v] + ∇G_B(x0, z)·1{z ∈ B_0},

where U is a walk's value sample after its first step, v its first direction, ω the first step's
weight (zero-mean control variate ω·v) and β the per-axis regression coefficient.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import time
import warnings
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import kernels
from .._validate import as_point
from ..domains.base import CompiledDistance, Domain
from ..domains.box import Box
from ..errors import InvalidInputError, TimeBudgetExceeded, WosmanipWarning
from ..pde import GoalBall, GoalModel, PointSource
from . import _engine as E
from ._tables import log_mass_table, log_psi_table
from .settings import WalkSettings
from .stats import WalkBatch, WalkStats

__all__ = ["Estimate", "estimate", "safe_radius"]

log = logging.getLogger(__name__)

_BLOCK = 256  # walks per accumulation block; fixed, so results do not depend on threads or batches
_WEIGHT_SHARE_WARN = 0.2
# Large walk counts run in batches of whole blocks, each folded into the running sums at once,
# so memory stays constant. Batches grow or shrink to about _BATCH_SECONDS each; their size
# never changes the result. Compiled walks run on a worker thread without the GIL while the
# calling thread keeps the deadline and Ctrl-C (``_watched``).
_FIRST_BATCH = 16 * _BLOCK  # walks
_MAX_BATCH = 2**22  # walks
_BATCH_SECONDS = 0.2

DistanceLike = Domain | Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class Estimate:
    """A WoS estimate at one point.

    Attributes:
        point: query point x0, shape (n,).
        value: estimate of u(x0).
        value_se: its standard error.
        gradient: estimate of ∇u(x0), shape (n,).
        gradient_se: per-component standard errors, shape (n,).
        safe_radius: radius R_0 of the first ball, [length].
        stats: walk statistics.
        batch: the raw mergeable sums (for adaptive budgets).
    """

    point: NDArray[np.float64]
    value: float
    value_se: float
    gradient: NDArray[np.float64]
    gradient_se: NDArray[np.float64]
    safe_radius: float
    stats: WalkStats
    batch: WalkBatch

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit gradient direction, shape (n,); zeros if the gradient is zero."""
        norm = float(np.linalg.norm(self.gradient))
        return self.gradient / norm if norm > 0 else np.zeros_like(self.gradient)

    @property
    def direction_se(self) -> float:
        """Angular standard error of the direction, ≈ |SE_⊥| / |∇u|, [rad]; inf if ∇u = 0."""
        norm = float(np.linalg.norm(self.gradient))
        if norm == 0 or not np.isfinite(norm):
            return float("inf")
        d = self.gradient / norm
        # Error components perpendicular to the estimate move its direction.
        perp2 = float(np.sum(self.gradient_se**2) - np.sum((d * self.gradient_se) ** 2))
        return float(np.sqrt(max(perp2, 0.0)) / norm)


@dataclass(frozen=True)
class _Problem:
    """Everything the compiled engine needs, packed once per call."""

    fp: NDArray[np.float64]
    ip: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    kind: NDArray[np.int8]
    goals: NDArray[np.float64]
    tab_mass: NDArray[np.float64]
    tab_psi: NDArray[np.float64]

    def args(self) -> tuple:
        return (
            self.fp,
            self.ip,
            self.lo,
            self.hi,
            self.kind,
            self.goals,
            self.tab_mass,
            self.tab_psi,
        )


def _pack(dim: int, goal: GoalModel, settings: WalkSettings, box: Box | None) -> _Problem:
    mu = float(np.sqrt(settings.screening))
    nu = dim / 2 - 1
    if box is None:
        lo, hi = np.full(dim, -np.inf), np.full(dim, np.inf)
        kind = np.zeros(dim, dtype=np.int8)
    else:
        lo, hi, kind = np.array(box.lower), np.array(box.upper), box.axis_kinds()
    refl = kind == E.AXIS_REFLECTING
    # A ball wider than a reflecting axis would need multiple images; capping it is always safe.
    cap = float(np.min((hi - lo)[refl])) if np.any(refl) else np.inf
    fp = np.zeros(E.N_FP)
    fp[E.FP_EPS] = settings.eps
    fp[E.FP_MU] = mu
    fp[E.FP_MAX_RADIUS] = settings.max_radius
    fp[E.FP_REFLECT_CAP] = cap
    ip = np.zeros(E.N_IP, dtype=np.int64)
    ip[E.IP_DIM] = dim
    ip[E.IP_MAX_STEPS] = settings.max_steps
    ip[E.IP_IMPORTANCE] = int(settings.importance)
    if isinstance(goal, GoalBall):
        ip[E.IP_GOAL_KIND] = E.GOAL_BALLS
        fp[E.FP_GOAL_RADIUS] = goal.radius
        fp[E.FP_GOAL_VALUE] = goal.value
    else:
        ip[E.IP_GOAL_KIND] = E.GOAL_POINT_SOURCE
        fp[E.FP_SOURCE] = goal.strength
    # Copies: the compiled signature takes writeable arrays; the cached tables are read-only.
    tab_psi = log_psi_table(nu).copy()
    return _Problem(
        fp, ip, lo, hi, kind, np.array(goal.centers), log_mass_table(nu).copy(), tab_psi
    )


def _check(
    domain: DistanceLike, x0: ArrayLike, goal: GoalModel, settings: WalkSettings, box: Box | None
) -> tuple[NDArray[np.float64], Callable, CompiledDistance | None]:
    if not isinstance(settings, WalkSettings):
        raise InvalidInputError(
            f"settings must be a WalkSettings, got {type(settings).__name__}",
            name="settings",
            value=settings,
        )
    if not isinstance(goal, PointSource | GoalBall):
        raise InvalidInputError(
            f"goal must be a PointSource or a GoalBall, got {goal!r}", name="goal", value=goal
        )
    dim = getattr(domain, "dim", None)
    x = as_point(x0, "x0", dim)
    n = x.shape[0]
    if n < 2:
        raise InvalidInputError(f"the dimension must be >= 2, got {n}", name="x0", value=x0)
    if goal.dim != n:
        raise InvalidInputError(
            f"goal has dimension {goal.dim}, expected {n} (that of x0)", name="goal", value=goal
        )
    if box is not None and box.dim != n:
        raise InvalidInputError(
            f"box has dimension {box.dim}, expected {n} (that of x0)", name="box", value=box
        )
    if box is not None and not box.contains(x):
        raise InvalidInputError(
            f"x0 = {x.tolist()} lies outside the box [{box.lower.tolist()}, {box.upper.tolist()}]",
            name="x0",
            value=x0,
        )
    if settings.importance:
        if not isinstance(goal, GoalBall):
            raise InvalidInputError(
                "importance sampling needs a GoalBall goal: a point source lies"
                " inside the walk's balls, where the h-transform does not "
                "telescope",
                name="importance",
                value=True,
            )
        if n < 3:
            raise InvalidInputError(
                "importance sampling needs dimension n >= 3 (the 2-D Green's "
                f"function is not positive), got n = {n}",
                name="importance",
                value=True,
            )
        if box is not None and np.any(box.reflecting) and settings.screening == 0.0:
            warnings.warn(
                "importance sampling with reflecting limits at screening 0: each fold multiplies "
                "the weight by H(fold(y))/H(y) >= 1 and the weights become heavy-tailed (in 7-D "
                "some walks weighed 5000x the others). Use screening >= 1 or absorbing limits.",
                WosmanipWarning,
                stacklevel=3,
            )
    compiled = getattr(domain, "compiled", None)
    if hasattr(domain, "clearance"):
        clearance = domain.clearance
    elif callable(domain):
        clearance = domain
    else:
        raise InvalidInputError(
            f"domain must have a clearance(points) method or be callable, got"
            f" {type(domain).__name__}",
            name="domain",
            value=domain,
        )
    return x, clearance, compiled


def _clearance_checked(clearance: Callable, points: NDArray[np.float64]) -> NDArray[np.float64]:
    d = np.asarray(clearance(points), dtype=float)
    if d.shape != (points.shape[0],):
        raise InvalidInputError(
            f"the distance function returned shape {d.shape} for "
            f"{points.shape[0]} points, expected ({points.shape[0]},)",
            name="domain",
            value=d.shape,
        )
    if np.any(np.isnan(d)):
        bad = points[np.isnan(d)][0]
        raise InvalidInputError(
            f"the distance function returned NaN at {bad.tolist()}", name="domain", value=bad
        )
    return d


def safe_radius(
    domain: DistanceLike,
    x0: ArrayLike,
    goal: GoalModel,
    *,
    box: Box | None = None,
    eps: float = 0.0,
    max_radius: float = float("inf"),
) -> float:
    """Radius of the first walk ball at x0: min(clearance, absorbing faces, goal distance).

    Reflecting faces do not count, but the radius is capped at the narrowest reflecting axis.
    """
    settings = WalkSettings(n_walks=1, eps=max(eps, 1e-300), max_radius=max_radius)
    x, clearance, _ = _check(domain, x0, goal, settings, box)
    prob = _pack(x.shape[0], goal, settings, box)
    r_obs = float(_clearance_checked(clearance, x[None, :])[0])
    radius, d_goal = E.boundary_distances(
        x, r_obs, prob.fp, prob.ip, prob.lo, prob.hi, prob.kind, prob.goals
    )
    return float(min(radius, d_goal, prob.fp[E.FP_REFLECT_CAP]))


@contextlib.contextmanager
def _threads(n_threads: int | None) -> Iterator[None]:
    old = numba.get_num_threads()
    want = (
        numba.config.NUMBA_NUM_THREADS
        if n_threads is None
        else min(n_threads, numba.config.NUMBA_NUM_THREADS)
    )
    numba.set_num_threads(want)
    try:
        yield
    finally:
        numba.set_num_threads(old)


def _fold(total: NDArray[np.float64] | None, rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """Add block sums ``rows`` (m, width) to the running ``total`` (width,), in walk order.

    numpy reduces axis 0 row after row, so folding batch after batch gives the same bits as
    summing every block row at once: batch boundaries never change a result.
    """
    stacked = rows if total is None else np.vstack([total[None, :], rows])
    out = stacked.sum(axis=0)
    out[E.S_MAX_STEPS] = stacked[:, E.S_MAX_STEPS].max()
    out[E.S_MAX_ABS_U] = stacked[:, E.S_MAX_ABS_U].max()
    return out


def _next_batch(size: int, seconds: float) -> int:
    """The next batch size [walks]: whole blocks, about ``_BATCH_SECONDS`` long."""
    if seconds <= 0:
        want = 2 * size
    else:
        want = int(size * min(max(_BATCH_SECONDS / seconds, 0.25), 4.0))
    return int(min(max(want // _BLOCK, 1) * _BLOCK, _MAX_BATCH))


def _run_batches(run_batch, n_walks: int, total, deadline: float | None, first: int):
    """Run ``n_walks`` walks as ``run_batch(start, m)`` over batches of whole blocks, folding the
    block sums of each into ``total``.

    ``run_batch`` returns None when the deadline (``time.monotonic()`` [s]) stopped it; that
    batch is dropped whole, so the walks kept are [0, done) and their estimate is unbiased.
    Returns (total, walks done).
    """
    done = 0
    size = max(_BLOCK, (first // _BLOCK) * _BLOCK)
    while done < n_walks:
        if deadline is not None and time.monotonic() >= deadline:
            break
        m = min(size, n_walks - done)
        t0 = time.perf_counter()
        rows = run_batch(done, m)
        if rows is None:
            break
        total = _fold(total, rows)
        done += m
        size = _next_batch(size, time.perf_counter() - t0)
    return total, done


_POLL = 0.05  # [s] how often the calling thread looks at the clock while walks run
_pool: ThreadPoolExecutor | None = None


def _walk_thread() -> ThreadPoolExecutor:
    """The one thread compiled walks run on (one, so its OpenMP team is made once)."""
    global _pool
    if _pool is None:
        _pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wosmanip-walks")
    return _pool


def _watched(job: Callable[[], NDArray[np.float64]], stop, deadline: float | None):
    """Run ``job`` (compiled walks that poll ``stop[0]``) on the walk thread while this thread
    keeps the clock and Ctrl-C: past the deadline, or on KeyboardInterrupt (re-raised once the
    walks have stopped, within one walk step), it sets ``stop[0]``."""
    future = _walk_thread().submit(job)
    try:
        while True:
            try:
                return future.result(timeout=_POLL)
            except concurrent.futures.TimeoutError:
                if deadline is not None and time.monotonic() >= deadline:
                    stop[0] = 1
    except KeyboardInterrupt:
        stop[0] = 1
        concurrent.futures.wait([future])
        raise


def _run_python(clearance, x0, settings, prob, walk_offset, log_h0, start, m, deadline):
    """Lockstep driver for a Python distance function: one batched call per step.

    Runs walks [start, start + m) of the estimate; returns their block sums, or None when the
    deadline passed first.
    """
    rows = []
    batch = max(_BLOCK, (settings.batch_size // _BLOCK) * _BLOCK)
    for first in range(start, start + m, batch):
        m_b = min(batch, start + m - first)
        part = _run_python_batch(clearance, x0, settings, prob, walk_offset + first, m_b, log_h0,
                                 deadline)  # fmt: skip
        if part is None:
            return None
        rows.append(part)
    return np.vstack(rows)


def _run_python_batch(clearance, x0, settings, prob, offset, m, log_h0, deadline):
    """Walks [offset, offset + m) in lockstep; returns their block sums (None: deadline)."""
    n = x0.shape[0]
    pos = np.empty((m, n))
    lw, hx, acc = np.empty(m), np.empty(m), np.empty(m)
    steps = np.empty(m, dtype=np.int64)
    status = np.empty(m, dtype=np.int8)
    rng = np.empty(m, dtype=np.uint64)
    first_dir, omega = np.zeros((m, n)), np.zeros(m)
    E.init_batch(x0, settings.seed, offset, pos, lw, hx, acc, steps, status, rng, log_h0)
    # Each pass advances every active walk by one step or ends it; max_steps + 2 passes suffice.
    for _ in range(settings.max_steps + 2):
        active = np.flatnonzero(status == E.ACTIVE)
        if active.size == 0:
            break
        if deadline is not None and time.monotonic() >= deadline:
            return None
        radii = _clearance_checked(clearance, pos[active])
        E.advance_batch(
            active, radii, pos, lw, hx, acc, steps, status, rng, first_dir, omega, *prob.args()
        )
    return E.accumulate_blocks(acc, steps, status, first_dir, omega, _BLOCK)


def estimate(
    domain: DistanceLike,
    x0: ArrayLike,
    goal: GoalModel,
    settings: WalkSettings | None = None,
    *,
    box: Box | None = None,
    walk_offset: int = 0,
    previous: Estimate | None = None,
    deadline: float | None = None,
) -> Estimate:
    """Estimate u(x0) and ∇u(x0) for -Δu + c·u = f with walk-on-spheres.

    Walks run in batches of whole 256-walk blocks, each folded into the running sums, so memory
    does not grow with ``settings.n_walks`` and the result has the same bits however the walks
    are batched. The deadline and Ctrl-C are honoured within about 0.05 s, even inside one
    batch: compiled walks run on a worker thread that stops at its next step when asked, and
    the batch it was in is dropped.

    Args:
        domain: an object with ``clearance(points)`` (and, for speed, ``compiled``), or a batched
            function; points (m, n) -> lower bounds on the obstacle distance (m,), [length].
        x0: query point, shape (n,); its safe radius must be > 0.
        goal: ``PointSource`` or ``GoalBall``.
        settings: walk settings; defaults to ``WalkSettings()``.
        box: joint limits, absorbing or reflecting; None for none.
        walk_offset: index of the first walk's random stream. Estimates with disjoint walk ranges
            are independent and their ``batch`` objects merge.
        previous: an estimate at the same x0 with the same goal and settings, from a disjoint walk
            range; its walks are merged in (for adaptive walk budgets), with the same bits as
            one estimate over both ranges.
        deadline: a ``time.monotonic()`` time [s]; once it has passed the walks stop.

    Returns:
        The estimate, with standard errors and walk statistics.

    Raises:
        InvalidInputError: on a wrong dimension, non-finite input, or a query point with safe
            radius ≤ 0 (outside the domain or on its boundary).
        TimeBudgetExceeded: the deadline passed before every walk ran; its ``partial`` is the
            estimate of the walks run so far.
        KeyboardInterrupt: Ctrl-C, raised once the walks have stopped.
    """
    settings = WalkSettings() if settings is None else settings
    x, clearance, compiled = _check(domain, x0, goal, settings, box)
    n = x.shape[0]
    prob = _pack(n, goal, settings, box)

    r_obs = float(_clearance_checked(clearance, x[None, :])[0])
    radius, d_goal = E.boundary_distances(
        x, r_obs, prob.fp, prob.ip, prob.lo, prob.hi, prob.kind, prob.goals
    )
    r0 = float(min(radius, d_goal, prob.fp[E.FP_REFLECT_CAP]))
    if not r0 > 0:
        where = "inside the goal set" if d_goal <= 0 else "outside the domain or on its boundary"
        raise InvalidInputError(
            f"x0 = {x.tolist()} has safe radius {r0:.3g} <= 0: it lies {where}", name="x0", value=x0
        )
    if r0 <= settings.eps:
        log.debug(
            "x0 lies in the eps-shell (R0 = %g <= eps = %g): every walk ends at once",
            r0,
            settings.eps,
        )

    log_h0 = 0.0
    if settings.importance:
        log_h0 = float(E._log_h(x, prob.goals, prob.fp[E.FP_MU], n / 2 - 1, prob.tab_psi))

    if previous is not None and not np.array_equal(previous.point, x):
        raise InvalidInputError(
            f"previous estimate is at {previous.point.tolist()}, not at x0 = {x.tolist()}",
            name="previous",
            value=previous,
        )
    if compiled is not None:

        def run_batch(start: int, m: int) -> NDArray[np.float64] | None:
            stop = np.zeros(1, dtype=np.int64)

            def job() -> NDArray[np.float64]:
                with _threads(settings.n_threads):  # thread-local in numba: set on the walk thread
                    return E.run_compiled(
                        compiled.fn,
                        compiled.data,
                        x,
                        m,
                        _BLOCK,
                        np.uint64(settings.seed),
                        walk_offset + start,
                        log_h0,
                        *prob.args(),
                        stop,
                    )

            rows = _watched(job, stop, deadline)
            return None if stop[0] else rows

        first = _FIRST_BATCH
    else:

        def run_batch(start: int, m: int) -> NDArray[np.float64] | None:
            with _threads(settings.n_threads):
                return _run_python(
                    clearance, x, settings, prob, walk_offset, log_h0, start, m, deadline
                )

        first = max(_FIRST_BATCH, settings.batch_size)
    start_total = None if previous is None else previous.batch.total()
    total, done = _run_batches(run_batch, settings.n_walks, start_total, deadline, first)
    if total is None:
        raise TimeBudgetExceeded(
            f"deadline passed before the first walks at x0 = {x.tolist()}", partial=None
        )
    batch = WalkBatch(total[None, :], n)
    bad = int(batch.total()[E.S_OUTCOMES + E.BAD_DISTANCE])
    if bad:
        raise InvalidInputError(
            f"the distance function returned NaN for {bad} of "
            f"{done} walks started at x0 = {x.tolist()}",
            name="domain",
            value=domain,
        )
    result = _finish(batch, x, goal, settings, r0, box)
    if done < settings.n_walks:
        raise TimeBudgetExceeded(
            f"deadline passed after {done} of {settings.n_walks} walks at x0 = {x.tolist()}",
            partial=result,
        )
    return result


def _source_images(
    z: NDArray[np.float64], x: NDArray[np.float64], radius: float, box: Box | None
) -> list[NDArray[np.float64]]:
    """z and its mirror images across the reflecting faces that lie within ``radius`` of x."""
    images = [z]
    if box is None:
        return images
    for a in np.flatnonzero(box.reflecting):
        lo, hi = box.lower[a], box.upper[a]
        new = []
        for face in (lo, hi):
            if abs(x[a] - face) < radius:
                for img in images:
                    mirrored = img.copy()
                    mirrored[a] = 2.0 * face - img[a]
                    new.append(mirrored)
        images += new
    return [img for img in images if np.linalg.norm(img - x) < radius]


def _finish(
    batch: WalkBatch,
    x: NDArray[np.float64],
    goal: GoalModel,
    settings: WalkSettings,
    r0: float,
    box: Box | None,
) -> Estimate:
    n = x.shape[0]
    c = settings.screening
    t = batch.total()
    count = t[E.S_COUNT]
    mean_u = t[E.S_SUM_U] / count
    var_u = max(t[E.S_SUM_U2] / count - mean_u**2, 0.0)

    src_value, src_grad = 0.0, np.zeros(n)
    if isinstance(goal, PointSource):
        # The first ball's source term is deterministic: every image of z inside it contributes.
        for img in _source_images(goal.position, x, r0, box):
            offset = img - x
            r = float(np.linalg.norm(offset))
            src_value += goal.strength * float(kernels.green_ball(r, r0, n, c))
            src_grad = src_grad + goal.strength * kernels.green_ball_gradient(offset, r0, n, c)

    ratio = float(kernels.gradient_weight(r0, n, c) / kernels.poisson_kernel_mass(r0, n, c))
    v = E.S_VEC
    mean_a = t[v : v + n] / count
    var_a = np.maximum(t[v + n : v + 2 * n] / count - mean_a**2, 0.0)
    mean_c = t[v + 2 * n : v + 3 * n] / count
    var_c = np.maximum(t[v + 3 * n : v + 4 * n] / count - mean_c**2, 0.0)
    cov = t[v + 4 * n : v + 5 * n] / count - mean_a * mean_c
    if settings.control_variate:
        beta = np.where(var_c > 0, cov / np.where(var_c > 0, var_c, 1.0), 0.0)
        resid = np.maximum(var_a - beta * cov, 0.0)
        grad_walk = mean_a - beta * mean_c
    else:
        resid, grad_walk = var_a, mean_a

    stats = WalkStats.from_batch(batch)
    if stats.max_weight_share > _WEIGHT_SHARE_WARN and stats.n_walks >= 1000:
        warnings.warn(
            f"one walk carries {stats.max_weight_share:.0%} of the estimate at x0 = {x.tolist()}: "
            "the weights are heavy-tailed and the standard error is unreliable",
            WosmanipWarning,
            stacklevel=3,
        )
    return Estimate(
        point=x,
        value=float(src_value + mean_u),
        value_se=float(np.sqrt(var_u / count)),
        gradient=ratio * grad_walk + src_grad,
        gradient_se=ratio * np.sqrt(resid / count),
        safe_radius=r0,
        stats=stats,
        batch=batch,
    )
