"""Issue 21, items 5-8: budgets, user errors without tracebacks, SIGTERM, one writer per --out,
and the smaller items (a goal on a limit, --no-importance, messages, warnings, bounds, stats)."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from wosmanip.cli import main

ROOT = Path(__file__).resolve().parents[1]
RR = ["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2", "--walks",
      "2000", "--quiet"]  # fmt: skip
MBM = ROOT / "robots" / "mbm" / "panda" / "box"


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


# ----------------------------------------------------------------------------------- budgets
def test_a_budget_spent_before_the_tree_is_a_timeout_not_bad_input(tmp_path, capsys):
    """A Panda shelf-box plan on a budget the escape chains spend: status timeout, exit 1 (it
    was exit 2, "--time-budget must be a finite number > 0, got 0.0")."""
    out = tmp_path / "p"
    argv = ["plan", "--robot", "panda", "--scene", str(MBM / "scene0001.yaml"), "--request",
            str(MBM / "request0001.yaml"), "--time-budget", "0.05", "--out", str(out), "--quiet"]  # fmt: skip
    assert main(argv) == 1
    assert json.loads((out / "path.json").read_text())["status"] == "timeout"
    assert "status     timeout: time budget spent" in capsys.readouterr().out


def test_ik_with_no_solution_before_the_deadline_is_a_timeout():
    """IK that finds nothing before the deadline: TimeBudgetExceeded (a timeout), not "the pose
    is unreachable" (bad input) after every seed."""
    from tests.test_cli_pose_timing import _rr_pose
    from wosmanip.errors import TimeBudgetExceeded
    from wosmanip.goal_set import GoalSetSettings, pose_goal_set
    from wosmanip.planning import RobotProblem, check_free
    from wosmanip.pose import PoseGoal
    from wosmanip.robot import load_robot
    from wosmanip.robot.ik import IKSettings, solve_ik
    from wosmanip.scene import load_scene

    rr = load_robot("rr")
    pose = [float(v) for v in _rr_pose([2.042, 0.2])]
    goal = PoseGoal(position=pose[:3], quaternion=pose[3:])
    t0 = time.monotonic()
    ik = solve_ik(rr, goal, settings=IKSettings(n_seeds=10**7), deadline=time.monotonic() + 0.5)
    assert time.monotonic() - t0 < 5 and ik.timed_out and 0 < ik.n_seeds < 10**7
    scene = load_scene(ROOT / "robots" / "rr_scene.yaml")
    exact = check_free(RobotProblem(rr, scene, None, np.array([0.785, 0.8]), np.zeros((0, 2))))
    far = PoseGoal(position=[5.0, 0.0, 0.0], quaternion=[0, 0, 0, 1])  # out of reach
    with pytest.raises(TimeBudgetExceeded, match="ran out in IK"):
        pose_goal_set(rr, exact, np.array([0.785, 0.8]), far,
                      GoalSetSettings(ik=IKSettings(n_seeds=10**7)), time.monotonic() + 0.5)  # fmt: skip


def test_the_tree_takes_a_spent_budget():
    """grow_trees(time_budget=0): status timeout, nothing searched (it raised InvalidInputError)."""
    from wosmanip.planner.ball_tree import grow_trees

    res = grow_trees(lambda q: 0.05, np.zeros(3), np.ones(3), -np.ones(3) * 2, np.ones(3) * 2,
                     start_radius=0.05, goal_radius=0.05, time_budget=0.0)  # fmt: skip
    assert res.status == "timeout" and res.iterations == 0


def test_ik_seeds_stop_at_the_time_budget(tmp_path, capsys):
    """--ik-seeds 10^7 on a 1 s budget: the IK stops at the budget, status timeout, exit 1,
    within seconds (it ran every seed first: minutes)."""
    from tests.test_cli_pose_timing import _rr_pose

    out = tmp_path / "rr"
    t0 = time.monotonic()
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal-pose",
                 *_rr_pose([2.042, 0.2]), "--ik-seeds", "10000000", "--time-budget", "1",
                 "--walks", "100", "--out", str(out), "--quiet"])  # fmt: skip
    assert time.monotonic() - t0 < 30
    assert code == 1
    doc = json.loads((out / "path.json").read_text())
    assert doc["status"] == "timeout"
    assert doc["metadata"]["pose_goal"]["n_seeds"] < 10_000_000


def test_bad_input_leaves_the_previous_results_untouched(tmp_path, capsys):
    """Nothing in --out is deleted before a new result replaces it: bad input (exit 2) leaves
    the old path.json and replay.html as they were, and creates no missing folder."""
    out = tmp_path / "rr"
    main([*RR, "--max-steps", "2", "--out", str(out), "--html"])
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"path.json", "replay.html"}
    assert main([*RR[:4], "5.0", *RR[5:], "--out", str(out)]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    new = tmp_path / "new" / "sub"
    assert main([*RR[:4], "5.0", *RR[5:], "--out", str(new)]) == 2
    assert not (tmp_path / "new").exists()


# ------------------------------------------------------------------------- one writer per --out
def test_a_second_plan_into_a_locked_out_fails_at_once(tmp_path, capsys):
    """Another process holds --out's lock: exit 2 at once, one line, the old files untouched."""
    out = tmp_path / "rr"
    main([*RR, "--max-steps", "2", "--out", str(out)])
    old = (out / "path.json").read_bytes()
    capsys.readouterr()
    fd = os.open(out / ".wosmanip.lock", os.O_RDWR | os.O_CREAT)
    os.write(fd, b"4242\n")
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        assert main([*RR, "--max-steps", "2", "--out", str(out)]) == 2
    finally:
        os.close(fd)
    err = one_line(capsys)
    assert "is in use: another wosmanip plan (pid 4242)" in err
    assert (out / "path.json").read_bytes() == old
    assert main([*RR, "--max-steps", "2", "--out", str(out)]) == 1  # free again
    assert sorted(p.name for p in out.iterdir()) == ["path.json"]  # the lock file is gone


# ------------------------------------------------------------------------------ user errors
def test_time_with_tiny_velocity_limits_is_one_line_naming_the_flag(tmp_path, capsys):
    """--velocity-limits 1e-9 would make 10^11 samples (2 TiB): refused, exit 2. The made-up
    path has no scene to verify against, so ``time`` needs --force (one warning line) to reach
    the limits."""
    from tests.helpers import make_result

    result = make_result([0.785, 0.8], [1.2, 0.6], 5, {"robot": "rr", "locked": {}})
    result.to_json(tmp_path / "path.json")
    capsys.readouterr()
    code = main(["time", str(tmp_path / "path.json"), "--velocity-limits", "1e-9",
                 "--acceleration-limits", "1", "--force"])  # fmt: skip
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(lines) == 2 and "warning" in lines[0] and "Traceback" not in lines[1], lines
    err = lines[1]
    assert "--velocity-limits (the smallest 1e-09 rad/s" in err and "limit of 1e+06 samples" in err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--acceleration-limits", "-1"], "--acceleration-limits value 1 = -1 is not a valid"),
        (["--velocity-scale", "2"], "--velocity-scale must be in (0, 1]"),
        (["--dt", "0"], "--dt must be a finite number > 0"),
    ],
)
def test_timing_errors_name_the_flags(argv, message, tmp_path, capsys):
    """Not velocity_limits[0] or dt: the flags the user typed."""
    code = main([*RR, "--max-steps", "2", "--out", str(tmp_path), "--timing", *argv])
    assert code == 2 and message in one_line(capsys)


def test_ik_seed_errors_name_the_flag(tmp_path, capsys):
    from tests.test_cli_pose_timing import _rr_pose

    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal-pose",
                 *_rr_pose([2.042, 0.2]), "--ik-seeds", "-1", "--out", str(tmp_path)])  # fmt: skip
    assert code == 2
    assert "--ik-seeds must be an integer >= 0, got -1" in one_line(capsys)


def test_a_malformed_cluster_address_is_one_line(capsys):
    assert main(["bench", "mbm", "--cluster", "not-an-address", "--quiet"]) == 2
    err = one_line(capsys)
    assert "--cluster 'not-an-address' is not a Dask scheduler address" in err


def test_an_unreachable_cluster_fails_in_bounded_time_with_one_line(monkeypatch, capsys):
    """Nothing listens on port 9: exit 1 (well-formed, but no scheduler answers: not the
    input's form, the environment) within the connect timeout, one line."""
    pytest.importorskip("distributed")
    from wosmanip.bench import mbm

    monkeypatch.setattr(mbm, "CLUSTER_CONNECT_TIMEOUT", 2.0)
    t0 = time.monotonic()
    code = main(["bench", "mbm", "--cluster", "tcp://127.0.0.1:9", "--scenes", "box",
                 "--limit", "1", "--quiet"])  # fmt: skip
    assert time.monotonic() - t0 < 20
    assert code == 1
    assert "--cluster tcp://127.0.0.1:9: no Dask scheduler answered within 2 s" in one_line(capsys)


def test_verify_refuses_a_resolution_with_too_many_checks(tmp_path, capsys):
    main([*RR, "--max-steps", "2", "--out", str(tmp_path)])
    capsys.readouterr()
    t0 = time.monotonic()
    assert main(["verify", str(tmp_path), "--resolution", "1e-9"]) == 2
    assert time.monotonic() - t0 < 20
    err = one_line(capsys)
    assert "--resolution 1e-09 rad asks" in err and "more than the limit of 1e+06" in err


# ---------------------------------------------------------------------------------- signals
def test_sigterm_writes_the_partial_path_and_exits_143(tmp_path):
    """SIGTERM during a 10^8-walk estimate: handled as Ctrl-C (path.json with status
    interrupted, the reason naming SIGTERM), exit 143, and the walks that ran are counted
    (they were reported as "0 walks, 0.00 s in walks")."""
    from tests.helpers import running_cli

    out = tmp_path / "rr"
    proc = running_cli([*RR, "--walks", "1e8", "--out", str(out)])
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=30)
    assert proc.returncode == 143
    doc = json.loads((out / "path.json").read_text())
    assert doc["status"] == "interrupted" and "SIGTERM" in doc["reason"]
    assert doc["n_walks"] > 0 and doc["timings"]["walks_s"] > 1.0
    assert stdout.startswith("status     interrupted")


def test_ctrl_c_counts_the_walks_of_the_estimate_it_stopped(tmp_path):
    """Ctrl-C 3 s into a 10^8-walk estimate: the stats count the walks and seconds that ran."""
    out = tmp_path / "rr"
    timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        code = main([*RR, "--walks", "1e8", "--out", str(out)])
    finally:
        timer.cancel()
    assert code == 130
    doc = json.loads((out / "path.json").read_text())
    assert doc["status"] == "interrupted"
    assert doc["n_walks"] > 0 and doc["timings"]["walks_s"] > 1.0


# ------------------------------------------------------------------------------ smaller items
def test_the_ascent_accepts_a_goal_on_a_joint_limit(tmp_path, capsys):
    """RR joint2's lower limit is 0: with reflecting limits the ascent plans toward a goal on it
    (it refused it: "in collision or on the boundary"); on an absorbing limit a point source
    has no potential (u = 0 there), and the refusal says so."""
    out = tmp_path / "rr"
    on_limit = [*RR[:7], "2.042", "0.0", *RR[9:], "--max-steps", "3", "--out", str(out)]
    assert main([*on_limit, "--reflecting"]) == 1
    assert json.loads((out / "path.json").read_text())["status"] == "max_steps"
    capsys.readouterr()
    assert main(on_limit) == 2
    assert "lies on an absorbing joint limit (u = 0 there)" in one_line(capsys)


def test_no_importance_reaches_the_guided_planner(monkeypatch, tmp_path):
    """--no-importance is honoured by the guided planner, not overridden."""
    from wosmanip.planning import strategies

    seen = {}

    def capture(*args, **kwargs):
        seen.update(kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(strategies, "plan_guided", capture)  # the guided entry's call
    argv = ["plan", "--robot", "panda", "--scene", str(MBM / "scene0001.yaml"), "--request",
            str(MBM / "request0001.yaml"), "--out", str(tmp_path), "--quiet"]  # fmt: skip
    assert main([*argv, "--no-importance"]) == 130
    assert seen["importance"] is False and seen["walk"].importance is False
    assert main(argv) == 130
    assert seen["importance"] is True


def test_another_robots_path_names_the_joints_the_robot_plans(tmp_path, capsys):
    """An RR path relabelled "panda" (it records RR's locked joints, none): "plans 7", not 9."""
    main([*RR, "--max-steps", "2", "--out", str(tmp_path)])
    doc = json.loads((tmp_path / "path.json").read_text())
    doc["metadata"]["robot"] = "panda"
    (tmp_path / "other.json").write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["verify", str(tmp_path / "other.json")]) == 2
    err = one_line(capsys)
    assert "robot 'panda' plans 7 (" in err and "plans 9" not in err


def test_a_pose_request_message_names_both_constraints():
    from wosmanip.errors import InvalidInputError
    from wosmanip.scene.request import _one

    with pytest.raises(InvalidInputError) as info:
        _one({"orientation_constraints": []}, "orientation_constraints", "r.yaml")
    assert "one position and one orientation constraint" in str(info.value)


def test_a_scene_for_another_robot_warns(tmp_path, capsys):
    """A robot_model_name: panda scene planned for the xArm7: one warning line."""
    from wosmanip.cli.outputs import warn_model_name
    from wosmanip.robot import load_robot

    scene = tmp_path / "s.yaml"
    scene.write_text("name: s\nrobot_model_name: panda\nworld: {collision_objects: []}\n")
    warn_model_name(scene, load_robot("xarm7"), "scene")
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "was made for robot 'panda' (robot_model_name), not 'xarm7'" in err
    warn_model_name(scene, load_robot("panda"), "scene")
    assert capsys.readouterr().err == ""
