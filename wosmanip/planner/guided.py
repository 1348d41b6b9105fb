"""Planning when the goal is hidden behind obstacles: a certified guide, then WoS ascent along it.

Gradient ascent on u toward a goal behind a shelf board fails: the h-transform draws walks along
the straight line to the goal, which collides, and no walk reaches it. The guided planner splits
the problem where the walks can do their job:

1. **Leave near contact.** A start or goal within a few millimetres of an obstacle (a grasp) gets
   certified escape chains (``wosmanip.planner.escape``) out to where the balls are wider.
2. **Guide.** Two certified ball trees (``wosmanip.planner.ball_tree``) connect start and goal;
   their path is a chain of safe balls, then shortcut where a straight chain certifies it
   (``wosmanip.planner.certify``). The certificate may be measured on a finer domain than the
   walks' (``guide_domain``: a sphere cover with more balls reads more of a narrow gap, while a
   walk's ball only needs to be free).
3. **Guided ascent.** From the start, the WoS potential of a sub-goal ball on the guide, at most
   ``lookahead`` ahead, is climbed by certified gradient steps, as in ``plan``; entering the ball
   of a guide node moves the sub-goal on. Each sub-goal is in sight of the walks, so importance
   sampling toward it works, and the potential keeps the path away from the obstacles instead of
   grazing them like the guide's straight pieces. Where the guide runs through near contact
   (compiled radius below ``wos_min_radius``, where the walks' ε-shell would swallow them) the
   path follows the guide's own certified balls. A sub-goal the ascent cannot reach within
   ``ascent_steps`` is joined by a certified straight chain, or, failing that, the guide is
   followed from the last guide node: a fallback, counted in ``stats["ascent_fallbacks"]``.
   The path counts as found by guided ascent when gradient steps make at least ``wos_share``
   of its length outside near contact (``stats["wos_fraction_open"]``), else by the tree.
4. **Shortcut** the result (``simplify``), keeping the certificate.

Every segment of the result is certified by the safe balls of its two ends (``PlanResult``
checks ``|w_{k+1} - w_k| < r_k + r_{k+1}``), and every waypoint lies in the closed joint box.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validate import as_point
from ..box import Box
from ..domains.base import is_lower_bound
from ..errors import InvalidInputError
from ..goals import GoalModel
from ..walk.settings import WalkSettings
from .ball_tree import grow_trees
from .certify import RadiusFunction, shortcut
from .escape import escape_chain
from .result import PlanMethod, PlanResult, PlanStatus
from .settings import PlannerSettings
from .subgoal_ascent import FALLBACK, NEAR, WOS, SubgoalAscent

__all__ = ["plan_guided"]

log = logging.getLogger(__name__)

#: Seed offset between tree restarts (any odd number far from the walk offsets).
_RESTART_SEED = 7919


def plan_guided(
    domain,
    start: ArrayLike,
    goal: GoalModel,
    *,
    box: Box,
    walk: WalkSettings | None = None,
    planner: PlannerSettings | None = None,
    exact=None,
    escape_guides: Sequence[Callable[[NDArray[np.float64]], NDArray[np.float64]]] = (),
    metadata: dict[str, Any] | None = None,
    deadline: float | None = None,
    importance: bool = True,
    guide_domain=None,
) -> PlanResult:
    """Plan from ``start`` to a goal hidden behind obstacles (module docstring).

    Args:
        domain: the free space: ``clearance(points)``, a lower bound on the C-space distance
            to collision [rad], and for speed ``compiled`` (e.g. the sphere cover); without it
            (``LipschitzDomain`` on a 7-joint arm) the tree calls ``clearance`` per node.
        start: start configuration, shape (n,), in the closed box [rad].
        goal: the goal model, with one centre (the goal configuration): any ``GoalModel``
            (a ``GoalBall``, say); the path ends exactly at the centre, so the model's shape
            (a ball's radius) does not decide where it goes.
        box: the joint limits (finite); the path stays in the closed box.
        walk: walk settings of the ascent's gradient estimates (importance sampling is used).
        planner: planner settings (``strategy``, tree and ascent settings, time budget).
        exact: exact distances of the robot in its scene (``wosmanip.robot.ExactDistance``),
            used near contact: at the start and goal, in escape chains and tree nodes near them.
            None plans with the compiled distance alone.
        escape_guides: joint directions q -> c (n,) to leave near contact along (say, backing
            the gripper out along its approach axis), besides opening every near pair.
        metadata: context stored in the result; ``lower_bound`` is added (whether ``domain``
            is a proven lower bound, without which nothing is certified).
        deadline: a ``time.monotonic()`` time [s] the plan must end by, besides
            ``planner.time_budget`` from the call (a caller that spent part of the budget
            already, in IK say, passes what is left as a deadline); None: the budget alone.
        importance: the ascent's walks draw their sphere points toward the sub-goal
            (importance sampling, the default, whatever ``walk.importance`` says: plain walks
            rarely reach a sub-goal in 7-D); False runs them as ``walk`` says.
        guide_domain: the free space as the certificate measures it: the escape chains'
            compiled radii, the trees, the ascent's step chains and the shortcuts (a finer
            sphere cover, say: ``PlannerSettings.guide_spheres``); the walks see ``domain``.
            None: ``domain`` for everything.

    The time budget holds inside each gradient estimate (its walks stop between batches; the
    ascent then follows the certified guide), and Ctrl-C during the ascent or the shortcutting
    ends the plan with status "interrupted".
    """
    walk = WalkSettings() if walk is None else walk
    planner = PlannerSettings() if planner is None else planner
    t0 = time.perf_counter()
    metadata = dict(metadata or {})
    cert = domain if guide_domain is None else guide_domain
    metadata["lower_bound"] = (bool(metadata.get("lower_bound", True)) and is_lower_bound(domain)
                               and is_lower_bound(cert))  # fmt: skip
    q0 = as_point(start, "start", box.dim)
    goals = np.asarray(goal.centers, dtype=float)
    if goals.shape[0] != 1:
        raise InvalidInputError(
            f"the guided planner takes one goal configuration, got {goals.shape[0]}",
            name="goal",
            value=goal,
        )
    q1 = goals[0]
    if not np.all(np.isfinite(box.lower) & np.isfinite(box.upper)):
        raise InvalidInputError(
            "the guided planner needs finite joint limits on every axis", name="box", value=box
        )
    radius = RadiusFunction(
        cert.clearance,
        None if exact is None else exact.clearance,
        exact_below=planner.exact_below,
        max_exact=planner.max_exact,
    )
    # Shortcuts measure with the compiled distance alone: near contact their chains would ask
    # the exact one at every bisection point (about two thirds of the shortcutting time on 12
    # shared MBM problems), and the pieces there are the escape chains' nearly straight runs.
    # The compiled distance bisects each chain in one call (the same chains).
    shortcut_radius = RadiusFunction(cert.clearance, compiled=getattr(cert, "compiled", None))
    run = _Run(q0=q0, goals=goals, t0=t0, radius=radius, walk=walk, planner=planner, box=box,
               goal=goal, metadata=metadata)  # fmt: skip
    r0, r1 = _root_radius(cert, exact, q0), _root_radius(cert, exact, q1)
    n_exact = 2 if exact is not None else 0
    lo, hi = np.asarray(box.lower, float), np.asarray(box.upper, float)

    def budget_left() -> float:
        left = planner.time_budget - (time.perf_counter() - t0)
        return left if deadline is None else min(left, deadline - time.monotonic())

    left0 = budget_left()
    escape_deadline = time.monotonic() + left0 if np.isfinite(left0) else None

    # 1. Escape chains out of near contact.
    chains: list[list[tuple[NDArray[np.float64], NDArray[np.float64]]]] = [[], []]
    if exact is not None:
        for side, (q, r, other) in enumerate(((q0, r0, q1), (q1, r1, q0))):
            if r >= planner.open_radius:
                continue
            for guide in (None, *escape_guides, lambda x, o=other: o - x):
                ch = escape_chain(exact, cert.clearance, q, lo, hi, radius0=r, guide=guide,
                                  open_radius=planner.open_radius,
                                  max_steps=planner.escape_steps,
                                  step_radii=planner.escape_step_radii,
                                  patience=planner.escape_patience,
                                  dive=planner.escape_dive,
                                  deadline=escape_deadline)  # fmt: skip
                n_exact += ch.exact_queries
                if len(ch.nodes) > 1:
                    chains[side].append((ch.nodes, ch.radii))
                # One chain out to open space is a way out for the tree; the next guides cost
                # up to escape_steps exact queries each for a second one (often the shorter).
                if planner.escape_first_open and ch.reason == "open":
                    break
    t_escape = time.perf_counter() - t0

    # 2. The guide.
    # A domain without a compiled distance (the exact Lipschitz one on a 7-joint arm) grows the
    # same trees through its Python clearance, one query per call.
    compiled = getattr(cert, "compiled", None)
    # Restarts (``PlannerSettings.tree_restart``): a search that has not connected within its
    # share of the budget starts again from the same roots and chains with another seed and
    # twice the share. Ball trees in cages have a heavy tail over seeds (one MBM cage problem
    # took 9 s with one seed and more than 60 s with another); restarting cuts the tail.
    attempt, share, tree_s, fast_q, exact_q = 0, planner.tree_restart, 0.0, 0, 0
    while True:
        left = max(budget_left(), 0.0)
        restart = share > 0 and share < left
        tree = grow_trees(
            compiled if compiled is not None else _point_distance(cert),
            q0,
            q1,
            lo,
            hi,
            start_radius=r0,
            goal_radius=r1,
            settings=planner.tree,
            exact=None if exact is None else exact.clearance,
            time_budget=share if restart else left,
            seed=walk.seed + _RESTART_SEED * attempt,
            start_chains=chains[0],
            goal_chains=chains[1],
        )
        tree_s, fast_q, exact_q = tree_s + tree.seconds, fast_q + tree.fast_queries, (
            exact_q + tree.exact_queries)  # fmt: skip
        # A search whose trees filled up (``TreeSettings.max_nodes``) before the budget was
        # spent starts again too: Fetch cage searches filled both trees and ended after 24
        # to 31 s of a 60 s budget. No plan that connects ever filled a tree, so those are
        # the same bit for bit. Without a finite budget full trees still end the plan: nothing
        # else would.
        full = tree.status == "max_nodes" and share > 0 and 0 < budget_left() < np.inf
        if tree.success or not (full or (restart and tree.status == "timeout")):
            break
        attempt, share = attempt + 1, 2.0 * share
    n_exact += exact_q
    timings = {"escape_s": t_escape, "tree_s": tree_s}
    stats: dict[str, Any] = {
        "tree_nodes": list(tree.nodes),
        "tree_fast_queries": fast_q,
        "tree_restarts": attempt,
        "escape_chains": [len(c) for c in chains],
    }
    if not tree.success:
        status = {"interrupted": PlanStatus.INTERRUPTED, "max_nodes": PlanStatus.MAX_STEPS}.get(
            tree.status, PlanStatus.TIMEOUT
        )
        reason = (
            f"the certified guide did not connect start and goal: {tree.status} after "
            f"{tree.iterations} iterations ({tree.nodes[0]} + {tree.nodes[1]} nodes, "
            f"{tree.seconds:.1f} s)"
        )
        if tree.status == "timeout":
            reason = (
                f"time budget spent before the certified guide connected start and goal "
                f"({tree.iterations} tree iterations, {tree.nodes[0]} + {tree.nodes[1]} nodes"
                f"{f' in the last of {attempt + 1} searches' if attempt else ''}; "
                f"{t_escape:.1f} s in escape chains, {tree_s:.1f} s in the tree)"
            )
        return _result(run, status=status, reason=reason, path=np.array([q0]),
                       radii=np.array([r0]), goal_index=-1, timings=timings, n_walks=0,
                       n_exact=n_exact, stats=stats, method=PlanMethod.NONE)  # fmt: skip

    guide_w, guide_r = tree.path, tree.radii
    if planner.simplify and budget_left() > 0:
        t = time.perf_counter()
        guide_w, guide_r = shortcut(shortcut_radius, guide_w, guide_r,
                                    attempts=planner.simplify_attempts,
                                    time_budget=min(planner.simplify_time, budget_left()),
                                    seed=walk.seed)  # fmt: skip
        timings["guide_shortcut_s"] = time.perf_counter() - t
    stats["guide_raw_length"] = _length(tree.path)
    stats["guide_length"] = _length(guide_w)

    # 3. Guided ascent along the guide (or, for comparison, the guide itself).
    t = time.perf_counter()
    ascent = SubgoalAscent(domain, radius, guide_w, guide_r, box, walk, planner, budget_left,
                           importance=importance)  # fmt: skip
    try:
        if planner.ascent:
            path, radii, kinds = ascent.run()
        else:
            path, radii = np.array(guide_w), np.array(guide_r)
            kinds = [FALLBACK] * (len(path) - 1)
    except KeyboardInterrupt:
        # The ascent's partial path does not reach the goal: keep the start only, and say so.
        # What ran is counted: the walks and their time, the estimates.
        timings["ascent_s"] = time.perf_counter() - t
        timings["walks_s"] = ascent.walk_seconds
        stats["n_estimates"] = ascent.n_estimates
        stats["walk_steps"] = ascent.n_walk_steps
        reason = (
            f"interrupted (Ctrl-C) during the guided ascent, after {ascent.n_estimates} "
            "gradient estimates; no path to the goal was kept"
        )
        return _result(run, status=PlanStatus.INTERRUPTED, reason=reason, path=np.array([q0]),
                       radii=np.array([r0]), goal_index=-1, timings=timings,
                       n_walks=ascent.n_walks, n_exact=n_exact, stats=stats,
                       method=PlanMethod.NONE)  # fmt: skip
    timings["ascent_s"] = time.perf_counter() - t
    timings["walks_s"] = ascent.walk_seconds
    stats["n_estimates"] = ascent.n_estimates
    stats["walk_steps"] = ascent.n_walk_steps
    stats["ascent_fallbacks"] = ascent.n_fallbacks
    stats["fallback_reasons"] = ascent.fallback_reasons

    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    wos_length = float(sum(s for s, k in zip(lengths, kinds, strict=True) if k == WOS))
    open_length = float(sum(s for s, k in zip(lengths, kinds, strict=True) if k != NEAR))
    stats["wos_fraction"] = wos_length / max(float(lengths.sum()), 1e-300)
    stats["wos_fraction_open"] = wos_length / max(open_length, 1e-300)
    if len(guide_w) == 2 and ascent.n_fallbacks == 0:
        method = PlanMethod.ASCENT  # start and goal balls overlap: no guide was needed
    elif stats["wos_fraction_open"] >= planner.wos_share:
        method = PlanMethod.GUIDED_ASCENT
    else:
        method = PlanMethod.TREE
    stats["raw_length"] = float(lengths.sum())

    # 4. Certified shortcutting of the result.
    if planner.simplify and budget_left() > 0:
        t = time.perf_counter()
        path, radii = shortcut(shortcut_radius, path, radii,
                               attempts=planner.simplify_attempts,
                               time_budget=min(planner.simplify_time, max(budget_left(), 0.0)),
                               seed=walk.seed + 1)  # fmt: skip
        timings["shortcut_s"] = time.perf_counter() - t
    n_walks = ascent.n_walks
    stats["shortcut_queries"] = shortcut_radius.n_fast
    reason = (
        f"goal reached along a certified guide of {len(guide_w)} balls "
        f"({method.value}; WoS made {stats['wos_fraction']:.0%} of the raw path)"
    )
    return _result(run, status=PlanStatus.REACHED, reason=reason, path=path, radii=radii,
                   goal_index=0, timings=timings, n_walks=n_walks, n_exact=n_exact, stats=stats,
                   method=method)  # fmt: skip


def _root_radius(domain, exact, q: NDArray[np.float64]) -> float:
    r = float(domain.clearance(q[None])[0])
    if exact is not None:
        r = max(r, float(exact.clearance(q)))
    if not r > 0:
        raise InvalidInputError(
            f"configuration {np.round(q, 4).tolist()} has no certified clearance (radius "
            f"{r:.3g} <= 0): in collision or touching",
            name="start",
            value=q,
        )
    return r


def _point_distance(domain) -> Callable[[NDArray[np.float64]], float]:
    """The domain's clearance at one configuration, q (n,) -> [rad]."""

    def distance(q: NDArray[np.float64]) -> float:
        return float(domain.clearance(q[None])[0])

    return distance


def _length(w: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum()) if len(w) > 1 else 0.0


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Run:
    """What one guided plan runs with, for its result (``_result``).

    Attributes:
        q0: (n,) the start [rad].
        goals: (1, n) the goal configuration [rad].
        t0: ``time.perf_counter()`` at the start of the plan [s].
        radius: the certificate's radius function (its query count goes into the result).
        walk, planner, box, goal: the settings, joint limits and goal model planned with.
        metadata: the context the result records.
    """

    q0: NDArray[np.float64]
    goals: NDArray[np.float64]
    t0: float
    radius: RadiusFunction
    walk: WalkSettings
    planner: PlannerSettings
    box: Box
    goal: GoalModel
    metadata: dict[str, Any]


def _result(run: _Run, *, status, reason, path, radii, goal_index, timings, n_walks, n_exact,
            stats, method) -> PlanResult:  # fmt: skip
    """The plan's result: the path with its safe radii [rad], the outcome, the counts."""
    q0, goals, radius, walk, planner, box = (
        run.q0,
        run.goals,
        run.radius,
        run.walk,
        run.planner,
        run.box,
    )
    goal, metadata = run.goal, run.metadata
    total = time.perf_counter() - run.t0
    n = len(q0)
    timings = {"total_s": total, **timings}
    timings.setdefault("walks_s", 0.0)
    timings["per_step_s"] = total / max(len(path) - 1, 1)
    return PlanResult(
        status=status,
        reason=reason,
        waypoints=np.asarray(path, dtype=float).reshape(-1, n),
        safe_radii=np.asarray(radii, dtype=float),
        gradients=np.zeros((max(len(path) - 1, 0), n)),
        gradient_se=np.zeros((max(len(path) - 1, 0), n)),
        direction_se=np.zeros(max(len(path) - 1, 0)),
        start=q0,
        goal=goals,
        goal_index=goal_index,
        timings=timings,
        n_walks=n_walks,
        n_distance_queries=radius.n_fast
        + n_exact
        + int(stats.get("tree_fast_queries", 0))
        + int(stats.get("shortcut_queries", 0))
        + int(stats.get("walk_steps", 0)),
        settings={
            "walk": dataclasses.asdict(walk),
            "planner": dataclasses.asdict(planner),
            "goal_model": type(goal).__name__,
            "goal_radius": getattr(goal, "radius", None),
            "box": {
                "lower": box.lower.tolist(),
                "upper": box.upper.tolist(),
                "reflecting": box.reflecting.tolist(),
            },
        },
        metadata={**dict(metadata or {}), "stats": stats, "exact_queries": n_exact},
        method=method,
    )
