"""Objects attached to the robot: a held object moves with a link (MoveIt's
``AttachedCollisionObject``).

An attached object becomes part of the robot. Its shapes are added to the robot's collision (and
visual) model as geometry objects on the link's parent joint, so everything that reads the
robot's geometry sees it with no special case: the sphere cover and its Lipschitz bounds
(``wosmanip.domains.spheres``), the exact Coal distances and their certified balls
(``wosmanip.robot.distance``), ``verify`` and the replay. The certificate therefore covers the
object.

Self collision, MoveIt's way: the object is checked against every geometry of the robot except
those on its own link and on its ``touch_links`` (the fingers that hold it). Two objects on the
same link do not move relative to each other and are not paired.

A plan records its attached objects in path.json (``metadata["attached"]``), and
``wosmanip.plan_metadata.metadata_robot`` attaches them again, so ``verify`` checks the same
robot that was planned.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..errors import InvalidInputError
from ..scene.scene import Obstacle, Scene

if TYPE_CHECKING:
    from .model import Robot

__all__ = [
    "ATTACHED_COLOR",
    "AttachedObject",
    "attach",
    "contact_split",
    "detach",
    "finger_sides",
    "gripper_links",
    "hand_link",
    "held_distances",
    "held_geometries",
    "object_supports",
    "posed",
    "take_from_scene",
]

#: RGBA of attached shapes in the replay, teal: apart from the robot (orange), the obstacles
#: (red), the start and goal ghosts (green, purple) and the trace (yellow).
ATTACHED_COLOR = (0.0, 0.72, 0.68, 1.0)


@dataclass(frozen=True)
class AttachedObject:
    """An object held by the robot.

    Attributes:
        name: the object's name (a MoveIt object id); its geometry objects are named
            ``name/k``, one per shape.
        link: the robot link it moves with.
        shapes: its shapes (``Obstacle``s), posed in the link's frame [m].
        touch_links: links it may touch (besides ``link``): no self pair with them is checked.
        from_scene: the obstacle names it was taken from in the scene (removed from the scene
            while it is held), recorded so ``verify`` rebuilds the same scene; () if none.
    """

    name: str
    link: str
    shapes: tuple[Obstacle, ...]
    touch_links: tuple[str, ...] = ()
    from_scene: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InvalidInputError(
                f"an attached object needs a nonempty name, got {self.name!r}",
                name="name",
                value=self.name,
            )
        shapes = tuple(self.shapes)
        if not shapes:
            raise InvalidInputError(
                f"attached object {self.name!r} has no shapes", name="shapes", value=()
            )
        bad = [s for s in shapes if not isinstance(s, Obstacle)]
        if bad:
            raise InvalidInputError(
                f"attached object {self.name!r}: shapes must be wosmanip Obstacles, got "
                f"{type(bad[0]).__name__}",
                name="shapes",
                value=bad[0],
            )
        unbounded = [s.name for s in shapes if not s.bounded]
        if unbounded:
            raise InvalidInputError(
                f"attached object {self.name!r}: shapes {unbounded} are unbounded (a half-space "
                "cannot be held)",
                name="shapes",
                value=unbounded,
            )
        object.__setattr__(self, "shapes", shapes)
        object.__setattr__(self, "touch_links", tuple(str(t) for t in self.touch_links))
        object.__setattr__(self, "from_scene", tuple(str(t) for t in self.from_scene))

    def to_dict(self) -> dict[str, Any]:
        """The object as path.json records it (``from_dict`` reads it back)."""
        return {"name": self.name, "link": self.link, "touch_links": list(self.touch_links),
                "from_scene": list(self.from_scene),
                "shapes": [shape_record(s) for s in self.shapes]}  # fmt: skip

    @classmethod
    def from_dict(cls, doc: Any) -> AttachedObject:
        """The object of a ``to_dict`` record.

        Raises:
            InvalidInputError: a record that is not one.
        """
        if not isinstance(doc, Mapping) or not isinstance(doc.get("shapes"), list):
            raise InvalidInputError(
                f"an attached-object record needs 'name', 'link' and 'shapes', got {doc!r}",
                name="attached",
                value=doc,
            )
        shapes = tuple(shape_from_record(s) for s in doc["shapes"])
        return cls(name=doc.get("name"), link=doc.get("link"), shapes=shapes,
                   touch_links=tuple(doc.get("touch_links") or ()),
                   from_scene=tuple(doc.get("from_scene") or ()))  # fmt: skip


def shape_record(shape: Obstacle) -> dict[str, Any]:
    """An obstacle as path.json records it: its fields, JSON-ready (``shape_from_record``)."""
    return _plain({k: v for k, v in dataclasses.asdict(shape).items() if v is not None})


def shape_from_record(record: Any) -> Obstacle:
    """The obstacle of a ``shape_record``.

    Raises:
        InvalidInputError: a record that is not one.
    """
    if not isinstance(record, Mapping):
        raise InvalidInputError(
            f"a shape record must be a mapping of Obstacle fields, got {record!r}",
            name="shapes",
            value=record,
        )
    try:
        return Obstacle(**_tuples(dict(record)))
    except TypeError as exc:
        raise InvalidInputError(f"not a shape record: {exc}", name="shapes", value=record) from exc


def _plain(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


def _tuples(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    if isinstance(value, dict):
        return {k: _tuples(v) for k, v in value.items()}
    return value


def body_links(robot: Robot) -> tuple[str, ...]:
    """Names of the robot's links (Pinocchio BODY frames), in model order."""
    return tuple(f.name for f in robot.model.frames if f.type == pin.FrameType.BODY)


def link_frame(robot: Robot, link: str, what: str = "") -> int:
    """The frame id of the robot's link ``link``.

    Raises:
        InvalidInputError: a name that is not one of its links (``what`` prefixes the line).
    """
    links = body_links(robot)
    if link not in links:
        raise InvalidInputError(
            f"{what}link {link!r} is not a link of robot {robot.name!r}; its links are "
            f"{list(links)}",
            name="link",
            value=link,
        )
    return int(robot.model.getFrameId(link, pin.FrameType.BODY))


def _check(robot: Robot, obj: AttachedObject) -> int:
    """The link's frame id, after checking the object against the robot."""
    fid = link_frame(robot, obj.link, f"attached object {obj.name!r}: ")
    links = body_links(robot)
    unknown = [t for t in obj.touch_links if t not in links]
    if unknown:
        raise InvalidInputError(
            f"attached object {obj.name!r}: touch_links {unknown} name no link of robot "
            f"{robot.name!r}; its links are {list(links)}",
            name="touch_links",
            value=unknown,
        )
    held = {a.name for a in robot.attached}
    if obj.name in held:
        raise InvalidInputError(
            f"robot {robot.name!r} already holds an object named {obj.name!r}",
            name="name",
            value=obj.name,
        )
    return fid


def attach(robot: Robot, objects: AttachedObject | Sequence[AttachedObject]) -> Robot:
    """The robot holding ``objects`` as well (module docstring); ``robot`` is unchanged.

    Raises:
        InvalidInputError: an object on a link the robot lacks, a touch link that names no
            link, or a name the robot already holds.
    """
    objs = [objects] if isinstance(objects, AttachedObject) else list(objects)
    if not objs:
        return robot
    collision = robot.collision_model.copy()
    visual = None if robot.visual_model is None else robot.visual_model.copy()
    held = robot
    for obj in objs:
        fid = _check(held, obj)
        frame = robot.model.frames[fid]
        links = [robot.model.frames[g.parentFrame].name for g in collision.geometryObjects]
        skip = {obj.link, *obj.touch_links}
        others = [b for b, name in enumerate(links) if name not in skip]
        for k, shape in enumerate(obj.shapes):
            placement = frame.placement * pin.SE3(shape.rotation, np.asarray(shape.position))
            gname = f"{obj.name}/{k}"
            for model in (collision, visual):
                if model is None:
                    continue
                g = pin.GeometryObject(gname, int(frame.parentJoint), int(fid), placement,
                                       shape.geometry())  # fmt: skip
                g.meshColor = np.array(ATTACHED_COLOR)
                g.overrideMaterial = True
                index = model.addGeometryObject(g)
                if model is collision:
                    for b in others:
                        collision.addCollisionPair(pin.CollisionPair(b, index))
        held = dataclasses.replace(held, collision_model=collision, visual_model=visual,
                                   attached=(*held.attached, obj))  # fmt: skip
    # Detaching everything gives back this very robot, with what it derived (covers, bounds).
    object.__setattr__(held, "_bare", robot.without_attached())
    return held


def detach(robot: Robot, name: str) -> Robot:
    """The robot without the attached object ``name`` (the others stay attached).

    Raises:
        InvalidInputError: the robot holds no object of that name.
    """
    names = [a.name for a in robot.attached]
    if name not in names:
        raise InvalidInputError(
            f"robot {robot.name!r} holds no object named {name!r}; it holds {names}",
            name="name",
            value=name,
        )
    bare = robot.without_attached()
    return attach(bare, [a for a in robot.attached if a.name != name])


def own_geometry_count(robot: Robot) -> int:
    """How many of the robot's geometry objects are its own (the attached ones follow them)."""
    return int(robot.collision_model.ngeoms) - sum(len(a.shapes) for a in robot.attached)


def hand_link(robot: Robot) -> str:
    """The link a grasped object rides on by default: the first link with collision geometry at
    or above the end-effector frame (the Panda's ``panda_hand``).

    Raises:
        InvalidInputError: a robot without an end-effector frame, or none with geometry above it.
    """
    if robot.ee_frame is None:
        raise InvalidInputError(
            f"robot {robot.name!r} has no end-effector frame: name the link that holds the object",
            name="link",
            value=None,
        )
    carrying = set(robot.geometry_links())
    fid = robot.frame_id(robot.ee_frame)
    frames = robot.model.frames
    while fid > 0:
        f = frames[fid]
        if f.type == pin.FrameType.BODY and f.name in carrying:
            return f.name
        fid = int(f.parentFrame)
    raise InvalidInputError(
        f"robot {robot.name!r}: no link with collision geometry holds its end-effector frame "
        f"{robot.ee_frame!r}: name the link that holds the object",
        name="link",
        value=None,
    )


def gripper_links(robot: Robot, link: str) -> tuple[str, ...]:
    """The links with collision geometry below ``link`` in the frame tree (the fingers of a
    hand): the default ``touch_links`` of an object held by ``link``."""
    frames = robot.model.frames
    top = robot.model.getFrameId(link, pin.FrameType.BODY)
    below = []
    for name in dict.fromkeys(robot.geometry_links()):
        fid = int(robot.model.getFrameId(name, pin.FrameType.BODY))  # Baxter: a joint too
        while fid > 0 and fid != top:
            fid = int(frames[fid].parentFrame)
        if fid == top and name != link:
            below.append(name)
    return tuple(below)


def finger_links(robot: Robot, link: str) -> tuple[str, ...]:
    """The tips of the gripper below ``link``: its ``gripper_links`` with no other one below
    them (the Panda's two fingers, the Robotiq's finger and finger-tip links)."""
    frames = robot.model.frames
    below = gripper_links(robot, link)

    def under(a: str, b: str) -> bool:  # b lies below a
        fid = int(robot.model.getFrameId(b, pin.FrameType.BODY))
        top = int(robot.model.getFrameId(a, pin.FrameType.BODY))
        while fid > 0 and fid != top:
            fid = int(frames[fid].parentFrame)
        return fid == top and a != b

    return tuple(a for a in below if not any(under(a, b) for b in below))


def object_parts(scene: Scene, name: str) -> tuple[str, ...]:
    """The obstacle names of the scene's object ``name`` (``Scene.object_names``).

    Raises:
        InvalidInputError: the scene has no such object (its objects are named).
    """
    parts = scene.object_names(name)
    if not parts:
        ids = sorted(dict.fromkeys(o.name.split("/", 1)[0] for o in scene.obstacles))
        raise InvalidInputError(
            f"scene {scene.name!r} has no object {name!r}; its objects are {ids}",
            name="object",
            value=name,
        )
    return parts


def take_from_scene(robot: Robot, scene: Scene, name: str, q: ArrayLike, *,
                    link: str | None = None,
                    touch_links: Sequence[str] | None = None) -> tuple[Robot, Scene]:  # fmt: skip
    """Grasp the scene's object ``name`` where it lies: the robot holding it at configuration q
    (its pose relative to the link kept from q on), and the scene without it.

    Args:
        robot: the robot.
        scene: the scene holding the object (an obstacle ``name`` or its parts ``name/k``).
        name: the object.
        q: (n,) the configuration at which it is grasped [rad].
        link: the link that holds it; default ``hand_link(robot)``.
        touch_links: links it may touch; default ``gripper_links(robot, link)``.

    Raises:
        InvalidInputError: an object the scene lacks (the scene's objects named), or what
            ``attach`` refuses.
    """
    parts = object_parts(scene, name)
    link = hand_link(robot) if link is None else link
    fid = link_frame(robot, link)
    touch = gripper_links(robot, link) if touch_links is None else tuple(touch_links)
    to_link = robot.forward(q).oMf[fid].inverse()
    shapes = [posed(o, to_link) for o in scene.obstacles if o.name in parts]
    obj = AttachedObject(name=name, link=link, shapes=tuple(shapes), touch_links=touch,
                         from_scene=parts)  # fmt: skip
    return robot.attach(obj), scene.without(parts)


def resolve_attached(robot: Robot, entries: Sequence[Any], q: ArrayLike) -> list[AttachedObject]:
    """MoveIt's attached objects as read (``wosmanip.scene.moveit.AttachedEntry``), posed in
    their links' frames at configuration q (n,) [rad]: a pose in the link's own frame is kept,
    one in another robot frame or the world frame is carried over by forward kinematics at q.

    Raises:
        InvalidInputError: a pose frame that is neither a robot frame nor a world frame.
    """
    from ..scene.moveit import DEFAULT_WORLD_FRAMES

    out = []
    data = None
    for e in entries:
        shapes = tuple(e.shapes)
        if e.frame != e.link:
            if e.frame in DEFAULT_WORLD_FRAMES:
                world_frame = pin.SE3.Identity()
            elif robot.model.existFrame(e.frame):
                data = robot.forward(q) if data is None else data
                world_frame = data.oMf[robot.model.getFrameId(e.frame)]
            else:
                raise InvalidInputError(
                    f"attached object {e.name!r}: its poses are in frame {e.frame!r}, which is "
                    f"neither a frame of robot {robot.name!r} nor a world frame "
                    f"{list(DEFAULT_WORLD_FRAMES)}",
                    name="header.frame_id",
                    value=e.frame,
                )
            fid = link_frame(robot, e.link, f"attached object {e.name!r}: ")
            data = robot.forward(q) if data is None else data
            to_link = data.oMf[fid].inverse()
            shapes = tuple(posed(s, to_link * world_frame) for s in shapes)
        out.append(AttachedObject(name=e.name, link=e.link, shapes=shapes,
                                  touch_links=tuple(e.touch_links)))  # fmt: skip
    return out


def posed(shape: Obstacle, tf: pin.SE3) -> Obstacle:
    """``shape`` moved by ``tf`` (its pose composed on the left)."""
    local = tf * pin.SE3(shape.rotation, np.asarray(shape.position))
    quat = pin.Quaternion(local.rotation).coeffs()  # x, y, z, w
    return dataclasses.replace(shape, position=tuple(float(v) for v in local.translation),
                               orientation=tuple(float(c) for c in quat))  # fmt: skip


#: How far from each side of the gripper a grasped object may be [m]: MotionBenchMaker's grasps
#: leave 2 to 11 mm between the Panda's fingers and the can, and 18.5 to 21.9 mm between Fetch's
#: open fingers and the can on both sides; its UR5 cage goals that hold no cube leave 17 to
#: 20 mm on one side and 32 to 66 mm on the other.
GRASP_REACH = 0.025


def finger_sides(robot: Robot, link: str, q: ArrayLike) -> tuple[tuple[str, ...], ...]:
    """The ``finger_links`` below ``link`` grouped by the side of the gripper they are on at
    configuration q (n,) [rad]: split at the widest gap of their origins along the direction
    in which those spread most (the Panda's left and right finger; the Robotiq's finger and
    finger-tip links of each side, which hang from different knuckles, so the frame tree does
    not group them). One group for a single finger."""
    fingers = finger_links(robot, link)
    if len(fingers) < 2:
        return (fingers,) if fingers else ()
    data = robot.forward(q)
    at = np.array([data.oMf[robot.model.getFrameId(f, pin.FrameType.BODY)].translation
                   for f in fingers])  # fmt: skip
    centred = at - at.mean(axis=0)
    spread = np.linalg.svd(centred, full_matrices=False)[2][0]
    along = centred @ spread
    order = np.argsort(along, kind="stable")
    cut = int(np.argmax(np.diff(along[order]))) + 1
    sides = (order[:cut], order[cut:])
    return tuple(tuple(fingers[i] for i in sorted(side)) for side in sides)


def grasped_object(robot: Robot, scene: Scene, q: ArrayLike, link: str | None = None, *,
                   within: float = GRASP_REACH) -> str:  # fmt: skip
    """The scene object the fingers hold at configuration q (n,) [rad]: of the objects within
    ``within`` of every side of the gripper (``finger_sides`` of the holding link's
    ``finger_links``; the link and its ``gripper_links`` when it has none), the one whose
    exact Coal distance to the farther side is least; when none is, the object nearest a
    finger, within ``within`` of it (held against one side). Between the fingers first: a
    finger beside a shelf board is nearer to it than to the can it holds (Fetch's gripper in
    MotionBenchMaker's bookshelves). The fingers, not the whole hand: the UR5's Robotiq gripper
    reaches into MotionBenchMaker's box with its palm closer to a wall than to the can its
    fingers hold.

    Raises:
        InvalidInputError: an empty scene, a link the robot lacks, or no object within
            ``within`` [m] of any finger (the nearest named, with its distance to each side).
    """
    import coal

    if not len(scene):
        raise InvalidInputError(
            f"scene {scene.name!r} has no object to grasp", name="object", value=None
        )
    link = hand_link(robot) if link is None else link
    sides = finger_sides(robot, link, q) or ((link, *gripper_links(robot, link)),)
    side_of = {name: k for k, group in enumerate(sides) for name in group}
    gdata = robot.geometry_data(q)
    near: dict[str, NDArray[np.float64]] = {}  # object -> least distance to each side [m]
    for i, g in enumerate(robot.collision_model.geometryObjects):
        k = side_of.get(robot.model.frames[g.parentFrame].name)
        if k is None:
            continue
        tf = coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)
        for o in scene.obstacles:
            d = coal.distance(g.geometry, tf, o.geometry(), o.transform(),
                              coal.DistanceRequest(), coal.DistanceResult())  # fmt: skip
            row = near.setdefault(o.name.split("/", 1)[0], np.full(len(sides), np.inf))
            row[k] = min(row[k], float(d))
    if not near:
        raise InvalidInputError(
            f"link {link!r} of robot {robot.name!r} has no collision geometry below it to hold "
            "an object with: name the link that holds it",
            name="link",
            value=link,
        )
    between = min(near, key=lambda n: float(near[n].max()))
    if float(near[between].max()) <= within:
        return between
    # Held against one side (a cube pushed onto one finger of an open Robotiq): the nearest.
    name = min(near, key=lambda n: float(near[n].min()))
    if float(near[name].min()) > within:
        mm = ", ".join(f"{v * 1e3:.0f}" for v in near[name])
        raise InvalidInputError(
            f"no object is between the fingers at this configuration: the nearest, {name!r}, "
            f"is {mm} mm from {'them' if len(sides) == 1 else 'their sides'} (a grasp holds "
            f"one within {within * 1e3:.0f} mm)",
            name="object",
            value=name,
        )
    return name


def held_geometries(robot: Robot, name: str) -> list[int]:
    """Indices of the collision geometries of the held object ``name``.

    Raises:
        InvalidInputError: the robot holds no such object.
    """
    held = [a.name for a in robot.attached]
    if name not in held:
        raise InvalidInputError(f"robot {robot.name!r} holds no object named {name!r}; it holds "
                                f"{held}", name="name", value=name)  # fmt: skip
    objs = robot.collision_model.geometryObjects
    return [i for i, g in enumerate(objs) if g.name.startswith(f"{name}/")]


def held_distances(robot: Robot, scene: Scene, q: ArrayLike, geoms: list[int]) -> dict[str, float]:
    """Exact signed Coal distance [m] of the geometries ``geoms`` (``held_geometries``) at
    configuration q (n,) [rad] to each scene obstacle, by name."""
    import coal

    gdata = robot.geometry_data(q)
    objs = robot.collision_model.geometryObjects
    request = coal.DistanceRequest()
    request.enable_signed_distance = True
    out: dict[str, float] = {}
    for i in geoms:
        tf = coal.Transform3s(gdata.oMg[i].rotation, gdata.oMg[i].translation)
        for o in scene.obstacles:
            d = coal.distance(objs[i].geometry, tf, o.geometry(), o.transform(), request,
                              coal.DistanceResult())  # fmt: skip
            out[o.name] = min(out.get(o.name, np.inf), float(d))
    return out


def object_supports(robot: Robot, scene: Scene, q: ArrayLike, name: str, *,
                    tolerance: float) -> tuple[str, ...]:  # fmt: skip
    """The scene obstacles that the held object ``name`` touches at configuration q (n,)
    [rad]: those within ``tolerance`` [m] of it by exact Coal (in contact or sunk in; the
    validity checks take ``robot.distance.COLLISION_TOLERANCE``).

    Raises:
        InvalidInputError: the robot holds no such object.
    """
    dist = held_distances(robot, scene, np.asarray(q, dtype=float), held_geometries(robot, name))
    return tuple(o for o, d in dist.items() if d <= tolerance)


def contact_split(
    robot: Robot, scene: Scene, name: str, supports: Sequence[str]
) -> tuple[tuple[Robot, Scene], tuple[Robot, Scene]]:
    """The two collision models of a motion in which the held object ``name`` may touch the
    obstacles ``supports`` and nothing else may touch anything: the robot without the object
    against the supports alone, and the robot with it against the rest of the scene (the self
    pairs in both). A motion free in both is free but for that contact (MoveIt's allowed touch
    objects of a post-grasp retreat, ``wosmanip.lift``).

    Raises:
        InvalidInputError: the robot holds no such object, or a support the scene lacks.
    """
    supports = tuple(supports)
    names = [o.name for o in scene.obstacles]
    missing = sorted(set(supports) - set(names))
    if missing:
        raise InvalidInputError(
            f"the supports {missing} of {name!r} are not obstacles of scene {scene.name!r}; it "
            f"has {names}",
            name="supports",
            value=missing,
        )
    bare = detach(robot, name)
    alone = scene.without([n for n in names if n not in supports])
    return (bare, alone), (robot, scene.without(supports))
