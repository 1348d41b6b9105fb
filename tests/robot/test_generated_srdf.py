"""A URDF without an SRDF checks self collision (issue 21, "Certified means proven").

It used to load with no collision pairs at all, so a folded arm passed every check. Now
``load_robot`` generates the SRDF MoveIt's setup assistant would (adjacent links, pairs colliding
at the reference configuration, pairs colliding always), stores it in the cache, records it in
the plan, and ``verify`` rebuilds the same pairs.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from wosmanip.errors import InvalidInputError
from wosmanip.robot import ExactDistance, load_robot
from wosmanip.scene import Scene

#: Three revolute joints about y, a box base, two cylinders, a box and a sphere tool fixed on
#: the last link. Folding both elbows (q = [0, 2.6, 2.6]) drives l3 into l1.
_URDF = """<?xml version="1.0"?>
<robot name="fold">
  <link name="base"><collision><origin xyz="0 0 {base_z}"/>
    <geometry><box size="0.3 0.3 {base_h}"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.25"/>
    <geometry><cylinder radius="0.04" length="0.5"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.25"/>
    <geometry><cylinder radius="0.04" length="0.5"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0 0 0.2"/>
    <geometry><box size="0.06 0.06 0.4"/></geometry></collision></link>
  <link name="tool"><collision><geometry><sphere radius="0.12"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.4"/></joint>
</robot>
"""
FOLDED = np.array([0.0, 2.6, 2.6])
NON_ADJACENT = {
    ("base", "l2"),
    ("base", "l3"),
    ("base", "tool"),
    ("l1", "l3"),
    ("l1", "tool"),
    ("l2", "tool"),
}


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WOSMANIP_CACHE_DIR", str(tmp_path / "cache"))


def _urdf(folder: Path, *, tall_base: bool = False) -> Path:
    """The test arm; ``tall_base`` makes the base box reach up into l2 at q = 0."""
    h = 0.9 if tall_base else 0.1
    path = folder / ("tall.urdf" if tall_base else "fold.urdf")
    path.write_text(_URDF.format(base_z=h / 2, base_h=h))
    return path


def _link_pairs(robot) -> set[tuple[str, str]]:
    links = robot.geometry_links()
    return {(links[p.first], links[p.second]) for p in robot.collision_model.collisionPairs}


def _disabled(srdf: Path) -> dict[tuple[str, str], str]:
    root = ET.parse(srdf).getroot()
    assert root.tag == "robot"
    return {
        (e.get("link1"), e.get("link2")): e.get("reason") for e in root.iter("disable_collisions")
    }


def test_a_urdf_alone_checks_its_non_adjacent_pairs(tmp_path):
    robot = load_robot(_urdf(tmp_path))
    assert _link_pairs(robot) == NON_ADJACENT  # main: no pairs at all
    info = robot.self_collision()
    assert info["source"] == "generated" and info["pairs"] == len(NON_ADJACENT)
    path = Path(info["path"])
    assert path.is_file() and path.parent == tmp_path / "cache" / "srdf"
    assert _disabled(path) == {
        ("base", "l1"): "Adjacent",
        ("l1", "l2"): "Adjacent",
        ("l2", "l3"): "Adjacent",
        ("l3", "tool"): "Adjacent",
    }


def test_a_folded_arm_is_in_collision(tmp_path):
    """l3 folded into l1: the exact distance and the planning validity check both see it."""
    from wosmanip.planning import RobotProblem, check_free

    robot = load_robot(_urdf(tmp_path))
    empty = Scene(obstacles=())
    closest = ExactDistance(robot, empty).closest(FOLDED)
    assert closest.self_pair and closest.distance < 0
    assert {closest.first, closest.second} == {"l1_0", "l3_0"}
    problem = RobotProblem(robot=robot, scene=empty, scene_path=None, start=FOLDED,
                           goals=np.zeros((1, 3)))  # fmt: skip
    with pytest.raises(InvalidInputError, match=r"start .* is in collision.*robot link"):
        check_free(problem)


def test_the_generated_srdf_round_trips(tmp_path):
    urdf = _urdf(tmp_path)
    generated = load_robot(urdf)
    again = load_robot(urdf, srdf=generated.srdf_path)
    assert again.self_collision_source == "srdf"
    assert [(p.first, p.second) for p in again.collision_model.collisionPairs] == [
        (p.first, p.second) for p in generated.collision_model.collisionPairs
    ]
    # A second load reads the cached file instead of generating it again.
    assert load_robot(urdf).srdf_path == generated.srdf_path
    assert load_robot(urdf, srdf=False).self_collision() == {
        "source": "none",
        "path": None,
        "pairs": 0,
    }


def test_a_pair_colliding_at_the_reference_configuration_is_disabled_as_default(tmp_path):
    robot = load_robot(_urdf(tmp_path, tall_base=True))
    assert _disabled(robot.srdf_path)[("base", "l2")] == "Default"
    assert _link_pairs(robot) == NON_ADJACENT - {("base", "l2")}
    # Without that pair the reference configuration is free, so it can be planned from.
    assert ExactDistance(robot, Scene(obstacles=())).task_distance(np.zeros(3)) > 0


def test_a_plan_records_its_self_collision_model_and_verify_checks_it(tmp_path):
    import dataclasses

    from wosmanip.planner import PlannerSettings
    from wosmanip.planning import RobotProblem, plan_robot
    from wosmanip.scene import load_scene
    from wosmanip.verify import verify_path

    robot = load_robot(_urdf(tmp_path))
    scene_path = tmp_path / "empty.yaml"
    scene_path.write_text("name: empty\nobstacles: []\n")
    start, goal = np.array([0.0, 0.3, 0.3]), np.array([0.4, 1.2, 0.9])
    problem = RobotProblem(robot=robot, scene=load_scene(scene_path), scene_path=scene_path,
                           start=start, goals=goal[None])  # fmt: skip
    planner = PlannerSettings(strategy="guided", time_budget=10.0, ascent=False,
                              simplify_attempts=10)  # fmt: skip
    result = plan_robot(problem, distance="lipschitz", goal_model="ball", planner=planner)
    assert result.success and result.certified, result.reason
    assert result.metadata["self_collision"] == robot.self_collision()
    assert verify_path(result).ok
    # A record of fewer pairs than verify rebuilds is refused, not silently re-checked.
    meta = {**result.metadata, "self_collision": {**robot.self_collision(), "pairs": 0}}
    report = verify_path(dataclasses.replace(result, metadata=meta))
    assert not report.ok and any("self-collision model differs" in p for p in report.problems)


def test_cli_plan_takes_an_srdf_and_verify_rebuilds_it(tmp_path, capsys):
    """``wosmanip plan --srdf PATH`` plans with the given pairs, path.json records them, and
    ``wosmanip verify`` checks the same ones; a missing SRDF is one line, exit 2."""
    import json

    from wosmanip.cli import main

    urdf = _urdf(tmp_path)
    srdf = tmp_path / "mine.srdf"
    srdf.write_text(load_robot(urdf).srdf_path.read_text())
    scene = tmp_path / "empty.yaml"
    scene.write_text("name: empty\nobstacles: []\n")
    out = tmp_path / "out"
    args = ["plan", "--robot", str(urdf), "--srdf", str(srdf), "--scene", str(scene),
            "--start", "0", "0.3", "0.3", "--goal", "0.4", "1.2", "0.9", "--distance",
            "lipschitz", "--time-budget", "10", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    record = json.loads((out / "path.json").read_text())["metadata"]["self_collision"]
    assert record == {"source": "srdf", "path": str(srdf), "pairs": len(NON_ADJACENT)}
    assert main(["verify", str(out)]) == 0
    capsys.readouterr()
    args[args.index("--srdf") + 1] = str(tmp_path / "missing.srdf")
    assert main([*args, "--force"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.srdf" in err[0] and "Traceback" not in err[0]


@pytest.mark.parametrize(
    ("entry", "why"),
    [
        ('link1="l1" link2="l3" reason="Always"', "marked Always but does not collide"),
        ('link1="l1" link2="tool" reason="Default"', "marked Default but does not collide"),
        ('link1="base" link2="l3" reason="Adjacent"', "is not a parent and child"),
        ('link1="l1" link2="l3" reason="Never"', "has reason 'Never'"),
        ('link1="l1" link2="nowhere" reason="Always"', "names a link without collision"),
    ],
)
def test_a_tampered_cached_srdf_is_caught_by_the_spot_check_and_rebuilt(tmp_path, caplog,
                                                                       entry, why):  # fmt: skip
    """A cached SRDF that disables a pair the generator would check (here the l1-l3 pair that
    a folded arm collides through) is refused with one warning naming why, and rebuilt: the
    robot checks every non-adjacent pair again and the folded arm is in collision."""
    urdf = _urdf(tmp_path)
    path = load_robot(urdf).srdf_path
    text = path.read_text()
    path.write_text(text.replace("</robot>", f"  <disable_collisions {entry}/>\n</robot>"))
    with caplog.at_level("WARNING", logger="wosmanip.robot.self_collision"):
        robot = load_robot(urdf)
    assert [why in r.getMessage() for r in caplog.records] == [True]
    assert _link_pairs(robot) == NON_ADJACENT
    assert path.read_text() == text
    assert ExactDistance(robot, Scene(obstacles=())).closest(FOLDED).distance < 0


def test_the_generators_own_file_passes_the_spot_check(tmp_path, caplog):
    """Files the generator wrote (with "Default" pairs, and with none) load without a warning."""
    for tall in (False, True):
        urdf = _urdf(tmp_path, tall_base=tall)
        first = load_robot(urdf)
        with caplog.at_level("WARNING", logger="wosmanip.robot.self_collision"):
            again = load_robot(urdf)
        assert again.srdf_path == first.srdf_path and not caplog.records
        assert _link_pairs(again) == _link_pairs(first)
