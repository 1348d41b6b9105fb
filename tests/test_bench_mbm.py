"""`wosmanip bench mbm` and the 7-DoF defaults of `wosmanip plan` on real MotionBenchMaker files."""

from __future__ import annotations

import dataclasses
import itertools
import json
import shutil
import sys

import numpy as np
import pytest

from wosmanip.bench.mbm import MbmConfig, discover, run_mbm_benchmark, run_problem
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError
from wosmanip.robot import ROBOTS_DIR

MBM = ROBOTS_DIR / "mbm" / "panda"


def _folder(tmp_path, pairs):
    """A benchmark folder holding copies of the given (scene folder, number) problems."""
    for scene, k in pairs:
        dst = tmp_path / "mbm" / scene
        dst.mkdir(parents=True, exist_ok=True)
        for kind in ("scene", "request"):
            shutil.copy(MBM / scene / f"{kind}{k:04d}.yaml", dst)
    return tmp_path / "mbm"


def test_discover_pairs_every_scene_with_its_request(tmp_path):
    specs = discover(MbmConfig(folder=MBM))
    assert len(specs) == 70 and len({s.scene_name for s in specs}) == 7
    assert len(discover(MbmConfig(folder=MBM, scenes=("box",), limit=3))) == 3
    folder = _folder(tmp_path, [("box", 1)])
    (folder / "box" / "request0001.yaml").unlink()
    with pytest.raises(InvalidInputError, match="no request file"):
        discover(MbmConfig(folder=folder))
    with pytest.raises(InvalidInputError, match="does not exist"):
        discover(MbmConfig(folder=tmp_path / "nope"))


def test_invalid_problems_are_listed_not_counted():
    """cage 0001's goal collides with these meshes: reported with the exact pair, no rows."""
    spec = next(s for s in discover(MbmConfig(folder=MBM, scenes=("cage",))) if s.index == 1)
    out = run_problem(spec, MbmConfig(folder=MBM, planners=("wos",)))
    assert out["valid"] is False and out["rows"] == []
    assert "in collision" in out["invalid_reason"] and "Cube1" in out["invalid_reason"]


@pytest.mark.slow
def test_bench_rows_are_verified_and_identical_on_a_dask_cluster(tmp_path):
    """Each WoS path is verified; a local Dask cluster started here gives the same rows."""
    distributed = pytest.importorskip("distributed")
    folder = _folder(tmp_path, [("table_pick", 1), ("bookshelf_small", 3)])
    config = MbmConfig(folder=folder, planners=("wos",), time_budget=60.0)
    serial = run_mbm_benchmark(config)
    rows = [row for p in serial["problems"] for row in p["rows"]]
    assert len(rows) == 2 and all(r["status"] == "reached" and r["verified"] for r in rows)
    assert serial["summary"][-1]["verified"] == 2
    # the cost table: each phase's median, and the setup outside the planner, add up to about
    # the median row time
    phases = serial["summary"][-1]["median_phase_s"]
    assert set(phases) == {"escape_s", "tree_s", "guide_shortcut_s", "ascent_s", "walks_s",
                           "shortcut_s", "setup_s"}  # fmt: skip
    assert all(v is not None and v >= 0 for v in phases.values())
    assert phases["walks_s"] <= phases["ascent_s"]
    times = sorted(r["seconds"] for r in rows)
    parts = sum(v for k, v in phases.items() if k != "walks_s")
    assert times[0] * 0.5 <= parts <= times[-1] * 1.5
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True) as cluster:
        remote = run_mbm_benchmark(config, cluster=cluster.scheduler_address)

    def key(doc):
        return [
            (p["scene"], p["problem"], r["status"], r["method"])
            for p in doc["problems"]
            for r in p["rows"]
        ]

    def lengths(doc):
        return [r["length"] for p in doc["problems"] for r in p["rows"]]

    assert key(remote) == key(serial)
    # Coal's distances carry the process's history in their last bits (one box-box distance
    # first moves a sum of 300 exact Panda distances by 1e-9 m), and a path of ~5 rad moved by
    # 5e-10 rad between this process and a fresh worker: equal up to that, not bit for bit.
    assert lengths(remote) == pytest.approx(lengths(serial), rel=1e-8)


@pytest.mark.slow
def test_plan_uses_7dof_defaults_and_the_request_budget(tmp_path, capsys):
    """No tuning flag: guided ascent, the request's allowed_planning_time as the budget, a path
    that `wosmanip verify` passes; --time-budget replaces the request's."""
    scene, request = MBM / "table_pick" / "scene0001.yaml", MBM / "table_pick" / "request0001.yaml"
    out = tmp_path / "plan"
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(out), "--quiet"])  # fmt: skip
    assert code == 0, capsys.readouterr()
    doc = json.loads((out / "path.json").read_text())
    assert doc["settings"]["planner"]["strategy"] == "guided"
    assert doc["settings"]["planner"]["time_budget"] == 60.0  # the request's
    assert doc["settings"]["walk"]["n_walks"] == 32 and doc["method"] in ("guided_ascent", "tree")
    assert doc["certified"] is True
    assert main(["verify", str(out / "path.json")]) == 0
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(out), "--quiet", "--time-budget", "45", "--set", "lookahead=0.3",
                 "--no-simplify"])  # fmt: skip
    doc = json.loads((out / "path.json").read_text())
    assert doc["settings"]["planner"]["time_budget"] == 45.0
    assert doc["settings"]["planner"]["lookahead"] == 0.3
    assert doc["settings"]["planner"]["simplify"] is False


@pytest.mark.parametrize(
    ("flag", "words"),
    [
        ("lookahed=0.3", ["lookahed=0.3", "KEY one of", "lookahead"]),
        ("lookahead=far", ["lookahead takes a float", "'far'"]),
        ("tree.max_nodes=1", ["max_nodes must be an integer >= 2"]),
    ],
)
def test_plan_set_refuses_unknown_or_bad_settings(tmp_path, capsys, flag, words):
    scene, request = MBM / "box" / "scene0001.yaml", MBM / "box" / "request0001.yaml"
    code = main(["plan", "--robot", "panda", "--scene", str(scene), "--request", str(request),
                 "--out", str(tmp_path), "--quiet", "--set", flag])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    for word in words:
        assert word in err, err


# ----------------------------------------------------------------------------- the VAMP row
def _rz_ry_rx(a, b, c):
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _hand_made_scene():
    from wosmanip.scene import Obstacle, Scene

    s = np.sqrt(0.5)
    return Scene(
        (
            Obstacle("ball", "sphere", position=(0.4, 0.1, 0.3), radius=0.05),
            # a box turned 0.3 rad about z, then a general orientation, then gimbal lock
            Obstacle(
                "shelf",
                "box",
                position=(0.5, -0.2, 0.1),
                orientation=(0, 0, np.sin(0.15), np.cos(0.15)),
                half_extents=(0.3, 0.2, 0.01),
            ),
            Obstacle(
                "tilted",
                "box",
                position=(0.1, 0.6, 0.2),
                orientation=(0.2, -0.4, 0.3, 0.84),
                half_extents=(0.1, 0.05, 0.02),
            ),
            Obstacle(
                "locked",
                "box",
                position=(0, 0, 1),
                orientation=(0, s, 0, s),
                half_extents=(0.1, 0.1, 0.1),
            ),
            Obstacle(
                "can",
                "cylinder",
                position=(0.6, 0.3, -0.3),
                orientation=(s, 0, 0, s),
                radius=0.03,
                length=0.14,
            ),
            Obstacle("rod", "capsule", position=(-0.3, 0.0, 0.5), radius=0.02, length=0.4),
        ),
        name="hand",
    )


def test_vamp_primitives_of_a_hand_made_scene():
    """Scene -> VAMP primitives without VAMP: kinds, sizes, and Euler XYZ angles that rebuild
    each obstacle's rotation as Rz Ry Rx (VAMP's factory convention)."""
    from wosmanip.baselines.vamp import euler_xyz, vamp_primitives
    from wosmanip.scene import Obstacle, Scene

    scene = _hand_made_scene()
    prims = vamp_primitives(scene)
    assert [(p["name"], p["kind"]) for p in prims] == [
        ("ball", "sphere"), ("shelf", "cuboid"), ("tilted", "cuboid"), ("locked", "cuboid"),
        ("can", "capsule"), ("rod", "capsule")]  # fmt: skip
    by = {p["name"]: p for p in prims}
    assert by["ball"]["radius"] == 0.05 and by["ball"]["center"] == [0.4, 0.1, 0.3]
    np.testing.assert_allclose(by["shelf"]["euler_xyz"], [0, 0, 0.3], atol=1e-12)
    np.testing.assert_allclose(by["shelf"]["half_extents"], [0.3, 0.2, 0.01])
    assert by["can"]["radius"] == 0.03 and by["can"]["length"] == 0.14
    np.testing.assert_allclose(by["locked"]["euler_xyz"][1], np.pi / 2)
    for ob in scene.obstacles:
        if ob.type != "sphere":
            np.testing.assert_allclose(_rz_ry_rx(*by[ob.name]["euler_xyz"]), ob.rotation,
                                       atol=1e-9, err_msg=ob.name)  # fmt: skip
    for angles in ([0.3, -1.2, 2.9], [-2.0, 0.4, -0.7]):
        np.testing.assert_allclose(euler_xyz(_rz_ry_rx(*angles)), angles, atol=1e-12)
    # the box scene's rule: a cylinder as its bounding cuboid
    cub = {p["name"]: p for p in vamp_primitives(scene, cylinder_as="cuboid")}["can"]
    assert cub["kind"] == "cuboid" and cub["half_extents"] == [0.03, 0.03, 0.07]
    cone = Scene((Obstacle("funnel", "cone", radius=0.1, length=0.2),))
    with pytest.raises(InvalidInputError, match="'funnel' of type 'cone' has no VAMP primitive"):
        vamp_primitives(cone)
    with pytest.raises(InvalidInputError, match="cylinder_as"):
        vamp_primitives(scene, cylinder_as="sphere")


@pytest.fixture
def no_vamp(monkeypatch):
    """`import vamp` fails, whether or not it is installed."""
    from wosmanip.baselines import vamp as vb

    vb.vamp_missing.cache_clear()
    monkeypatch.setitem(sys.modules, "vamp", None)
    yield
    monkeypatch.undo()
    vb.vamp_missing.cache_clear()


def test_vamp_row_is_skipped_with_a_note_when_vamp_is_missing(tmp_path, capsys, no_vamp):
    folder = _folder(tmp_path, [("box", 2)])
    out = tmp_path / "b.json"
    code = main(["bench", "mbm", str(folder), "--planners", "rrt_connect", "vamp", "--quiet",
                 "--time-budget", "20", "--json", str(out)])  # fmt: skip
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert "Traceback" not in cap.err + cap.out
    notes = [line for line in cap.out.splitlines() if line.startswith("note (vamp)")]
    assert len(notes) == 1 and "vamp row skipped: vamp is not importable" in notes[0]
    assert "make vamp" in notes[0]
    doc = json.loads(out.read_text())
    assert {s["planner"] for s in doc["summary"]} == {"rrt_connect"}
    assert [r["planner"] for r in doc["problems"][0]["rows"]] == ["rrt_connect"]
    assert doc["config"]["planners"] == ["rrt_connect"] and "vamp" in doc["notes"]
    # vamp alone: nothing to run, one line, exit 1 (a missing dependency, not bad input)
    code = main(["bench", "mbm", str(folder), "--planners", "vamp", "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "nothing to run: vamp is not importable" in err


def test_vamp_environment_holds_the_scene_primitives():
    """With VAMP: its cuboids' axes are the obstacles' rotation columns, its capsules' ends the
    cylinder's cap centres (checks the Euler convention against VAMP's own factory)."""
    pytest.importorskip("vamp")
    from wosmanip.baselines.vamp import vamp_environment, vamp_primitives

    scene = _hand_made_scene()
    env = vamp_environment(vamp_primitives(scene))
    obs = {ob.name: ob for ob in scene.obstacles}
    cuboids = {c.name: c for c in [*env.cuboids, *env.z_aligned_cuboids]}
    assert set(cuboids) == {"shelf", "tilted", "locked"}
    for name, c in cuboids.items():
        axes = np.array([[c.axis_1_x, c.axis_1_y, c.axis_1_z], [c.axis_2_x, c.axis_2_y,
                         c.axis_2_z], [c.axis_3_x, c.axis_3_y, c.axis_3_z]]).T  # fmt: skip
        np.testing.assert_allclose(axes, obs[name].rotation, atol=1e-6, err_msg=name)
        np.testing.assert_allclose([c.axis_1_r, c.axis_2_r, c.axis_3_r], obs[name].half_extents,
                                   atol=1e-7)  # fmt: skip
        np.testing.assert_allclose([c.x, c.y, c.z], obs[name].position, atol=1e-6)
    capsules = {c.name: c for c in [*env.capsules, *env.z_aligned_capsules]}
    for name in ("can", "rod"):
        c, ob = capsules[name], obs[name]
        half = 0.5 * ob.length * ob.rotation[:, 2]
        ends = {tuple(np.round([c.x1, c.y1, c.z1], 5)), tuple(np.round([c.x2, c.y2, c.z2], 5))}
        assert ends == {tuple(np.round(ob.position + half, 5)),
                        tuple(np.round(ob.position - half, 5))}, name  # fmt: skip
        assert c.r == pytest.approx(ob.radius)
    assert [s.name for s in env.spheres] == ["ball"]


@pytest.mark.parametrize(("scene_name", "index"), [("table_pick", 2), ("box", 1)])
def test_vamp_path_verify_agrees_with_an_independent_dense_check(scene_name, index):
    """A real MBM problem planned by VAMP: the row's verdict is wosmanip verify's, and a dense
    exact check (0.002 rad, our robot) agrees: verified -> no sample within 1 um of contact and
    every waypoint in the limits; not verified -> a sample in contact or a waypoint outside.
    (With the build here, table_pick 2's path touches a box by 0.6 mm on our Panda and box 1's
    passes: both branches are taken.)"""
    pytest.importorskip("vamp")
    from wosmanip.baselines.vamp import mbm_cylinder_as
    from wosmanip.planning import robot_in_scene
    from wosmanip.robot import load_robot
    from wosmanip.robot.distance import ExactDistance
    from wosmanip.scene import load_scene

    spec = next(
        s for s in discover(MbmConfig(folder=MBM, scenes=(scene_name,))) if s.index == index
    )
    config = MbmConfig(folder=MBM, planners=("vamp",))
    out = run_problem(spec, config)
    assert out["valid"]
    (row,) = out["rows"]
    assert row["planner"] == "vamp" and row["status"] == "reached", row["reason"]
    assert row["certified"] is False and row["vamp_seconds"] > 0 and row["seconds"] > 0
    again = run_problem(spec, config)["rows"][0]  # the same seed: the same path
    assert again["length"] == row["length"]
    # the path itself: rerun VAMP through the baseline to get the waypoints (the row drops them)
    from wosmanip.baselines.vamp import vamp_primitives, vamp_rrtc
    from wosmanip.scene import load_motion_request

    scene = load_scene(spec.scene)
    robot = load_robot("panda")
    start, goals = load_motion_request(spec.request).to_vectors(robot.planning_joints,
                                                                ignore=robot.locked)  # fmt: skip
    robot = robot_in_scene(robot, scene)
    res = vamp_rrtc("panda", robot.planning_joints, start, goals[0],
                    vamp_primitives(scene, cylinder_as=mbm_cylinder_as(scene_name)),
                    skip=config.seed + spec.index)  # fmt: skip
    w = res["waypoints"]
    assert res["length"] == pytest.approx(row["length"])
    np.testing.assert_array_equal(w[0], start)
    np.testing.assert_array_equal(w[-1], goals[0])
    exact = ExactDistance(robot, scene)
    dense = [a + t * (b - a) for a, b in itertools.pairwise(w)
             for t in np.linspace(0, 1, max(2, int(np.ceil(np.linalg.norm(b - a) / 0.002)) + 1))]  # fmt: skip
    d = np.array([exact.closest(q).distance for q in dense])
    in_limits = bool(np.all(robot.within_limits(w)))
    if row["verified"]:
        assert in_limits and d.min() > 1e-6
        assert row["min_clearance"] == pytest.approx(d.min(), abs=2e-3)
    else:
        assert not in_limits or d.min() <= 1e-4, (row["verify_problems"], d.min())


@pytest.mark.parametrize(
    ("robot", "folder", "scene", "ignored"),
    [("ur5", "ur5", "box", 6), ("fetch", "fetch", "box", 7),
     ("baxter", "baxter", "bookshelf_tall_both_arms_easy", 5),
     ("panda-mbm", "panda", "box", 2)],
)  # fmt: skip
def test_each_mbm_robot_runs_its_own_subset_with_held_joints(robot, folder, scene, ignored):
    # the robot's shipped subset by default; each request's group planned, its other joints
    # held; RRT-Connect on the robot's own meshes (self collision included), its path verified
    config = MbmConfig(robot=robot, planners=("rrt_connect",), time_budget=2.0, limit=1,
                       scenes=(scene,))  # fmt: skip
    assert config.folder == ROBOTS_DIR / "mbm" / folder
    spec = discover(config)[0]
    out = run_problem(spec, config)
    assert out["valid"], out["invalid_reason"]
    assert len(out["start_state_ignored"]) == ignored
    (row,) = out["rows"]
    assert row["planner"] == "rrt_connect" and row["status"] in ("reached", "failed", "timeout")
    assert row["verified"] == (row["status"] == "reached" and not row["verify_problems"])


def test_a_goal_just_past_the_urdf_limits_is_moved_onto_them_and_the_row_says_so():
    # Fetch's URDF bounds wrist_roll_joint by +-3.14159; this goal asks -3.1415926 (2.6e-6
    # past): within LIMIT_TOLERANCE it is moved onto the limit, the problem is valid, and the
    # row records the move
    config = MbmConfig(robot="fetch", planners=("rrt_connect",), scenes=("bookshelf_small",),
                       limit=1, time_budget=1.0)  # fmt: skip
    out = run_problem(discover(config)[0], config)
    assert out["valid"], out.get("invalid_reason")
    (note,) = out["request_adjusted"]
    assert "goal[0] joint 'wrist_roll_joint'" in note and "moved onto it" in note


def test_a_goal_outside_the_urdf_limits_is_an_invalid_problem_not_an_error():
    # table_under_pick 3 asks panda_joint4 = -0.0428, 0.027 rad above its limit -0.0698 (far past
    # LIMIT_TOLERANCE): reported as invalid with the joint and the limits, not hidden
    config = MbmConfig(planners=("rrt_connect",), scenes=("table_under_pick",), limit=3)
    spec = next(s for s in discover(config) if s.index == 3)
    out = run_problem(spec, config)
    assert out["valid"] is False and out["rows"] == []
    assert "panda_joint4" in out["invalid_reason"] and "outside its limits" in out["invalid_reason"]


def test_a_robot_without_shipped_problems_needs_a_folder(tmp_path, capsys):
    with pytest.raises(InvalidInputError, match="has no shipped MotionBenchMaker problems"):
        MbmConfig(robot="rr")
    code = main(["bench", "mbm", "--robot", "xarm7", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "'ur5'" in err


def test_a_failed_start_up_probe_does_not_lose_the_rows(monkeypatch):
    # the probe's first walk cannot start where the sphere-cover bound is negative (the UR5's
    # start today): the report says so, and the rows are kept
    import wosmanip.bench.startup as startup
    from wosmanip.bench.mbm import format_report

    def fails(*args):
        raise RuntimeError("start-up probe failed: ['safe radius -0.239 <= 0']")

    monkeypatch.setattr(startup, "startup_times", fails)
    config = MbmConfig(robot="ur5", planners=("rrt_connect",), time_budget=1.0, limit=1,
                       scenes=("box",))  # fmt: skip
    doc = run_mbm_benchmark(config)
    assert len(doc["problems"]) == 1 and doc["problems"][0]["rows"]
    assert "safe radius" in doc["startup"]["error"]
    assert "start-up: not measured" in format_report(doc)


def test_the_start_up_probe_moves_on_to_a_problem_it_can_walk_in(monkeypatch):
    # Fetch's first problem reads in contact on the cover at both ends (its folded start and
    # its goal): the probe tries the next problems in order, and the report names the one used
    import wosmanip.bench.startup as startup
    from wosmanip.bench.mbm import _startup, discover, format_report

    specs = list(discover(MbmConfig(robot="ur5", scenes=("box",), limit=3)))
    tried = []

    def probe(robot, scene, request):
        tried.append(scene)
        if len(tried) < 2:
            raise RuntimeError("start-up probe failed: ['safe radius -0.00427 <= 0']")
        return {"import_s": 0.1, "first_walk_s": 0.2, "cli_overhead_s": 0.3, "robot": robot}

    monkeypatch.setattr(startup, "startup_times", probe)
    got = _startup("ur5", specs)
    assert tried == [specs[0].scene, specs[1].scene]
    assert got["problem"] == "box#2" and got["first_walk_s"] == 0.2
    doc = {"problems": [], "summary": [], "notes": [], "startup": got, "wall_seconds": 1.0,
           "cpu_count": 2, "config": {}}  # fmt: skip
    assert "start-up (box#2): import wosmanip 0.10 s" in format_report(doc)


def test_the_retreat_holds_the_grasped_object_and_verifies_with_it():
    """box 0002 backwards: from the grasp, holding Can1 (out of the world), to the start; a
    bookshelf can that stands 10 mm inside its shelf is lifted off it first, certified with
    that contact allowed, and the plans start where the lift ends."""
    box = next(s for s in discover(MbmConfig(folder=MBM, scenes=("box",))) if s.index == 2)
    config = MbmConfig(folder=MBM, planners=("wos", "rrt_connect"), time_budget=20.0,
                       retreat=True)  # fmt: skip
    out = run_problem(box, config)
    assert out["valid"] and out["held"] == "Can1"
    rows = {r["planner"]: r for r in out["rows"]}
    assert rows["wos"]["status"] == "reached" and rows["wos"]["certified"]
    assert rows["wos"]["verified"] and rows["wos"]["min_clearance"] > 0
    shelf = next(s for s in discover(MbmConfig(folder=MBM, scenes=("bookshelf_small",)))
                 if s.index == 1)  # fmt: skip
    out = run_problem(shelf, config)
    assert out["valid"] and out["held"] == "Can3"
    lift = out["lift"]
    assert lift["supports"] == ["shelf_bottom/0"] and lift["verified"] and not lift["problems"]
    assert lift["height_m"] >= 0.01 and lift["clearance_m"] >= 0.002
    rows = {r["planner"]: r for r in out["rows"]}
    assert rows["wos"]["certified"] and rows["wos"]["verified"]
    assert lift["length"] > 0


def test_a_retreat_whose_lift_is_not_certified_is_a_failed_row_not_an_invalid_problem(
        monkeypatch):  # fmt: skip
    """The lift is our step, so a lift the checks reject fails every planner's row (with the
    checks' words), and the problem still counts as valid."""
    import wosmanip.lift as lift_module
    from wosmanip.lift import Lift

    class Rejected:
        ok = False
        problems = ("in collision on segments [6, 7] (clearance -0.00134 m)",)

    def rejected(robot, scene, q, name, **_):
        return Lift(waypoints=np.array([q, q]), supports=("shelf_bottom/0",), height=0.002,
                    clearance=0.0, reports=(Rejected(), Rejected()))  # fmt: skip

    monkeypatch.setattr(lift_module, "lift_off", rejected)
    shelf = next(s for s in discover(MbmConfig(folder=MBM, scenes=("bookshelf_small",)))
                 if s.index == 1)  # fmt: skip
    config = MbmConfig(folder=MBM, planners=("wos", "rrt_connect"), time_budget=5.0,
                       retreat=True)  # fmt: skip
    out = run_problem(shelf, config)
    assert out["valid"] and not out["lift"]["verified"]
    assert [r["planner"] for r in out["rows"]] == ["wos", "rrt_connect"]
    for row in out["rows"]:
        assert row["status"] == "failed" and not row["verified"]
        assert "no certified lift off ['shelf_bottom/0']" in row["reason"]
        assert "segments [6, 7]" in row["reason"]


def test_a_retreat_from_a_grasp_that_collides_without_the_object_is_an_invalid_problem():
    """Fetch's bookshelf_tall #3 grasp has the head inside the upper arm: no lift can start
    there, and the problem is invalid (as it is forward), not a failed lift of ours."""
    folder = ROBOTS_DIR / "mbm" / "fetch"
    spec = next(s for s in discover(MbmConfig(folder=folder, robot="fetch",
                                              scenes=("bookshelf_tall",))) if s.index == 3)  # fmt: skip
    out = run_problem(spec, MbmConfig(folder=folder, robot="fetch", planners=("wos",),
                                      time_budget=5.0, retreat=True))  # fmt: skip
    assert not out["valid"] and out["rows"] == []
    reason = out["invalid_reason"]
    assert reason.startswith("without the held object 'Can") and "in collision" in reason
    assert "head_pan_link" in reason and "\n" not in reason


@pytest.mark.slow
def test_point_cloud_option_plans_against_the_points_and_verifies(tmp_path):
    """``--point-cloud``: the scene's obstacles become surface points (the grasped can, named
    in the allowed collisions, a cloud of its own); the WoS path is certified and verified
    against the points, and the table says how many points there were."""
    spec = next(s for s in discover(MbmConfig(folder=MBM, scenes=("box",))) if s.index == 2)
    config = MbmConfig(folder=MBM, planners=("wos",), point_cloud=0.01)
    out = run_problem(spec, config)
    assert out["valid"] and out["point_cloud"]["points"] > 50_000
    assert out["point_cloud"]["spacing"] == 0.01 and out["point_cloud"]["kept"] == []
    (row,) = out["rows"]
    assert row["status"] == "reached" and row["certified"] and row["verified"], row
    doc = {"config": {"point_cloud": 0.01, "point_radius": 0.0}, "problems": [out]}
    from wosmanip.bench.mbm import _point_cloud_line

    assert "every 10 mm" in _point_cloud_line(doc)[0]


@pytest.mark.parametrize("flag", [["--point-cloud", "0"], ["--point-cloud", "nan"],
                                  ["--point-cloud", "0.005", "--point-radius", "-1"]])  # fmt: skip
def test_point_cloud_flags_refuse_bad_values_in_one_line(flag, capsys):
    assert main(["bench", "mbm", "--planners", "wos", "--limit", "1", *flag]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "point_" in err, err


def test_the_warm_up_plans_the_first_valid_problem_once_untimed_and_is_not_counted(monkeypatch):
    """Before the timed rows the first valid problem is planned once with a 1 s budget (a cold
    numba cache compiles there, not inside the first row's budget); its row is not counted, and
    a run without a WoS planner has no warm-up."""
    import wosmanip.bench.mbm as bench
    import wosmanip.bench.startup as startup

    monkeypatch.setattr(startup, "startup_times", lambda *a: {"error": "not probed here"})
    calls = []
    real = bench.run_problem

    def spy(spec, config):
        calls.append((f"{spec.scene_name}#{spec.index}", config.time_budget, config.planners))
        return real(spec, config)

    monkeypatch.setattr(bench, "run_problem", spy)
    config = MbmConfig(robot="panda", planners=("tree",), time_budget=30.0, limit=1,
                       scenes=("box",))  # fmt: skip
    doc = run_mbm_benchmark(config)
    assert calls == [("box#1", bench.WARM_UP_BUDGET, ("wos",)), ("box#1", 30.0, ("tree",))]
    assert doc["warm_up"]["problem"] == "box#1" and doc["warm_up"]["seconds"] > 0
    assert len(doc["problems"]) == 1 and doc["summary"][-1]["valid"] == 1
    assert "warm-up: box#1 planned once untimed" in bench.format_report(doc)
    calls.clear()
    rrt = run_mbm_benchmark(dataclasses.replace(config, planners=("rrt_connect",)))
    assert rrt["warm_up"] is None and [c[2] for c in calls] == [("rrt_connect",)]


def test_workers_are_spawned_so_walks_run_in_this_process_first_stay_sound(monkeypatch):
    """With --workers 2 after walks ran in this process (the warm-up plans here): forked
    workers inherited numba's OpenMP threads, and their walks gave invalid values or hung
    (libgomp: "fork() called from a process already using GNU OpenMP"). Spawned ones plan as
    usual."""
    import wosmanip.bench.startup as startup

    monkeypatch.setattr(startup, "startup_times", lambda *a: {"error": "not probed here"})
    config = MbmConfig(robot="panda", planners=("wos",), time_budget=30.0, limit=1,
                       scenes=("box", "table_pick"), workers=2)  # fmt: skip
    doc = run_mbm_benchmark(config)
    assert doc["warm_up"]["problem"] == "box#1"
    rows = [row for p in doc["problems"] for row in p["rows"]]
    assert len(rows) == 2 and all(r["status"] == "reached" and r["verified"] for r in rows)
    assert all(r["method"] == "guided_ascent" for r in rows)
