"""Independent verification of a planned path: limits, dense exact collision check, goal.

The planner certifies its path against the distance function it planned with. ``verify_path``
does not trust that function: it rebuilds the robot and scene named in the path's metadata (with
the scene's allowed collisions) and checks what the path promises:

- **joint limits**: every waypoint lies in the closed joint box (the segments then do too);
- **collision**: configurations spaced at most ``resolution`` apart along every segment are
  measured with the exact Coal distance (``wosmanip.robot.ExactDistance``: obstacles and the
  allowed self pairs). Discrete checks alone can miss a thin obstacle (a point obstacle is never
  hit exactly by a sample), so between neighbouring checks q, q' it also asks the Lipschitz
  question: with K the global Lipschitz constant of the forward kinematics, no point of the
  robot moves more than K·|q' - q| along the segment (and two links move apart no faster, their
  constant being at most K), so d(q) + d(q') > K·|q' - q| proves the whole piece free. Where that
  fails the piece is bisected (to a bounded depth); a piece that can be neither proved free nor
  refined further counts as a collision;
- **self-collision model**: the robot is rebuilt with the SRDF recorded in
  ``metadata["self_collision"]`` (the registry's, the user's or the generated one), and its pair
  count must match the recorded one: a path is not checked against fewer self pairs than it was
  planned with;
- **certificate**: a path planned with a proven lower bound on the distance has overlapping
  safe balls on every segment (``PlanResult.balls_cover``) and at least one segment; the stored
  radii are not trusted: each is recomputed with the certified distance the path names
  (``metadata["distance"]``, rebuilt for its robot and scene, and the exact Coal clearance that
  the guided planner's chains use: a stored radius may be either, so the larger counts), and a
  stored radius above the recomputed one (beyond ``RADIUS_TOLERANCE``) fails the certificate. A
  path planned with an approximate distance (the paper's "ik") claims no certificate, and the
  report says so;
- **allowed contact**: a leg that lets a held object touch what it rests on (a lift off a shelf
  board, ``metadata["allowed_contact"]``) is checked, as above, in two models instead of one:
  the robot without the object against those supports, and the robot with it against the rest;
- **goal**: a path with status "reached" ends at one of its goals, or inside its goal region
  (``metadata["goal_region"]``: a request's tolerance box); any other status is a failure named
  with its reason (a timed-out or interrupted plan does not verify).

Each failure is named in the report; ``ok`` is the verdict (``wosmanip verify`` exits 1 unless
it holds).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InvalidInputError
from .planner.result import PlanResult

__all__ = ["VerifyReport", "recomputed_radii", "verify_path", "verify_waypoints"]

#: A waypoint closer than this to a goal reaches it, [rad].
GOAL_TOLERANCE = 1e-9

#: A stored safe radius may exceed the recomputed one by this much (relative, and as many
#: radians): rounding, not a looser bound.
RADIUS_TOLERANCE = 1e-9


@dataclass(frozen=True)
class VerifyReport:
    """What the checks found.

    Attributes:
        collision_free: no checked configuration is within ``tolerance`` of collision, and every
            piece between neighbouring checks is proved free by the Lipschitz bound.
        min_clearance: smallest exact task-space clearance along the path, [m].
        where: configuration of the smallest clearance, shape (n,), [rad].
        segment: index of the segment holding it.
        pair: (robot geometry, obstacle or robot geometry) of the smallest clearance.
        n_checked: configurations checked.
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration counts as in collision, [m].
        collisions: indices of the segments with a colliding configuration.
        within_limits: every waypoint lies in the closed joint box.
        outside_limits: indices of the waypoints outside it.
        certified: the path is certified: a proven lower-bound distance and safe radii that
            cover every segment (None for a bare polyline).
        lower_bound: the path was planned with a proven lower bound on the distance (None for a
            bare polyline); False means it claims no certificate.
        reaches_goal: the path ends at one of its goals (None when not claimed: a failed plan
            or a bare polyline).
        problems: one line per failed check.
        segment_min_clearance: smallest exact clearance found on each segment [m], shape (K,)
            (for a single configuration, its clearance).
        uncertified_reason: why ``certified`` is False, in one line (None when it holds or
            for a bare polyline).
        allowed_contact: the one contact the path was checked without (``{"object": name,
            "supports": [...]}``, a held object lifted off its support), or None.
    """

    collision_free: bool
    min_clearance: float
    where: NDArray[np.float64]
    segment: int
    pair: tuple[str, str]
    n_checked: int
    resolution: float
    tolerance: float
    collisions: tuple[int, ...]
    within_limits: bool = True
    outside_limits: tuple[int, ...] = ()
    certified: bool | None = None
    lower_bound: bool | None = None
    reaches_goal: bool | None = None
    problems: tuple[str, ...] = field(default_factory=tuple)
    segment_min_clearance: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    uncertified_reason: str | None = None
    allowed_contact: dict[str, Any] | None = None

    @property
    def ok(self) -> bool:
        """Every check passed."""
        return not self.problems

    def summary(self) -> str:
        """The verdict in one line (for a replay's legend)."""
        if self.ok:
            return f"verified: passed (collision-free, min clearance {self.min_clearance:.4g} m)"
        return "verification FAILED: " + "; ".join(self.problems)

    def to_dict(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "problems": list(self.problems),
            "collision_free": self.collision_free,
            "within_limits": self.within_limits,
            "outside_limits": list(self.outside_limits),
            "certified": self.certified,
            "uncertified_reason": self.uncertified_reason,
            "allowed_contact": self.allowed_contact,
            "lower_bound": self.lower_bound,
            "reaches_goal": self.reaches_goal,
            "min_clearance": self.min_clearance if np.isfinite(self.min_clearance) else None,
            "where": self.where.tolist(),
            "segment": self.segment,
            "pair": list(self.pair),
            "n_checked": self.n_checked,
            "resolution": self.resolution,
            "tolerance": self.tolerance,
            "collisions": list(self.collisions),
            "segment_min_clearance": [
                float(v) if np.isfinite(v) else None for v in self.segment_min_clearance
            ],
        }

    def clearance_between(self, waypoints: NDArray[np.float64], lo: float, hi: float) -> float:
        """Smallest clearance [m] over the segments that lie between fractions ``lo`` and ``hi``
        of the path's length (0: start, 1: goal); inf when none does."""
        w = np.asarray(waypoints, dtype=float)
        seg = np.linalg.norm(np.diff(w, axis=0), axis=1)
        if not len(seg) or not len(self.segment_min_clearance):
            return float("inf")
        s = np.concatenate([[0.0], np.cumsum(seg)]) / max(float(seg.sum()), 1e-300)
        inside = (s[:-1] >= lo) & (s[1:] <= hi)
        vals = self.segment_min_clearance[inside]
        return float(vals.min()) if vals.size else float("inf")


def _robot_and_scene(result: PlanResult, source_dir: Path | None):
    from .plan_metadata import metadata_robot, metadata_scene
    from .planning import robot_in_scene

    robot = metadata_robot(result.metadata, source_dir=source_dir)
    if robot.dim != result.dim:
        raise InvalidInputError(
            f"the path has {result.dim} joints but robot {robot.name!r} plans "
            f"{robot.dim} ({list(robot.planning_joints)})",
            name="path",
            value=result.dim,
        )
    scene = metadata_scene(result.metadata, source_dir=source_dir)
    return robot_in_scene(robot, scene), scene


def verify_path(
    path: PlanResult | str | Path, *, resolution: float = 0.005, tolerance: float = 1e-6
) -> VerifyReport:
    """Re-check everything a path promises (module docstring).

    Args:
        path: a ``PlanResult`` or the path of a path.json.
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration is in collision, [m].

    Returns:
        The report; ``ok`` is the verdict, ``problems`` names each failed check.

    Raises:
        InvalidInputError: unreadable path, no robot/scene metadata, a joint-count mismatch, or
            a non-finite waypoint.
    """
    result = path if isinstance(path, PlanResult) else PlanResult.from_json(path)
    source_dir = None if isinstance(path, PlanResult) else Path(path).parent
    robot, scene = _robot_and_scene(result, source_dir)
    models = _collision_models(result, robot, scene)
    report = _merged_report([verify_waypoints(r, s, result.waypoints, resolution=resolution,
                                             tolerance=tolerance) for r, s in models])  # fmt: skip
    problems = list(report.problems)
    record = result.metadata.get("self_collision") if isinstance(result.metadata, dict) else None
    if isinstance(record, dict) and "pairs" in record:
        rebuilt = robot.self_collision()
        if rebuilt["pairs"] != record["pairs"]:
            problems.append(
                f"the self-collision model differs: planned with {record['pairs']} pairs "
                f"({record.get('source')}, {record.get('path')}), rebuilt with "
                f"{rebuilt['pairs']} ({rebuilt['source']}, {rebuilt['path']})"
            )
    if result.success and result.lower_bound and not result.balls_cover:
        problems.append("the stored safe radii do not certify every segment")
    elif result.success and result.lower_bound and len(result.waypoints) < 2:
        problems.append(str(result.uncertified_reason))
    uncertified = result.uncertified_reason
    if result.lower_bound and len(result.safe_radii) == len(result.waypoints):
        radius_problem = _radius_problem(result, models)
        if radius_problem is not None:
            uncertified = uncertified or radius_problem
            problems.append(radius_problem)
    reaches = None
    if result.success:
        reaches, why = _reaches_goal(result)
        if not reaches:
            problems.append(f"status 'reached' but {why}")
    else:
        problems.append(
            f"the plan did not reach its goal (status {result.status.value!r}: {result.reason})"
        )
    return VerifyReport(
        **{
            **report.__dict__,
            "certified": uncertified is None,
            "uncertified_reason": uncertified,
            "allowed_contact": result.metadata.get("allowed_contact") if len(models) > 1 else None,
            "lower_bound": result.lower_bound,
            "reaches_goal": reaches,
            "problems": tuple(problems),
        }
    )


def _collision_models(result: PlanResult, robot, scene) -> list[tuple[Any, Any]]:
    """The (robot, scene) pairs the path must be free in: the one, or, for a leg that lets a
    held object touch its supports (``metadata["allowed_contact"]``: ``{"object": name,
    "supports": [obstacle names]}``, a lift off a shelf board), the robot without the object
    against the supports and the robot with it against the rest
    (``wosmanip.robot.attached.contact_split``).

    Raises:
        InvalidInputError: an allowed contact that is not such a record, or that names an object
            the robot does not hold or supports the scene lacks.
    """
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    contact = meta.get("allowed_contact")
    if contact is None:
        return [(robot, scene)]
    from .robot.attached import contact_split

    supports = contact.get("supports") if isinstance(contact, dict) else None
    if (not isinstance(contact, dict) or not isinstance(contact.get("object"), str)
            or not isinstance(supports, list) or not supports
            or not all(isinstance(x, str) for x in supports)):  # fmt: skip
        raise InvalidInputError(
            "metadata['allowed_contact'] must be {'object': name, 'supports': [obstacle "
            f"names]}}, got {contact!r}",
            name="allowed_contact",
            value=contact,
        )
    return list(contact_split(robot, scene, contact["object"], supports))


def _merged_report(reports: list[VerifyReport]) -> VerifyReport:
    """One report of the same path checked in several collision models (``_collision_models``):
    free where all are, its least clearance, every problem (each model's distinct ones)."""
    if len(reports) == 1:
        return reports[0]
    worst = min(reports, key=lambda r: r.min_clearance)
    problems = tuple(dict.fromkeys(p for r in reports for p in r.problems))
    per_segment = np.min([r.segment_min_clearance for r in reports], axis=0)
    return VerifyReport(
        collision_free=all(r.collision_free for r in reports),
        min_clearance=worst.min_clearance,
        where=worst.where,
        segment=worst.segment,
        pair=worst.pair,
        n_checked=sum(r.n_checked for r in reports),
        resolution=worst.resolution,
        tolerance=worst.tolerance,
        collisions=tuple(sorted({k for r in reports for k in r.collisions})),
        within_limits=all(r.within_limits for r in reports),
        outside_limits=worst.outside_limits,
        problems=problems,
        segment_min_clearance=per_segment,
    )


def recomputed_radii(result: PlanResult, robot, scene) -> tuple[NDArray[np.float64], str]:
    """The certified safe radius at each waypoint, recomputed: the larger of the clearance of
    the distance the path names (``metadata["distance"]``, rebuilt for this robot and scene) and
    the exact Coal clearance (``ExactDistance.clearance``) [rad], and what was used (for the
    report). A distance that cannot be rebuilt (unknown, or not for this robot) leaves the
    exact clearance alone."""
    from .planning import DISTANCES, make_domain
    from .robot.distance import ExactDistance
    from .walk.walker import Distance

    w = np.atleast_2d(np.asarray(result.waypoints, dtype=float))
    exact = ExactDistance(robot, scene).clearances(w)
    name = result.metadata.get("distance") if isinstance(result.metadata, dict) else None
    backend = DISTANCES.get(name) if isinstance(name, str) else None
    if backend is None or not backend.lower_bound:
        return exact, "the exact clearance"
    try:
        domain = make_domain(robot, scene, name)
    except InvalidInputError:
        return exact, "the exact clearance"
    fresh = np.asarray(Distance.of(domain).clearance(w), dtype=float).reshape(len(w))
    # The guided planner measures its certificate on a finer sphere cover
    # (``PlannerSettings.guide_spheres``): rebuild that one too. Both are proven lower bounds,
    # so the larger of the two is one.
    settings = result.settings if isinstance(result.settings, dict) else {}
    planner = settings.get("planner") if isinstance(settings.get("planner"), dict) else {}
    spheres = planner.get("guide_spheres")
    finer = getattr(domain, "with_spheres", None)
    what = f"the {name!r} distance"
    if finer is not None and isinstance(spheres, int) and spheres > 0:
        guide = finer(spheres)
        if guide is not domain:
            fine = np.asarray(Distance.of(guide).clearance(w), dtype=float).reshape(len(w))
            fresh = np.maximum(fresh, fine)
            what += f" (on its {spheres}-ball cover too)"
    return np.maximum(fresh, exact), f"{what} and the exact clearance"


def _radius_problem(result: PlanResult, models) -> str | None:
    """One line naming the stored safe radii above the recomputed ones (the least over the
    collision models, ``_collision_models``), or None."""
    stored = np.asarray(result.safe_radii, dtype=float)
    fresh, what = recomputed_radii(result, *models[0])
    for robot, scene in models[1:]:  # an allowed contact's two models: free in both
        fresh = np.minimum(fresh, recomputed_radii(result, robot, scene)[0])
    over = np.flatnonzero(~(stored <= fresh + RADIUS_TOLERANCE * np.maximum(np.abs(fresh), 1.0)))
    if not len(over):
        return None
    k = int(over[0])
    n_seg = len(stored) - 1
    segs = [s for s in (k - 1, k) if 0 <= s < n_seg]
    where = (f"segment{'s' if len(segs) > 1 else ''} {' and '.join(map(str, segs))}"
             if segs else "no segment")  # fmt: skip
    return (
        f"the certificate fails: {len(over)} stored safe radi{'i' if len(over) > 1 else 'us'} "
        f"exceed the recomputed ones ({what}), first at waypoint {k} ({where}): stored "
        f"{stored[k]:.6g} rad > recomputed {fresh[k]:.6g} rad"
    )


def _reaches_goal(result: PlanResult) -> tuple[bool, str]:
    """(whether the last waypoint lies on a goal or in its recorded goal region, why not)."""
    end = result.waypoints[-1]
    gap = float(np.min(np.linalg.norm(result.goal - end, axis=1)))
    if gap <= GOAL_TOLERANCE:
        return True, ""
    region = result.metadata.get("goal_region") if isinstance(result.metadata, dict) else None
    if not region:
        return False, f"the path ends {gap:.3g} rad from its goal"
    for box in region:
        lo = np.asarray(box["lower"], float) - GOAL_TOLERANCE
        hi = np.asarray(box["upper"], float) + GOAL_TOLERANCE
        if lo.shape == end.shape and np.all((end >= lo) & (end <= hi)):
            return True, ""
    return False, f"the path ends outside every goal's tolerance box ({gap:.3g} rad from a goal)"


#: Most configurations ``verify_waypoints`` checks (each an exact Coal query, about 0.1-1 ms on
#: the 7-joint arms): a finer resolution is refused rather than left running for hours.
MAX_CHECKS = 10**6


def verify_waypoints(
    robot,
    scene,
    waypoints: NDArray[np.float64],
    *,
    resolution: float = 0.005,
    tolerance: float = 1e-6,
) -> VerifyReport:
    """The limit check and the dense, Lipschitz-certified collision check on a bare polyline.

    Args:
        robot: the robot (``wosmanip.robot.Robot``), with the scene's allowed collisions applied.
        scene: the obstacles (``wosmanip.scene.Scene``).
        waypoints: shape (K+1, n), [rad].
        resolution: largest joint-space spacing between checked configurations, [rad].
        tolerance: clearance at or below which a configuration is in collision, [m].
    """
    from .robot.distance import ExactDistance
    from .robot.lipschitz import fk_lipschitz_constant

    if not resolution > 0:
        raise InvalidInputError(
            f"resolution must be > 0, got {resolution!r}", name="resolution", value=resolution
        )
    w = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if w.shape[1] != robot.dim or w.shape[0] < 1:
        raise InvalidInputError(
            f"waypoints must have shape (K+1, {robot.dim}), got {w.shape}",
            name="waypoints",
            value=w.shape,
        )
    bad = np.argwhere(~np.isfinite(w))
    if len(bad):
        k, j = (int(i) for i in bad[0])
        what = "NaN (or null)" if np.isnan(w[k, j]) else f"{w[k, j]} (infinite)"
        raise InvalidInputError(
            f"waypoint {k} joint {robot.planning_joints[j]!r} is {what}: not a configuration",
            name="waypoints",
            value=w[k].tolist(),
        )
    lengths = np.linalg.norm(np.diff(w, axis=0), axis=1)
    n_checks = float(np.sum(np.maximum(2, np.ceil(lengths / resolution) + 1))) if len(w) > 1 else 1
    if n_checks > MAX_CHECKS:
        raise InvalidInputError(
            f"resolution {resolution:g} rad asks {n_checks:.3g} exact checks along this "
            f"{lengths.sum():.4g} rad path, more than the limit of {MAX_CHECKS:.0e}; use a "
            f"resolution of at least {lengths.sum() / max(MAX_CHECKS - 2 * len(lengths), 1):.2g} rad",
            name="resolution",
            value=resolution,
        )
    outside = tuple(int(k) for k in np.flatnonzero(~robot.within_limits(w)))
    lipschitz = fk_lipschitz_constant(robot)
    exact = ExactDistance(robot, scene)
    state = {"best": (np.inf, np.zeros(robot.dim), -1, ("", "")), "n": 0}
    n_seg = max(len(w) - 1, 1)
    per_segment = np.full(n_seg, np.inf)

    def check(q: NDArray[np.float64], k: int) -> float:
        c = exact.closest(q)
        state["n"] += 1
        per_segment[k] = min(per_segment[k], c.distance)
        if c.distance < state["best"][0]:
            state["best"] = (c.distance, q.copy(), k, (c.first, c.second))
        return -1.0 if c.distance <= tolerance else c.distance / lipschitz

    collisions: list[int] = []
    segments = [(w[0], w[0])] if len(w) == 1 else list(itertools.pairwise(w))
    for k, (a, b) in enumerate(segments):
        m = max(2, int(np.ceil(np.linalg.norm(b - a) / resolution)) + 1)
        qs = np.linspace(a, b, m)
        ds = [check(q, k) for q in qs]
        hit = any(d < 0 for d in ds)
        for j in range(m - 1):
            if hit:
                break
            hit = not _certify(qs[j], ds[j], qs[j + 1], ds[j + 1], check, k)
        if hit:
            collisions.append(k)
    best = state["best"]
    problems = []
    if collisions:
        problems.append(f"in collision on segments {collisions} (clearance {best[0]:.3g} m)")
    if outside:
        k = outside[0]
        j = int(np.flatnonzero((w[k] < robot.lower) | (w[k] > robot.upper))[0])
        problems.append(
            f"{len(outside)} waypoint(s) outside the joint limits, first {k}: joint "
            f"{robot.planning_joints[j]!r} = {w[k, j]:.4f} not in [{robot.lower[j]:.4f}, "
            f"{robot.upper[j]:.4f}]"
        )
    return VerifyReport(
        collision_free=not collisions,
        min_clearance=float(best[0]),
        where=best[1],
        segment=best[2],
        pair=best[3],
        n_checked=int(state["n"]),
        resolution=resolution,
        tolerance=tolerance,
        collisions=tuple(collisions),
        within_limits=not outside,
        outside_limits=outside,
        problems=tuple(problems),
        segment_min_clearance=per_segment,
    )


_MAX_DEPTH = 24  # bisections of one piece: 2^-24 of 0.005 rad is below 1e-9 rad


def _certify(qa, da, qb, db, check, k: int) -> bool:
    """Prove the piece [qa, qb] free from the C-space clearances da, db at its ends (bisecting)."""
    stack = [(qa, da, qb, db, 0)]
    while stack:
        qa, da, qb, db, depth = stack.pop()
        if da < 0 or db < 0:
            return False
        if da + db > np.linalg.norm(qb - qa):
            continue
        if depth >= _MAX_DEPTH:
            return False
        qm = 0.5 * (qa + qb)
        dm = check(qm, k)
        stack += [(qa, da, qm, dm, depth + 1), (qm, dm, qb, db, depth + 1)]
    return True
