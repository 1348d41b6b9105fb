"""MoveIt motion-plan requests (``moveit_msgs/MotionPlanRequest`` as YAML): start and joint goals.

Read fields (the rest of the message is checked to be empty or ignored, see below)::

    group_name: panda_arm                  # optional
    planner_id: RRTConnect                 # optional
    allowed_planning_time: 5.0             # optional [s]
    start_state:
      joint_state:
        name: [panda_joint1, ..., panda_joint7]
        position: [0.0, ..., 0.785]        # [rad] (or [m] for prismatic joints)
    goal_constraints:                      # one goal per entry: joint constraints ...
      - joint_constraints:
          - {joint_name: panda_joint1, position: 0.9, tolerance_above: 0.01,
             tolerance_below: 0.01, weight: 1.0}
          - ...
    goal_constraints:                      # ... or one pose goal (the only entry)
      - position_constraints:
          - header: {frame_id: panda_link0}
            link_name: panda_hand_tcp
            target_point_offset: {x: 0, y: 0, z: 0}
            constraint_region:
              primitives: [{type: 2, dimensions: [0.0001]}]   # SPHERE of radius 0.1 mm
              primitive_poses: [{position: {x: 0.15, y: -0.66, z: 0.35},
                                 orientation: {x: 0, y: 0, z: 0, w: 1}}]
            weight: 1.0
        orientation_constraints:
          - header: {frame_id: panda_link0}
            link_name: panda_hand_tcp
            orientation: {x: 0.368, y: 0.602, z: -0.370, w: 0.605}
            absolute_x_axis_tolerance: 0.001
            absolute_y_axis_tolerance: 0.001
            absolute_z_axis_tolerance: 0.001
            parameterization: 0            # 0: XYZ Euler angles (MoveIt's default), 1: rotation vector
            weight: 1.0

A pose goal is one position constraint and one orientation constraint on the same link, in the
robot's root frame (``wosmanip.pose.PoseGoal``): the region is one SPHERE (its radius is the
position tolerance) or one BOX (its inscribed ball is used, which is conservative: a point in the
ball lies in the box), at the primitive pose's position; ``target_point_offset`` must be zero.

The request may be wrapped as ``motion_plan_request: {...}`` or ``request: {...}`` (the MoveGroup
action goal; its ``planning_options`` are ignored). Visibility constraints, a goal that mixes joint
and pose constraints, a position constraint without an orientation constraint (or the reverse),
several pose goals, and path or trajectory constraints are errors rather than silently dropped.
The start state's ``attached_collision_objects`` are read (``MotionRequest.attached``): the
problem's robot holds them. A ``multi_dof_joint_state`` may hold MoveIt's virtual joint at the identity transform
(MoveIt writes it in every exported start state); any other transform is an error that names it.
Fields that do not change a geometric plan are read and ignored: ``planner_id``,
``workspace_parameters``, ``num_planning_attempts``, the velocity and acceleration scaling
factors, ``pipeline_id`` and ``reference_trajectories``. ``allowed_planning_time`` is kept: the CLI
takes it as the time budget unless ``--time-budget`` is given.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..pose import PoseGoal
from .moveit import (
    PRIMITIVE_TYPES,
    AttachedEntry,
    _check_fields,
    _is_empty,
    attached_collision_objects,
    check_virtual_joints,
)
from .scene import read_yaml

__all__ = ["MotionRequest", "load_motion_request", "motion_request_from_dict"]

_REQUEST_FIELDS = (
    "workspace_parameters",
    "start_state",
    "goal_constraints",
    "path_constraints",
    "trajectory_constraints",
    "reference_trajectories",
    "pipeline_id",
    "planner_id",
    "group_name",
    "num_planning_attempts",
    "allowed_planning_time",
    "max_velocity_scaling_factor",
    "max_acceleration_scaling_factor",
    "cartesian_speed_limited_link",
    "max_cartesian_speed",
    "cartesian_speed_end_effector_link",
)
_WRAPPERS = ("motion_plan_request", "request")
_STATE_FIELDS = ("joint_state", "multi_dof_joint_state", "attached_collision_objects", "is_diff")
_JOINT_STATE_FIELDS = ("header", "name", "position", "velocity", "effort")
_CONSTRAINTS_FIELDS = (
    "name",
    "joint_constraints",
    "position_constraints",
    "orientation_constraints",
    "visibility_constraints",
)
_Vector = NDArray[np.float64]
_Tolerance = tuple[float | None, float | None]
_JOINT_CONSTRAINT_FIELDS = (
    "joint_name",
    "position",
    "tolerance_above",
    "tolerance_below",
    "weight",
)
_POSITION_CONSTRAINT_FIELDS = (
    "header",
    "link_name",
    "target_point_offset",
    "constraint_region",
    "weight",
)
_REGION_FIELDS = ("primitives", "primitive_poses", "meshes", "mesh_poses")
_ORIENTATION_CONSTRAINT_FIELDS = (
    "header",
    "orientation",
    "link_name",
    "absolute_x_axis_tolerance",
    "absolute_y_axis_tolerance",
    "absolute_z_axis_tolerance",
    "parameterization",
    "weight",
)
#: moveit_msgs/OrientationConstraint parameterization codes.
_PARAMETERIZATIONS = {0: "xyz_euler", 1: "rotation_vector"}


@dataclass(frozen=True)
class MotionRequest:
    """A joint-space motion-plan request: a start configuration and one or more goals.

    Attributes:
        start: joint name -> start value [rad] (or [m]); empty if the request has no start state
            (MoveIt then starts from the current state).
        goals: one mapping joint name -> goal value per ``goal_constraints`` entry of joint
            constraints; empty for a pose goal.
        tolerances: per goal, joint name -> (tolerance_below, tolerance_above) as given, each
            None when absent.
        pose_goal: the pose goal of a request whose goal is a position and an orientation
            constraint, else None.
        group_name: the MoveIt planning group, or None.
        planner_id: the requested planner, or None.
        allowed_planning_time: [s], or None.
        source: the file it was read from, if any.
        attached: objects the start state holds (``start_state.attached_collision_objects``,
            ``wosmanip.scene.moveit.AttachedEntry``); ``RobotProblem.from_request`` attaches them.
    """

    start: Mapping[str, float]
    goals: tuple[Mapping[str, float], ...]
    tolerances: tuple[Mapping[str, tuple[float | None, float | None]], ...] = ()
    group_name: str | None = None
    planner_id: str | None = None
    allowed_planning_time: float | None = None
    source: Path | None = None
    pose_goal: PoseGoal | None = None
    attached: tuple[AttachedEntry, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", MappingProxyType(dict(self.start)))
        object.__setattr__(self, "goals", tuple(MappingProxyType(dict(g)) for g in self.goals))
        object.__setattr__(
            self, "tolerances", tuple(MappingProxyType(dict(t)) for t in self.tolerances)
        )
        if not self.goals and self.pose_goal is None:
            raise InvalidInputError(
                "a motion request needs at least one goal", name="goals", value=self.goals
            )
        if self.goals and self.pose_goal is not None:
            raise InvalidInputError(
                "a motion request has joint goals or a pose goal, not both",
                name="pose_goal",
                value=self.pose_goal,
            )

    def to_vectors(
        self, joint_names: Iterable[str], *, ignore: Iterable[str] = ()
    ) -> tuple[_Vector, _Vector]:
        """Start and goals as vectors over a robot's planning joints, in their order.

        Args:
            joint_names: the n planning joints, e.g. ``robot.planning_joints``.
            ignore: joints that may appear in the request without being planning joints, and are
                dropped, e.g. ``robot.locked`` (Panda's fingers, which MoveIt start states list).

        Returns:
            start (n,) and goals (k, n), k = ``len(goals)`` (0 for a pose goal).

        Raises:
            InvalidInputError: a joint of the request that is neither a planning joint nor
                ignored, or a planning joint missing from the start or from a goal; the message
                lists the planning joints.
        """
        names = tuple(joint_names)
        if len(set(names)) != len(names) or not names:
            raise InvalidInputError(
                f"joint_names must be nonempty and unique, got {list(names)}",
                name="joint_names",
                value=names,
            )
        known = set(names) | set(ignore)
        where = f"{self.source}: " if self.source is not None else ""
        parts = [("start_state", self.start)] + [
            (f"goal_constraints[{i}]", g) for i, g in enumerate(self.goals)
        ]
        for label, values in parts:
            unknown = [j for j in values if j not in known]
            if unknown:
                raise InvalidInputError(
                    f"{where}{label}: joint(s) {unknown} are not planning "
                    f"joints of the robot; its planning joints are "
                    f"{list(names)}",
                    name="joint_names",
                    value=unknown,
                )
            missing = [j for j in names if j not in values]
            if missing:
                raise InvalidInputError(
                    f"{where}{label}: missing planning joint(s) {missing}; the "
                    f"robot's planning joints are {list(names)}",
                    name="joint_names",
                    value=missing,
                )
        start = np.array([self.start[j] for j in names], dtype=float)
        goals = np.array([[g[j] for j in names] for g in self.goals], dtype=float)
        return start, goals.reshape(len(self.goals), len(names))

    def goal_tolerances(
        self, joint_names: Iterable[str], *, locked: Mapping[str, float] | None = None
    ) -> NDArray[np.float64]:
        """The goals' joint tolerances as (below, above) per goal and planning joint.

        A missing tolerance is 0 (the goal value exactly), as in ``moveit_msgs/JointConstraint``.
        A constraint on a locked joint is honoured only when the locked value lies inside it.

        Args:
            joint_names: the n planning joints, in order.
            locked: joints held fixed, name -> value; their constraints are checked, not planned.

        Returns:
            shape (k, n, 2), [rad] (or [m]), k = ``len(goals)``.

        Raises:
            InvalidInputError: a locked joint whose value lies outside its goal tolerance, named
                with the value and the interval (it cannot be honoured).
        """
        names = tuple(joint_names)
        locked = dict(locked or {})
        where = f"{self.source}: " if self.source is not None else ""
        out = np.zeros((len(self.goals), len(names), 2))
        tolerances = self.tolerances or tuple({} for _ in self.goals)
        for i, (goal, tol) in enumerate(zip(self.goals, tolerances, strict=True)):
            for j, name in enumerate(names):
                below, above = tol.get(name, (None, None))
                out[i, j] = (below or 0.0, above or 0.0)
            for name, value in locked.items():
                if name not in goal:
                    continue
                below, above = tol.get(name, (None, None))
                lo, hi = goal[name] - (below or 0.0), goal[name] + (above or 0.0)
                if not lo - 1e-12 <= value <= hi + 1e-12:
                    raise InvalidInputError(
                        f"{where}goal_constraints[{i}]: joint {name!r} is locked at {value:g}, "
                        f"outside its goal tolerance [{lo:g}, {hi:g}]; this goal cannot be "
                        "honoured (the joint is not planned)",
                        name="goal_constraints",
                        value=name,
                    )
        return out


def load_motion_request(path: str | Path) -> MotionRequest:
    """Read a MoveIt ``MotionPlanRequest`` YAML file (see the module docstring).

    Raises:
        InvalidInputError: unreadable file, invalid YAML, an unsupported constraint or a malformed
            field; the message names the file, the entry and the field.
    """
    path = Path(path)
    return motion_request_from_dict(read_yaml(path, "motion request"), path)


def motion_request_from_dict(doc: Any, source: str | Path = "<motion request>") -> MotionRequest:
    """A ``MotionRequest`` from an already parsed ``MotionPlanRequest`` document.

    Args:
        doc: the parsed YAML, possibly wrapped as ``motion_plan_request:`` or ``request:``.
        source: names the document in error messages.
    """
    src = str(source)
    if isinstance(doc, Mapping) and not any(k in doc for k in _REQUEST_FIELDS):
        for key in _WRAPPERS:
            if isinstance(doc.get(key), Mapping):
                doc, src = doc[key], f"{src}: {key}"
                break
    if not isinstance(doc, Mapping):
        raise InvalidInputError(
            f"{src}: a motion request must be a mapping (moveit_msgs/MotionPlanRequest)",
            name="request",
            value=doc,
        )
    _check_fields(doc, _REQUEST_FIELDS, src)
    for key in ("path_constraints", "trajectory_constraints"):
        if not _is_empty(doc.get(key)):
            raise InvalidInputError(
                f"{src}: field {key!r}: {key} are not supported (only a start "
                "state and joint-space goals are)",
                name=key,
                value=None,
            )
    start = _start_state(doc.get("start_state"), f"{src}: start_state")
    state = doc.get("start_state")
    attached = attached_collision_objects(
        state.get("attached_collision_objects") if isinstance(state, Mapping) else None,
        f"{src}: start_state",
    )
    goals_doc = doc.get("goal_constraints")
    if not isinstance(goals_doc, list) or not goals_doc:
        raise InvalidInputError(
            f"{src}: field 'goal_constraints' must be a nonempty list of "
            f"Constraints with joint_constraints, got {goals_doc!r}",
            name="goal_constraints",
            value=goals_doc,
        )
    goals, tolerances = [], []
    poses = [i for i, e in enumerate(goals_doc) if _is_pose_goal(e)]
    if poses and len(goals_doc) > 1:
        raise InvalidInputError(
            f"{src}: goal_constraints[{poses[0]}] is a pose goal; a pose goal must be the only "
            f"entry of 'goal_constraints' (got {len(goals_doc)} entries)",
            name="goal_constraints",
            value=None,
        )
    pose_goal = _pose_goal(goals_doc[0], f"{src}: goal_constraints[0]") if poses else None
    for i, entry in enumerate([] if poses else goals_doc):
        goal, tol = _goal(entry, f"{src}: goal_constraints[{i}]")
        goals.append(goal)
        tolerances.append(tol)
    return MotionRequest(
        start=start,
        goals=tuple(goals),
        tolerances=tuple(tolerances),
        pose_goal=pose_goal,
        group_name=_string(doc, "group_name", src),
        planner_id=_string(doc, "planner_id", src),
        allowed_planning_time=_time(doc, src),
        source=Path(source) if isinstance(source, Path) else None,
        attached=attached,
    )


# ------------------------------------------------------------------------------------ helpers
def _number(value: Any, where: str, field: str, *, minimum: float | None = None) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if isinstance(value, bool) or not np.isfinite(v) or (minimum is not None and v < minimum):
        need = "a finite number" + (f" >= {minimum}" if minimum is not None else "")
        raise InvalidInputError(
            f"{where}: field {field!r} must be {need}, got {value!r}", name=field, value=value
        )
    return v


def _string(doc: Mapping[str, Any], key: str, where: str) -> str | None:
    value = doc.get(key)
    if value is None or value == "":
        return None
    if not isinstance(value, str):
        raise InvalidInputError(
            f"{where}: field {key!r} must be a string, got {value!r}", name=key, value=value
        )
    return value


def _time(doc: Mapping[str, Any], where: str) -> float | None:
    if doc.get("allowed_planning_time") is None:
        return None
    return _number(doc["allowed_planning_time"], where, "allowed_planning_time", minimum=0.0)


def _start_state(state: Any, where: str) -> dict[str, float]:
    if state is None:
        return {}
    if not isinstance(state, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping (moveit_msgs/RobotState), got {state!r}",
            name="start_state",
            value=state,
        )
    _check_fields(state, _STATE_FIELDS, where)
    check_virtual_joints(state.get("multi_dof_joint_state"), where)
    js = state.get("joint_state")
    if js is None:
        return {}
    where = f"{where}.joint_state"
    if not isinstance(js, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping with 'name' and 'position', got {js!r}",
            name="joint_state",
            value=js,
        )
    _check_fields(js, _JOINT_STATE_FIELDS, where)
    names = js.get("name") or []
    positions = js.get("position") or []
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise InvalidInputError(
            f"{where}: field 'name' must be a list of joint names, got {names!r}",
            name="name",
            value=names,
        )
    if not isinstance(positions, list) or len(positions) != len(names):
        raise InvalidInputError(
            f"{where}: field 'position' must be a list of {len(names)} numbers "
            f"(one per name), got {positions!r}",
            name="position",
            value=positions,
        )
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InvalidInputError(
            f"{where}: field 'name' repeats joint(s) {dup}", name="name", value=dup
        )
    return {
        n: _number(p, where, f"position[{i}]")
        for i, (n, p) in enumerate(zip(names, positions, strict=True))
    }


def _goal(entry: Any, where: str) -> tuple[dict[str, float], dict[str, _Tolerance]]:
    if not isinstance(entry, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping (moveit_msgs/Constraints), got {entry!r}",
            name="goal_constraints",
            value=entry,
        )
    _check_fields(entry, _CONSTRAINTS_FIELDS, where)
    for key in ("position_constraints", "orientation_constraints", "visibility_constraints"):
        if not _is_empty(entry.get(key)):
            raise InvalidInputError(
                f"{where}: field {key!r}: only joint-space goals (joint_constraints) are supported",
                name=key,
                value=None,
            )
    items = entry.get("joint_constraints")
    if not isinstance(items, list) or not items:
        raise InvalidInputError(
            f"{where}: field 'joint_constraints' must be a nonempty list, got {items!r}",
            name="joint_constraints",
            value=items,
        )
    goal: dict[str, float] = {}
    tol: dict[str, _Tolerance] = {}
    for k, jc in enumerate(items):
        at = f"{where}.joint_constraints[{k}]"
        if not isinstance(jc, Mapping):
            raise InvalidInputError(
                f"{at} must be a mapping with 'joint_name' and 'position', got {jc!r}",
                name="joint_constraints",
                value=jc,
            )
        _check_fields(jc, _JOINT_CONSTRAINT_FIELDS, at)
        name = jc.get("joint_name")
        if not isinstance(name, str) or not name:
            raise InvalidInputError(
                f"{at}: field 'joint_name' must be a nonempty string, got {name!r}",
                name="joint_name",
                value=name,
            )
        if name in goal:
            raise InvalidInputError(
                f"{at}: joint {name!r} is constrained twice in this goal",
                name="joint_name",
                value=name,
            )
        if "position" not in jc:
            raise InvalidInputError(
                f"{at} ({name!r}): missing required field 'position'", name="position", value=None
            )
        goal[name] = _number(jc["position"], f"{at} ({name!r})", "position")
        below, above = (
            None if jc.get(key) is None else _number(jc[key], f"{at} ({name!r})", key, minimum=0.0)
            for key in ("tolerance_below", "tolerance_above")
        )
        tol[name] = (below, above)
        if jc.get("weight") is not None:
            _number(jc["weight"], f"{at} ({name!r})", "weight", minimum=0.0)
    return goal, tol


def _is_pose_goal(entry: Any) -> bool:
    return isinstance(entry, Mapping) and not (
        _is_empty(entry.get("position_constraints"))
        and _is_empty(entry.get("orientation_constraints"))
    )


def _one(entry: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    items = entry.get(key)
    if not isinstance(items, list) or len(items) != 1 or not isinstance(items[0], Mapping):
        raise InvalidInputError(
            f"{where}: field {key!r} must hold exactly one constraint for a pose goal (one "
            f"position and one orientation constraint on the same link), got {items!r}",
            name=key,
            value=items,
        )
    return items[0]


def _xyz(value: Any, keys: str, where: str, field: str) -> list[float]:
    """A geometry_msgs Point/Quaternion given as a mapping ({x: .., y: ..}) or a list."""
    if isinstance(value, Mapping):
        missing = [k for k in keys if k not in value]
        if missing:
            raise InvalidInputError(
                f"{where}: field {field!r} is missing {missing} (expected keys {list(keys)})",
                name=field,
                value=value,
            )
        unknown = sorted(str(k) for k in value if k not in keys)
        if unknown:
            raise InvalidInputError(
                f"{where}: field {field!r} has unknown key(s) {unknown}; expected {list(keys)}",
                name=field,
                value=value,
            )
        return [_number(value[k], where, f"{field}.{k}") for k in keys]
    if isinstance(value, list) and len(value) == len(keys):
        return [_number(v, where, f"{field}[{i}]") for i, v in enumerate(value)]
    raise InvalidInputError(
        f"{where}: field {field!r} must be a mapping with keys {list(keys)} (or a list of "
        f"{len(keys)} numbers), got {value!r}",
        name=field,
        value=value,
    )


def _frame_id(doc: Mapping[str, Any], where: str) -> str:
    header = doc.get("header") or {}
    if not isinstance(header, Mapping):
        raise InvalidInputError(
            f"{where}: field 'header' must be a mapping, got {header!r}",
            name="header",
            value=header,
        )
    frame = header.get("frame_id") or ""
    if not isinstance(frame, str):
        raise InvalidInputError(
            f"{where}: field 'header.frame_id' must be a string, got {frame!r}",
            name="frame_id",
            value=frame,
        )
    return frame


def _link(doc: Mapping[str, Any], where: str) -> str:
    link = doc.get("link_name")
    if not isinstance(link, str) or not link:
        raise InvalidInputError(
            f"{where}: field 'link_name' must be a nonempty string, got {link!r}",
            name="link_name",
            value=link,
        )
    return link


def _pose_goal(entry: Mapping[str, Any], where: str) -> PoseGoal:
    """A PoseGoal from one Constraints entry with a position and an orientation constraint."""
    _check_fields(entry, _CONSTRAINTS_FIELDS, where)
    for key in ("joint_constraints", "visibility_constraints"):
        if not _is_empty(entry.get(key)):
            raise InvalidInputError(
                f"{where}: field {key!r}: a pose goal (position and orientation constraints) "
                "cannot be combined with other constraints",
                name=key,
                value=None,
            )
    at_p = f"{where}.position_constraints[0]"
    pos = _one(entry, "position_constraints", where)
    _check_fields(pos, _POSITION_CONSTRAINT_FIELDS, at_p)
    at_o = f"{where}.orientation_constraints[0]"
    ori = _one(entry, "orientation_constraints", where)
    _check_fields(ori, _ORIENTATION_CONSTRAINT_FIELDS, at_o)
    link, link_o = _link(pos, at_p), _link(ori, at_o)
    if link != link_o:
        raise InvalidInputError(
            f"{where}: the position constraint is on link {link!r} and the orientation "
            f"constraint on {link_o!r}; a pose goal constrains one link",
            name="link_name",
            value=link_o,
        )
    frame, frame_o = _frame_id(pos, at_p), _frame_id(ori, at_o)
    if frame != frame_o:
        raise InvalidInputError(
            f"{where}: the position constraint is in frame {frame!r} and the orientation "
            f"constraint in {frame_o!r}; give both in the same frame",
            name="frame_id",
            value=frame_o,
        )
    offset = pos.get("target_point_offset")
    if offset is not None and any(_xyz(offset, "xyz", at_p, "target_point_offset")):
        raise InvalidInputError(
            f"{at_p}: field 'target_point_offset' must be zero, got {offset!r} (constrain a "
            "frame at that point instead)",
            name="target_point_offset",
            value=offset,
        )
    center, radius = _region(pos.get("constraint_region"), f"{at_p}.constraint_region")
    quat = _xyz(ori.get("orientation"), "xyzw", at_o, "orientation")
    tol = [
        _number(ori.get(f"absolute_{a}_axis_tolerance"), at_o, f"absolute_{a}_axis_tolerance")
        for a in "xyz"
    ]
    code = ori.get("parameterization", 0)
    if code not in _PARAMETERIZATIONS or isinstance(code, bool):
        raise InvalidInputError(
            f"{at_o}: field 'parameterization' must be 0 (XYZ Euler angles) or 1 (rotation "
            f"vector), got {code!r}",
            name="parameterization",
            value=code,
        )
    for w, at in ((pos.get("weight"), at_p), (ori.get("weight"), at_o)):
        if w is not None:
            _number(w, at, "weight", minimum=0.0)
    try:
        return PoseGoal(
            position=center,
            quaternion=quat,
            frame=link,
            reference_frame=frame,
            position_tolerance=radius,
            orientation_tolerance=tol,
            orientation_error=_PARAMETERIZATIONS[code],
        )
    except InvalidInputError as exc:
        raise InvalidInputError(f"{where}: {exc}", name=exc.name, value=exc.value) from exc


def _region(region: Any, where: str) -> tuple[list[float], float]:
    """Centre [m] and radius [m] of a constraint region of one SPHERE or BOX primitive."""
    if not isinstance(region, Mapping):
        raise InvalidInputError(
            f"{where} must be a mapping (moveit_msgs/BoundingVolume), got {region!r}",
            name="constraint_region",
            value=region,
        )
    _check_fields(region, _REGION_FIELDS, where)
    if not _is_empty(region.get("meshes")) or not _is_empty(region.get("mesh_poses")):
        raise InvalidInputError(
            f"{where}: mesh regions are not supported; use one SPHERE or BOX primitive",
            name="meshes",
            value=None,
        )
    prims, poses = region.get("primitives"), region.get("primitive_poses")
    if not (isinstance(prims, list) and isinstance(poses, list) and len(prims) == len(poses) == 1):
        raise InvalidInputError(
            f"{where}: expected exactly one primitive and one primitive pose, got "
            f"{prims!r} and {poses!r}",
            name="primitives",
            value=prims,
        )
    prim, pose = prims[0], poses[0]
    if not isinstance(prim, Mapping) or not isinstance(pose, Mapping):
        raise InvalidInputError(
            f"{where}: a primitive and its pose must be mappings, got {prim!r} and {pose!r}",
            name="primitives",
            value=prim,
        )
    kind = PRIMITIVE_TYPES.get(prim.get("type")) if not isinstance(prim.get("type"), bool) else None
    dims = prim.get("dimensions")
    if kind not in ("SPHERE", "BOX"):
        raise InvalidInputError(
            f"{where}.primitives[0]: type {prim.get('type')!r} is not supported for a goal "
            "region; use 1 (BOX) or 2 (SPHERE)",
            name="type",
            value=prim.get("type"),
        )
    need = 1 if kind == "SPHERE" else 3
    if not isinstance(dims, list) or len(dims) != need:
        raise InvalidInputError(
            f"{where}.primitives[0]: a {kind} takes {need} dimension(s), got {dims!r}",
            name="dimensions",
            value=dims,
        )
    size = [_number(d, f"{where}.primitives[0]", f"dimensions[{i}]") for i, d in enumerate(dims)]
    radius = size[0] if kind == "SPHERE" else min(size) / 2.0  # the box's inscribed ball
    center = _xyz(pose.get("position"), "xyz", f"{where}.primitive_poses[0]", "position")
    return center, radius
