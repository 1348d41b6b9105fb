"""Pick and place: three certified plans, the middle one holding the object.

``pick_place(robot, scene, start, grasp, obj, place)`` plans

1. **approach**: start -> grasp, the object still in the world (the grasp is a near-contact
   configuration, as MotionBenchMaker's goals are);
2. **lift**, only where the object rests on something at the grasp (a can on a shelf board:
   held, it would start the carry in collision): the object is attached, and the hand lifts it
   straight off its supports (``wosmanip.lift.lift_off``, MoveIt's post-grasp retreat), a leg
   certified with that one contact allowed (``metadata["allowed_contact"]``, which ``verify``
   checks);
3. **carry**: the object is attached where it lies at the grasp (``take_from_scene``: it leaves
   the world and rides on the hand, ``wosmanip.robot.attached``), then grasp (or the lift's
   end) -> place holding it, so the certificate covers the object too;
4. **lower**, only where the object, placed, rests on something (set down on a table): the
   carry ends above the place instead, where the object is 2 mm clear, and the hand lowers it
   straight down onto its supports (``wosmanip.lift.lower_onto``; for a place given as joints,
   the lift off the place run backwards), a leg certified as the lift is;
5. **retreat**: the object is detached where the hand leaves it (it is back in the world, at
   its new pose), then place -> retreat (the start by default).

Each leg but the lift and the lowering is an ordinary ``plan_robot`` plan with its own
certificate and path.json (those two have theirs, with the allowed contact). Goals are joint
configurations, or poses: the grasp a pose of the end-effector frame, the place a pose of
the object (its first shape), which becomes an end-effector pose goal through the grasp's
object-in-hand transform. ``PickPlaceResult.write`` writes one folder per leg (path.json, which
``verify`` rebuilds: the carry leg records the held object, the retreat leg the object's new
place), a summary and, when timed, one trajectory of the whole sequence (rest at the grasp and
the place). ``wosmanip.replay.write_pick_place_replay`` draws the sequence with the object
riding in the gripper.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..lift import lift_off, lower_onto
from ..pose import PoseGoal
from ..robot.attached import (
    AttachedObject,
    object_parts,
    object_supports,
    posed,
    shape_record,
    take_from_scene,
)
from ..robot.distance import COLLISION_TOLERANCE
from ..scene.scene import Obstacle, Scene
from .problem import RobotProblem, robot_in_scene
from .run import plan_robot
from .settings import settings_for

if TYPE_CHECKING:
    from ..planner.result import PlanResult
    from ..robot.model import Robot
    from ..trajectory.core import Trajectory
    from ..trajectory.timing import TimingSettings

__all__ = ["LEGS", "REQUIRED_LEGS", "ObjectPose", "PickPlaceResult", "pick_place"]

#: The legs of a pick and place, in order; "lift" runs only where the object rests on something
#: at the grasp, "lower" only where it comes to rest on something at the place.
LEGS = ("approach", "lift", "carry", "lower", "retreat")
#: The legs every pick and place runs.
REQUIRED_LEGS = ("approach", "carry", "retreat")


@dataclass(frozen=True)
class ObjectPose:
    """Where the object is placed: the world pose of its first shape.

    Attributes:
        position: (3,) [m].
        quaternion: (4,) unit quaternion [x, y, z, w].
        position_tolerance, orientation_tolerance: how far the place may be off [m], [rad]
            (those of the end-effector pose goal it becomes).
    """

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    position_tolerance: float = 1e-3
    orientation_tolerance: float = 1e-2

    def transform(self) -> pin.SE3:
        """The pose (world <- object's first shape), its quaternion normalised."""
        quat = np.asarray(self.quaternion, dtype=float)
        return pin.SE3(pin.Quaternion(quat[3], *quat[:3]).normalized().matrix(),
                       np.asarray(self.position, dtype=float))  # fmt: skip


@dataclass(frozen=True)
class PickPlaceResult:
    """The three legs and what joins them.

    Attributes:
        status: "reached" when every leg reached its goal, else the failed leg's status.
        reason: one line: which leg ended how.
        legs: leg name -> its plan, for the legs that ran (``LEGS`` order; "lift" only where
            the object rested on something at the grasp, "lower" where it does at the place).
        problems: leg name -> its problem (robot, scene, start, goals).
        held: the object as carried (its shapes in the hand link's frame).
        placed: the object's shapes where the carry (or the lowering) leaves them (world
            frame), or None.
        trajectory: one time law of the whole sequence (at rest at the grasp and the place),
            or None when not timed or not every leg reached its goal.
    """

    status: str
    reason: str
    legs: Mapping[str, PlanResult]
    problems: Mapping[str, RobotProblem]
    held: AttachedObject | None
    placed: tuple[Obstacle, ...] | None
    trajectory: Trajectory | None = None

    @property
    def success(self) -> bool:
        return self.status == "reached" and all(leg in self.legs for leg in REQUIRED_LEGS)

    @property
    def certified(self) -> bool:
        """Every leg ran, reached its goal and is certified."""
        return self.success and all(r.certified for r in self.legs.values())

    def sequence(self) -> NDArray[np.float64]:
        """The waypoints of the legs one after the other (each junction once), (K+1, n)."""
        parts = [self.legs[leg].waypoints for leg in LEGS if leg in self.legs]
        return np.concatenate([parts[0], *[p[1:] for p in parts[1:]]])

    def junctions(self) -> tuple[int, ...]:
        """Index in ``sequence()`` of the grasp and of the place waypoints (where the object is
        attached and where it is let go; a lift and a lowering lie between them)."""
        out, k = [], 0
        for leg in LEGS[:-1]:
            if leg in self.legs:
                k += len(self.legs[leg].waypoints) - 1
                if leg == "approach":
                    out.append(k)
        if any(leg in self.legs for leg in ("carry", "lower")):
            out.append(k)
        return tuple(out)

    def summary(self) -> dict[str, Any]:
        """JSON-ready: the status and each leg's status, length, certificate and time."""
        legs = {}
        for leg, r in self.legs.items():
            legs[leg] = {"status": str(r.status), "reason": r.reason, "length": r.length,
                         "certified": r.certified, "seconds": r.timings.get("total_s"),
                         "path": f"{leg}/path.json"}  # fmt: skip
        return {"status": self.status, "reason": self.reason, "certified": self.certified,
                "legs": legs, "held": None if self.held is None else self.held.to_dict(),
                "duration_s": None if self.trajectory is None else self.trajectory.duration}  # fmt: skip

    def write(self, folder: str | Path) -> list[Path]:
        """Write ``folder/<leg>/path.json`` for each leg, ``folder/pick_place.json`` and, when
        timed, ``folder/trajectory.yaml`` and ``.csv`` of the whole sequence; the paths written.

        Raises:
            InvalidInputError: a folder that cannot be written.
        """
        from ..planner.result import write_atomic
        from ..trajectory.export import write_csv, write_moveit_yaml

        root = Path(folder)
        written = []
        try:
            for leg, r in self.legs.items():
                (root / leg).mkdir(parents=True, exist_ok=True)
                written.append(r.to_json(root / leg / "path.json"))
            written.append(write_atomic(root / "pick_place.json",
                                        json.dumps(self.summary(), indent=2)))  # fmt: skip
        except OSError as exc:
            raise InvalidInputError(
                f"cannot write {str(root)!r}: {exc.strerror or exc}",
                name="folder",
                value=str(root),
            ) from exc
        if self.trajectory is not None:
            written.append(write_moveit_yaml(self.trajectory, root / "trajectory.yaml"))
            written.append(write_csv(self.trajectory, root / "trajectory.csv"))
        return written


def _goal(value: Any, name: str, n: int) -> tuple[NDArray[np.float64] | None, PoseGoal | None]:
    if isinstance(value, PoseGoal):
        return None, value
    q = np.asarray(value, dtype=float).reshape(-1)
    if q.shape != (n,) or not np.all(np.isfinite(q)):
        raise InvalidInputError(
            f"{name} must be {n} finite joint values or a PoseGoal, got {value!r}",
            name=name,
            value=value,
        )
    return q, None


def _place_goal(place: ObjectPose, held: Robot, grasp: NDArray[np.float64]) -> PoseGoal:
    """The end-effector pose that puts the object's first shape at ``place``."""
    frame = held.ee_frame
    if frame is None:
        raise InvalidInputError(
            f"robot {held.name!r} has no end-effector frame: give the place as joint values",
            name="place",
            value=place,
        )
    obj = held.attached[-1]
    fid = held.model.getFrameId(frame)
    link = held.model.getFrameId(obj.link, pin.FrameType.BODY)
    data = held.forward(grasp)
    shape = obj.shapes[0]
    # object-in-ee: ee <- link <- shape, fixed while it is held
    in_ee = data.oMf[fid].inverse() * data.oMf[link] * pin.SE3(shape.rotation,
                                                              np.asarray(shape.position))  # fmt: skip
    ee = place.transform() * in_ee.inverse()
    return PoseGoal(position=tuple(ee.translation),
                    quaternion=tuple(pin.Quaternion(ee.rotation).coeffs()), frame=frame,
                    position_tolerance=place.position_tolerance,
                    orientation_tolerance=place.orientation_tolerance)  # fmt: skip


def _placed_shapes(held: Robot, q: NDArray[np.float64]) -> tuple[Obstacle, ...]:
    """The held object's shapes in the world where the hand is at q."""
    obj = held.attached[-1]
    link = held.forward(q).oMf[held.model.getFrameId(obj.link, pin.FrameType.BODY)]
    out = []
    for k, s in enumerate(obj.shapes):
        name = obj.from_scene[k] if k < len(obj.from_scene) else f"{obj.name}/{k}"
        out.append(dataclasses.replace(posed(s, link), name=name))
    return tuple(out)


def _contact_leg(leg, lift, seconds, robot, rest, approach_meta, legs, problems,
                 path) -> PlanResult:  # fmt: skip
    """A lift off the object's supports or a lowering onto them (``wosmanip.lift``) as the
    ``PlanResult`` of leg ``leg``, recorded in ``legs`` and ``problems``: its path.json names
    the robot, the held object, the scene and the allowed contact, so that ``verify`` rebuilds
    the same two collision models. A leg that is not certified has status "stalled" (it
    stopped short of a certified leg) and the checks' findings as its reason."""
    keep = ("robot", "planning_joints", "locked", "group", "package_dirs", "scene")
    meta = {k: approach_meta[k] for k in keep if k in approach_meta}
    result = lift.to_result(robot, rest, metadata={**meta, "pick_place_leg": leg},
                            seconds=seconds)  # fmt: skip
    problems[leg] = RobotProblem(robot=robot, scene=rest, scene_path=path,
                                 start=lift.waypoints[0], goals=lift.end[None])  # fmt: skip
    legs[leg] = result
    return result


def _object_at(held: AttachedObject, place: ObjectPose, rise: float = 0.0) -> list[Obstacle]:
    """The held object's shapes in the world with its first shape at ``place``, raised by
    ``rise`` [m] along the world's z."""
    first = held.shapes[0]
    in_first = pin.SE3(first.rotation, np.asarray(first.position)).inverse()
    at = place.transform()
    at.translation = at.translation + np.array([0.0, 0.0, rise])
    return [posed(s, at * in_first) for s in held.shapes]


def _touching(shapes: Sequence[Obstacle], scene: Scene, tolerance: float) -> tuple[str, ...]:
    """The scene obstacles within ``tolerance`` [m] of any of ``shapes``, by exact Coal."""
    import coal

    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    near = []
    for o in scene.obstacles:
        d = min(float(coal.distance(s.geometry(), s.transform(), o.geometry(), o.transform(),
                                    request, coal.DistanceResult())) for s in shapes)  # fmt: skip
        if d <= tolerance:
            near.append(o.name)
    return tuple(near)


#: How far above its supports a placed object is carried before it is lowered [m]: the lift's
#: clearance, reached in the lift's steps.
_PLACE_CLEARANCE, _PLACE_STEP, _PLACE_MAX_RISE = 0.002, 0.002, 0.1


def _clear_height(held, place, rest, under) -> float:
    """The least rise, in steps of 2 mm, that leaves the object at ``place`` 2 mm clear of the
    obstacles it rests on there.

    Raises:
        InvalidInputError: 0.1 m above the place the object still touches them.
    """
    supports = rest.without([o.name for o in rest.obstacles if o.name not in under])
    rise = 0.0
    while _touching(_object_at(held, place, rise), supports, _PLACE_CLEARANCE):
        rise += _PLACE_STEP
        if rise > _PLACE_MAX_RISE + 1e-12:
            raise InvalidInputError(
                f"the place puts {held.name!r} into {list(under)}: {_PLACE_MAX_RISE} m above "
                "it, it still touches them",
                name="place",
                value=place,
            )
    return rise


def _raised(place: ObjectPose, rise: float) -> ObjectPose:
    x, y, z = place.position
    return dataclasses.replace(place, position=(x, y, z + rise))


def pick_place(
    robot: Robot,
    scene: Scene,
    start: ArrayLike,
    grasp: ArrayLike | PoseGoal,
    obj: str,
    place: ArrayLike | ObjectPose,
    *,
    retreat: ArrayLike | None = None,
    link: str | None = None,
    touch_links: Sequence[str] | None = None,
    scene_path: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    seed: int = 0,
    timing: TimingSettings | None = None,
) -> PickPlaceResult:
    """Plan start -> grasp, carry ``obj`` grasp -> place, and retreat (module docstring).

    Args:
        robot: the robot (an object it holds already stays held through every leg).
        scene: the scene, holding ``obj`` (an obstacle ``obj`` or its parts ``obj/k``).
        start: (n,) start configuration [rad].
        grasp: (n,) grasp configuration [rad], or a ``PoseGoal`` of the end-effector.
        obj: the object to pick.
        place: (n,) place configuration [rad], or an ``ObjectPose`` of the object.
        retreat: (n,) where the retreat ends [rad]; None: ``start``.
        link, touch_links: as in ``take_from_scene``.
        scene_path: the scene file, recorded in each path.json for ``verify``.
        overrides: plan settings for every leg (``settings_for``: "time_budget", ...).
        seed: base seed; leg k plans with seed + k.
        timing: time the whole sequence with these settings; None: not timed.

    Returns:
        The result; legs after a failed one are not planned (``status`` and ``reason`` say
        which failed and why).

    Raises:
        InvalidInputError: a bad start, grasp, place or retreat (with the leg's check), an
            object the scene lacks, a lift that joint limits stop or that ``lift_off``'s
            height leaves short (``wosmanip.lift``), or what ``plan_robot`` refuses.
    """
    n = robot.dim
    q0, _ = _goal(start, "start", n)
    if q0 is None:
        raise InvalidInputError("start must be joint values", name="start", value=start)
    end, _ = _goal(q0 if retreat is None else retreat, "retreat", n)
    if end is None:
        raise InvalidInputError("retreat must be joint values", name="retreat", value=retreat)
    grasp_q, grasp_pose = _goal(grasp, "grasp", n)
    object_parts(scene, obj)  # an object the scene lacks is refused before any leg plans
    path = None if scene_path is None else Path(scene_path)
    legs: dict[str, PlanResult] = {}
    problems: dict[str, RobotProblem] = {}

    def run(leg: str, problem: RobotProblem, goal_pose=None, metadata=None) -> PlanResult:
        s = settings_for(problem.robot, dict(overrides or {}), seed=seed + LEGS.index(leg))
        problems[leg] = problem
        result = plan_robot(problem, goal_model=s.goal_model, goal_radius=s.goal_radius,
                            walk=s.walk, planner=s.planner, goal_pose=goal_pose,
                            metadata={"pick_place_leg": leg, **(metadata or {})})  # fmt: skip
        legs[leg] = result
        return result

    def stopped(leg: str, result: PlanResult, held=None, placed=None) -> PickPlaceResult:
        return PickPlaceResult(status=str(result.status), reason=f"{leg}: {result.reason}",
                               legs=legs, problems=problems, held=held, placed=placed)  # fmt: skip

    first = run("approach", RobotProblem(robot=robot, scene=scene, scene_path=path, start=q0,
                                         goals=None if grasp_q is None else grasp_q[None]),
                goal_pose=grasp_pose)  # fmt: skip
    if not first.success:
        return stopped("approach", first)
    at_grasp = first.waypoints[-1]
    held_robot, rest = take_from_scene(robot, scene, obj, at_grasp, link=link,
                                       touch_links=touch_links)  # fmt: skip
    held = held_robot.attached[-1]
    in_scene = robot_in_scene(held_robot, rest)
    # The lowering onto what the object rests on at the place: the leg, or how far to lower.
    down, rise, down_s, under = None, 0.0, 0.0, ()
    if isinstance(place, ObjectPose):
        under = _touching(_object_at(held, place), rest, COLLISION_TOLERANCE)
        if under:  # carried to above the place, then lowered onto it
            rise = _clear_height(held, place, rest, under)
        place_q, place_pose = None, _place_goal(_raised(place, rise), held_robot, at_grasp)
    else:
        place_q, place_pose = _goal(place, "place", n)
        if object_supports(held_robot, rest, place_q, obj, tolerance=COLLISION_TOLERANCE):
            t = time.perf_counter()
            down = lift_off(in_scene, rest, place_q, obj).reversed()
            down_s = time.perf_counter() - t
            place_q = down.waypoints[0]  # carried to the lift's top, lowered along it
    carry_start = at_grasp
    if object_supports(held_robot, rest, at_grasp, obj, tolerance=COLLISION_TOLERANCE):
        # Held, the object would start the carry inside what it stands on: lift it off first.
        t = time.perf_counter()
        lift = lift_off(in_scene, rest, at_grasp, obj)
        up = _contact_leg("lift", lift, time.perf_counter() - t, in_scene, rest, first.metadata,
                          legs, problems, path)  # fmt: skip
        if not up.success:
            return stopped("lift", up, held)
        carry_start = up.waypoints[-1]
    if down is not None and not down.ok:  # no certified way down onto the place: no carry
        low = _contact_leg("lower", down, down_s, in_scene, rest, first.metadata, legs, problems,
                           path)  # fmt: skip
        return stopped("lower", low, held)
    carry = run("carry", RobotProblem(robot=held_robot, scene=rest, scene_path=path,
                                      start=carry_start,
                                      goals=None if place_q is None else place_q[None]),
                goal_pose=place_pose)  # fmt: skip
    if not carry.success:
        return stopped("carry", carry, held)
    if down is None and rise > 0:
        t = time.perf_counter()
        down = lower_onto(in_scene, rest, carry.waypoints[-1], obj, under, rise)
        down_s = time.perf_counter() - t
    if down is not None:
        low = _contact_leg("lower", down, down_s, in_scene, rest, first.metadata, legs, problems,
                           path)  # fmt: skip
        if not low.success:
            return stopped("lower", low, held)
    at_place = legs["lower" if down is not None else "carry"].waypoints[-1]
    placed = _placed_shapes(held_robot, at_place)
    world = dataclasses.replace(rest, obstacles=(*rest.obstacles, *placed))
    back = run("retreat", RobotProblem(robot=robot, scene=world, scene_path=path, start=at_place,
                                       goals=end[None]),
               metadata={"scene_removed": list(held.from_scene),
                         "scene_added": [shape_record(s) for s in placed]})  # fmt: skip
    if not back.success:
        return stopped("retreat", back, held, placed)
    trajectory = None
    if timing is not None:
        from ..trajectory.core import Trajectory
        from ..trajectory.timing import time_result

        parts = [time_result(legs[leg], problems[leg].robot, timing).trajectory
                 for leg in LEGS if leg in legs]  # fmt: skip
        trajectory = Trajectory.concatenate(parts)
    return PickPlaceResult(status="reached", reason="every leg reached its goal", legs=legs,
                           problems=problems, held=held, placed=placed,
                           trajectory=trajectory)  # fmt: skip
