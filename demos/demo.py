"""The main job (`make demo`): plan the RR reference path and a Panda shelf grasp.

The RR arm plans with the paper's settings (Table I of arXiv:2406.01713); the Panda plans a
MotionBenchMaker problem (a grasp inside a bookshelf, every straight line blocked) with the
defaults of `wosmanip plan` for 7-DoF arms: guided ascent on a certified ball-tree guide.

For each problem it writes, under out/demo/<name>/: path.json, replay.html (standalone, offline),
joint_space.png, and verify.json (the certified dense re-check); then it prints a summary table and
the paths of the files. The Panda path is also timed (toppra within the URDF's velocity limits
and MoveIt's Panda acceleration limits): its path.json holds the trajectory, the replay plays in
real time, joint_space.png has velocity and acceleration panels, and trajectory.yaml (a MoveIt
RobotTrajectory) and trajectory.csv are written next to it.

    .venv/bin/python demos/demo.py [--quick] [--out out/demo]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from wosmanip.errors import WosmanipWarning
from wosmanip.planner import PlannerSettings
from wosmanip.planner.result import strict_json
from wosmanip.planning import RobotProblem, plan_robot, settings_for
from wosmanip.plot import joint_space_png
from wosmanip.replay import write_replay
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.trajectory.export import write_csv, write_moveit_yaml
from wosmanip.trajectory.timing import time_result
from wosmanip.verify import verify_path
from wosmanip.walk import WalkSettings

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _rr as RR


def _rr_problem(quick: bool):
    robot = load_robot("rr")
    scene_path = ROBOTS_DIR / "rr_scene.yaml"
    problem = RobotProblem(
        robot=robot,
        scene=load_scene(scene_path),
        scene_path=scene_path,
        start=RR.START,
        goals=RR.GOAL[None, :],
    )
    walk = WalkSettings(n_walks=10_000 if quick else 100_000, eps=0.02, screening=0.0, seed=0)
    kwargs = dict(
        distance="ik-conservative",  # the paper's IK points less half their spacing: a proof
        goal_model="source",
        walk=walk,
        planner=PlannerSettings(step_max=0.1, progress=True),
    )
    return problem, kwargs


def _panda_problem(quick: bool):
    robot = load_robot("panda")
    folder = ROBOTS_DIR / "mbm" / "panda" / "bookshelf_small"
    scene_path = folder / "scene0001.yaml"
    request = load_motion_request(folder / "request0001.yaml")
    problem = RobotProblem.from_request(request, robot, load_scene(scene_path),
                                        scene_path=scene_path)  # fmt: skip
    # What `wosmanip plan --robot panda` uses with no tuning flag, with its progress bar.
    s = settings_for(robot, {"progress": True}, seed=0)
    kwargs = dict(goal_model=s.goal_model, goal_radius=s.goal_radius, walk=s.walk,
                  planner=s.planner)  # fmt: skip
    return problem, kwargs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer walks (a smoke run)")
    parser.add_argument("--out", type=Path, default=Path("out/demo"))
    args = parser.parse_args(argv)
    rows, files = [], []
    for name, make in (("rr", _rr_problem), ("panda", _panda_problem)):
        problem, kwargs = make(args.quick)
        out = args.out / name
        out.mkdir(parents=True, exist_ok=True)
        print(f"planning {name}: {problem.robot.dim} joints, start {np.round(problem.start, 3)}")
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", WosmanipWarning)
            result = plan_robot(problem, **kwargs)
        seconds = time.perf_counter() - t0
        written = []
        if name == "panda" and result.success:
            result = time_result(result, problem.robot)
            written.append(write_moveit_yaml(result.trajectory, out / "trajectory.yaml"))
            written.append(write_csv(result.trajectory, out / "trajectory.csv"))
        written.append(result.to_json(out / "path.json"))
        written.append(write_replay(result, out / "replay.html"))
        plane = RR.draw_joint_space if name == "rr" else None
        written.append(
            joint_space_png(
                result, out / "joint_space.png", robot_name=problem.robot.name, draw_plane=plane
            )
        )
        report = verify_path(result)
        (out / "verify.json").write_text(
            json.dumps(strict_json(report.to_dict()), indent=1, allow_nan=False)
        )
        written.append(out / "verify.json")
        files += written
        rows.append(
            (
                name,
                result.status,
                result.length,
                len(result.waypoints) - 1,
                seconds,
                result.n_walks,
                report.ok,
                report.min_clearance,
                None if result.trajectory is None else result.trajectory.duration,
            )
        )
    print()
    print(
        f"{'robot':8s} {'status':9s} {'length':>8s} {'steps':>6s} {'time s':>7s} {'walks':>9s}"
        f" {'verified':>9s} {'min clear m':>12s} {'motion s':>9s}"
    )
    for name, status, length, steps, sec, walks, free, clear, motion in rows:
        timed = "-" if motion is None else f"{motion:.2f}"
        print(
            f"{name:8s} {status:9s} {length:8.3f} {steps:6d} {sec:7.1f} {walks:9d} "
            f"{'passed' if free else 'FAILED':>9s} {clear:12.4f} {timed:>9s}"
        )
    print()
    for f in files:
        print(f"  {f}  ({Path(f).stat().st_size / 1e6:.2f} MB)")
    return 0 if all(r[1] == "reached" and r[6] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
