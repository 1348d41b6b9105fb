"""`wosmanip plan --goal-pose`, `--timing` and `wosmanip time`: files, summary and exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.helpers import make_result
from wosmanip.cli import main
from wosmanip.robot import load_robot
from wosmanip.trajectory.export import read_moveit_yaml
from wosmanip.trajectory.timing import DEFAULT_ACCELERATION_LIMITS

PANDA_START = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
PANDA_GOAL = PANDA_START + np.array([0.6, 0.3, -0.2, 0.4, 0.2, -0.3, 0.5])


def _rr_pose(q) -> list[str]:
    """--goal-pose values of the RR arm's tip at configuration q."""
    t = load_robot("rr").fk_frames(q, ["tip"])[0]
    values = [*t[:3, 3], *Rotation.from_matrix(t[:3, :3]).as_quat()]
    return [repr(float(v)) for v in values]


def _plan(tmp_path, *argv) -> list[str]:
    return ["plan", "--robot", "rr", "--walks", "100", "--out", str(tmp_path), "--quiet", *argv]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--goal-pose", "1", "1", "0", "0", "0", "0", "0"], "must be a unit quaternion"),
        (
            ["--goal-pose", "1", "1", "0", "0", "0", "0", "1", "--goal-frame", "hand"],
            "robot 'rr' has no frame 'hand' for the goal pose",
        ),
        (["--goal-pose", "5", "0", "0", "0", "0", "0", "1"], "is unreachable: no IK solution"),
        (["--goal-pose", *_rr_pose([0.707584, 1.726424])], "reachable only in collision"),
        (
            ["--goal-pose", "1", "1", "0", "0", "0", "0", "1", "--goal-position-tolerance", "-1"],
            "position tolerance [m] must be a finite number > 0",
        ),
        (
            ["--goal", "2.042", "0.2", "--timing", "--acceleration-limits", "-1"],
            "--acceleration-limits value 1 = -1 is not a valid limit",
        ),
        (
            ["--goal", "2.042", "0.2", "--timing", "--velocity-scale", "2"],
            "--velocity-scale must be in (0, 1]",
        ),
        (
            ["--goal", "2.042", "0.2", "--goal-pose", "1", "1", "0", "0", "0", "0", "1"],
            "give --goal or --goal-pose, not both",
        ),
        (["--goal", "2.042", "0.2", "--goal-frame", "tip"], "give --goal-pose too"),
    ],
)
def test_bad_pose_and_timing_input_exits_2_with_one_line(argv, message, tmp_path, capsys):
    """Bad input: exit code 2 and one line that names the problem, before any planning."""
    code = main(_plan(tmp_path, "--start", "0.785", "0.8", *argv))
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert message in err and "\n" not in err and "Traceback" not in err
    assert err.startswith("wosmanip: error:")
    assert not (tmp_path / "path.json").exists()


def test_a_pose_only_reachable_in_collision_gives_the_best_residual(tmp_path, capsys):
    code = main(_plan(tmp_path, "--start", "0.785", "0.8", "--goal-pose",
                      *_rr_pose([0.707584, 1.726424])))  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "no collision-free solution" in err and "best residual" in err


def _refuse(token: str):
    raise ValueError(f"not strict JSON: {token}")


def _certified_panda(tmp_path, n: int = 6):
    """A straight Panda path over the table, with the safe radii ``verify`` recomputes: a
    certified path (``wosmanip time`` refuses any other without --force)."""
    import dataclasses

    from wosmanip.robot.model import ROBOTS_DIR
    from wosmanip.verify import _robot_and_scene, recomputed_radii

    meta = {"robot": "panda", "scene": str(ROBOTS_DIR / "scenes" / "table.yaml"),
            "distance": "spheres", "lower_bound": True,
            "locked": {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}}  # fmt: skip
    result = make_result(PANDA_START, PANDA_GOAL, n, meta)
    radii, _ = recomputed_radii(result, *_robot_and_scene(result, None))
    result = dataclasses.replace(result, safe_radii=radii)
    assert result.certified
    return result


@pytest.fixture()
def panda_path(tmp_path):
    return _certified_panda(tmp_path).to_json(tmp_path / "plan" / "path.json")


def test_time_writes_the_trajectory_files_within_the_limits(panda_path, capsys):
    """`wosmanip time`: path.json gains the samples; the YAML read back obeys every limit."""
    code = main(["time", str(panda_path)])
    out = capsys.readouterr().out
    assert code == 0, out
    folder = panda_path.parent
    for name in ("trajectory.yaml", "trajectory.csv", "joint_space.png"):
        assert (folder / name).is_file() and str(folder / name) in out
    assert (folder / "joint_space.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = json.loads(panda_path.read_text(), parse_constant=_refuse)  # strict JSON
    traj = data["trajectory"]
    assert traj["method"] == "toppra" and traj["duration"] > 0
    assert traj["duration"] <= traj["baseline_duration"] * (1 + 1e-6)
    vel = np.array([2.175] * 4 + [2.61] * 3)
    acc = np.array(DEFAULT_ACCELERATION_LIMITS["panda"])
    back = read_moveit_yaml(folder / "trajectory.yaml", velocity_limits=vel,
                            acceleration_limits=acc)  # fmt: skip
    dv, da = back.limit_excess()
    assert dv <= 1e-6 and da <= 1e-6
    assert back.joint_names == tuple(f"panda_joint{j}" for j in range(1, 8))
    assert "trapezoid baseline" in out and "peak" in out


def test_time_with_scaled_limits_is_slower_by_the_scale(panda_path, tmp_path, capsys):
    """Velocity limits x k and acceleration limits x k² give the same law at t/k: k = 1/2
    doubles every duration."""
    assert main(["time", str(panda_path), "--out", str(tmp_path / "a")]) == 0
    assert main(["time", str(panda_path), "--out", str(tmp_path / "b"), "--velocity-scale", "0.5",
                 "--acceleration-scale", "0.25"]) == 0  # fmt: skip
    fast = json.loads((tmp_path / "a" / "path.json").read_text())["trajectory"]
    slow = json.loads((tmp_path / "b" / "path.json").read_text())["trajectory"]
    assert slow["baseline_duration"] == pytest.approx(2 * fast["baseline_duration"], rel=1e-12)
    assert slow["duration"] == pytest.approx(2 * fast["duration"], rel=1e-3)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--acceleration-limits", "1", "2"],
            "--acceleration-limits has 2 values; robot 'panda' has 7",
        ),
        (["--acceleration-limits", "0"], "--acceleration-limits value 1 = 0 is not a valid limit"),
        (["--dt", "0"], "--dt must be a finite number > 0"),
    ],
)
def test_bad_time_input_exits_2(panda_path, argv, message, capsys):
    code = main(["time", str(panda_path), *argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and "\n" not in err


def test_time_refuses_an_uncertified_or_colliding_path_unless_forced(tmp_path, capsys):
    """Issue 21 item 4: `time` exported trajectories of colliding or uncertified paths without
    a word. Now one line, exit 2, unless --force (then a one-line warning)."""
    import dataclasses

    good = _certified_panda(tmp_path)
    through_table = np.add(good.waypoints, [0, 2.0, 0, 1.5, 0, 0, 0])  # the hand in the table top
    cases = {
        # radii above the recomputed ones: the stored certificate is false
        "radii": (dataclasses.replace(good, safe_radii=np.full(6, 5.0)),
                  "it is not certified: the certificate fails"),
        # the paper's approximate distance claims no certificate
        "approximate": (dataclasses.replace(good, metadata={**good.metadata, "distance": "ik",
                                                            "lower_bound": False}),
                        "it is not certified: approximate distance 'ik'"),
        "colliding": (dataclasses.replace(good, waypoints=through_table,
                                          safe_radii=np.full(6, 5.0)), "IN COLLISION"),
    }  # fmt: skip
    for name, (result, why) in cases.items():
        path = result.to_json(tmp_path / name / "path.json")
        assert main(["time", str(path)]) == 2, name
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"wosmanip: error: refusing to time {path}: "), err
        assert why in err and "--force" in err and "\n" not in err, err
        assert json.loads(path.read_text())["trajectory"] is None
        assert main(["time", str(path.parent)]) == 2  # the folder plan wrote names its path.json
        assert f"refusing to time {path}" in capsys.readouterr().err
        assert main(["time", str(path), "--force"]) == 0, name
        err = capsys.readouterr().err.strip()
        assert f"wosmanip: warning: time {path} although" in err and why in err, err
        assert json.loads(path.read_text())["trajectory"] is not None


def test_time_refuses_a_failed_plan(tmp_path, capsys):
    import dataclasses

    result = make_result(PANDA_START, PANDA_GOAL, 3, {"robot": "panda"})
    path = dataclasses.replace(result, status="timeout").to_json(tmp_path / "path.json")
    assert main(["time", str(path)]) == 2
    assert "only a path that reached its goal is timed" in capsys.readouterr().err


@pytest.mark.slow
def test_plan_a_pose_goal_with_timing_end_to_end(tmp_path, capsys):
    """RR: a pose of the tip, planned to and timed in one command; the reached pose is exact."""
    out = tmp_path / "rr"
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal-pose",
                 *_rr_pose([2.042, 0.2]), "--screening", "5", "--walks", "3000", "--seed", "0",
                 "--out", str(out), "--timing", "--quiet"])  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 0, printed
    data = json.loads((out / "path.json").read_text())
    pose = data["metadata"]["pose_goal"]
    assert pose["n_kept"] >= 1 and pose["reached"] == data["goal_index"] == 0
    assert pose["reached_position_error_m"] <= 1e-4
    np.testing.assert_allclose(data["waypoints"][-1], [2.042, 0.2], atol=1e-6)
    assert data["trajectory"]["duration"] > 0
    for word in ("pose goal", "reached    goal 0", "timing", "trajectory.yaml"):
        assert word in printed
