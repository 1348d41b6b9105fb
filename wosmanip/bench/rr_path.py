"""The paper's RR IK path, timed with the grid search of the IK points and with the scan of
every point, side by side in one run (the RR-path row of ``wosmanip bench engine``).

Both plan the RR reference path of arXiv:2406.01713 (start (0.785, 0.8), goal (2.042, 0.2),
c = 0, the ``wosmanip plan --robot rr`` defaults, seed 0) with the conservative IK points:
``IKPointsDomain()``, the default grid of Voronoi cell lists, and ``cells=0``, the brute-force
minimum over the 200 points. The two distances agree bit for bit, so the two paths must be the
same, waypoint for waypoint; ``same_path`` says whether they are. Each time is the best of
``repeats`` runs, alternating, after one warm-up plan of each; the domain build (the grid's cell
lists) is timed apart, since ``wosmanip plan`` builds it once per run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

__all__ = ["RRPathResult", "RRPathRow", "run_rr_path"]

START, GOAL = (0.785, 0.8), (2.042, 0.2)
#: The two nearest-point searches: name -> ``IKPointsDomain`` keyword arguments (the grid: the
#: default cells).
SEARCHES: dict[str, dict[str, int]] = {"grid": {}, "scan": {"cells": 0}}


@dataclass(frozen=True)
class RRPathRow:
    """One search's plan.

    Attributes:
        search: "grid" (per-cell candidate lists) or "scan" (every point).
        seconds: best wall time of the plans, [s].
        runs: wall time of each timed plan, [s].
        steps: gradient steps of the path.
        length: path length [rad].
        status: the plan's status.
        cells: grid cells per axis of the search (0: the scan).
        build_seconds: wall time to build the domain (points and grid), [s]; the first build
            after an install also compiles the grid builder (numba, cached on disk after).
    """

    search: str
    seconds: float
    runs: tuple[float, ...]
    steps: int
    length: float
    status: str
    cells: int = 0
    build_seconds: float = 0.0

    def to_json(self) -> dict:
        return {"search": self.search, "seconds": self.seconds, "runs": list(self.runs),
                "steps": self.steps, "length": self.length, "status": self.status,
                "cells": self.cells, "build_seconds": self.build_seconds}  # fmt: skip


@dataclass(frozen=True)
class RRPathResult:
    """Both searches' plans of the same path.

    Attributes:
        n_walks: walks per gradient estimate.
        rows: the grid search's plan, then the scan's.
        same_path: whether the two paths have the same waypoints, bit for bit.
    """

    n_walks: int
    rows: tuple[RRPathRow, ...]
    same_path: bool

    @property
    def speedup(self) -> float:
        """Scan seconds / grid seconds."""
        by = {r.search: r.seconds for r in self.rows}
        return by["scan"] / by["grid"]

    def to_json(self) -> dict:
        return {"n_walks": self.n_walks, "rows": [r.to_json() for r in self.rows],
                "same_path": self.same_path, "speedup": self.speedup}  # fmt: skip

    def report_lines(self) -> list[str]:
        lines = [f"RR IK path (c = 0, {self.n_walks:,} walks per estimate, seed 0, conservative "
                 "IK points), nearest point by:"]  # fmt: skip
        for r in self.rows:
            lines.append(f"  {r.search:<5} {r.seconds:8.2f} s  {r.steps} steps, length "
                         f"{r.length:.6f} rad, {r.status}; cells {r.cells}, domain built in "
                         f"{r.build_seconds:.3f} s")  # fmt: skip
        lines.append(f"  grid {self.speedup:.2f}x faster than scan; the same waypoints: "
                     f"{self.same_path}")  # fmt: skip
        return lines


def run_rr_path(n_walks: int = 100_000, *, repeats: int = 2, seed: int = 0) -> RRPathResult:
    """Plan the RR reference path with both searches (module docstring)."""
    from ..domains.ik_points import IKPointsDomain
    from ..planner import PlannerSettings
    from ..planning import PAPER_DEFAULTS, RobotProblem, plan_robot
    from ..robot import load_robot
    from ..robot.model import default_scene
    from ..scene import load_scene
    from ..walk import WalkSettings

    robot = load_robot("rr")
    scene_path = default_scene(robot)
    scene = load_scene(scene_path)
    problem = RobotProblem(robot=robot, scene=scene, scene_path=scene_path,
                           start=np.array(START), goals=np.array([GOAL]))  # fmt: skip
    d = PAPER_DEFAULTS
    walk = WalkSettings(n_walks=n_walks, eps=d["eps"], screening=d["screening"], seed=seed)
    planner = PlannerSettings(step_max=d["step_max"], step_fraction=d["step_fraction"])
    domains, build = {}, {}
    for name, kwargs in SEARCHES.items():
        t = time.perf_counter()
        domains[name] = IKPointsDomain.from_robot(robot, scene, conservative=True, **kwargs)
        build[name] = time.perf_counter() - t

    def plan(name: str):
        t = time.perf_counter()
        result = plan_robot(problem, goal_model=d["goal_model"], goal_radius=d["goal_radius"],
                            walk=walk, planner=planner, domain=domains[name],
                            distance="ik-conservative")  # fmt: skip
        return time.perf_counter() - t, result

    for name in domains:  # warm-up: numba's disk cache, the first allocations
        plan(name)
    runs: dict[str, list[float]] = {name: [] for name in domains}
    results = {}
    for _ in range(max(1, int(repeats))):
        for name in domains:
            seconds, results[name] = plan(name)
            runs[name].append(seconds)
    rows = tuple(
        RRPathRow(name, min(runs[name]), tuple(runs[name]), len(res.waypoints) - 1,
                  float(res.length), res.status.value, domains[name].cells, build[name])
        for name, res in results.items()
    )  # fmt: skip
    same = bool(np.array_equal(results["grid"].waypoints, results["scan"].waypoints))
    return RRPathResult(n_walks=n_walks, rows=rows, same_path=same)
