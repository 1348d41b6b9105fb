"""The replay page: ``write_replay`` and the standalone, offline HTML file it writes.

``write_replay`` resolves and checks what to show (``resolve``), has ``builder`` record the scene
and animation as meshcat commands, and writes one HTML file holding meshcat's viewer script
inline, the commands (base64 msgpack, decoded synchronously by a small bootstrap script, so that the
scene is complete once the page's scripts have run), the camera view, and a legend with the plan's
certificate and verification verdict. The file is written atomically and needs no server or
network.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError, WosmanipError
from ..planner.result import PlanResult, strict_json, write_atomic
from ..robot import Robot
from ..scene import Scene
from .builder import Carried, ReplayBuilder
from .resolve import (
    check_options,
    check_output,
    check_waypoints,
    read_result,
    resolve_robot,
    resolve_scene,
)
from .style import GOAL_COLOR, OBSTACLE_COLOR, SAFE_BALL_COLOR, START_COLOR, TRACE_COLOR
from .viewer import VIEWER_JS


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
    carried: Carried | None = None,
) -> Path:
    """Write a standalone, offline HTML replay of a planned path.

    See the ``wosmanip.replay`` package docstring for what is drawn and for the metadata convention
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
        carried: an object that rides with a link for part of the path
            (``wosmanip.replay.builder.Carried``: a pick-and-place sequence), or None.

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

    builder = ReplayBuilder(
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
        carried=carried,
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


def write_pick_place_replay(result: Any, html_path: str | Path, **options: Any) -> Path:
    """One replay of a whole pick and place (``wosmanip.planning.pick_place``): the approach,
    the carry with the object riding on its link, and the retreat with the object left at its
    place; timed when the sequence is (``PickPlaceResult.trajectory``).

    Args:
        result: a ``PickPlaceResult`` whose three legs reached their goals.
        html_path: the HTML file to write.
        options: those of ``write_replay`` (``geometry``, ``fps``, ...), but not ``robot``,
            ``scene`` or ``carried``, which the result gives.

    Raises:
        InvalidInputError: a result whose legs did not all reach their goals, or what
            ``write_replay`` refuses.
    """
    import dataclasses

    if not result.success or any(not r.success for r in result.legs.values()):
        raise InvalidInputError(
            f"only a pick and place whose legs all reached their goals is replayed as one "
            f"({result.reason})",
            name="result",
            value=result.status,
        )
    legs = list(result.legs.values())  # in the order they ran
    seq = result.sequence()
    grasp, place = result.junctions()

    # Each leg keeps its own waypoints and safe radii (the carry's are those of the robot with
    # the object): a junction appears twice, joined by a segment of length 0, so the legs'
    # certificates hold in the whole path as they do in each.
    def joined(key: str) -> np.ndarray:
        arrays = [np.asarray(getattr(r, key), dtype=float) for r in legs]
        if key in ("waypoints", "safe_radii"):
            return np.concatenate(arrays)
        gap = np.zeros((1, *arrays[0].shape[1:]))  # the junction's segment
        return np.concatenate([part for a in arrays for part in (gap, a)][1:])

    keys = ("waypoints", "safe_radii", "gradients", "gradient_se", "direction_se")
    whole = dataclasses.replace(legs[0], goal=legs[-1].goal, trajectory=result.trajectory,
                                **{k: joined(k) for k in keys})  # fmt: skip
    if result.trajectory is not None:
        times = result.trajectory.waypoint_times
        span = (float(times[grasp]), float(times[place]))
    else:
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seq, axis=0), axis=1))])
        span = (float(cum[grasp] / cum[-1]), float(cum[place] / cum[-1]))
    held = result.held
    options.setdefault("title", f"wosmanip pick and place: {held.name}")
    return write_replay(whole, html_path, robot=result.problems["approach"].robot,
                        scene=result.problems["carry"].scene,
                        carried=Carried(shapes=held.shapes, link=held.link, span=span),
                        **options)  # fmt: skip


def replay_from_file(path_json: str | Path, html: str | Path, **options: Any) -> Path:
    """``write_replay`` on a path.json file; ``options`` are those of ``write_replay``."""
    return write_replay(Path(path_json), html, **options)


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
