"""The main job (`make demo`): plan the RR reference path and a Panda shelf grasp.

The RR arm plans with the paper's settings (Table I of arXiv:2406.01713); the Panda plans a
MotionBenchMaker problem (a grasp inside a bookshelf, every straight line blocked) with the
defaults of `wosmanip plan` for 7-DoF arms: guided ascent on a certified ball-tree guide.

For each problem it writes, under out/demo/<name>/: path.json, replay.html (standalone, offline),
joint_space.png, and verify.json (the certified dense re-check); then it prints a summary table and
the paths of the files.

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
from matplotlib.figure import Figure

from wosmanip.errors import WosmanipWarning
from wosmanip.planner import PlannerSettings, PlanResult
from wosmanip.planning import RobotProblem, default_settings, plan_robot
from wosmanip.replay import write_replay
from wosmanip.robot import load_robot
from wosmanip.robot.model import ROBOTS_DIR
from wosmanip.scene import load_motion_request, load_scene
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
        distance="ik",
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
    start, goals = request.to_vectors(robot.planning_joints, ignore=robot.locked)
    problem = RobotProblem(
        robot=robot, scene=load_scene(scene_path), scene_path=scene_path, start=start, goals=goals
    )
    d = default_settings(robot)  # what `wosmanip plan --robot panda` uses with no tuning flag
    walk = WalkSettings(
        n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"], seed=0, importance=True
    )
    kwargs = dict(
        goal_model=d["goal_model"],
        goal_radius=d["goal_radius"],
        walk=walk,
        planner=PlannerSettings(
            strategy=d["strategy"],
            step_max=d["step_max"],
            step_fraction=d["step_fraction"],
            time_budget=d["time_budget"],
            progress=True,
        ),
    )
    return problem, kwargs


def joint_space_png(result: PlanResult, path: Path, robot_name: str) -> Path:
    """RR: the path in the (q1, q2) plane over the collision curve; others: q_i against arc length."""
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    w = result.waypoints
    if robot_name == "rr":
        RR.draw_joint_space(ax)
        ax.plot(w[:, 0], w[:, 1], color="tab:blue", lw=1.8, label=f"path ({result.length:.2f} rad)")
        ax.legend(fontsize=8, loc="upper right")
    else:
        s = np.r_[0.0, np.cumsum(result.segment_lengths)]
        for j in range(w.shape[1]):
            ax.plot(s, w[:, j], marker=".", ms=3, label=f"$q_{j + 1}$")
        ax.set_xlabel("arc length in joint space [rad]")
        ax.set_ylabel("joint value [rad]")
        ax.legend(fontsize=8, ncol=4)
    ax.set_title(f"{robot_name}: {result.status}, length {result.length:.3f} rad")
    fig.savefig(path, dpi=120)
    return path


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
        written = [result.to_json(out / "path.json")]
        written.append(write_replay(result, out / "replay.html"))
        written.append(joint_space_png(result, out / "joint_space.png", problem.robot.name))
        report = verify_path(result)
        (out / "verify.json").write_text(json.dumps(report.to_dict(), indent=1))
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
            )
        )
    print()
    print(
        f"{'robot':8s} {'status':9s} {'length':>8s} {'steps':>6s} {'time s':>7s} {'walks':>9s}"
        f" {'verified':>9s} {'min clear m':>12s}"
    )
    for name, status, length, steps, sec, walks, free, clear in rows:
        print(
            f"{name:8s} {status:9s} {length:8.3f} {steps:6d} {sec:7.1f} {walks:9d} "
            f"{'passed' if free else 'FAILED':>9s} {clear:12.4f}"
        )
    print()
    for f in files:
        print(f"  {f}  ({Path(f).stat().st_size / 1e6:.2f} MB)")
    return 0 if all(r[1] == "reached" and r[6] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
