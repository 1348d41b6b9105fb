"""The paper's RR IK path with the grid search of the IK points against the scan of every point,
side by side in one run.

Both plan the RR reference path (c = 0, 10^5 walks, seed 0, the conservative IK points, the
``wosmanip plan --robot rr`` defaults) with ``IKPointsDomain(cells=64)`` and with ``cells=0``
(the brute-force minimum over the 200 points). The two distances agree bit for bit, so the two
paths must be the same, waypoint for waypoint; the script checks it. Each time is the best of
``--repeats`` runs, alternating, after one warm-up plan of each::

    .venv/bin/python demos/rr_distance_speed.py --json out/rr_distance_speed.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from wosmanip.domains.ik_points import IKPointsDomain
from wosmanip.planner import PlannerSettings
from wosmanip.planning import PAPER_DEFAULTS, RobotProblem, plan_robot
from wosmanip.robot import ROBOTS_DIR, load_robot
from wosmanip.scene import load_scene
from wosmanip.walk import WalkSettings

START, GOAL = (0.785, 0.8), (2.042, 0.2)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walks", type=int, default=PAPER_DEFAULTS["n_walks"])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)

    robot = load_robot("rr")
    scene_path = ROBOTS_DIR / "rr_scene.yaml"
    scene = load_scene(scene_path)
    problem = RobotProblem(robot=robot, scene=scene, scene_path=scene_path,
                           start=np.array(START), goals=np.array([GOAL]))  # fmt: skip
    d = PAPER_DEFAULTS
    walk = WalkSettings(n_walks=args.walks, eps=d["eps"], screening=d["screening"], seed=0)
    planner = PlannerSettings(step_max=d["step_max"], step_fraction=d["step_fraction"])
    domains = {name: IKPointsDomain.from_robot(robot, scene, conservative=True, cells=cells)
               for name, cells in (("scan", 0), ("grid", 64))}  # fmt: skip

    def run(name: str):
        t = time.perf_counter()
        result = plan_robot(problem, goal_model=d["goal_model"], goal_radius=d["goal_radius"],
                            walk=walk, planner=planner, domain=domains[name],
                            distance="ik-conservative")  # fmt: skip
        return time.perf_counter() - t, result

    results, times = {}, {name: [] for name in domains}
    for name in domains:  # warm-up: numba's disk cache
        run(name)
    for _ in range(args.repeats):
        for name in domains:
            seconds, results[name] = run(name)
            times[name].append(seconds)
    scan, grid = results["scan"], results["grid"]
    same = bool(np.array_equal(scan.waypoints, grid.waypoints))
    best = {name: min(t) for name, t in times.items()}
    print(f"{'distance':>8} {'best s':>8} {'steps':>6} {'length':>10}  status")
    for name, res in results.items():
        print(f"{name:>8} {best[name]:8.2f} {len(res.waypoints) - 1:6d} {res.length:10.6f}  "
              f"{res.status.value}")  # fmt: skip
    print(f"speed-up {best['scan'] / best['grid']:.2f}x; the same waypoints: {same}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        doc = {"walks": args.walks, "seconds": times, "best": best, "same_path": same,
               "steps": len(grid.waypoints) - 1, "length": grid.length}  # fmt: skip
        args.json.write_text(json.dumps(doc, indent=2))
        print(f"wrote {args.json}")
    if not same:
        raise SystemExit("the grid search changed the path")


if __name__ == "__main__":
    main()
