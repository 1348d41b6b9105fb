"""Offline HTML replays of a planned path: one standalone file, meshcat's viewer, no network.

``write_replay(result, "out/replay.html")`` writes a single HTML file that inlines meshcat's viewer
JavaScript (``meshcat/viewer/dist/main.min.js``) and every piece of geometry (meshes as inline
binary data), so it opens from ``file://`` in any WebGL browser with no server and makes no network
request. The scene is built with meshcat's own Python API (``meshcat.Visualizer``, geometry,
materials and ``meshcat.animation.Animation``), but recorded in-process instead of through
meshcat's ZMQ server: the commands are the same msgpack blobs that meshcat's
``Visualizer.static_html()`` embeds, only decoded synchronously (``atob``) rather than through
``fetch("data:...")``, so that the scene is complete when the page's scripts have run.

The replay shows

- the robot (its collision geometry by default, or its visual geometry), animated along the path:
  one ``Animation`` holds the whole path (meshcat 0.3.2 keeps only the last animation set); each
  mesh is sent once and only the joint frames are animated, so the file size does not grow with
  the number of frames;
- the scene's obstacles (a point obstacle, i.e. a sphere of radius 0, is drawn as a small red
  marker);
- the end-effector trace: a thin tube through the end-effector positions of the path, densified by
  linear interpolation in joint space;
- the start (green) and goal (purple) configurations as semi-transparent ghosts;
- optionally (``safe_balls=True``) the safe balls in task space, as in the paper's Fig. 4: for a
  waypoint q with safe radius r, the arm's links (the segments between consecutive joint origins
  and the end-effector) at ``safe_ball_samples`` configurations q + r·u, u on the unit sphere
  (u = (cos t, sin t) for a 2-joint arm, a fixed pseudo-random set of directions otherwise), drawn
  as a light translucent set of lines;
- a floor grid sized to the drawing (meshcat's own 20 m grid is hidden);
- meshcat's animation player (Animations folder of the control panel, open on load: play, pause,
  reset, a time scrubber and the playback speed), and a small legend.

A timed path (``PlanResult.trajectory``, from ``wosmanip time`` or ``plan --timing``) plays in
real time: frame k shows the trajectory at k/fps seconds, so the replay lasts the trajectory's
duration (rounded up to whole frames) and slows down where the robot does. An untimed path plays
at a constant joint-space speed.

The default camera looks at the bounding box of everything drawn and is just far enough for all of
it to fit left of the control panel: straight down onto the plane for a planar robot (all of it
within a thin z slab, e.g. the RR arm), a 3/4 view from the front right and above otherwise (e.g.
Panda's table-top). The mouse orbits, pans and zooms as usual in meshcat. Opening the file with
``#t=<seconds>`` appended to the URL pauses the replay at that time (useful for screenshots);
otherwise it plays once on load.

Input convention (``PlanResult.metadata``, as written by the planner front ends):

- ``metadata["robot"]``: robot name ("rr", "panda", "xarm7") or a path to a URDF file;
- ``metadata["scene"]``: path of a scene YAML file, or absent (no obstacles);
- ``metadata.get("distance")``: the distance backend's name (shown in the legend only).

Relative paths are tried as given (current directory), then next to the path.json file, then in
the repository's ``robots/`` folder. The ``robot=`` and ``scene=`` arguments override the metadata.

Display-only conventions: a link whose collision primitive has radius 0 (the RR arm's segments) is
drawn with a small radius (1.25 % of the arm's reach) so that it is visible; meshes are decimated
by vertex clustering (and then shaded per face) when the robot has more than ``max_triangles``
triangles (the ghosts get a quarter of that budget each): Panda's visual meshes (~140k triangles)
are, its collision meshes (~2.5k) are not. Neither changes what was planned.
"""

from __future__ import annotations

import base64
import html
import itertools
import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import umsgpack
from numpy.typing import NDArray

from ..errors import InvalidInputError, WosmanipError
from ..planner.result import PlanResult, strict_json, write_atomic
from ..robot import Robot
from ..scene import Scene
from ..trajectory.core import Trajectory
from .geometry import (
    BOX_SIGNS,
    Ordered,
    Part,
    mesh,
    obstacle_geometry,
    robot_parts,
    safe_name,
    tube,
)
from .resolve import (
    GEOMETRY_KINDS,
    check_options,
    check_output,
    check_waypoints,
    read_result,
    resolve_robot,
    resolve_scene,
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
from .viewer import VIEWER_JS, mc_animation, meshcat, mg

__all__ = ["GEOMETRY_KINDS", "replay_from_file", "write_replay"]


_TRACE_POINTS = 500  # about this many interpolated points on the trace, plus the waypoints
_MAX_SAFE_BALLS = 40  # at most this many waypoints get a safe ball drawn (evenly spread)
_DEFAULT_SPEED = 0.75  # [rad/s] joint-space speed of the default duration
_ROOT = "wosmanip"  # meshcat path under /meshcat of everything drawn


# ------------------------------------------------------------------------------ public API
def write_replay(
    result_or_path: PlanResult | str | Path,
    html_path: str | Path,
    *,
    geometry: str = "collision",
    safe_balls: bool = False,
    fps: float = 30.0,
    duration: float | None = None,
    robot: Robot | str | Path | None = None,
    scene: Scene | str | Path | None = None,
    safe_ball_samples: int = 200,
    max_triangles: int = 60_000,
    title: str | None = None,
    verification: str | None = None,
) -> Path:
    """Write a standalone, offline HTML replay of a planned path.

    See the module docstring for what is drawn and for the metadata convention
    (``metadata["robot"]``, ``metadata["scene"]``, ``metadata.get("distance")``).

    Args:
        result_or_path: a ``PlanResult``, or the path of a path.json written by
            ``PlanResult.to_json``.
        html_path: the HTML file to write (parent folders are created).
        geometry: "collision" (default) or "visual": which geometry of the robot to draw.
        safe_balls: also draw the safe balls in task space (the arm swept over each ball's
            boundary).
        fps: key frames per second of the animation (> 0).
        duration: playback time of the whole path [s] (> 0, rounded to whole frames); None:
            the trajectory's duration for a timed path (real time), else path length /
            0.75 rad/s clipped to [2, 20] s.
        robot: the robot (a ``Robot``, a name or a URDF path); None: ``metadata["robot"]``.
        scene: the obstacles (a ``Scene`` or a YAML path); None: ``metadata["scene"]``, if any.
        safe_ball_samples: configurations per safe ball (>= 3).
        max_triangles: triangle budget of the robot's meshes (decimated beyond it, for display).
        title: page title; None: built from the robot, scene and status.
        verification: the verdict of ``wosmanip.verify.verify_path`` in one line
            (``VerifyReport.summary()``), shown in the legend; None: "not verified".

    Returns:
        The path written.

    Raises:
        InvalidInputError: missing or corrupt path.json, unknown robot or scene, a path whose joint
            count does not match the robot's planning joints, non-finite waypoints, a bad option,
            or an output path that cannot be written.
    """
    result, source_dir = read_result(result_or_path)
    out = check_output(html_path)
    check_options(geometry, fps, duration, safe_ball_samples, max_triangles)

    metadata = result.metadata if isinstance(result.metadata, Mapping) else {}
    rob = resolve_robot(robot, metadata, source_dir, visual=geometry == "visual")
    scn = resolve_scene(scene, metadata, source_dir)
    waypoints = check_waypoints(result, rob)

    builder = _ReplayBuilder(
        rob,
        scn,
        waypoints,
        np.asarray(result.safe_radii, dtype=float),
        geometry=geometry,
        fps=float(fps),
        duration=duration,
        safe_balls=safe_balls,
        safe_ball_samples=int(safe_ball_samples),
        max_triangles=int(max_triangles),
        trajectory=result.trajectory if duration is None else None,
    )
    builder.build()
    info = _info_lines(result, rob, scn, metadata, geometry, builder.duration, builder.timed)
    info.append(f"certified: {result.certified}" + ("" if result.lower_bound else
                " (approximate distance, not certified)"))  # fmt: skip
    info.append(verification or "not verified (wosmanip verify checks the path)")
    if title is None:
        title = f"wosmanip replay: {rob.name}" + (f" in {scn.name}" if scn.obstacles else "")
    page = _render_html(builder.commands(), builder.view(), title, info, safe_balls)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(out, page)
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write replay {str(out)!r}: {exc.strerror or exc}",
            name="html_path",
            value=str(out),
        ) from exc
    return out


def replay_from_file(path_json: str | Path, html: str | Path, **options: Any) -> Path:
    """``write_replay`` on a path.json file; ``options`` are those of ``write_replay``."""
    return write_replay(Path(path_json), html, **options)


# ------------------------------------------------------------------------ meshcat recording
class _Recorder:
    """A meshcat "window" that keeps the commands, in order, instead of sending them to a server.

    ``meshcat.Visualizer(window=_Recorder())`` then builds the scene with meshcat's own API.
    """

    def __init__(self) -> None:
        self.blobs: list[bytes] = []

    def send(self, command: Any) -> None:
        self.blobs.append(umsgpack.packb(command.lower()))


# ---------------------------------------------------------------------------- the builder
class _ReplayBuilder:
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
    ) -> None:
        self.robot = robot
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

    def _animate(self, parts: list[Part]) -> None:
        joints = sorted({p.joint for p in parts} - {0})
        anim = mc_animation.Animation(default_framerate=self.fps)
        for i, q in enumerate(self.frames):
            data = self._fk(q)
            with anim.at_frame(self.vis, i) as frame:
                for j in joints:
                    jname = safe_name(self.robot.model.names[j])
                    frame[f"{_ROOT}/robot/{jname}"].set_transform(data.oMi[j].homogeneous)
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
        self._draw_grid()
        self._animate(parts)

    def commands(self) -> list[bytes]:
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


# ------------------------------------------------------------------------------ the page
def _info_lines(
    result: PlanResult,
    robot: Robot,
    scene: Scene,
    metadata: Mapping[str, Any],
    geometry: str,
    duration: float,
    timed: bool = False,
) -> list[str]:
    k = int(np.asarray(result.waypoints).shape[0])
    lines = [
        f"robot {robot.name} ({robot.dim} joints, {geometry} geometry)",
        f"scene {scene.name} ({len(scene.obstacles)} obstacles)",
        f"status {result.status}, {k} waypoints, length {result.length:.3g} rad, {duration:.3g} s",
    ]
    if result.trajectory is not None:
        traj = result.trajectory
        how = "played in real time" if timed else "played at the requested duration"
        lines.append(f"timed ({traj.method}): {traj.duration:.3g} s, {how}")
    if metadata.get("distance") is not None:
        lines.append(f"distance backend {metadata['distance']}")
    return lines


_LEGEND = (
    ("start", START_COLOR),
    ("goal", GOAL_COLOR),
    ("trace", TRACE_COLOR),
    ("obstacles", OBSTACLE_COLOR),
)

_BOOTSTRAP = r"""
(function () {
  "use strict";
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var blobs = JSON.parse(document.getElementById("wosmanip-commands").textContent);
  for (var i = 0; i < blobs.length; i++) {
    var s = atob(blobs[i]), b = new Uint8Array(s.length);
    for (var j = 0; j < s.length; j++) b[j] = s.charCodeAt(j);
    viewer.handle_command_bytearray(b);
  }
  var view = JSON.parse(document.getElementById("wosmanip-view").textContent);
  // meshcat's world is z-up; three.js (camera, orbit target) is y-up: (x, y, z) -> (x, z, -y).
  function three(p) { return [p[0], p[2], -p[1]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function unit(a) { var n = Math.sqrt(dot(a, a)); return [a[0] / n, a[1] / n, a[2] / n]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  // Look at the box centre from the view direction, from just far enough that its 8 corners
  // fit the window (times a margin): top-down for a planar drawing, else a 3/4 view.
  // The open control panel covers the top right: fit left of it, then pan to centre there.
  function fitCamera() {
    var cam = viewer.camera, c = view.center, dir, d = 0;
    var w = Math.max(window.innerWidth, 1), h = Math.max(window.innerHeight, 1);
    var gui = viewer.gui.domElement, panel = viewer.gui.closed ? 0 : gui.offsetWidth;
    if (panel > 0.35 * w) panel = 0;
    var tv = Math.tan(view.fov * Math.PI / 360), th = tv * (w - panel) / h;
    if (view.mode === "top") {
      dir = unit([0, -0.01, 1]);
    } else {
      var az = view.azimuth * Math.PI / 180, el = view.elevation * Math.PI / 180;
      dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
    }
    var right = unit(cross([0, 0, 1], dir)), up = cross(dir, right);
    view.corners.forEach(function (q) {
      var o = [q[0] - c[0], q[1] - c[1], q[2] - c[2]];
      var need = Math.max(Math.abs(dot(o, right)) / th, Math.abs(dot(o, up)) / tv);
      d = Math.max(d, dot(o, dir) + view.margin * need);
    });
    var s = panel * d * tv / h;  // half the panel's width, in world units at the target
    c = [c[0] + s * right[0], c[1] + s * right[1], c[2] + s * right[2]];
    var p = three([c[0] + d * dir[0], c[1] + d * dir[1], c[2] + d * dir[2]]), t = three(c);
    cam.fov = view.fov;
    cam.near = d / 1000;
    cam.far = d * 100;
    cam.position.set(p[0], p[1], p[2]);
    cam.updateProjectionMatrix();
    viewer.controls.target.set(t[0], t[1], t[2]);
    viewer.controls.update();
    viewer.set_dirty();
  }
  // Show the control panel with the animation player (play, pause, reset, time scrubber).
  viewer.gui.open();
  if (viewer.gui.__folders && viewer.gui.__folders.Scene) viewer.gui.__folders.Scene.close();
  fitCamera();
  var a = viewer.animator, m = /(?:^#|&)t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (m && a.actions.length) {
    var t = Math.max(0, Math.min(parseFloat(m[1]) || 0, a.duration));
    a.play();
    a.pause();
    a.seek(t);
    a.display_progress(t);
  }
  window.wosmanipReplay = {ready: true, duration: view.duration, fitCamera: fitCamera};
})();
"""

_STYLE = """
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#wosmanip-info { position: fixed; left: 8px; bottom: 8px; padding: 6px 9px; max-width: 60vw;
  font: 12px/1.35 sans-serif; color: #f4f4f4; background: rgba(20, 20, 30, 0.55);
  border-radius: 4px; pointer-events: none; }
#wosmanip-info b { font-weight: 600; }
#wosmanip-info .sw { display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 8px;
  border-radius: 2px; vertical-align: -1px; }
"""


def _render_html(
    blobs: list[bytes], view: dict[str, Any], title: str, info: list[str], safe_balls: bool
) -> str:
    try:
        js = VIEWER_JS.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - a broken meshcat install
        raise WosmanipError(
            f"cannot read meshcat's viewer script {str(VIEWER_JS)!r}: {exc.strerror or exc}"
        ) from exc
    bad = [t for t in ("</script", "<!--", "<script") if t in js.lower()]
    if bad:  # pragma: no cover - would end (or confuse) the inline script element
        raise WosmanipError(
            f"meshcat's viewer script {str(VIEWER_JS)!r} contains {bad[0]!r}; it cannot be inlined"
        )
    commands = json.dumps([base64.b64encode(b).decode("ascii") for b in blobs])
    view_json = json.dumps(strict_json(view), allow_nan=False)  # strict: no NaN or Infinity
    legend = list(_LEGEND) + ([("safe balls", SAFE_BALL_COLOR)] if safe_balls else [])
    swatches = "".join(
        f'<span class="sw" style="background:#{c:06x}"></span>{html.escape(n)}' for n, c in legend
    )
    body = "<br>".join(html.escape(line) for line in info)
    return (
        '<!DOCTYPE html>\n<html>\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        '<div id="meshcat-pane"></div>\n'
        f'<div id="wosmanip-info"><b>{html.escape(title)}</b><br>{body}<br>{swatches}</div>\n'
        f"<script>\n{js}\n</script>\n"
        f'<script id="wosmanip-commands" type="application/json">{commands}</script>\n'
        f'<script id="wosmanip-view" type="application/json">{view_json}</script>\n'
        f"<script>{_BOOTSTRAP}</script>\n</body>\n</html>\n"
    )
