"""A prepared WoS solver: one domain, goal model, walk settings and joint box.

``Walker`` validates and packs its problem once (parameters, the goal model's block, the Bessel
tables, the backend), then answers many calls: ``estimate(x, …)`` of u and ∇u, and the two radii a
planner needs, ``safe_radius`` (the first walk ball) and ``planning_radius`` (the step bound).
``wosmanip.walk.estimate`` is the one-shot wrapper.

Walks run in batches of whole 256-walk blocks, each folded into the running sums, so memory does
not grow with the walk count and the result has the same bits however the walks are batched.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point
from ..box import Box
from ..domains.base import CompiledDistance, Domain
from ..errors import InvalidInputError, TimeBudgetExceeded, WosmanipWarning
from ..goals import GoalModel
from . import _engine as E
from . import _goals
from ._tables import log_mass_table, log_psi_table
from .backends import BLOCK, LockstepBackend, WalkBackend, select_backend
from .estimate import Estimate, finish
from .settings import WalkSettings
from .stats import WalkBatch

__all__ = ["Distance", "DistanceLike", "PackedProblem", "Walker"]

log = logging.getLogger(__name__)

# Large walk counts run in batches of whole blocks, each folded into the running sums at once,
# so memory stays constant. Batches grow or shrink to about _BATCH_SECONDS each; their size
# never changes the result.
_FIRST_BATCH = 16 * BLOCK  # walks
_MAX_BATCH = 2**22  # walks
_BATCH_SECONDS = 0.2

DistanceLike = Domain | Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class Distance:
    """A domain's distance as the walks see it: a checked batched clearance, and the compiled
    point function when the domain has one.

    Attributes:
        domain: the domain (or bare batched function) it was made from.
        compiled: the domain's ``CompiledDistance``, or None.
    """

    domain: DistanceLike
    compiled: CompiledDistance | None
    _clearance: Callable[[NDArray[np.float64]], NDArray[np.float64]]

    @classmethod
    def of(cls, domain: DistanceLike) -> Distance:
        """Wrap a domain (``clearance(points)``, optionally ``compiled``) or a batched function."""
        if isinstance(domain, Distance):
            return domain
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
        return cls(domain, getattr(domain, "compiled", None), clearance)

    @property
    def dim(self) -> int | None:
        return getattr(self.domain, "dim", None)

    def clearance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Lower bounds on the obstacle distance, points (m, n) -> (m,) [length], checked.

        Raises:
            InvalidInputError: a wrong output shape, or NaN.
        """
        d = np.asarray(self._clearance(points), dtype=float)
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


@dataclass(frozen=True)
class PackedProblem:
    """Everything the compiled engine needs, packed once per Walker.

    Attributes:
        args: the problem tuple of ``_engine`` (fp, ip, lo, hi, kind, goals, gp, tab_mass,
            tab_psi).
        reflect_cap: the cap on every ball's radius from the narrowest reflecting axis.
        max_steps, batch_size, n_threads: from the walk settings.
    """

    args: tuple
    reflect_cap: float
    max_steps: int
    batch_size: int
    n_threads: int | None

    @classmethod
    def pack(cls, dim: int, goal: GoalModel, settings: WalkSettings, box: Box | None):
        nu = dim / 2 - 1
        if box is None:
            lo, hi = np.full(dim, -np.inf), np.full(dim, np.inf)
            kind = np.zeros(dim, dtype=np.int8)
        else:
            lo, hi, kind = np.array(box.lower), np.array(box.upper), box.axis_kinds()
        refl = kind == E.AXIS_REFLECTING
        # A ball wider than a reflecting axis would need multiple images; capping it is safe.
        cap = float(np.min((hi - lo)[refl])) if np.any(refl) else np.inf
        fp = np.zeros(E.N_FP)
        fp[E.FP_EPS] = settings.eps
        fp[E.FP_MU] = float(np.sqrt(settings.screening))
        fp[E.FP_MAX_RADIUS] = settings.max_radius
        fp[E.FP_REFLECT_CAP] = cap
        ip = np.zeros(E.N_IP, dtype=np.int64)
        ip[E.IP_DIM] = dim
        ip[E.IP_MAX_STEPS] = settings.max_steps
        ip[E.IP_GOAL_KIND] = _goals.kernel_id(goal.kernel)
        ip[E.IP_IMPORTANCE] = int(settings.importance)
        gp = np.zeros(_goals.N_GP)
        block = np.asarray(goal.parameters(), dtype=float)
        gp[: block.shape[0]] = block
        # Copies: the compiled signature takes writeable arrays; the cached tables are read-only.
        args = (fp, ip, lo, hi, np.ascontiguousarray(kind, dtype=np.int8),
                np.array(goal.kernel_rows(), dtype=float), gp, log_mass_table(nu).copy(),
                log_psi_table(nu).copy())  # fmt: skip
        return cls(args, cap, settings.max_steps, settings.batch_size, settings.n_threads)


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
    return int(min(max(want // BLOCK, 1) * BLOCK, _MAX_BATCH))


def _run_batches(run_batch, n_walks: int, total, deadline: float | None, first: int):
    """Run ``n_walks`` walks as ``run_batch(start, m)`` over batches of whole blocks, folding the
    block sums of each into ``total``.

    ``run_batch`` returns None when the deadline (``time.monotonic()`` [s]) stopped it; that
    batch is dropped whole, so the walks kept are [0, done) and their estimate is unbiased.
    Returns (total, walks done).
    """
    done = 0
    size = max(BLOCK, (first // BLOCK) * BLOCK)
    while done < n_walks:
        if deadline is not None and time.monotonic() >= deadline:
            break
        m = min(size, n_walks - done)
        t0 = time.perf_counter()
        try:
            rows = run_batch(done, m)
        except KeyboardInterrupt as exc:
            exc.walks_done = done  # whole batches run before Ctrl-C, for the caller's counts
            raise
        if rows is None:
            break
        total = _fold(total, rows)
        done += m
        size = _next_batch(size, time.perf_counter() - t0)
    return total, done


class Walker:
    """WoS estimates of u and ∇u for -Δu + c·u = f, prepared once for many query points.

    Args:
        domain: an object with ``clearance(points)`` (and, for speed, ``compiled``), or a batched
            function; points (m, n) -> lower bounds on the obstacle distance (m,), [length].
        goal: the goal model (``PointSource``, ``GoalBall``, or another ``GoalModel``).
        settings: walk settings; defaults to ``WalkSettings()``.
        box: joint limits, absorbing or reflecting; None for none.
        backend: a name of ``wosmanip.walk.backends.BACKENDS`` or a backend; None takes
            ``settings.backend``, and where that is None too, the compiled one when the domain
            has a compiled distance, else lockstep.

    Raises:
        InvalidInputError: mismatched dimensions, a goal model the engine cannot run, or
            importance sampling with a goal model or dimension that does not support it.
    """

    def __init__(
        self,
        domain: DistanceLike,
        goal: GoalModel,
        settings: WalkSettings | None = None,
        *,
        box: Box | None = None,
        backend: str | WalkBackend | None = None,
    ) -> None:
        settings = WalkSettings() if settings is None else settings
        if not isinstance(settings, WalkSettings):
            raise InvalidInputError(
                f"settings must be a WalkSettings, got {type(settings).__name__}",
                name="settings",
                value=settings,
            )
        if not isinstance(goal, GoalModel):
            raise InvalidInputError(
                f"goal must be a PointSource or a GoalBall (a wosmanip.goals.GoalModel), got {goal!r}",
                name="goal",
                value=goal,
            )
        self.distance = Distance.of(domain)
        n = goal.dim
        if self.distance.dim is not None and self.distance.dim != n:
            raise InvalidInputError(
                f"goal has dimension {n}, expected {self.distance.dim} (that of the domain)",
                name="goal",
                value=goal,
            )
        if n < 2:
            raise InvalidInputError(f"the dimension must be >= 2, got {n}", name="goal", value=goal)
        if box is not None and box.dim != n:
            raise InvalidInputError(
                f"box has dimension {box.dim}, expected {n} (that of the goal)", name="box",
                value=box,
            )  # fmt: skip
        if settings.importance:
            goal.check_importance(n)
            if box is not None and np.any(box.reflecting) and settings.screening == 0.0:
                warnings.warn(
                    "importance sampling with reflecting limits at screening 0: each fold "
                    "multiplies the weight by H(fold(y))/H(y) >= 1 and the weights become "
                    "heavy-tailed (in 7-D some walks weighed 5000x the others). Use screening "
                    ">= 1 or absorbing limits.",
                    WosmanipWarning,
                    stacklevel=2,
                )
        self.goal, self.settings, self.box, self.dim = goal, settings, box, n
        self.problem = PackedProblem.pack(n, goal, settings, box)
        self.backend = select_backend(
            self.distance, settings.backend if backend is None else backend
        )

    def __repr__(self) -> str:
        return (f"Walker(goal={type(self.goal).__name__}, dim={self.dim}, "
                f"backend={self.backend.name!r}, settings={self.settings!r})")  # fmt: skip

    # ------------------------------------------------------------------ radii
    def _point(self, x: ArrayLike, name: str = "x0") -> NDArray[np.float64]:
        x = as_point(x, name, self.dim)
        if self.box is not None and not self.box.contains(x):
            raise InvalidInputError(
                f"{name} = {x.tolist()} lies outside the box [{self.box.lower.tolist()}, "
                f"{self.box.upper.tolist()}]",
                name=name,
                value=x,
            )
        return x

    def _first_ball(self, x: NDArray[np.float64]) -> tuple[float, float]:
        """(R_0, distance to the goal set) at x."""
        r_obs = float(self.distance.clearance(x[None, :])[0])
        radius, d_goal = E.boundary_distances(x, r_obs, self.problem.args)
        return float(min(radius, d_goal, self.problem.reflect_cap)), float(d_goal)

    def safe_radius(self, x: ArrayLike) -> float:
        """Radius R_0 of the first walk ball at x (n,): min(clearance, absorbing faces, goal
        distance), capped at the narrowest reflecting axis; reflecting faces do not count."""
        return self._first_ball(self._point(x))[0]

    def planning_radius(self, q: ArrayLike) -> float:
        """Safe radius for stepping at q (n,): min(clearance, every box face), [rad].

        Unlike the walk's radius it counts reflecting faces too (the path must stay inside the
        limits), and the goal set does not bound it.
        """
        q = as_point(q, "q", self.dim)
        d = float(self.distance.clearance(q[None, :])[0])
        if self.box is not None:
            d = min(d, float(self.box.face_distance(q, absorbing_only=False)))
        return d

    # ------------------------------------------------------------------ estimates
    def estimate(
        self,
        x: ArrayLike,
        n_walks: int | None = None,
        seed: int | None = None,
        *,
        walk_offset: int = 0,
        previous: Estimate | None = None,
        deadline: float | None = None,
    ) -> Estimate:
        """Estimate u(x) and ∇u(x) with walk-on-spheres.

        The deadline and Ctrl-C are honoured within about 0.05 s, even inside one batch (the
        compiled backend's walks stop at their next step when asked, and the batch they were in
        is dropped).

        Args:
            x: query point, shape (n,); its safe radius must be > 0.
            n_walks: walks to run; None takes the settings' ``n_walks``.
            seed: seed of the walks' streams; None takes the settings' ``seed``.
            walk_offset: index of the first walk's random stream. Estimates with disjoint walk
                ranges are independent and their ``batch`` objects merge.
            previous: an estimate at the same x with this walker, from a disjoint walk range;
                its walks are merged in (for adaptive walk budgets), with the same bits as one
                estimate over both ranges.
            deadline: a ``time.monotonic()`` time [s]; once it has passed the walks stop.

        Returns:
            The estimate, with standard errors and walk statistics.

        Raises:
            InvalidInputError: a wrong dimension, non-finite input, or a query point with safe
                radius ≤ 0 (outside the domain or on its boundary).
            TimeBudgetExceeded: the deadline passed before every walk ran; its ``partial`` is
                the estimate of the walks run so far.
            KeyboardInterrupt: Ctrl-C, raised once the walks have stopped.
        """
        settings = self.settings
        if n_walks is not None or seed is not None:
            settings = dataclasses.replace(
                settings,
                n_walks=settings.n_walks if n_walks is None else n_walks,
                seed=settings.seed if seed is None else seed,
            )
        x = self._point(x)
        r0, d_goal = self._first_ball(x)
        if not r0 > 0:
            where = (
                "inside the goal set" if d_goal <= 0 else "outside the domain or on its boundary"
            )
            raise InvalidInputError(
                f"x0 = {x.tolist()} has safe radius {r0:.3g} <= 0: it lies {where}",
                name="x0",
                value=x,
            )
        if r0 <= settings.eps:
            log.debug("x0 lies in the eps-shell (R0 = %g <= eps = %g): every walk ends at once",
                      r0, settings.eps)  # fmt: skip
        if previous is not None and not np.array_equal(previous.point, x):
            raise InvalidInputError(
                f"previous estimate is at {previous.point.tolist()}, not at x0 = {x.tolist()}",
                name="previous",
                value=previous,
            )

        def run_batch(start: int, m: int) -> NDArray[np.float64] | None:
            return self.backend.run(self.problem, self.distance, x, m, settings.seed,
                                    walk_offset + start, deadline)  # fmt: skip

        first = _FIRST_BATCH
        if isinstance(self.backend, LockstepBackend):  # one distance call serves a whole batch
            first = max(_FIRST_BATCH, settings.batch_size)
        start_total = None if previous is None else previous.batch.total()
        total, done = _run_batches(run_batch, settings.n_walks, start_total, deadline, first)
        if total is None:
            raise TimeBudgetExceeded(
                f"deadline passed before the first walks at x0 = {x.tolist()}", partial=None
            )
        batch = WalkBatch(total[None, :], self.dim)
        bad = int(batch.total()[E.S_OUTCOMES + E.BAD_DISTANCE])
        if bad:
            raise InvalidInputError(
                f"the distance function returned NaN for {bad} of "
                f"{done} walks started at x0 = {x.tolist()}",
                name="domain",
                value=self.distance.domain,
            )
        result = finish(batch, x, self.goal, settings, r0, self.box)
        if done < settings.n_walks:
            raise TimeBudgetExceeded(
                f"deadline passed after {done} of {settings.n_walks} walks at x0 = {x.tolist()}",
                partial=result,
            )
        return result
