"""Offline HTML replays (wosmanip.replay), checked without a browser.

The replay's scene is read back from the HTML itself: the inline commands are meshcat's msgpack
blobs, so the tests decode them and check what the viewer will be told to draw.
"""

from __future__ import annotations

import ast
import base64
import importlib
import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from tests.helpers import make_result
from wosmanip.errors import InvalidInputError
from wosmanip.replay import replay_from_file, write_replay
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import Obstacle, Scene

RR_SCENE = ROBOTS_DIR / "rr_scene.yaml"
RR_START, RR_GOAL = np.array([-0.6, 1.4]), np.array([2.2, 0.9])
PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = PANDA_START + np.array([1.2, 0.5, 0.3, 0.6, 0.2, -0.4, 0.5])
# meshcat's viewer bundle, located without importing meshcat (its import warns, see
# wosmanip/replay/viewer.py).
VIEWER_JS = Path(importlib.util.find_spec("meshcat").origin).parent / "viewer/dist/main.min.js"


def table_scene() -> Scene:
    return Scene(
        (
            Obstacle("table", "box", (0.55, 0.0, -0.03), half_extents=(0.45, 0.6, 0.03)),
            Obstacle("ball", "sphere", (0.5, 0.15, 0.2), radius=0.08),
        ),
        name="table_top",
    )


def commands(html_text: str) -> list[dict]:
    """The meshcat commands embedded in a replay, decoded."""
    m = re.search(
        r'<script id="wosmanip-commands" type="application/json">(.*?)</script>', html_text, re.S
    )
    assert m, "the replay has no inline command block"
    return [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(m.group(1))]


def view(html_text: str) -> dict:
    m = re.search(
        r'<script id="wosmanip-view" type="application/json">(.*?)</script>', html_text, re.S
    )
    assert m
    return json.loads(m.group(1))


def by_path(cmds: list[dict], kind: str) -> dict[str, dict]:
    return {c["path"]: c for c in cmds if c["type"] == kind}


def buffer(attr: dict) -> np.ndarray:
    """A packed meshcat typed array (msgpack Ext) as a numpy array of shape (count, itemSize)."""
    dtypes = {0x14: np.uint16, 0x16: np.uint32, 0x17: np.float32}
    ext = attr["array"]
    return np.frombuffer(ext.data, dtype=dtypes[ext.type]).reshape(-1, attr["itemSize"])


@pytest.fixture(scope="module")
def rr():
    return load_robot("rr")


@pytest.fixture(scope="module")
def rr_result():
    return make_result(
        RR_START, RR_GOAL, 25, {"robot": "rr", "scene": str(RR_SCENE), "distance": "coal"}
    )


@pytest.fixture(scope="module")
def rr_html(tmp_path_factory, rr_result):
    path = write_replay(
        rr_result, tmp_path_factory.mktemp("rr") / "rr.html", safe_balls=True, safe_ball_samples=120
    )
    return path, path.read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def panda_html(tmp_path_factory, panda):
    result = make_result(PANDA_START, PANDA_GOAL, 12, {"robot": "panda"})
    path = write_replay(
        result, tmp_path_factory.mktemp("panda") / "panda.html", robot=panda, scene=table_scene()
    )
    return path, path.read_text(encoding="utf-8")


# ------------------------------------------------------------------------- self-contained
_EXTERNAL = re.compile(
    r"<(script|link|img|iframe|source|video|audio)\b[^>]*?\b(src|href)\s*=\s*"
    r"[\"']?\s*(https?:|//)",
    re.I,
)


@pytest.mark.parametrize("which", ["rr_html", "panda_html"])
def test_replay_is_a_standalone_html_file_with_no_external_reference(which, request):
    """The file must inline the viewer and all data: no tag may load anything over the network."""
    path, text = request.getfixturevalue(which)
    assert path.is_file() and text.startswith("<!DOCTYPE html>")
    assert _EXTERNAL.search(text) is None
    assert not re.search(r"<(script|img|iframe)\b[^>]*\bsrc\s*=", text, re.I), (
        "everything must be inline: no src= at all"
    )
    assert not re.search(r"<link\b", text, re.I)
    # The only absolute URLs are XML namespace names inside three.js (never fetched).
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", text))
    assert all(u.startswith("http://www.w3.org/") for u in urls), sorted(urls)
    # meshcat's viewer script is inlined verbatim, and no websocket connection is attempted.
    assert VIEWER_JS.read_text(encoding="utf-8")[:2000] in text
    assert "viewer.connect(" not in text


def test_rr_replay_is_small(rr_html):
    size = rr_html[0].stat().st_size
    assert VIEWER_JS.stat().st_size < size < 2_000_000, f"RR replay is {size} bytes"


def test_panda_replay_with_collision_meshes_is_under_5_mb(panda_html):
    size = panda_html[0].stat().st_size
    assert size < 5_000_000, f"Panda replay is {size} bytes"


def test_panda_replay_with_visual_meshes_is_under_5_mb(tmp_path, panda):
    """Panda's visual meshes (~140k triangles) are decimated to the triangle budget."""
    result = make_result(PANDA_START, PANDA_GOAL, 6, {"robot": "panda"})
    path = write_replay(result, tmp_path / "visual.html", geometry="visual")
    size = path.stat().st_size
    assert size < 5_000_000, f"Panda visual replay is {size} bytes"
    meshes = [
        c
        for c in commands(path.read_text(encoding="utf-8"))
        if c["type"] == "set_object" and "/wosmanip/robot/" in c["path"]
    ]
    tris = sum(
        buffer(g["data"]["index"]).size // 3
        for c in meshes
        for g in c["object"]["geometries"]
        if g["type"] == "BufferGeometry"
    )
    assert 20_000 < tris <= 60_000


# ---------------------------------------------------------------------------- the content
def test_rr_replay_draws_robot_ghosts_obstacle_trace_and_safe_balls(rr_html):
    cmds = commands(rr_html[1])
    objects = by_path(cmds, "set_object")
    root = "/meshcat/wosmanip"
    for part in ("joint1/link1_0", "joint2/link2_0"):
        for copy in ("robot", "ghosts/start", "ghosts/goal"):
            assert f"{root}/{copy}/{part}" in objects, f"{copy}/{part} is not drawn"
    assert f"{root}/obstacles/point" in objects
    assert f"{root}/trace" in objects
    assert f"{root}/safe_balls" in objects
    # The ghosts are translucent, the robot is not.
    ghost = objects[f"{root}/ghosts/goal/joint2/link2_0"]["object"]["materials"][0]
    robot = objects[f"{root}/robot/joint2/link2_0"]["object"]["materials"][0]
    assert ghost["transparent"] and ghost["opacity"] < 1
    assert robot["opacity"] == 1
    # The radius-0 collision segments get a visible display radius.
    geom = objects[f"{root}/robot/joint1/link1_0"]["object"]["geometries"][0]
    assert geom["type"] == "CylinderGeometry" and geom["radiusTop"] > 0.005
    assert geom["height"] == pytest.approx(1.0)


def test_point_obstacle_is_a_small_marker_at_its_position(rr_html):
    cmds = commands(rr_html[1])
    obj = by_path(cmds, "set_object")["/meshcat/wosmanip/obstacles/point"]["object"]
    geom = obj["geometries"][0]
    assert geom["type"] == "SphereGeometry" and 0.01 < geom["radius"] < 0.1
    tf = np.array(by_path(cmds, "set_transform")["/meshcat/wosmanip/obstacles/point"]["matrix"])
    np.testing.assert_allclose(tf.reshape(4, 4).T[:3, 3], [0.0, 1.3, 0.0])


def test_one_animation_holds_the_whole_path_and_ends_at_start_and_goal(rr_html, rr):
    cmds = commands(rr_html[1])
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1, "meshcat keeps only the last animation: there must be exactly one"
    assert cmds[-1]["type"] == "set_animation"
    clips = {a["path"]: a["clip"] for a in anims[0]["animations"]}
    assert set(clips) == {"/meshcat/wosmanip/robot/joint1", "/meshcat/wosmanip/robot/joint2"}
    track = {t["name"]: t for t in clips["/meshcat/wosmanip/robot/joint2"]["tracks"]}
    keys = track[".position"]["keys"]
    assert len(keys) > 30
    for key, q in ((keys[0], RR_START), (keys[-1], RR_GOAL)):
        elbow = rr.forward(q).oMi[2].translation
        np.testing.assert_allclose(key["value"], elbow, atol=1e-9)
    times = [k["time"] for k in keys]
    assert times == sorted(times)


def test_meshes_are_sent_once_whatever_the_frame_rate(rr_result, tmp_path):
    """Only transforms are animated: more frames must not add objects, only animation keys."""
    slow = commands(write_replay(rr_result, tmp_path / "a.html", fps=10).read_text())
    fast = commands(write_replay(rr_result, tmp_path / "b.html", fps=60).read_text())
    assert len(by_path(slow, "set_object")) == len(by_path(fast, "set_object"))
    assert len(slow) == len(fast)

    def n_keys(cmds):
        anim = next(c for c in cmds if c["type"] == "set_animation")
        return sum(len(t["keys"]) for a in anim["animations"] for t in a["clip"]["tracks"])

    assert n_keys(fast) > 4 * n_keys(slow)


def test_trace_passes_through_the_end_effector_at_every_waypoint(rr_html, rr_result, rr):
    cmds = commands(rr_html[1])
    geom = by_path(cmds, "set_object")["/meshcat/wosmanip/trace"]["object"]["geometries"][0]
    verts = buffer(geom["data"]["attributes"]["position"]).astype(float)
    tips = rr.frame_positions(rr_result.waypoints, "tip")
    gap = np.min(np.linalg.norm(verts[None, :, :] - tips[:, None, :], axis=2), axis=1)
    radius = np.max(np.linalg.norm(verts - verts.mean(axis=0), axis=1))  # bound, not the radius
    assert np.all(gap < 0.03), f"trace misses waypoint tips by {gap.max():.3g} m ({radius=:.3g})"
    # Densified: many more points than waypoints.
    assert verts.shape[0] > 20 * tips.shape[0]


def test_rr_safe_balls_are_the_arm_swept_over_each_ball_boundary(rr_html, rr_result, rr):
    """Lines from the joint origins to the elbow and the tip at q + r(cos t, sin t)."""
    cmds = commands(rr_html[1])
    obj = by_path(cmds, "set_object")["/meshcat/wosmanip/safe_balls"]["object"]
    assert obj["object"]["type"] == "LineSegments"
    mat = obj["materials"][0]
    assert mat["transparent"] and mat["opacity"] < 0.5
    pts = buffer(obj["geometries"][0]["data"]["attributes"]["position"]).astype(float)
    n_balls, samples = rr_result.waypoints.shape[0], 120
    assert pts.shape[0] == n_balls * samples * 2 * 2  # 2 links, 2 end points each
    q = rr_result.waypoints[7] + 0.2 * np.array([np.cos(0.0), np.sin(0.0)])
    tip = rr.frame_positions(q, "tip")
    assert np.min(np.linalg.norm(pts - tip, axis=1)) < 1e-5
    assert np.max(np.linalg.norm(pts, axis=1)) <= 2.0 + 1e-5  # within the arm's reach


def test_default_cameras_top_down_for_rr_and_three_quarter_for_panda(rr_html, panda_html):
    rr_view, panda_view = view(rr_html[1]), view(panda_html[1])
    assert rr_view["mode"] == "top"
    # The bounding box contains the point obstacle.
    lo = np.subtract(rr_view["center"], rr_view["half"])
    hi = np.add(rr_view["center"], rr_view["half"])
    assert np.all(lo[:2] <= [0.0, 1.3]) and np.all(hi[:2] >= [0.0, 1.3])
    assert panda_view["mode"] == "iso"
    assert 0 < panda_view["elevation"] < 90


def test_panda_replay_draws_the_table_top_and_all_links(panda_html, panda):
    objects = by_path(commands(panda_html[1]), "set_object")
    robot = [p for p in objects if p.startswith("/meshcat/wosmanip/robot/")]
    assert len(robot) == len(panda.collision_model.geometryObjects)
    assert {"/meshcat/wosmanip/obstacles/table", "/meshcat/wosmanip/obstacles/ball"} <= set(objects)
    box = objects["/meshcat/wosmanip/obstacles/table"]["object"]["geometries"][0]
    assert (box["width"], box["height"], box["depth"]) == pytest.approx((0.9, 1.2, 0.06))


def test_visual_geometry_of_the_rr_arm(rr_result, tmp_path):
    text = write_replay(rr_result, tmp_path / "v.html", geometry="visual").read_text()
    objects = by_path(commands(text), "set_object")
    assert "/meshcat/wosmanip/robot/universe/base_link_0" in objects
    # The fixed base is drawn once: the ghosts leave it out.
    assert not any(p.startswith("/meshcat/wosmanip/ghosts/") and "/universe/" in p for p in objects)


def test_library_prints_nothing(rr_result, tmp_path, capfd):
    write_replay(rr_result, tmp_path / "quiet.html", safe_balls=True)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# --------------------------------------------------------------------------- from a file
def test_replay_from_a_hand_written_path_json(tmp_path):
    """A minimal path.json; the scene path is resolved next to the JSON or in robots/."""
    doc = {
        "status": "reached",
        "reason": "hand-written",
        "start": [0.3, 0.4],
        "goal": [[1.6, 0.6]],
        "goal_index": 0,
        "waypoints": [[0.3, 0.4], [1.0, 0.5], [1.6, 0.6]],
        "safe_radii": [0.2, 0.2, 0.2],
        "gradients": [[0, 0], [0, 0]],
        "gradient_se": [[0, 0], [0, 0]],
        "direction_se": [0, 0],
        "timings": {},
        "n_walks": 0,
        "n_distance_queries": 0,
        "settings": {},
        "metadata": {"robot": "rr", "scene": "rr_scene.yaml"},
    }
    src = tmp_path / "path.json"
    src.write_text(json.dumps(doc))
    out = replay_from_file(src, tmp_path / "sub" / "dir" / "replay.html", safe_balls=True)
    assert out == tmp_path / "sub" / "dir" / "replay.html" and out.is_file()
    assert "/meshcat/wosmanip/obstacles/point" in by_path(commands(out.read_text()), "set_object")
    # write_replay takes the path directly too.
    assert write_replay(src, tmp_path / "again.html").is_file()


def test_a_path_without_scene_draws_no_obstacles(tmp_path):
    result = make_result(RR_START, RR_GOAL, 5, {"robot": "rr"})
    objects = by_path(commands(write_replay(result, tmp_path / "x.html").read_text()), "set_object")
    assert not any("/obstacles/" in p for p in objects)


# ------------------------------------------------------------------------------ bad input
def _one_line_error(excinfo) -> str:
    msg = str(excinfo.value)
    assert "\n" not in msg, f"error message is not one line: {msg!r}"
    return msg


def test_missing_path_json(tmp_path):
    with pytest.raises(InvalidInputError) as exc:
        replay_from_file(tmp_path / "nope.json", tmp_path / "r.html")
    assert "cannot read" in _one_line_error(exc)


def test_corrupt_path_json(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"status": "reached", "waypoints": [[0, 0]')
    with pytest.raises(InvalidInputError) as exc:
        replay_from_file(bad, tmp_path / "r.html")
    assert "not valid JSON" in _one_line_error(exc)
    bad.write_text('{"status": "reached"}')
    with pytest.raises(InvalidInputError) as exc:
        replay_from_file(bad, tmp_path / "r.html")
    assert "not a wosmanip path" in _one_line_error(exc)


def test_joint_count_mismatch(tmp_path, panda):
    result = make_result(RR_START, RR_GOAL, 4, {"robot": "panda"})
    with pytest.raises(InvalidInputError) as exc:
        write_replay(result, tmp_path / "r.html", robot=panda)
    assert _one_line_error(exc) == "path has 2 joints, robot panda plans 7"
    assert not (tmp_path / "r.html").exists()


def test_output_that_cannot_be_written(tmp_path, rr_result):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(InvalidInputError) as exc:
        write_replay(rr_result, blocker / "replay.html")
    assert "cannot write replay" in _one_line_error(exc)
    with pytest.raises(InvalidInputError) as exc:
        write_replay(rr_result, tmp_path)  # a directory
    assert "cannot write replay" in _one_line_error(exc)


def test_a_single_waypoint_path(tmp_path):
    result = make_result(RR_START, RR_START, 1, {"robot": "rr"})
    cmds = commands(write_replay(result, tmp_path / "one.html", safe_balls=True).read_text())
    assert sum(c["type"] == "set_animation" for c in cmds) == 1


def test_a_failed_replay_creates_no_folder(tmp_path, panda):
    result = make_result(RR_START, RR_GOAL, 4, {"robot": "panda"})
    with pytest.raises(InvalidInputError):
        write_replay(result, tmp_path / "new" / "r.html", robot=panda)
    assert not (tmp_path / "new").exists()


def test_missing_robot_metadata_and_bad_options(tmp_path):
    result = make_result(RR_START, RR_GOAL, 3, {})
    with pytest.raises(InvalidInputError) as exc:
        write_replay(result, tmp_path / "r.html")
    assert "metadata['robot']" in _one_line_error(exc)
    ok = make_result(RR_START, RR_GOAL, 3, {"robot": "rr"})
    with pytest.raises(InvalidInputError, match="geometry must be one of"):
        write_replay(ok, tmp_path / "r.html", geometry="wireframe")
    with pytest.raises(InvalidInputError, match="fps must be"):
        write_replay(ok, tmp_path / "r.html", fps=0)
    with pytest.raises(InvalidInputError, match="unknown robot"):
        write_replay(make_result(RR_START, RR_GOAL, 3, {"robot": "r2d2"}), tmp_path / "r.html")
    with pytest.raises(InvalidInputError, match="cannot read scene file"):
        write_replay(
            make_result(RR_START, RR_GOAL, 3, {"robot": "rr", "scene": "nope.yaml"}),
            tmp_path / "r.html",
        )


def test_non_finite_waypoints(tmp_path):
    result = make_result(RR_START, RR_GOAL, 3, {"robot": "rr"})
    result.waypoints[1, 0] = np.nan
    with pytest.raises(InvalidInputError) as exc:
        write_replay(result, tmp_path / "r.html")
    assert _one_line_error(exc) == "path has non-finite waypoints"


def test_halfspace_and_mesh_obstacles_are_drawn_as_finite_geometry(tmp_path, rr_result):
    """An unbounded plane and a mesh file must not break drawing or the camera framing."""
    cube = tmp_path / "cube.obj"
    cube.write_text(
        "\n".join(
            [f"v {x} {y} {z}" for x in (0, 0.2) for y in (0, 0.2) for z in (0, 0.2)]
            + [
                "f 1 2 4",
                "f 1 4 3",
                "f 5 7 8",
                "f 5 8 6",
                "f 1 5 6",
                "f 1 6 2",
                "f 3 4 8",
                "f 3 8 7",
                "f 1 3 7",
                "f 1 7 5",
                "f 2 6 8",
                "f 2 8 4",
            ]
        )
        + "\n"
    )
    scene = Scene(
        (
            Obstacle("floor", "halfspace", normal=(0.0, 0.0, 1.0), offset=-0.5),
            Obstacle("cube", "mesh", (0.5, 1.0, 0.0), file=str(cube)),
        ),
        name="plane_and_mesh",
    )
    path = write_replay(rr_result, tmp_path / "r.html", scene=scene)
    cmds = commands(path.read_text(encoding="utf-8"))
    cam = view(path.read_text(encoding="utf-8"))
    text = json.dumps(cam)
    assert "Infinity" not in text and "NaN" not in text and "e+30" not in text
    names = " ".join(by_path(cmds, "set_object"))
    assert "floor" in names and "cube" in names


def test_a_timed_path_plays_in_real_time(tmp_path, rr_result, rr):
    """Frame k shows the trajectory at k/fps: slow at the ends of a rest-to-rest motion, and
    the whole replay lasts the trajectory's duration (to a frame)."""
    import dataclasses
    import math

    from wosmanip.trajectory.timing import time_waypoints

    traj = time_waypoints(rr_result.waypoints, [2.0, 2.0], [2.0, 2.0], joint_names=("j1", "j2"))
    timed = dataclasses.replace(rr_result, trajectory=traj)
    text = write_replay(timed, tmp_path / "timed.html", fps=30).read_text(encoding="utf-8")
    assert view(text)["duration"] == pytest.approx(math.ceil(traj.duration * 30) / 30)
    anim = next(c for c in commands(text) if c["type"] == "set_animation")
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    track = {t["name"]: t for t in clips["/meshcat/wosmanip/robot/joint2"]["tracks"]}
    keys = track[".position"]["keys"]
    assert len(keys) == math.ceil(traj.duration * 30) + 1
    for k in (0, len(keys) // 5, len(keys) // 2, len(keys) - 1):
        elbow = rr.forward(traj.at(k / 30)).oMi[2].translation
        np.testing.assert_allclose(keys[k]["value"], elbow, atol=1e-9)
    # A fifth of the time covers less than a fifth of the way (it is still accelerating).
    s = np.linalg.norm(traj.at(traj.duration / 5) - RR_START)
    assert s < 0.2 * np.linalg.norm(RR_GOAL - RR_START)
    assert "played in real time" in text


# ------------------------------------------------------------------------- the package
# Each module of wosmanip/replay/ may import only the modules listed before it here (the layers).
REPLAY_LAYERS = ("style", "viewer", "resolve", "geometry", "builder", "html")


def test_the_replay_modules_import_one_way():
    """resolve and geometry know nothing of the builder, nor the builder of the page: no cycles."""
    package = Path(importlib.util.find_spec("wosmanip.replay").origin).parent
    modules = {p.stem for p in package.glob("*.py")} - {"__init__"}
    assert modules == set(REPLAY_LAYERS), "a new replay module needs its place in REPLAY_LAYERS"
    for i, name in enumerate(REPLAY_LAYERS):
        tree = ast.parse((package / f"{name}.py").read_text(encoding="utf-8"))
        siblings = {
            n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 1
        }
        assert siblings <= set(REPLAY_LAYERS[:i]), f"replay.{name} imports {sorted(siblings)}"


def test_the_replay_package_exports_what_it_always_did():
    """cli.py, demos and users import these from wosmanip.replay; the split must not move them."""
    module = importlib.import_module("wosmanip.replay")
    assert set(module.__all__) == {"GEOMETRY_KINDS", "replay_from_file", "write_replay",
                                   "write_pick_place_replay"}  # fmt: skip
    for name in module.__all__:
        assert getattr(module, name) is not None, name
    assert module.GEOMETRY_KINDS == ("collision", "visual")
