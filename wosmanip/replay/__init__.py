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

Modules, imports flowing one way (style, viewer → resolve, geometry → builder → html):

- ``resolve``: reads the path.json, rebuilds its robot and scene (``wosmanip.plan_metadata``) and
  checks the waypoints, the options and the output path;
- ``geometry``: the robot's parts and the obstacles as meshcat geometry (primitives, meshes and
  their decimation, the trace tube);
- ``builder``: ``ReplayBuilder``, the frames, everything drawn, the animation and the camera view,
  recorded as meshcat commands;
- ``html``: ``write_replay``, the page that inlines meshcat's viewer and the commands;
- ``style`` (colours, opacities, display sizes) and ``viewer`` (the quiet meshcat import).
"""

from __future__ import annotations

from .html import replay_from_file, write_pick_place_replay, write_replay
from .resolve import GEOMETRY_KINDS

__all__ = ["GEOMETRY_KINDS", "replay_from_file", "write_pick_place_replay", "write_replay"]
