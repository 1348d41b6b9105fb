"""Lifting a held object off what it rests on: MoveIt's post-grasp retreat.

An object picked where it lies touches its support: MotionBenchMaker's bookshelf cans stand on
their boards (bookshelf_tall's sink 1 cm into them). Held, the object is part of the robot, so
the grasp is in collision and no plan from it is valid. MoveIt's pick pipeline first moves the
hand along a retreat direction with the object allowed to touch its support surface
(``Grasp.post_grasp_retreat``, ``allowed_touch_objects``); ``lift_off`` does the same: the end
effector moves in a straight line along a world direction (up by default), its orientation
kept, in small joint steps, until the object is ``clearance`` from every support. The leg is
certified with one exception, the held object against its supports: ``verify_waypoints``
checks the robot without the object against the supports, and the robot with it against the
rest of the scene (self pairs included in both). ``lower_onto`` is the same leg the other way, a
set distance straight down onto a support (a place on a table), and ``Lift.to_result`` makes a
leg a path.json whose allowed contact ``verify`` checks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ._validate import positive
from .errors import InvalidInputError
from .robot.attached import contact_split, held_distances, held_geometries
from .robot.distance import COLLISION_TOLERANCE

if TYPE_CHECKING:
    from .planner.result import PlanResult
    from .verify import VerifyReport

__all__ = ["UP", "Lift", "lift_off", "lower_onto"]


@dataclass(frozen=True)
class Lift:
    """A certified lift of a held object off its supports (``lift_off``).

    Attributes:
        waypoints: (k + 1, n) configurations from the grasp to the lifted one [rad].
        supports: the scene obstacles the object touched at the grasp.
        height: how far the end effector moved along the direction [m].
        clearance: the object's exact distance to its supports at the leg's upper end (the
            lifted one) [m].
        reports: ``verify_waypoints`` of the leg for the robot without the object against
            the supports, and for the robot with it against the rest of the scene.
        name: the held object.
        lowered: the leg runs down, onto the supports (a place on a table: ``lower_onto``,
            ``Lift.reversed``), not up off them.
    """

    waypoints: NDArray[np.float64]
    supports: tuple[str, ...]
    height: float
    clearance: float
    reports: tuple[VerifyReport, VerifyReport]
    name: str = ""
    lowered: bool = False

    @property
    def ok(self) -> bool:
        """Whether both checks of the leg passed."""
        return all(r.ok for r in self.reports)

    @property
    def length(self) -> float:
        """Joint-space length of the leg [rad]."""
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())

    @property
    def end(self) -> NDArray[np.float64]:
        """(n,) the leg's last configuration [rad]: the lifted one, or the place of a lowering."""
        return self.waypoints[-1]

    def reversed(self) -> Lift:
        """The same leg run the other way (a lift off a place is the lowering onto it): the
        same segments, so the same checks hold."""
        import dataclasses

        return dataclasses.replace(self, waypoints=self.waypoints[::-1].copy(),
                                   lowered=not self.lowered)  # fmt: skip

    def to_result(self, robot, scene, *, metadata: dict | None = None,
                  seconds: float = 0.0) -> PlanResult:  # fmt: skip
        """The lift as a leg of a plan (``PlanMethod.LIFT``), for a path.json that
        ``verify_path`` checks: its waypoints, and safe radii that leave the allowed contact
        out, at each waypoint the smaller of the exact clearances [rad] of the two collision
        models (``contact_split``); ``metadata["allowed_contact"]`` names the object and its
        supports, so that verify checks the same two models. A segment whose two balls do not
        cover it is split at its midpoint (the same polyline, more waypoints) until they do: a
        joint step that a limit bends can be long beside balls that close to contact.

        Args:
            robot: the robot holding the object, as lifted (the scene's allowed collisions
                applied).
            scene: the scene without the object, with its supports.
            metadata: what rebuilds the robot and the scene (``plan_robot``'s: robot, scene,
                locked joints, self-collision model, attached objects); the lift's own keys
                are added.
            seconds: how long the lift took [s].
        """
        from .planner.result import PlanMethod, PlanResult
        from .robot.attached import contact_split
        from .robot.distance import ExactDistance

        exact = [ExactDistance(r, s) for r, s in contact_split(robot, scene, self.name,
                                                               self.supports)]  # fmt: skip
        w, radii = _covered(self.waypoints, lambda q: min(e.clearance(q) for e in exact))
        k, n = len(w) - 1, w.shape[1]
        box = robot.joint_box()
        meta = {**(metadata or {}), "distance": "exact", "lower_bound": True,
                "strategy": "lift", "attached": [a.to_dict() for a in robot.attached],
                "self_collision": robot.self_collision(),
                "allowed_contact": {"object": self.name, "supports": list(self.supports)},
                "lift": {key: v for key, v in self.to_dict().items() if key != "waypoints"}}  # fmt: skip
        verb, what = ("lowered", "onto") if self.lowered else ("lifted", "off")
        if self.ok:
            reason = (f"{verb} {self.name!r} {self.height * 1e3:.0f} mm {what} "
                      f"{list(self.supports)}, certified with that contact allowed")  # fmt: skip
        else:
            found = "; ".join(p for r in self.reports for p in r.problems)
            reason = f"the leg {what} {list(self.supports)} is not certified: {found}"
        bounds = {"lower": box.lower.tolist(), "upper": box.upper.tolist(),
                  "reflecting": box.reflecting.tolist()}  # fmt: skip
        timings = {"total_s": float(seconds), "walks_s": 0.0,
                   "per_step_s": float(seconds) / max(k, 1)}  # fmt: skip
        return PlanResult(
            status="reached" if self.ok else "stalled",
            reason=reason,
            waypoints=w.copy(),
            safe_radii=radii,
            gradients=np.zeros((k, n)),
            gradient_se=np.zeros((k, n)),
            direction_se=np.zeros(k),
            start=w[0].copy(),
            goal=w[-1:].copy(),
            goal_index=0,
            timings=timings,
            n_walks=0,
            n_distance_queries=2 * len(w),
            settings={"box": bounds},
            metadata=meta,
            method=PlanMethod.LIFT,
        )

    def to_dict(self) -> dict:
        """A JSON-ready summary (waypoints as lists)."""
        return {"supports": list(self.supports), "lowered": self.lowered, "height_m": self.height,
                "clearance_m": self.clearance, "length": self.length, "verified": self.ok,
                "problems": [p for r in self.reports for p in r.problems],
                "waypoints": self.waypoints.tolist()}  # fmt: skip


#: The world's up: the first lift direction tried by default; the second is up and back out
#: along the gripper's approach axis at 45° (``Robot.approach_axis``, its horizontal part), for
#: a wrist that straight up would take into the board above.
UP = (0.0, 0.0, 1.0)


def lift_off(robot, scene, q: ArrayLike, name: str, *,
             directions: Sequence[ArrayLike] | None = None, clearance: float = 0.002,
             max_height: float = 0.1, step: float = 0.002,
             resolution: float = 0.005) -> Lift | None:  # fmt: skip
    """Lift the held object ``name`` off what it touches at the grasp q (module docstring).

    Args:
        robot: the robot holding the object (``take_from_scene``), with an end-effector frame.
        scene: the scene without the object.
        q: (n,) the grasp [rad].
        name: the held object.
        directions: (3,) world directions the end effector may move along, tried in order
            until a lift is certified; None: up, then up and back along the approach axis.
        clearance: the object's distance to every support at the end [m].
        max_height: the farthest the end effector moves [m].
        step: the end effector's move per joint step [m].
        resolution: ``verify_waypoints``' spacing on the leg [rad].

    Returns:
        The first certified lift, else the last one tried (``Lift.ok`` False, its reports say
        what it hit), or None when the object touches nothing at q (no lift is needed).

    Raises:
        InvalidInputError: a clearance, height, step or resolution that is not a positive
            number, a robot without an end-effector frame, a zero direction, a robot that
            holds no such object, or, in every direction, a lift that joint limits stop or that
            leaves the object within ``clearance`` of a support after ``max_height``.
    """
    clearance = positive(clearance, "clearance")
    max_height = positive(max_height, "max_height")
    step = positive(step, "step")  # 0 would never leave the support
    resolution = positive(resolution, "resolution")
    q = np.asarray(q, dtype=float).copy()
    geoms = held_geometries(robot, name)
    touching = tuple(o for o, d in held_distances(robot, scene, q, geoms).items()
                     if d <= COLLISION_TOLERANCE)  # fmt: skip
    if not touching:
        return None
    if robot.ee_frame is None or not robot.model.existFrame(robot.ee_frame):
        raise InvalidInputError(f"robot {robot.name!r} has no end-effector frame to lift "
                                f"{name!r} with", name="ee_frame", value=robot.ee_frame)  # fmt: skip
    fid = robot.frame_id(robot.ee_frame)
    if directions is None:
        back = -(robot.forward(q).oMf[fid].rotation @ np.asarray(robot.approach_axis, float))
        back[2] = 0.0
        directions = [UP]
        if np.linalg.norm(back) > 1e-6:
            directions.append(np.asarray(UP) + back / np.linalg.norm(back))
    lift, error = None, None
    for direction in directions:
        try:
            lift = _lift_along(robot, scene, q, name, geoms, touching, direction, clearance,
                               max_height, step, resolution)  # fmt: skip
        except InvalidInputError as exc:
            if error is None:
                error = exc
            continue
        if lift.ok:
            return lift
    if lift is None:
        raise error
    return lift


def lower_onto(robot, scene, q: ArrayLike, name: str, supports: Sequence[str], height: float,
               *, step: float = 0.002, resolution: float = 0.005) -> Lift:  # fmt: skip
    """Lower the held object ``name`` from q straight down by ``height`` [m] onto ``supports``
    (a place on a table, from above it): the end effector moves along the world's -z, its
    orientation kept, in joint steps of ``step`` [m], certified as a lift is, with the object
    allowed to touch the supports and nothing else allowed to touch anything.

    Args:
        robot: the robot holding the object, with an end-effector frame.
        scene: the scene without the object, with the supports.
        q: (n,) where the lowering starts, above the place [rad].
        name: the held object.
        supports: the obstacles the object comes to rest on.
        height: how far to lower [m].
        step, resolution: as in ``lift_off``.

    Returns:
        The leg (``Lift.lowered``); ``Lift.ok`` says whether both checks passed.

    Raises:
        InvalidInputError: a height, step or resolution that is not a positive number, a
            robot without an end-effector frame or that holds no such object, a support the
            scene lacks, or joint limits that stop the lowering.
    """
    height = positive(height, "height")
    step = positive(step, "step")
    resolution = positive(resolution, "resolution")
    if robot.ee_frame is None or not robot.model.existFrame(robot.ee_frame):
        raise InvalidInputError(f"robot {robot.name!r} has no end-effector frame to lower "
                                f"{name!r} with", name="ee_frame", value=robot.ee_frame)  # fmt: skip
    q = np.asarray(q, dtype=float).copy()
    geoms = held_geometries(robot, name)
    return _lift_along(robot, scene, q, name, geoms, tuple(supports), (0.0, 0.0, -1.0), 0.0,
                       height, step, resolution, travel=height)  # fmt: skip


def _lift_along(robot, scene, q, name, geoms, touching, direction, clearance, max_height, step,
                resolution, travel=None) -> Lift:  # fmt: skip
    """The leg from q along ``direction`` until the object is ``clearance`` from ``touching``
    (a lift), or, with ``travel`` [m], for that distance (a lowering), and its two checks."""
    from .verify import verify_waypoints

    axis = np.asarray(direction, dtype=float).reshape(3)
    if not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
        raise InvalidInputError(f"lift direction {axis.tolist()} must be a finite non-zero "
                                "3-vector", name="direction", value=direction)  # fmt: skip
    unit = axis / np.linalg.norm(axis)
    fid = robot.frame_id(robot.ee_frame)
    data = robot.model.createData()
    # Each step aims at the point of the straight line (and the first orientation) at its
    # height, not at one step further from where the last ended: near a singular arm a step's
    # second-order error would otherwise add up (0.4 mm sideways over a 4 mm lowering).
    first = robot.forward(q).oMf[fid].copy()

    def aim(h: float) -> pin.SE3:
        return pin.SE3(first.rotation, first.translation + h * unit)

    (bare, support_scene), (_, rest) = contact_split(robot, scene, name, touching)
    path, height = [q.copy()], 0.0
    while travel is not None and height < travel - 1e-12:  # a lowering: a set distance
        move = min(step, travel - height)
        q = _move(robot, data, fid, q, aim(height + move), name, touching, height)
        path.append(q.copy())
        height += move
    while travel is None:
        gap = min(held_distances(robot, support_scene, q, geoms).values())
        if gap >= clearance:
            break
        if height >= max_height - 1e-12:
            raise InvalidInputError(
                f"lifting {name!r} {max_height} m along {axis.tolist()} leaves it {gap:.4g} m "
                f"from {list(touching)}; it needs {clearance} m", name="max_height",
                value=max_height)  # fmt: skip
        q = _move(robot, data, fid, q, aim(height + step), name, touching, height)
        path.append(q.copy())
        height += step
    if travel is not None:
        gap = min(held_distances(robot, support_scene, path[0], geoms).values())
    waypoints = np.array(path)
    reports = (
        verify_waypoints(bare, support_scene, waypoints, resolution=resolution),
        verify_waypoints(robot, rest, waypoints, resolution=resolution),
    )
    return Lift(waypoints=waypoints, supports=touching, height=height, clearance=gap,
                reports=reports, name=name, lowered=travel is not None)  # fmt: skip


#: Most waypoints ``_covered`` inserts into one leg.
_MAX_SPLITS = 4096


def _covered(waypoints, radius) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The polyline with midpoints inserted until each segment lies in the safe balls of its
    two ends (|b - a| < r(a) + r(b)), or ``_MAX_SPLITS`` are spent (the balls then certify
    less, and the result says so), and the radii (k,) of the points [rad]."""
    pts = [np.asarray(q, dtype=float) for q in waypoints]
    radii = [float(radius(q)) for q in pts]
    i, splits = 0, 0
    while i < len(pts) - 1:
        reach = max(radii[i], 0.0) + max(radii[i + 1], 0.0)
        if float(np.linalg.norm(pts[i + 1] - pts[i])) < reach:
            i += 1
            continue
        if splits >= _MAX_SPLITS:
            break
        mid = 0.5 * (pts[i] + pts[i + 1])
        pts.insert(i + 1, mid)
        radii.insert(i + 1, float(radius(mid)))
        splits += 1
    return np.array(pts), np.array(radii)


#: Newton iterations of one step toward its pose, and the error that ends them [m, rad].
_AIM_ITERATIONS, _AIM_TOLERANCE = 4, 1e-7


def _move(robot, data, fid, q, target, name, touching, height) -> NDArray[np.float64]:
    """q moved by least-squares joint steps that take the end effector from its pose at q to
    ``target`` (a ``pin.SE3``), in the world's axes: a few Newton iterations, so that each
    waypoint lies on the line (one step of a 2 mm move left 0.2 mm beside it near a singular
    arm)."""
    for _ in range(_AIM_ITERATIONS):
        pin.computeJointJacobians(robot.model, data, robot.configuration(q))
        pin.updateFramePlacements(robot.model, data)
        here = data.oMf[fid]
        twist = np.concatenate([target.translation - here.translation,
                                pin.log3(target.rotation @ here.rotation.T)])  # fmt: skip
        if np.linalg.norm(twist) < _AIM_TOLERANCE:
            break
        jac = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        q = _step(robot, q, jac[:, robot.v_index], twist, name, touching, height)
    return q


def _step(robot, q, jac, twist, name, touching, height) -> NDArray[np.float64]:
    """q moved by the least-squares joint step of the twist, a joint that the step would take
    past a limit held where it is and the step solved again with the others (a grasp often
    has a wrist at its limit)."""
    free = np.ones(len(q), dtype=bool)
    while free.any():
        dq = np.zeros(len(q))
        dq[free] = np.linalg.lstsq(jac[:, free], twist, rcond=None)[0]
        out = free & ((q + dq < robot.lower) | (q + dq > robot.upper))
        if not out.any():
            return q + dq
        free &= ~out
    raise InvalidInputError(
        f"lifting {name!r} off {list(touching)}: every joint is at a limit after {height:.3f} m",
        name="q", value=q)  # fmt: skip
