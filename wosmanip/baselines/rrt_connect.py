"""RRT-Connect baseline (OMPL) and the dense path re-check every planner's path goes through.

``rrt_connect`` plans in the joint-space box ``[lower, upper]`` with OMPL's ``RRTConnect``
(``ompl`` on PyPI, OMPL's official nanobind bindings, 2.x) against the caller's own collision
check ``is_valid(q) -> bool``, so that the WoS planner and this baseline run in one process on the
same collision model. What it does, exactly:

* **Motion validation** is OMPL's ``DiscreteMotionValidator``: an edge ``a -> b`` is accepted when
  ``is_valid`` holds at ``b`` and at ``ceil(|b - a| / edge_resolution) - 1`` evenly spaced interior
  points, i.e. at points at most ``edge_resolution`` [rad] apart (Euclidean joint-space distance).
  OMPL takes this resolution as a *fraction of the space's maximum extent* (the diagonal of the
  box), so it is set to ``edge_resolution / space.getMaximumExtent()``; the test suite checks the
  spacing of the points OMPL actually queries along the returned edges. Between those points
  nothing is checked: an obstacle thinner than ``edge_resolution`` can be jumped over. Re-check
  every returned path with ``edge_min_clearance`` (the benchmark does, for every planner).
* **Path**: the raw RRT-Connect path (tree vertices only, no intermediate states), start first,
  goal last, both bit-identical to the inputs. With ``simplify=True`` OMPL's ``PathSimplifier``
  (``SimpleSetup.simplifySolution``: shortcutting, vertex reduction, B-spline smoothing, each
  new edge validated the same discrete way) runs on it; both lengths are reported.
* **Time budget**: one budget for planning and simplification together, counted from the call.
  OMPL stops at its next termination check once the budget is spent; the simplifier always runs
  at least one pass (OMPL's ``atLeastOnce``), so with ``simplify=True`` the call may overrun the
  budget by one simplification pass. ``planning_time`` is the whole call's wall-clock time.
* **Seeding and reproducibility**: OMPL has one process-wide seed generator that seeds every
  ``RNG`` instance when it is created. Each call reseeds it (``RNG.setSeed(seed + 1)``; OMPL
  rejects 0) and then builds a fresh space, planner and sampler, so the same inputs and seed give
  the same path, run to run and call to call in one process, as long as the planner ends by
  finding a solution (a run cut short by the time budget depends on the machine's speed). OMPL
  logs an error ("Random number generation already started") whenever it is reseeded after its
  first use; that message is silenced here because reseeding is what this function intends.
  Reseeding is global: other OMPL users in the process see it.
* **Counting**: ``n_validity_checks`` is the number of calls to ``is_valid`` made by this function,
  including the two input checks of ``start`` and ``goal`` and OMPL's own re-checks;
  ``n_motion_checks`` is OMPL's count of edge validations (each makes at least one state check).
* **Logging**: OMPL's console log level is raised to warnings for the duration of the call (its
  default prints debug lines for every solve) and restored afterwards.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point, positive
from ..errors import InvalidInputError

__all__ = [
    "BaselineResult",
    "BaselineStatus",
    "DenseCheck",
    "edge_min_clearance",
    "ompl_version",
    "rrt_connect",
]

#: OMPL stores seeds as 32-bit unsigned integers and rejects 0; ``seed + 1`` is what it gets.
_MAX_SEED = 2**32 - 2
#: OMPL refuses a validity-checking fraction below FLT_EPSILON or at/above 1.
_FLT_EPSILON = float(np.finfo(np.float32).eps)

_INSTALL_HINT = (
    "the RRT-Connect baseline needs OMPL's Python bindings: pip install 'ompl>=2.0.1,<3' "
    "(or install wosmanip's 'bench' extra)"
)


class BaselineStatus:
    """Values of ``BaselineResult.status``."""

    REACHED = "reached"  #: an exact solution: the path runs from start to exactly the goal
    TIMEOUT = "timeout"  #: the time budget ran out before a solution was found
    FAILED = "failed"  #: OMPL ended without a solution for another reason (see ``reason``)

    ALL = (REACHED, TIMEOUT, FAILED)


@dataclass(frozen=True)
class BaselineResult:
    """The outcome of one baseline planning call.

    Attributes:
        status: why planning ended, one of ``BaselineStatus.ALL``.
        reason: human-readable explanation, with OMPL's own status string.
        waypoints: joint configurations [rad], shape (K+1, n), ``waypoints[0] == start`` and
            ``waypoints[-1] == goal``; the simplified path when ``simplify=True``, else the raw
            RRT-Connect path. Shape (0, n) unless ``status == "reached"``.
        length: joint-space length of ``waypoints``, sum of Euclidean edge lengths [rad]; NaN
            when there is no path.
        planning_time: wall-clock time of the whole call [s] (validation, setup, planning,
            simplification, conversion).
        n_validity_checks: calls of ``is_valid`` made during the call (collision queries).
        n_motion_checks: edge validations made by OMPL (planning and simplification).
        settings: what was run: planner, OMPL version, resolutions, range, budget, seeds.
        raw_waypoints: the raw RRT-Connect path before simplification, shape (K0+1, n); equal
            to ``waypoints`` when ``simplify=False``; shape (0, n) when there is no path.
        raw_length: joint-space length of ``raw_waypoints`` [rad]; NaN when there is no path.
        solve_time: wall-clock time of OMPL's solve [s].
        simplify_time: wall-clock time of the simplifier [s]; 0 when it did not run.
        n_validity_checks_simplify: the part of ``n_validity_checks`` made by the simplifier.
        ompl_status: OMPL's planner status string ("Exact solution", "Approximate solution",
            "Timeout", ...).
    """

    status: str
    reason: str
    waypoints: NDArray[np.float64]
    length: float
    planning_time: float
    n_validity_checks: int
    n_motion_checks: int
    settings: dict[str, Any]
    raw_waypoints: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0)))
    raw_length: float = math.nan
    solve_time: float = 0.0
    simplify_time: float = 0.0
    n_validity_checks_simplify: int = 0
    ompl_status: str = ""

    @property
    def success(self) -> bool:
        return self.status == BaselineStatus.REACHED

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary of every field (NaN lengths become None)."""

        def num(x: float) -> float | None:
            return None if math.isnan(x) else float(x)

        return {
            "status": self.status,
            "reason": self.reason,
            "waypoints": self.waypoints.tolist(),
            "length": num(self.length),
            "planning_time": self.planning_time,
            "n_validity_checks": self.n_validity_checks,
            "n_motion_checks": self.n_motion_checks,
            "settings": dict(self.settings),
            "raw_waypoints": self.raw_waypoints.tolist(),
            "raw_length": num(self.raw_length),
            "solve_time": self.solve_time,
            "simplify_time": self.simplify_time,
            "n_validity_checks_simplify": self.n_validity_checks_simplify,
            "ompl_status": self.ompl_status,
        }


def ompl_version() -> str | None:
    """The installed ``ompl`` distribution's version, or None when it is not installed."""
    from importlib import metadata

    try:
        return metadata.version("ompl")
    except metadata.PackageNotFoundError:
        return None


def _import_ompl() -> tuple[Any, Any, Any]:
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(_INSTALL_HINT) from exc
    return ob, og, ou


class _CountingChecker:
    """``is_valid`` as OMPL calls it: counts calls, converts states, never lets errors unwind.

    An exception raised by ``is_valid`` is stored, the state is reported invalid, and the planner
    is stopped through ``aborted`` (a termination condition); ``reraise`` raises it again once
    control is back in Python, so no Python exception unwinds through OMPL's C++ frames.
    """

    def __init__(self, is_valid: Callable[[NDArray[np.float64]], bool], dim: int) -> None:
        self._fn = is_valid
        self._idx = range(dim)
        self.count = 0
        self.error: BaseException | None = None

    def check(self, q: NDArray[np.float64]) -> bool:
        self.count += 1
        return bool(self._fn(q))

    def __call__(self, state: Any) -> bool:
        if self.error is not None:
            return False
        get = state.__getitem__  # RealVectorStateType: no bounds check, index only range(dim)
        q = np.array([get(i) for i in self._idx], dtype=float)
        try:
            # nanobind converts only a genuine Python bool: np.bool_ would raise std::bad_cast.
            return self.check(q)
        except BaseException as exc:
            self.error = exc
            return False

    def aborted(self) -> bool:
        return self.error is not None

    def reraise(self) -> None:
        if self.error is not None:
            err, self.error = self.error, None
            raise err


@contextlib.contextmanager
def _ompl_log_level(ou: Any, level: Any) -> Iterator[None]:
    """Raise OMPL's console log level to at least ``level`` inside the block, then restore."""
    old = ou.getLogLevel()
    if old.value < level.value:
        ou.setLogLevel(level)
    try:
        yield
    finally:
        ou.setLogLevel(old)


def _states_to_array(path: Any, dim: int) -> NDArray[np.float64]:
    states = path.getStates()
    out = np.empty((len(states), dim))
    for k, s in enumerate(states):
        for i in range(dim):
            out[k, i] = s[i]
    return out


def _length(waypoints: NDArray[np.float64]) -> float:
    if waypoints.shape[0] == 0:
        return math.nan
    return float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _validate(
    is_valid: object,
    lower: ArrayLike,
    upper: ArrayLike,
    start: ArrayLike,
    goal: ArrayLike,
    time_budget: float,
    edge_resolution: float,
    seed: int,
    simplify: object,
    max_extension: float | None,
) -> tuple[NDArray[np.float64], ...]:
    if not callable(is_valid):
        raise InvalidInputError(
            f"is_valid must be callable q -> bool, got {is_valid!r}",
            name="is_valid",
            value=is_valid,
        )
    lo = as_point(lower, "lower")
    n = lo.shape[0]
    if n < 1:
        raise InvalidInputError("lower must have at least one component", name="lower", value=lower)
    hi = as_point(upper, "upper", n)
    if np.any(hi <= lo):
        bad = np.flatnonzero(hi <= lo).tolist()
        raise InvalidInputError(
            f"upper must exceed lower in every joint; not so for joints {bad} "
            f"(lower={lo[bad].tolist()}, upper={hi[bad].tolist()})",
            name="upper",
            value=upper,
        )
    q0 = as_point(start, "start", n)
    q1 = as_point(goal, "goal", n)
    for name, q, raw in (("start", q0, start), ("goal", q1, goal)):
        out = np.flatnonzero((q < lo) | (q > hi))
        if out.size:
            j = out.tolist()
            raise InvalidInputError(
                f"{name} is outside the joint limits in joints {j}: {name}={q[j].tolist()}, "
                f"lower={lo[j].tolist()}, upper={hi[j].tolist()}",
                name=name,
                value=raw,
            )
    positive(time_budget, "time_budget")
    res = positive(edge_resolution, "edge_resolution")
    extent = float(np.linalg.norm(hi - lo))
    if not _FLT_EPSILON < res / extent < 1.0 - _FLT_EPSILON:
        raise InvalidInputError(
            f"edge_resolution must lie strictly between {_FLT_EPSILON * extent:.3g} and the box "
            f"diagonal {extent:.6g} rad (OMPL takes it as a fraction of that diagonal), "
            f"got {edge_resolution!r}",
            name="edge_resolution",
            value=edge_resolution,
        )
    if (
        isinstance(seed, bool)
        or not isinstance(seed, (int, np.integer))
        or not 0 <= int(seed) <= _MAX_SEED
    ):
        raise InvalidInputError(
            f"seed must be an integer in [0, {_MAX_SEED}], got {seed!r}", name="seed", value=seed
        )
    if not isinstance(simplify, (bool, np.bool_)):
        raise InvalidInputError(
            f"simplify must be True or False, got {simplify!r}", name="simplify", value=simplify
        )
    if max_extension is not None:
        positive(max_extension, "max_extension")
    return lo, hi, q0, q1


def rrt_connect(
    is_valid: Callable[[NDArray[np.float64]], bool],
    lower: ArrayLike,
    upper: ArrayLike,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    time_budget: float = 10.0,
    edge_resolution: float = 0.05,
    seed: int = 0,
    simplify: bool = False,
    max_extension: float | None = None,
) -> BaselineResult:
    """Plan from ``start`` to ``goal`` in the box ``[lower, upper]`` with OMPL's RRT-Connect.

    Args:
        is_valid: the collision check, ``is_valid(q) -> bool`` for a configuration ``q`` of shape
            (n,) [rad]; True means collision-free (e.g. an exact Coal check with a clearance
            threshold). Called only at points inside the box. An exception it raises stops the
            planner and is raised again from this function.
        lower, upper: joint limits [rad], shape (n,), ``lower < upper``.
        start, goal: configurations inside the limits at which ``is_valid`` holds, shape (n,).
        time_budget: wall-clock budget [s] for planning plus simplification (see module doc).
        edge_resolution: largest spacing [rad] of the discrete state checks along an edge.
        seed: seed of OMPL's random number generators, in [0, 2**32 - 2].
        simplify: run OMPL's path simplifier on the raw path.
        max_extension: RRT-Connect's range, the longest edge one extension adds [rad]; None
            keeps OMPL's default (0.2 × the box diagonal), recorded in ``settings["range"]``.

    Returns:
        A ``BaselineResult``; status "reached", "timeout" or "failed".

    Raises:
        InvalidInputError: a bad argument, ``start`` or ``goal`` outside the limits or invalid.
        ImportError: OMPL's Python bindings are not installed.
    """
    t0 = time.perf_counter()
    lo, hi, q0, q1 = _validate(
        is_valid,
        lower,
        upper,
        start,
        goal,
        time_budget,
        edge_resolution,
        seed,
        simplify,
        max_extension,
    )
    n = lo.shape[0]
    counter = _CountingChecker(is_valid, n)
    for name, q, raw in (("start", q0, start), ("goal", q1, goal)):
        if not counter.check(q.copy()):
            raise InvalidInputError(
                f"{name} is not valid: is_valid({name}) is False at {q.tolist()}",
                name=name,
                value=raw,
            )
    if np.array_equal(q0, q1):
        # OMPL's RRT-Connect answers this with a detour start -> sample -> start; the honest
        # answer is the zero-length path.
        wp = _frozen(np.stack([q0, q1]))
        return BaselineResult(
            status=BaselineStatus.REACHED,
            reason="start equals goal: zero-length path, OMPL not called",
            waypoints=wp,
            length=0.0,
            planning_time=time.perf_counter() - t0,
            n_validity_checks=counter.count,
            n_motion_checks=0,
            settings={
                "planner": "RRTConnect",
                "library": "ompl",
                "ompl_version": ompl_version(),
                "time_budget": float(time_budget),
                "edge_resolution": float(edge_resolution),
                "simplify": bool(simplify),
                "seed": int(seed),
            },
            raw_waypoints=wp,
            raw_length=0.0,
            ompl_status="not called",
        )

    ob, og, ou = _import_ompl()
    with _ompl_log_level(ou, ou.LogLevel.LOG_WARN):
        with _ompl_log_level(ou, ou.LogLevel.LOG_NONE):  # the expected reseeding error
            ou.RNG.setSeed(int(seed) + 1)
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        for i in range(n):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(counter)
        si = ss.getSpaceInformation()
        extent = float(space.getMaximumExtent())
        si.setStateValidityCheckingResolution(float(edge_resolution) / extent)
        planner = og.RRTConnect(si)
        planner.setIntermediateStates(False)
        if max_extension is not None:
            planner.setRange(float(max_extension))
        ss.setPlanner(planner)
        s_start, s_goal = space.allocState(), space.allocState()
        for i in range(n):
            s_start[i] = float(q0[i])
            s_goal[i] = float(q1[i])
        ss.setStartAndGoalStates(s_start, s_goal)
        ss.setup()
        stop = ob.PlannerTerminationCondition(counter.aborted)

        def budget_left() -> Any:
            left = max(float(time_budget) - (time.perf_counter() - t0), 0.0)
            return ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(left), stop)

        t_solve = time.perf_counter()
        ptc = budget_left()
        ompl_status = ss.solve(ptc).asString()
        solve_time = time.perf_counter() - t_solve
        counter.reraise()
        exact = bool(ss.haveExactSolutionPath())

        empty = np.empty((0, n))
        raw = _states_to_array(ss.getSolutionPath(), n) if exact else empty
        final = raw
        simplify_time = 0.0
        n_simplify = 0
        if exact and simplify:
            before = counter.count
            t_simp = time.perf_counter()
            ss.simplifySolution(budget_left())
            simplify_time = time.perf_counter() - t_simp
            counter.reraise()
            n_simplify = counter.count - before
            final = _states_to_array(ss.getSolutionPath(), n)
        n_motion = int(si.getCheckedMotionCount())
        settings = {
            "planner": "RRTConnect",
            "library": "ompl",
            "ompl_version": ompl_version(),
            "time_budget": float(time_budget),
            "edge_resolution": float(edge_resolution),
            "max_extent": extent,
            "validity_resolution_fraction": float(si.getStateValidityCheckingResolution()),
            "range": float(planner.getRange()),
            "intermediate_states": False,
            "simplify": bool(simplify),
            "seed": int(seed),
            "ompl_seed": int(seed) + 1,
            "goal_threshold": 0.0,
        }

    if exact:
        status = BaselineStatus.REACHED
        reason = f"exact solution with {final.shape[0] - 1} edges (OMPL: {ompl_status})"
    elif ompl_status in ("Approximate solution", "Timeout"):
        status = BaselineStatus.TIMEOUT
        reason = f"no solution within the {float(time_budget):g} s budget (OMPL: {ompl_status})"
    else:
        status = BaselineStatus.FAILED
        reason = f"OMPL ended without a solution: {ompl_status}"
    return BaselineResult(
        status=status,
        reason=reason,
        waypoints=_frozen(final),
        length=_length(final),
        planning_time=time.perf_counter() - t0,
        n_validity_checks=counter.count,
        n_motion_checks=n_motion,
        settings=settings,
        raw_waypoints=_frozen(raw),
        raw_length=_length(raw),
        solve_time=solve_time,
        simplify_time=simplify_time,
        n_validity_checks_simplify=n_simplify,
        ompl_status=ompl_status,
    )


@dataclass(frozen=True)
class DenseCheck:
    """The dense re-check of a path: clearance at points at most ``resolution`` apart.

    Attributes:
        min_clearance: the smallest clearance found at the checked points (same units as
            ``clearance_fn``; negative means a checked point is in collision).
        q_min: the checked configuration where it was found, shape (n,).
        edge_index: the edge ``waypoints[k] -> waypoints[k+1]`` holding ``q_min`` (0 for a path
            of one waypoint).
        n_points: how many points were checked (each waypoint once, plus interior points).
        resolution: the largest spacing between consecutive checked points [rad].
        certified: with a Lipschitz constant ``L`` given, True when every stretch between
            consecutive checked points p, p' is provably free, ``c(p) + c(p') > L·|p' - p|``
            (a clearance that is L-Lipschitz in joint space cannot reach 0 in between); None
            when no constant was given. Without it the check says nothing between the points.
    """

    min_clearance: float
    q_min: NDArray[np.float64]
    edge_index: int
    n_points: int
    resolution: float
    certified: bool | None


def edge_min_clearance(
    path: ArrayLike,
    clearance_fn: Callable[[NDArray[np.float64]], float],
    resolution: float = 0.05,
    *,
    batched: bool = False,
    lipschitz: float | None = None,
) -> DenseCheck:
    """Re-check a polyline path densely: clearance at points at most ``resolution`` apart.

    Each edge ``a -> b`` is split into ``m = max(1, ceil(|b - a| / resolution))`` equal pieces
    and ``clearance_fn`` is evaluated at all ``m + 1`` points (shared waypoints once). The same
    check is applied to every planner's path in the benchmark.

    Args:
        path: waypoints, shape (K+1, n), K >= 0.
        clearance_fn: signed clearance of one configuration (shape (n,)) -> float, or, with
            ``batched=True``, of an array (m, n) -> (m,). Positive means free.
        resolution: largest spacing of checked points along an edge [rad].
        batched: call ``clearance_fn`` once on all points instead of once per point.
        lipschitz: a Lipschitz constant of ``clearance_fn`` in joint space, to certify the
            stretches between checked points (see ``DenseCheck.certified``).

    Raises:
        InvalidInputError: an empty or malformed path, a bad resolution or Lipschitz constant,
            or a non-finite clearance.
    """
    try:
        wp = np.array(path, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"path must be an array of waypoints, got {path!r}", name="path", value=path
        ) from exc
    if wp.ndim != 2 or wp.shape[0] == 0 or wp.shape[1] == 0:
        raise InvalidInputError(
            f"path must have shape (K+1, n) with at least one waypoint, got shape {wp.shape} "
            "(a failed plan has no path to check)",
            name="path",
            value=path,
        )
    if not np.all(np.isfinite(wp)):
        raise InvalidInputError("path must be finite", name="path", value=path)
    if not callable(clearance_fn):
        raise InvalidInputError(
            f"clearance_fn must be callable, got {clearance_fn!r}",
            name="clearance_fn",
            value=clearance_fn,
        )
    res = positive(resolution, "resolution")
    lip = None if lipschitz is None else positive(lipschitz, "lipschitz")

    pts = [wp[:1]]
    edge_of = [np.zeros(1, dtype=int)]
    for k in range(wp.shape[0] - 1):
        a, b = wp[k], wp[k + 1]
        m = max(1, math.ceil(float(np.linalg.norm(b - a)) / res))
        t = np.arange(1, m + 1)[:, None] / m
        pts.append(a + t * (b - a))
        edge_of.append(np.full(m, k))
    points = np.concatenate(pts)
    edges = np.concatenate(edge_of)
    if batched:
        clr = np.asarray(clearance_fn(points), dtype=float).reshape(-1)
        if clr.shape[0] != points.shape[0]:
            raise InvalidInputError(
                f"clearance_fn returned {clr.shape[0]} values for {points.shape[0]} points",
                name="clearance_fn",
                value=clearance_fn,
            )
    else:
        clr = np.array([float(clearance_fn(p)) for p in points])
    if not np.all(np.isfinite(clr)):
        bad = int(np.flatnonzero(~np.isfinite(clr))[0])
        raise InvalidInputError(
            f"clearance_fn is not finite at {points[bad].tolist()}",
            name="clearance_fn",
            value=clearance_fn,
        )
    i = int(np.argmin(clr))
    certified = None
    if lip is not None:
        gaps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        certified = bool(np.all(clr > 0) and np.all(clr[:-1] + clr[1:] > lip * gaps))
    return DenseCheck(
        min_clearance=float(clr[i]),
        q_min=_frozen(points[i]),
        edge_index=int(edges[i]),
        n_points=int(points.shape[0]),
        resolution=res,
        certified=certified,
    )
