"""The replay's scene and animation, built with meshcat's own API and recorded in-process.

``ReplayBuilder`` turns a checked robot, scene and path into meshcat commands: it samples the key
frames (the trajectory in real time for a timed path, else evenly in joint-space arc length),
draws the obstacles, the start and goal ghosts, the end-effector trace, the safe balls, the robot
and a floor grid, animates the robot's joint frames in one ``Animation``, and fits the default
camera to everything drawn. A recording "window" keeps the commands instead of sending them to
meshcat's server; the page (``html``) embeds them.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import umsgpack
from numpy.typing import NDArray

from ..errors import InvalidInputError
from ..robot import Robot
from ..robot.attached import ATTACHED_COLOR
from ..scene import Scene
from ..scene.scene import Obstacle
from ..trajectory.core import Trajectory
from .geometry import (
    BOX_SIGNS,
    Ordered,
    Part,
    mesh,
    obstacle_geometry,
    rgba_to_hex,
    robot_parts,
    safe_name,
    tube,
)
from .style import (
    GHOST_OPACITY,
    GOAL_COLOR,
    GRID_COLOR,
    MARKER_RADIUS,
    MIN_LINK_RADIUS,
    OBSTACLE_COLOR,
    OBSTACLE_OPACITY,
    SAFE_BALL_COLOR,
    SAFE_BALL_OPACITY,
    START_COLOR,
    TRACE_COLOR,
    TRACE_RADIUS,
)
from .viewer import mc_animation, meshcat, mg

_TRACE_POINTS = 500  # about this many interpolated points on the trace, plus the waypoints


_MAX_SAFE_BALLS = 40  # at most this many waypoints get a safe ball drawn (evenly spread)


_DEFAULT_SPEED = 0.75  # [rad/s] joint-space speed of the default duration


_ROOT = "wosmanip"  # meshcat path under /meshcat of everything drawn


@dataclass(frozen=True)
class Carried:
    """An object that rides with a link for part of a replay (pick and place): before its span
    it stays where the link puts it at the span's start, after it where the link leaves it.

    Attributes:
        shapes: its shapes, posed in the link's frame [m].
        link: the link that carries it.
        span: (start, end) of the ride on the replay's clock: seconds for a timed path, else
            fractions of the path's joint-space length.
    """

    shapes: tuple[Obstacle, ...]
    link: str
    span: tuple[float, float]


class _Recorder:
    """A meshcat "window" that keeps the commands, in order, instead of sending them to a server.

    ``meshcat.Visualizer(window=_Recorder())`` then builds the scene with meshcat's own API.
    """

    def __init__(self) -> None:
        self.blobs: list[bytes] = []

    def send(self, command: Any) -> None:
        self.blobs.append(umsgpack.packb(command.lower()))


class ReplayBuilder:
    """One replay's scene and animation, recorded as meshcat commands.

    The constructor samples the frames; ``build`` draws, in this order, the obstacles, the start
    and goal ghosts, the end-effector trace, the safe balls (if asked), the robot, the floor grid
    and the animation; then ``commands`` and ``view`` give what the page needs.

    Args:
        robot: the robot to draw.
        scene: its obstacles.
        waypoints: the path, shape (k, robot.dim), k >= 1 [rad].
        safe_radii: the safe radius of each waypoint, shape (k,) [rad] (read for the safe
            balls only).
        geometry: "collision" or "visual".
        fps: key frames per second of the animation [1/s].
        duration: playback time of the whole path [s]; None: path length / 0.75 rad/s,
            clipped to [2, 20] s. Ignored for a timed path.
        safe_balls: whether to draw the safe balls.
        safe_ball_samples: configurations per safe ball.
        max_triangles: the robot's triangle budget (each ghost gets a quarter of it).
        trajectory: a timed path to play in real time; None: the waypoints at constant
            joint-space speed.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        waypoints: NDArray[np.float64],
        safe_radii: NDArray[np.float64],
        *,
        geometry: str,
        fps: float,
        duration: float | None,
        safe_balls: bool,
        safe_ball_samples: int,
        max_triangles: int,
        trajectory: Trajectory | None = None,
        carried: Carried | None = None,
    ) -> None:
        self.robot = robot
        self.carried = carried
        self._trajectory = trajectory
        self.scene = scene
        self.waypoints = waypoints
        self.safe_radii = safe_radii.reshape(-1)
        self.geometry = geometry
        self.fps = fps
        self.safe_balls = safe_balls
        self.samples = safe_ball_samples
        self.max_triangles = max_triangles
        self.recorder = _Recorder()
        self.vis = meshcat.Visualizer(window=self.recorder)
        self.data = robot.model.createData()
        self.points: list[NDArray[np.float64]] = []  # everything drawn, for the camera
        self.ee_frame = self._ee_frame()
        seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])
        length = float(self.cum[-1])
        wanted = (
            float(duration)
            if duration is not None
            else float(np.clip(length / _DEFAULT_SPEED, 2.0, 20.0))
        )
        if trajectory is not None and trajectory.duration > 0:
            # Real time: frame k is the trajectory at k / fps (the last one at its end).
            count = max(2, math.ceil(trajectory.duration * fps - 1e-9) + 1)
            self.frames = trajectory.at(np.arange(count) / fps)
        else:
            self.frames = self._resample(max(2, round(wanted * fps) + 1))
        self.duration = (self.frames.shape[0] - 1) / fps  # whole frames
        self.timed = trajectory is not None
        self.reach = self._reach()

    # -------------------------------------------------------------------- kinematics helpers
    def _ee_frame(self) -> int:
        model = self.robot.model
        if self.robot.ee_frame is not None and model.existFrame(self.robot.ee_frame):
            return int(model.getFrameId(self.robot.ee_frame))
        return len(model.frames) - 1

    def _fk(self, q: NDArray[np.float64]) -> pin.Data:
        pin.forwardKinematics(self.robot.model, self.data, self.robot.configuration(q))
        pin.updateFramePlacement(self.robot.model, self.data, self.ee_frame)
        return self.data

    def _chain_points(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """(njoints + 1, 3): joint origins (universe first) and the end-effector."""
        data = self._fk(q)
        pts = [data.oMi[j].translation for j in range(self.robot.model.njoints)]
        pts.append(data.oMf[self.ee_frame].translation)
        return np.array(pts)

    def _resample(self, count: int) -> NDArray[np.float64]:
        """``count`` configurations evenly spaced in joint-space arc length along the path."""
        wp = self.waypoints
        if wp.shape[0] == 1 or self.cum[-1] <= 0.0:
            return np.repeat(wp[:1], count, axis=0)
        s = np.linspace(0.0, self.cum[-1], count)
        return np.stack([np.interp(s, self.cum, wp[:, j]) for j in range(wp.shape[1])], axis=1)

    def _densified(self) -> NDArray[np.float64]:
        """The waypoints with segments subdivided (joint-space linear interpolation)."""
        wp = self.waypoints
        if wp.shape[0] == 1:
            return wp
        step = max(float(self.cum[-1]) / _TRACE_POINTS, 1e-9)
        out = [wp[:1]]
        for a, b in itertools.pairwise(wp):
            n = max(1, math.ceil(np.linalg.norm(b - a) / step))
            t = np.linspace(0.0, 1.0, n + 1)[1:, None]
            out.append(a + t * (b - a))
        return np.concatenate(out)

    def _reach(self) -> float:
        pts = np.concatenate(
            [self._chain_points(q) for q in self.frames[:: max(1, len(self.frames) // 20)]]
        )
        self.points.append(pts)
        r = float(np.max(np.linalg.norm(pts - pts[0], axis=1)))
        return r if r > 1e-6 else 1.0

    def _add_robot_extent(self, parts: list[Part]) -> None:
        """The robot's geometry bounding boxes along the path, for the camera."""
        step = max(1, len(self.frames) // 16)
        for q in np.concatenate([self.frames[::step], self.frames[-1:]]):
            data = self._fk(q)
            for p in parts:
                om = data.oMi[p.joint]
                self.points.append(p.corners @ om.rotation.T + om.translation)

    def _budgets(self, parts: list[Part], total: int) -> dict[str, int | None]:
        n = sum(p.faces for p in parts)
        if n <= total:
            return {p.name: None for p in parts}
        return {p.name: max(100, int(total * p.faces / n)) if p.faces else None for p in parts}

    def _draw_robot(
        self,
        prefix: str,
        parts: list[Part],
        q: NDArray[np.float64],
        material: Callable[[Part], mg.Material],
        budgets: Mapping[str, int | None],
        *,
        fixed: bool = True,
    ) -> None:
        """One copy of the robot at q; ``fixed=False`` leaves out the parts on the fixed base."""
        if not fixed:
            parts = [p for p in parts if p.joint != 0]
        data = self._fk(q)
        for j in sorted({p.joint for p in parts}):
            jname = safe_name(self.robot.model.names[j])
            self.vis[f"{prefix}/{jname}"].set_transform(data.oMi[j].homogeneous)
        for p in parts:
            jname = safe_name(self.robot.model.names[p.joint])
            node = self.vis[f"{prefix}/{jname}/{p.name}"]
            mat = material(p)
            if budgets[p.name] is not None and budgets[p.name] < p.faces:
                # Decimated meshes have poor vertex normals: shade them per face instead.
                mat.properties["flatShading"] = True
            node.set_object(mg.Mesh(p.make(budgets[p.name]), mat))
            node.set_transform(p.placement)

    def _draw_obstacles(self) -> None:
        for obs in self.scene.obstacles:
            geom, half, offset = obstacle_geometry(obs, MARKER_RADIUS * self.reach)
            mat = mg.MeshPhongMaterial(color=OBSTACLE_COLOR, opacity=OBSTACLE_OPACITY)
            node = self.vis[f"{_ROOT}/obstacles/{safe_name(obs.name)}"]
            node.set_object(geom, mat)
            rot, pos = obs.rotation, np.asarray(obs.position, dtype=float)
            tf = np.eye(4)
            tf[:3, :3] = rot
            tf[:3, 3] = pos + rot @ offset
            node.set_transform(tf)
            self.points.append(tf[:3, 3] + (BOX_SIGNS * half) @ rot.T)

    def _draw_trace(self) -> None:
        dense = self._densified()
        ee = np.array([self._fk(q).oMf[self.ee_frame].translation.copy() for q in dense])
        self.points.append(ee)
        trace = tube(ee, TRACE_RADIUS * self.reach)
        if trace is None:
            return
        mat = mg.MeshLambertMaterial(color=TRACE_COLOR)
        self.vis[f"{_ROOT}/trace"].set_object(mesh(*trace), mat)

    def _draw_safe_balls(self) -> None:
        radii = self.safe_radii
        n_wp = self.waypoints.shape[0]
        if radii.shape[0] != n_wp:
            raise InvalidInputError(
                f"path has {n_wp} waypoints but {radii.shape[0]} safe radii",
                name="safe_radii",
                value=radii.shape,
            )
        valid = np.flatnonzero(np.isfinite(radii) & (radii > 0))
        if valid.size == 0:
            return
        pick = valid[
            np.unique(
                np.linspace(0, valid.size - 1, min(valid.size, _MAX_SAFE_BALLS)).round().astype(int)
            )
        ]
        dirs = _sphere_directions(self.samples, self.robot.dim)
        parents = list(self.robot.model.parents)
        ee_parent = int(self.robot.model.frames[self.ee_frame].parentJoint)
        pairs = [(parents[j], j) for j in range(1, self.robot.model.njoints)]
        pairs.append((ee_parent, self.robot.model.njoints))  # joint -> end-effector
        segs = []
        for k in pick:
            chain = np.array([self._chain_points(q) for q in self.waypoints[k] + radii[k] * dirs])
            segs.append(
                np.stack([chain[:, [a for a, _ in pairs]], chain[:, [b for _, b in pairs]]], axis=2)
            )
        seg = np.concatenate(segs)  # (configs, pairs, 2, 3)
        moving = np.ptp(seg.reshape(seg.shape[0], -1, 6), axis=0).max(axis=1) > 1e-9
        long = np.linalg.norm(seg[:, :, 1] - seg[:, :, 0], axis=-1).max(axis=0) > 1e-9
        seg = seg[:, moving & long]
        if seg.size == 0:
            return
        pos = seg.reshape(-1, 3)
        self.points.append(pos[:: max(1, pos.shape[0] // 2000)])
        mat = mg.LineBasicMaterial(
            color=SAFE_BALL_COLOR, opacity=SAFE_BALL_OPACITY, transparent=True, depthWrite=False
        )
        geom = mg.PointsGeometry(np.ascontiguousarray(pos.T, dtype=np.float32))
        # Drawn first among the translucent things, so that the ghosts stay visible over it.
        self.vis[f"{_ROOT}/safe_balls"].set_object(Ordered(mg.LineSegments(geom, mat), -1))

    def _carried_poses(self) -> list[NDArray[np.float64]]:
        """World <- link transform of the carried object at each frame (held at the ride's
        ends before and after it)."""
        c = self.carried
        count = len(self.frames)
        clock = (np.arange(count) / self.fps if self.timed
                 else np.linspace(0.0, 1.0, count))  # fmt: skip
        # The configurations at the ride's ends exactly (not at the nearest frames).
        if self.timed:
            ends = self._trajectory.at(np.asarray(c.span, dtype=float))
        else:
            s = np.asarray(c.span, dtype=float) * self.cum[-1]
            ends = np.stack([np.interp(s, self.cum, self.waypoints[:, j])
                             for j in range(self.waypoints.shape[1])], axis=1)  # fmt: skip
        fid = self.robot.model.getFrameId(c.link)
        out = []
        for i in range(count):
            q = ends[0] if clock[i] < c.span[0] else ends[1] if clock[i] > c.span[1] else (
                self.frames[i])  # fmt: skip
            pin.forwardKinematics(self.robot.model, self.data, self.robot.configuration(q))
            out.append(pin.updateFramePlacement(self.robot.model, self.data, fid).homogeneous)
        return out

    def _draw_carried(self) -> list[NDArray[np.float64]]:
        """The carried object's shapes under one node moved by ``_carried_poses``."""
        poses = self._carried_poses()
        root = self.vis[f"{_ROOT}/carried"]
        for obs in self.carried.shapes:
            geom, half, offset = obstacle_geometry(obs, MARKER_RADIUS * self.reach)
            mat = mg.MeshPhongMaterial(color=rgba_to_hex(ATTACHED_COLOR)[0], opacity=1.0)
            node = root[safe_name(obs.name)]
            node.set_object(geom, mat)
            tf = np.eye(4)
            tf[:3, :3] = obs.rotation
            tf[:3, 3] = np.asarray(obs.position, dtype=float) + obs.rotation @ offset
            node.set_transform(tf)
            for pose in (poses[0], poses[-1]):
                corners = tf[:3, 3] + (BOX_SIGNS * half) @ obs.rotation.T
                self.points.append(corners @ pose[:3, :3].T + pose[:3, 3])
        root.set_transform(poses[0])
        return poses

    def _animate(self, parts: list[Part], carried: list[NDArray[np.float64]] | None) -> None:
        joints = sorted({p.joint for p in parts} - {0})
        anim = mc_animation.Animation(default_framerate=self.fps)
        for i, q in enumerate(self.frames):
            data = self._fk(q)
            with anim.at_frame(self.vis, i) as frame:
                for j in joints:
                    jname = safe_name(self.robot.model.names[j])
                    frame[f"{_ROOT}/robot/{jname}"].set_transform(data.oMi[j].homogeneous)
                if carried is not None:
                    frame[f"{_ROOT}/carried"].set_transform(carried[i])
        if joints:
            self.vis.set_animation(anim, play=True, repetitions=1)

    def _draw_grid(self) -> None:
        """A floor grid under the drawing, in place of meshcat's 20 m one.

        Its cell is a round length (1, 2 or 5 times a power of ten) of about a tenth of the
        drawing, and it lies a little below everything so that planar drawings do not z-fight
        with it. (meshcat's grid is hidden: its 20 m lines also cross the camera plane, which
        software WebGL, SwiftShader, fails to clip.)
        """
        pts = np.concatenate(self.points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-3 * self.reach))
        raw = span / 8
        power = 10.0 ** math.floor(math.log10(raw))
        cell = min((m * power for m in (1.0, 2.0, 5.0, 10.0)), key=lambda c: abs(c - raw))
        pad = 0.25 * span
        xs = np.arange(math.floor((lo[0] - pad) / cell), math.ceil((hi[0] + pad) / cell) + 1)
        ys = np.arange(math.floor((lo[1] - pad) / cell), math.ceil((hi[1] + pad) / cell) + 1)
        xs, ys = xs * cell, ys * cell
        z = min(0.0, float(lo[2])) - 0.005 * self.reach
        lines = [[(x, ys[0], z), (x, ys[-1], z)] for x in xs]
        lines += [[(xs[0], y, z), (xs[-1], y, z)] for y in ys]
        pos = np.asarray(lines, dtype=np.float32).reshape(-1, 3)
        mat = mg.LineBasicMaterial(color=GRID_COLOR)
        self.vis[f"{_ROOT}/grid"].set_object(mg.LineSegments(mg.PointsGeometry(pos.T), mat))
        self.vis["/Grid"].set_property("visible", False)

    def build(self) -> None:
        """Draw everything and record the animation (call once)."""
        self._draw_obstacles()
        parts = robot_parts(self.robot, self.geometry, MIN_LINK_RADIUS * self.reach)
        self._add_robot_extent(parts)
        budgets = self._budgets(parts, self.max_triangles)
        ghost_budgets = self._budgets(parts, max(100, self.max_triangles // 4))

        def ghost(color: int) -> Callable[[Part], mg.Material]:
            def material(_part: Part) -> mg.Material:
                return mg.MeshLambertMaterial(
                    color=color, opacity=GHOST_OPACITY, transparent=True, depthWrite=False
                )

            return material

        # The ghosts leave out the fixed base, which the robot itself draws at the same place.
        self._draw_robot(
            f"{_ROOT}/ghosts/start",
            parts,
            self.waypoints[0],
            ghost(START_COLOR),
            ghost_budgets,
            fixed=False,
        )
        self._draw_robot(
            f"{_ROOT}/ghosts/goal",
            parts,
            self.waypoints[-1],
            ghost(GOAL_COLOR),
            ghost_budgets,
            fixed=False,
        )
        self._draw_trace()
        if self.safe_balls:
            self._draw_safe_balls()
        self._draw_robot(
            f"{_ROOT}/robot",
            parts,
            self.waypoints[0],
            lambda p: mg.MeshPhongMaterial(color=p.color[0], opacity=p.color[1]),
            budgets,
        )
        carried = self._draw_carried() if self.carried is not None else None
        self._draw_grid()
        self._animate(parts, carried)

    def commands(self) -> list[bytes]:
        """The recorded meshcat commands, in order, each a msgpack blob."""
        return self.recorder.blobs

    def view(self) -> dict[str, Any]:
        """The default camera: the bounding box of everything drawn, and how to look at it."""
        pts = np.concatenate(self.points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        half = np.maximum((hi - lo) / 2, 0.05 * self.reach)
        planar = (hi[2] - lo[2]) <= 0.05 * max(hi[0] - lo[0], hi[1] - lo[1], 1e-9)
        corners = _outline(pts, centre + half * BOX_SIGNS)
        return {
            "mode": "top" if planar else "iso",
            "center": centre.tolist(),
            "half": half.tolist(),
            "corners": corners.tolist(),
            "azimuth": -40.0,
            "elevation": 30.0,
            "fov": 50.0,
            "margin": 1.06,
            "duration": self.duration,
        }


def _outline(points: NDArray[np.float64], fallback: NDArray[np.float64]) -> NDArray[np.float64]:
    """The vertices of the points' convex hull (at most 600), which is all a camera fit needs."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        idx = ConvexHull(points, qhull_options="QJ").vertices
    except (QhullError, ValueError):
        return fallback
    if idx.size > 600:
        idx = idx[np.linspace(0, idx.size - 1, 600).round().astype(int)]
    return np.concatenate([points[idx], fallback]) if idx.size < 8 else points[idx]


def _sphere_directions(count: int, dim: int) -> NDArray[np.float64]:
    if dim == 1:
        return np.array([[-1.0], [1.0]])
    if dim == 2:
        t = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
        return np.stack([np.cos(t), np.sin(t)], axis=1)
    u = np.random.default_rng(0).standard_normal((count, dim))
    return u / np.linalg.norm(u, axis=1, keepdims=True)
