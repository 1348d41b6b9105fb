"""Robot models: a Pinocchio kinematic model plus Coal collision geometry and planning joints.

``load_robot("rr")`` reads ``robots/rr.urdf`` of this repository; ``"panda"`` and ``"xarm7"`` are
read from the files of the installed ``example-robot-data`` package (only its data files are used:
its Python loader is not needed); ``"panda-mbm"``, ``"ur5"``, ``"fetch"`` and ``"baxter"`` are the
MotionBenchMaker models shipped under ``robots/`` (``robots/MBM_ROBOTS.md``). Any other ``.urdf``
path works as well, with its SRDF and a planning group as MoveIt has them
(``load_robot(path, srdf=..., group=..., start_state=request.start)``).

The planning configuration ``q`` (shape (n,)) holds the planning joints only; ``configuration``
expands it to Pinocchio's full configuration (shape (nq,)) by filling the locked joints (e.g.
Panda's fingers) with their fixed values.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import importlib.resources
import site
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..box import Box
from ..errors import InvalidInputError, WosmanipError

__all__ = [
    "ROBOTS_DIR",
    "CoverSettings",
    "Robot",
    "RobotSpec",
    "available_robots",
    "cover_settings",
    "default_scene",
    "example_robot_data_dir",
    "has_srdf",
    "load_robot",
    "packaged_path",
    "robot_spec",
    "search_dirs",
    "shipped_path",
]


def _robots_dir() -> Path:
    """The robot and scene files: ``wosmanip/robots`` in an installed wheel (package data, the
    top-level ``robots/`` folder mapped into the package), else ``robots/`` of the checkout."""
    packaged = Path(str(importlib.resources.files("wosmanip") / "robots"))
    return packaged if packaged.is_dir() else Path(__file__).resolve().parents[2] / "robots"


#: The robot files (URDF, scenes) and the MotionBenchMaker development subset.
ROBOTS_DIR = _robots_dir()


def shipped_path(path: str | Path) -> Path | None:
    """The shipped file a path names, existing or not: for a path through a ``robots`` folder,
    what follows its last ``robots`` under ``ROBOTS_DIR`` (so one recorded by another checkout
    or install); for another relative path, the path under ``ROBOTS_DIR``; else None."""
    p = Path(path)
    if "robots" in p.parts:
        last = len(p.parts) - 1 - p.parts[::-1].index("robots")
        return ROBOTS_DIR.joinpath(*p.parts[last + 1 :])
    return None if p.is_absolute() else ROBOTS_DIR / p


def packaged_path(path: str | Path) -> Path:
    """``path`` as given when it exists, else the shipped file it names.

    A relative path that does not exist is looked up in ``ROBOTS_DIR``, with a leading
    ``robots/`` dropped: ``robots/scenes/table.yaml`` and ``scenes/table.yaml`` name the shipped
    table scene from any folder, in a checkout or an installed wheel. Whatever is not found is
    returned as given, so the loader's error names it.
    """
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    shipped = shipped_path(p)
    return shipped if shipped is not None and shipped.is_file() else p


_ERD_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def example_robot_data_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data package.

    The package is located through its distribution metadata first, then by scanning the
    site-packages folders, because the cmeel wheel installs data only (no importable module).

    Raises:
        WosmanipError: if example-robot-data is not installed.
    """
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        candidates.append(Path(str(dist.locate_file(_ERD_SUBDIR))))
    except importlib.metadata.PackageNotFoundError:
        pass
    roots = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    candidates += [Path(p) / _ERD_SUBDIR for p in roots if p]
    for c in candidates:
        if c.is_dir():
            return c
    raise WosmanipError(
        "example-robot-data is not installed (no "
        f"'{_ERD_SUBDIR.as_posix()}' under site-packages); install it with "
        "`pip install example-robot-data`"
    )


@dataclass(frozen=True)
class CoverSettings:
    """The sphere covers a robot plans with (``wosmanip.domains.SphereCoverDomain``).

    Attributes:
        spheres: balls of the walks' cover (its moving geometry; the base gets a quarter more).
        spacing: largest spacing of a mesh cover's candidate centres [m]; None: 1/16 of each
            mesh's extent (34 mm on a 0.55 m link).
        guide_spheres: balls of the finer cover the guided planner's certificate reads
            (``PlannerSettings.guide_spheres``), at the same spacing.
        pair_tables: measure the self pairs that one or two revolute joints move by clearance
            tables, not balls (``SphereCoverDomain``'s ``pair_tables``).
    """

    spheres: int = 128
    spacing: float | None = None
    guide_spheres: int = 256
    pair_tables: bool = False


@dataclass(frozen=True)
class RobotSpec:
    """A named robot of the registry.

    Attributes:
        urdf: path of the URDF relative to ``root`` ("repo" or "erd").
        root: "repo" for ``ROBOTS_DIR``, "erd" for example-robot-data's robots folder.
        srdf: SRDF path relative to ``root``, or None.
        locked: joints held fixed during planning, name -> value ([rad] or [m]).
        ee_frame: name of the end-effector frame.
        approach_axis: the unit axis, in the end-effector frame, along which the gripper
            approaches a grasp (z for most grippers; x for Fetch's gripper_link): the guided
            planner backs out along its opposite.
        scene: the scene planned in when none is given, relative to ``ROBOTS_DIR``, or None
            (a scene is then required).
        group: the SRDF planning group the robot plans by default (informational: with no
            group given, every 1-DoF joint that is not locked plans, which for the named
            robots is this group), or None.
        group_aliases: request group names -> this SRDF's group (example-robot-data's Panda
            SRDF calls MotionBenchMaker's ``panda_arm`` ``arm``).
        mbm: the folder of MotionBenchMaker problems made for this robot, relative to
            ``ROBOTS_DIR`` (``wosmanip bench mbm --robot NAME``), or None.
        notes: one line on where the model comes from (``wosmanip robots``).
        cover: the sphere covers it plans with (``CoverSettings``); a robot whose enabled
            self pairs stay a few millimetres apart needs finer balls than the default.
    """

    urdf: str
    root: str
    srdf: str | None = None
    locked: Mapping[str, float] = field(default_factory=dict)
    ee_frame: str | None = None
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    scene: str | None = None
    group: str | None = None
    group_aliases: Mapping[str, str] = field(default_factory=dict)
    mbm: str | None = None
    notes: str = ""
    cover: CoverSettings = field(default_factory=CoverSettings)

    def base(self) -> Path:
        return ROBOTS_DIR if self.root == "repo" else example_robot_data_dir()

    def package_dirs(self) -> list[Path]:
        # URDFs of example-robot-data refer to meshes as package://example-robot-data/robots/...,
        # so the folder that contains "example-robot-data" must be a package dir.
        return [] if self.root == "repo" else [example_robot_data_dir().parents[1]]


#: Registry of the named robots; adding an arm is one more entry.
_REGISTRY: dict[str, RobotSpec] = {
    "rr": RobotSpec("rr.urdf", "repo", ee_frame="tip", scene="rr_scene.yaml"),
    # Fingers are locked open (0.04 m, their upper limit); they stay in the model with their
    # collision geometry, so the open gripper is what the planner keeps clear.
    "panda": RobotSpec(
        "panda_description/urdf/panda.urdf",
        "erd",
        srdf="panda_description/srdf/panda.srdf",
        locked={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
        ee_frame="panda_hand_tcp",
        group="arm",
        group_aliases={"panda_arm": "arm"},
        mbm="mbm/panda",
        notes="example-robot-data's Panda (fingers locked open at 0.04 m)",
    ),
    "xarm7": RobotSpec(
        "xarm_description/urdf/xarm7.urdf",
        "erd",
        srdf="xarm_description/srdf/xarm7.srdf",
        ee_frame="link_eef",
        group="xarm7",
        notes="example-robot-data's xArm7",
    ),
    # The robots MotionBenchMaker's problems were made for (robots/<name>/README.md): their
    # URDFs hold every joint outside the planning group fixed, and their collision meshes
    # stand in for the visual ones.
    "panda-mbm": RobotSpec(
        "panda-mbm/panda.urdf",
        "repo",
        srdf="panda-mbm/panda.srdf",
        ee_frame="panda_grasptarget",
        group="panda_arm",
        mbm="mbm/panda",
        notes="MotionBenchMaker's Panda (fingers fixed at MBM's opening)",
    ),
    "ur5": RobotSpec(
        "ur5/ur5.urdf",
        "repo",
        srdf="ur5/ur5.srdf",
        ee_frame="tool0",
        group="manipulator",
        mbm="mbm/ur5",
        notes="UR5 with a Robotiq 85 gripper and an FT300 sensor (MotionBenchMaker's)",
        # Its enabled self pairs base/upper arm and forearm/wrist 2 stay 14-16 mm apart over
        # most of the joint box: the default cover's balls (34 mm candidate spacing, 20-30 mm
        # excess) overlap there at every configuration. Those pairs, and the others that one
        # or two joints move, are measured by clearance tables instead (shipped), so the
        # default cover serves: 9 µs a query against 72 µs for the 881 balls at a 1 cm spacing
        # it needed without them, and more configurations read free (48 % against 37 %, of
        # 66 % free by Coal, on bookshelf_small #1).
        cover=CoverSettings(pair_tables=True),
    ),
    "fetch": RobotSpec(
        "fetch/fetch.urdf",
        "repo",
        srdf="fetch/fetch.srdf",
        ee_frame="gripper_link",
        approach_axis=(1.0, 0.0, 0.0),  # gripper_link's x points out between the fingers
        group="arm_with_torso",
        mbm="mbm/fetch",
        notes="Fetch, arm and prismatic torso (MotionBenchMaker's)",
    ),
    "baxter": RobotSpec(
        "baxter/baxter.urdf",
        "repo",
        srdf="baxter/baxter.srdf",
        ee_frame="right_gripper",
        group="both_arms",
        mbm="mbm/baxter",
        notes="Baxter, both arms (MotionBenchMaker's)",
    ),
}


def available_robots() -> list[str]:
    """Names accepted by ``load_robot`` (besides a path to a URDF file)."""
    return sorted(_REGISTRY)


def robot_spec(name: str) -> RobotSpec | None:
    """The registry entry of a named robot, or None."""
    return _REGISTRY.get(str(name).lower())


def cover_settings(robot: Robot) -> CoverSettings:
    """The sphere covers a robot plans with: its registry entry's for a named robot, else the
    defaults (``CoverSettings()``)."""
    spec = _REGISTRY.get(robot.name)
    return CoverSettings() if spec is None else spec.cover


def default_scene(robot: Robot) -> Path | None:
    """The shipped scene a named robot plans in when none is given (the RR arm's: one point
    obstacle, the paper's set-up), or None."""
    spec = _REGISTRY.get(robot.name)
    return None if spec is None or spec.scene is None else ROBOTS_DIR / spec.scene


@dataclass(frozen=True, eq=False)
class Robot:
    """A kinematic model with collision geometry and a set of planning joints.

    The cached Pinocchio/Coal data objects make the methods allocation-free but not thread-safe:
    use one ``Robot`` per thread (``load_robot`` is cheap for the RR arm).

    Attributes:
        name: robot name.
        model: the Pinocchio model.
        collision_model: collision geometry (Coal shapes attached to joints).
        visual_model: visual geometry, or None if it was not loaded.
        urdf_path: the URDF file.
        srdf_path: the SRDF whose disabled collision pairs were applied (the registry's, the
            user's, or the one generated for a URDF without one), or None.
        planning_joints: names of the n planning joints, in model order.
        lower: (n,) lower joint limits of the planning joints [rad] (or [m], prismatic).
        upper: (n,) upper joint limits of the planning joints.
        q_neutral: (nq,) full configuration; locked joints keep their values from it.
        locked: the locked joints, name -> value.
        ee_frame: name of the end-effector frame, or None.
        approach_axis: unit axis of the end-effector frame the gripper approaches along.
        self_collision_source: where the self-collision pairs come from: "srdf" (an SRDF file:
            the registry's or one passed in), "generated" (generated for a URDF without one,
            ``wosmanip.robot.self_collision``) or "none" (``srdf=False``: no self pairs).
        group: the SRDF planning group whose joints plan, or None (every 1-DoF joint that is
            not locked plans).
        package_dirs: the folders given for ``package://`` meshes (besides the URDF's own
            folder and its parents, always searched), recorded so the robot can be rebuilt.
        state_notes: joints of a start state that were neither planned nor held at its value,
            name -> why (fixed in the URDF, not in the URDF, several configuration variables,
            held at another value by the robot's definition or the caller).
        attached: the objects it holds (``wosmanip.robot.attached``): their shapes are the
            last geometry objects of ``collision_model`` (and ``visual_model``).
    """

    name: str
    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel | None
    urdf_path: Path
    srdf_path: Path | None
    planning_joints: tuple[str, ...]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    q_neutral: NDArray[np.float64]
    locked: Mapping[str, float]
    ee_frame: str | None = None
    self_collision_source: str = "none"
    group: str | None = None
    package_dirs: tuple[Path, ...] = ()
    approach_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    state_notes: Mapping[str, str] = field(default_factory=dict)
    attached: tuple[Any, ...] = ()
    _data: Any = field(init=False, repr=False)
    _geom_data: Any = field(init=False, repr=False)
    _q_index: NDArray[np.intp] = field(init=False, repr=False)
    _v_index: NDArray[np.intp] = field(init=False, repr=False)
    _derived: dict = field(init=False, repr=False)
    _bare: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        ids = [self.model.getJointId(n) for n in self.planning_joints]
        object.__setattr__(
            self, "_q_index", np.array([self.model.idx_qs[i] for i in ids], dtype=np.intp)
        )
        object.__setattr__(
            self, "_v_index", np.array([self.model.idx_vs[i] for i in ids], dtype=np.intp)
        )
        object.__setattr__(self, "_data", self.model.createData())
        object.__setattr__(self, "_geom_data", pin.GeometryData(self.collision_model))
        object.__setattr__(self, "_derived", {})
        object.__setattr__(self, "_bare", None)  # the robot holding nothing, set by ``attach``
        for arr in (self.lower, self.upper, self.q_neutral):
            arr.flags.writeable = False

    # ----------------------------------------------------------------------------- dimensions
    @property
    def dim(self) -> int:
        """Number n of planning joints."""
        return len(self.planning_joints)

    @property
    def q_index(self) -> NDArray[np.intp]:
        """(n,) indices of the planning joints in the full configuration q (nq,)."""
        return self._q_index

    @property
    def v_index(self) -> NDArray[np.intp]:
        """(n,) indices of the planning joints in the velocity vector v (nv,)."""
        return self._v_index

    @property
    def joint_ids(self) -> tuple[int, ...]:
        """Pinocchio joint ids of the planning joints."""
        return tuple(int(self.model.getJointId(n)) for n in self.planning_joints)

    def joint_box(self, reflecting: bool | ArrayLike = False):
        """The planning joint limits as a ``wosmanip.Box`` (absorbing faces by default)."""
        return Box(self.lower, self.upper, reflecting=reflecting)

    # ---------------------------------------------------------------------------- kinematics
    def configuration(self, q: ArrayLike) -> NDArray[np.float64]:
        """Full Pinocchio configuration(s) from planning configuration(s).

        Args:
            q: (n,) or (m, n) planning joint values [rad].

        Returns:
            (nq,) or (m, nq): ``q_neutral`` with the planning joints replaced.
        """
        arr = np.asarray(q, dtype=float)
        if arr.ndim not in (1, 2) or arr.shape[-1] != self.dim:
            raise InvalidInputError(
                f"q must have shape ({self.dim},) or (m, {self.dim}) for robot "
                f"{self.name!r} (planning joints {list(self.planning_joints)})"
                f", got shape {arr.shape}",
                name="q",
                value=q,
            )
        if arr.ndim == 1:  # the per-configuration path (escape steps, exact queries): a copy
            full = self.q_neutral.copy()  # costs 1 µs, broadcast_to and copy 15
            full[self._q_index] = arr
            return full
        full = np.broadcast_to(self.q_neutral, (*arr.shape[:-1], self.model.nq)).copy()
        full[..., self._q_index] = arr
        return full

    def forward(self, q: ArrayLike) -> pin.Data:
        """Forward kinematics (joints and frames) at one planning configuration.

        Args:
            q: (n,) planning joint values [rad].

        Returns:
            The robot's cached ``pin.Data`` (overwritten by the next call): ``oMi``, ``oMf``.
        """
        qf = self.configuration(q)
        if qf.ndim != 1:
            raise InvalidInputError(
                f"forward takes one configuration of shape ({self.dim},), got shape {np.shape(q)}",
                name="q",
                value=q,
            )
        pin.forwardKinematics(self.model, self._data, qf)
        pin.updateFramePlacements(self.model, self._data)
        return self._data

    def frame_id(self, frame: str) -> int:
        """Id of a named frame; raises InvalidInputError listing the frames if unknown."""
        if not self.model.existFrame(frame):
            names = [f.name for f in self.model.frames]
            raise InvalidInputError(
                f"robot {self.name!r} has no frame {frame!r}; frames are {names}",
                name="frame",
                value=frame,
            )
        return int(self.model.getFrameId(frame))

    def fk_frames(self, q: ArrayLike, frames: Sequence[str]) -> NDArray[np.float64]:
        """World placements of named frames.

        Args:
            q: (n,) planning joint values [rad].
            frames: frame names.

        Returns:
            (len(frames), 4, 4) homogeneous transforms, translations in [m].
        """
        ids = [self.frame_id(f) for f in frames]
        data = self.forward(q)
        return np.array([data.oMf[i].homogeneous for i in ids]).reshape(len(ids), 4, 4)

    def frame_positions(self, q: ArrayLike, frame: str) -> NDArray[np.float64]:
        """World position of one frame at each configuration.

        Args:
            q: (n,) or (m, n) planning joint values [rad].
            frame: frame name.

        Returns:
            (3,) or (m, 3) positions [m].
        """
        fid = self.frame_id(frame)
        qs = self.configuration(q)
        flat = np.atleast_2d(qs)
        out = np.empty((flat.shape[0], 3))
        for k, qf in enumerate(flat):
            pin.forwardKinematics(self.model, self._data, qf)
            out[k] = pin.updateFramePlacement(self.model, self._data, fid).translation
        return out[0] if qs.ndim == 1 else out

    def joint_positions(self, q: ArrayLike) -> NDArray[np.float64]:
        """World positions of every joint origin (universe excluded) at one configuration.

        Args:
            q: (n,) planning joint values [rad].

        Returns:
            (njoints - 1, 3) positions [m], in model order.
        """
        data = self.forward(q)
        return np.array([data.oMi[j].translation for j in range(1, self.model.njoints)])

    def geometry_data(self, q: ArrayLike) -> pin.GeometryData:
        """Collision geometry placements at one configuration.

        Args:
            q: (n,) planning joint values [rad].

        Returns:
            The cached ``pin.GeometryData`` (overwritten by the next call); ``oMg[i]`` is the world
            placement of ``collision_model.geometryObjects[i]``.
        """
        qf = self.configuration(q)
        pin.updateGeometryPlacements(
            self.model, self._data, self.collision_model, self._geom_data, qf
        )
        return self._geom_data

    def point_jacobian(self, q: ArrayLike, joint_id: int, point: ArrayLike) -> NDArray[np.float64]:
        """Jacobian of a point rigidly attached to a joint, w.r.t. the planning joints.

        Args:
            q: (n,) planning joint values [rad].
            joint_id: Pinocchio id of the joint the point moves with.
            point: (3,) the point in that joint's frame [m].

        Returns:
            (3, n) d(world position)/dq [m/rad].
        """
        qf = self.configuration(q)
        pin.computeJointJacobians(self.model, self._data, qf)
        jac = pin.getJointJacobian(self.model, self._data, joint_id, pin.LOCAL_WORLD_ALIGNED)
        om = self._data.oMi[joint_id]
        r = om.rotation @ np.asarray(point, dtype=float)  # point minus joint origin, world axes
        # v_p = v_o + w x r = v_o - [r]x w
        lin = jac[:3] - np.cross(r[:, None], jac[3:], axis=0)
        return lin[:, self._v_index]

    def geometry_links(self) -> tuple[str, ...]:
        """Name of the link (frame) each collision geometry is attached to, in model order."""
        frames = self.model.frames
        return tuple(frames[g.parentFrame].name for g in self.collision_model.geometryObjects)

    def link_names(self) -> tuple[str, ...]:
        """Names of the links that carry collision geometry, in model order, unique."""
        return tuple(dict.fromkeys(self.geometry_links()))

    def allow_collisions(self, link_pairs: Iterable[tuple[str, str]]) -> Robot:
        """A copy whose self-collision check skips every geometry pair between the given links.

        Args:
            link_pairs: (link, link) pairs allowed to touch, e.g. a MoveIt scene's allowed
                collision matrix; pairs naming a link without collision geometry are ignored.

        Returns:
            A new ``Robot`` sharing the kinematic model; ``self`` is unchanged. When no pair
            is left out (they are all gone already), ``self``: a robot in its scene stays the
            same object however often the scene's pairs are applied.
        """
        allowed = {frozenset(p) for p in link_pairs}
        links = self.geometry_links()
        drop = [pair for pair in self.collision_model.collisionPairs
                if frozenset((links[pair.first], links[pair.second])) in allowed]  # fmt: skip
        if not drop:
            return self
        collision = self.collision_model.copy()
        for pair in drop:
            collision.removeCollisionPair(pair)
        copy = dataclasses.replace(self, collision_model=collision)
        # Same kinematics and geometry, fewer pairs: what ``derived`` holds still applies.
        object.__setattr__(copy, "_derived", self._derived)
        return copy

    def attach(self, objects: Any) -> Robot:
        """A copy holding ``objects`` (``AttachedObject``s) too; see ``wosmanip.robot.attached``."""
        from .attached import attach

        return attach(self, objects)

    def detach(self, name: str) -> Robot:
        """A copy without the attached object ``name``; see ``wosmanip.robot.attached``."""
        from .attached import detach

        return detach(self, name)

    def without_attached(self) -> Robot:
        """A copy holding nothing: the attached objects' geometry and pairs removed."""
        if not self.attached:
            return self
        if self._bare is not None:
            return self._bare
        models = []
        for model in (self.collision_model, self.visual_model):
            if model is None:
                models.append(None)
                continue
            bare = model.copy()
            for obj in self.attached:
                for k in range(len(obj.shapes)):
                    bare.removeGeometryObject(f"{obj.name}/{k}")
            models.append(bare)
        return dataclasses.replace(self, collision_model=models[0], visual_model=models[1],
                                   attached=())  # fmt: skip

    def derived(self, key: Any, build: Any) -> Any:
        """``build()``, computed once per robot: a value that depends on the kinematic model,
        the planning joints and the collision geometry only, never on the self-collision pairs
        (Lipschitz radii, hulls, sphere covers, axis-distance bounds).

        ``allow_collisions`` copies share these values (they change the pairs only); any other
        copy (``dataclasses.replace``, say with other geometry) starts empty. Planning the same
        robot in many scenes therefore derives them once, not once per scene.

        Args:
            key: a hashable name of the value and of every parameter it depends on.
            build: computes the value (called at most once per key).
        """
        cache = self._derived
        if key not in cache:
            cache[key] = build()
        return cache[key]

    def self_collision(self) -> dict[str, Any]:
        """The self-collision model checked, as path.json records it: ``source`` (see
        ``self_collision_source``), ``path`` (the SRDF file, or None) and ``pairs`` (geometry
        pairs checked, after any allowed collisions)."""
        return {
            "source": self.self_collision_source,
            "path": None if self.srdf_path is None else str(self.srdf_path),
            "pairs": len(self.collision_model.collisionPairs),
        }

    def within_limits(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Whether planning configurations lie in the closed joint box; q (..., n) -> (...)."""
        arr = np.asarray(q, dtype=float)
        return np.all((arr >= self.lower) & (arr <= self.upper), axis=-1)


def _resolve(name_or_path: str | Path) -> tuple[str, Path, RobotSpec | None]:
    key = str(name_or_path)
    if key.lower() in _REGISTRY and not Path(key).suffix:
        spec = _REGISTRY[key.lower()]
        return key.lower(), spec.base() / spec.urdf, spec
    path = Path(name_or_path)
    if path.suffix.lower() == ".urdf":
        if not path.is_file():
            raise InvalidInputError(
                f"URDF file {str(path)!r} does not exist", name="name_or_path", value=str(path)
            )
        # A registered robot's own URDF, given by path, is that robot (same SRDF, locked
        # joints, end-effector frame and defaults as by name).
        for name, spec in _REGISTRY.items():
            try:
                if (spec.base() / spec.urdf).resolve() == path.resolve():
                    return name, spec.base() / spec.urdf, spec
            except WosmanipError:  # example-robot-data missing: not that robot
                continue
        return path.stem, path, None
    raise InvalidInputError(
        f"unknown robot {key!r}; available robots are {available_robots()}, "
        "or give a path to a .urdf file",
        name="name_or_path",
        value=name_or_path,
    )


def search_dirs(urdf: Path, package_dirs: Sequence[Path] = ()) -> list[Path]:
    """The folders searched for a URDF's ``package://NAME/...`` and relative mesh paths, in
    order: ``package_dirs``, then the URDF's own folder and each of its parents (a robot
    folder holding ``meshes/`` next to its URDF, or a ROS workspace holding the package)."""
    here = Path(urdf).resolve().parent
    return list(dict.fromkeys([*(Path(p) for p in package_dirs), here, *here.parents]))


def _build(urdf: Path, package_dirs: Sequence[Path], visual: bool, given: Sequence[Path] = ()):
    types = [pin.GeometryType.COLLISION] + ([pin.GeometryType.VISUAL] if visual else [])
    try:
        out = pin.buildModelsFromUrdf(
            str(urdf), package_dirs=[str(p) for p in package_dirs], geometry_types=types
        )
    except (ValueError, RuntimeError, OSError) as exc:
        text = str(exc).strip()
        if "could not be found" in text:  # a mesh: name where it was looked for
            here = Path(urdf).resolve().parent
            dirs = [str(p) for p in given] + [f"{here} and its parents"]
            text += (f" (searched {', '.join(dirs)}; give the folder holding the package with "
                     "--package-dir / package_dirs=)")  # fmt: skip
        raise InvalidInputError(
            f"cannot load URDF {str(urdf)!r}: {text}", name="urdf", value=str(urdf)
        ) from exc
    model, collision = out[0], out[1]
    return model, collision, (out[2] if visual else None)


def _check_value(
    model: pin.Model, jname: str, v: float, what: str, name: str, source: str = ""
) -> float:
    iq = model.idx_qs[model.getJointId(jname)]
    lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
    if not (np.isfinite(v) and lo <= v <= hi):
        raise InvalidInputError(
            f"{what} joint {jname!r}: value {v:g}{source} is outside its limits [{lo:g}, {hi:g}]",
            name=name,
            value=v,
        )
    return float(v)


def _locked_values(
    model: pin.Model,
    locked: Mapping[str, float] | Sequence[str],
    q0: NDArray[np.float64],
    start_state: Mapping[str, float] | None = None,
) -> dict[str, float]:
    names = list(model.names)[1:]
    items = locked.items() if isinstance(locked, Mapping) else ((n, None) for n in locked)
    out: dict[str, float] = {}
    for jname, value in items:
        if not model.existJointName(jname):
            raise InvalidInputError(
                f"locked joint {jname!r} is not a joint of the model; joints are {names}",
                name="locked",
                value=jname,
            )
        jid = model.getJointId(jname)
        if model.nqs[jid] != 1:
            raise InvalidInputError(
                f"locked joint {jname!r} has {model.nqs[jid]} configuration "
                "variables; only 1-DoF joints can be locked by value",
                name="locked",
                value=jname,
            )
        iq = model.idx_qs[jid]
        if value is None and start_state is not None and jname in start_state:
            value = start_state[jname]
        v = float(q0[iq] if value is None else value)
        out[jname] = _check_value(model, jname, v, "locked", "locked")
    return out


def _fixed_joints(urdf: Path) -> set[str]:
    from .groups import urdf_tree

    tree = urdf_tree(urdf)
    return {j for j, t in tree.joint_type.items() if t == "fixed"}


def _state_note(model: pin.Model, fixed: set[str], jname: str) -> str | None:
    """Why a start-state joint cannot be held at its value, or None when it can."""
    if not model.existJointName(jname):
        return (
            "fixed in the URDF: ignored" if jname in fixed else "not a joint of the URDF: ignored"
        )
    jid = model.getJointId(jname)
    if model.nqs[jid] != 1 or model.nvs[jid] != 1:
        return (f"{model.joints[jid].shortname()} with {model.nqs[jid]} configuration "
                "variables: held at its neutral, value ignored")  # fmt: skip
    return None


def load_robot(
    name_or_path: str | Path,
    *,
    package_dirs: Sequence[str | Path] | None = None,
    srdf: str | Path | bool | None = None,
    locked: Mapping[str, float] | Sequence[str] | None = None,
    visual: bool = False,
    group: str | None = None,
    start_state: Mapping[str, float] | None = None,
) -> Robot:
    """Load a robot by name (``available_robots()``) or from a URDF file.

    Args:
        name_or_path: a name of ``available_robots()`` or a path to a ``.urdf`` file.
        package_dirs: folders searched for ``package://NAME/...`` (and relative) mesh paths,
            after the registry's own and before the URDF's folder and its parents, which are
            always searched (``search_dirs``).
        srdf: an SRDF file whose disabled collision pairs are removed from the (then fully paired)
            collision model; True uses the registry's SRDF of a named robot; None (the default)
            uses it when the robot has one, and otherwise generates one
            (``wosmanip.robot.self_collision``: every pair of links except adjacent ones and
            those colliding at the neutral configuration or always), written to the user cache
            and recorded in ``srdf_path``, so every robot checks self collision; False: no
            pairs (self collision unchecked).
        locked: joints held fixed: name -> value, or names (held at their ``start_state``
            value, else the neutral one). None uses the registry's default (Panda: both fingers
            at 0.04 m); {} locks nothing.
        visual: also load the visual geometry (slower for mesh robots).
        group: an SRDF planning group (``wosmanip.robot.groups``; a named robot's
            ``group_aliases`` apply): its joints plan, and every other 1-DoF joint is held, at
            the value ``locked`` gives, else the registry's, else ``start_state``'s, else the
            neutral one; joints with several variables outside the group stay at their neutral.
            None: every 1-DoF joint that is not locked plans.
        start_state: a start state (a MoveIt request's ``start_state``, name -> value): held
            joints take their values from it; its joints that are fixed in the URDF, that the
            URDF lacks, that have several configuration variables or that are held at another
            value are not refused but recorded in ``state_notes`` with the reason.

    Returns:
        The robot.

    Raises:
        InvalidInputError: unknown name (the message lists the available names), missing file,
            unparsable URDF, a mesh that cannot be found (naming the folders searched), an
            unknown group or one naming joints the URDF lacks, an unknown or out-of-range
            locked or held joint (named with its value and limits), a locked joint of the
            group, or a planning joint with more than one configuration variable (e.g.
            continuous).
    """
    name, urdf, spec = _resolve(name_or_path)
    given = [Path(p) for p in package_dirs or []]
    dirs = search_dirs(urdf, ([] if spec is None else spec.package_dirs()) + given)
    model, collision, visual_model = _build(urdf, dirs, visual, given)

    # Neutral: Pinocchio's neutral clipped into the limits (Panda's joint 4 has 0 outside them).
    q0 = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)

    srdf_path: Path | None = None
    source = "none"
    registered = spec is not None and spec.srdf is not None
    if srdf is True or (srdf is None and registered):
        if not registered:
            raise InvalidInputError(
                f"robot {name!r} has no registered SRDF; pass a path, or leave srdf out to "
                "generate one",
                name="srdf",
                value=srdf,
            )
        srdf_path, source = spec.base() / spec.srdf, "srdf"  # type: ignore[union-attr]
    elif srdf is None:
        from .self_collision import generated_srdf

        # A URDF alone has no collision pairs: without this, self collision went unchecked.
        srdf_path, source = generated_srdf(name, urdf, model, collision, q0), "generated"
    elif srdf is not False:
        srdf_path, source = Path(srdf), "srdf"  # type: ignore[arg-type]
    if srdf_path is not None:
        if not srdf_path.is_file():
            raise InvalidInputError(
                f"SRDF file {str(srdf_path)!r} does not exist", name="srdf", value=str(srdf_path)
            )
        collision.addAllCollisionPairs()
        try:
            pin.removeCollisionPairs(model, collision, str(srdf_path))
        except (ValueError, RuntimeError) as exc:
            raise InvalidInputError(
                f"cannot read SRDF {str(srdf_path)!r}: {exc}", name="srdf", value=str(srdf_path)
            ) from exc
    state = dict(start_state or {})
    registry_lock = dict(spec.locked) if spec is not None else {}
    notes: dict[str, str] = {}
    if group is None:
        lock = _locked_values(model, registry_lock if locked is None else locked, q0, state)
        planning = _unlocked_joints(model, lock, locked)
    else:
        if source != "srdf" or srdf_path is None:
            raise InvalidInputError(
                f"group {group!r}: robot {name!r} has no SRDF with planning groups (its "
                f"self-collision model is {source!r}); give its SRDF (--srdf)",
                name="group",
                value=group,
            )
        from .groups import group_joints

        group = _group_name(spec, group, srdf_path)
        planning = list(group_joints(urdf, srdf_path, group, list(model.names)[1:]))
        for jname in planning:
            if not model.existJointName(jname):
                raise InvalidInputError(
                    f"group {group!r}: joint {jname!r} is not a joint of the model",
                    name="group",
                    value=jname,
                )
            jid = model.getJointId(jname)
            if model.nqs[jid] != 1 or model.nvs[jid] != 1:
                raise InvalidInputError(
                    f"group {group!r}: joint {jname!r} ({model.joints[jid].shortname()}) has "
                    f"nq={model.nqs[jid]}; planning joints must have one configuration "
                    "variable",
                    name="group",
                    value=jname,
                )
        user = {} if locked is None else locked
        clash = [j for j in user if j in planning]
        if clash:
            raise InvalidInputError(
                f"joint(s) {clash} are in group {group!r}, which plans them; they cannot also "
                "be held",
                name="locked",
                value=clash,
            )
        lock = _locked_values(model, user, q0, state)
        for jid in range(1, model.njoints):
            jname = model.names[jid]
            if jname in planning or jname in lock or model.nqs[jid] != 1:
                continue
            if jname in registry_lock:
                value, origin = registry_lock[jname], f" (robot {name!r}'s)"
            elif jname in state:
                value, origin = state[jname], " (the start state's)"
            else:
                value, origin = float(q0[model.idx_qs[jid]]), " (its neutral)"
            lock[jname] = _check_value(model, jname, float(value), "held", "start_state", origin)
    for jname, v in lock.items():
        q0[model.idx_qs[model.getJointId(jname)]] = v
    if state:
        fixed = _fixed_joints(urdf)
        for jname, v in state.items():
            if jname in planning:
                continue
            why = _state_note(model, fixed, jname)
            if why is None and jname in lock and lock[jname] != v:
                why = f"held at {lock[jname]:g}, not at the start state's {v:g}"
            elif why is None and jname not in lock:
                why = "neither planned nor held: ignored"
            if why is not None:
                notes[jname] = why
    iq = np.array([model.idx_qs[model.getJointId(n)] for n in planning], dtype=np.intp)
    lower = np.array(model.lowerPositionLimit[iq], dtype=float)
    upper = np.array(model.upperPositionLimit[iq], dtype=float)
    ee = spec.ee_frame if spec is not None else None
    return Robot(
        name=name,
        model=model,
        collision_model=collision,
        visual_model=visual_model,
        urdf_path=urdf,
        srdf_path=srdf_path,
        planning_joints=tuple(planning),
        lower=lower,
        upper=upper,
        q_neutral=q0,
        locked=dict(lock),
        ee_frame=ee,
        approach_axis=tuple(float(v) for v in spec.approach_axis)
        if spec is not None
        else (0.0, 0.0, 1.0),
        self_collision_source=source,
        group=group,
        package_dirs=tuple(given),
        state_notes=notes,
    )


def _group_name(spec: RobotSpec | None, group: str, srdf: Path) -> str:
    """The SRDF's group: ``group`` itself where the SRDF has it, else its registry alias."""
    if spec is None or group not in spec.group_aliases:
        return group
    from .groups import srdf_groups

    return group if group in srdf_groups(srdf) else spec.group_aliases[group]


def _unlocked_joints(
    model: pin.Model, lock: Mapping[str, float], locked: Mapping[str, float] | Sequence[str] | None
) -> list[str]:
    """Every joint that is not locked, in model order; each must have one variable."""
    planning: list[str] = []
    for jid in range(1, model.njoints):
        jname = model.names[jid]
        if jname in lock:
            continue
        if model.nqs[jid] != 1 or model.nvs[jid] != 1:
            raise InvalidInputError(
                f"joint {jname!r} ({model.joints[jid].shortname()}) has "
                f"nq={model.nqs[jid]}; planning joints must have one "
                "configuration variable, lock it with locked=",
                name="locked",
                value=locked,
            )
        planning.append(jname)
    return planning


def has_srdf(name_or_path: str | Path, srdf: str | Path | bool | None = None) -> bool:
    """Whether ``load_robot(name_or_path, srdf=srdf)`` reads an SRDF file (one given, or the
    named robot's), so that planning groups can be taken from it; a generated one has none."""
    if srdf is False:
        return False
    if srdf is not None and srdf is not True:
        return True
    try:
        _, _, spec = _resolve(name_or_path)
    except InvalidInputError:
        return False
    return spec is not None and spec.srdf is not None
