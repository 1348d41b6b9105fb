"""``wosmanip bench plan``: WoS against RRT-Connect on seeded table-top problems.

Both planners run side by side in one process, on the same robot collision geometry and scene,
with the same time budget. WoS plans with the compiled sphere-cover distance; RRT-Connect (OMPL)
checks states with the exact Coal distance at the usual 0.05 rad edge resolution. Every returned
path is then re-checked by the same certified dense verifier (``wosmanip.verify``), which gives
the minimum clearance of each path and catches any collision between checked states.
"""

from __future__ import annotations

import dataclasses
import json
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import WosmanipWarning
from ..robot.model import ROBOTS_DIR

__all__ = [
    "PlanBenchConfig",
    "PlanProblem",
    "WosConfig",
    "format_report",
    "make_problems",
    "run_plan_benchmark",
]

SCENES = ("table", "shelf", "clutter")


@dataclass(frozen=True)
class PlanProblem:
    """One benchmark problem.

    Attributes:
        robot: robot name.
        scene: scene name (a file robots/scenes/<scene>.yaml).
        index: problem number within (robot, scene).
        start, goal: configurations, shape (n,), [rad].
        straight_line_collides: whether the straight joint-space segment start→goal collides.
    """

    robot: str
    scene: str
    index: int
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    straight_line_collides: bool


@dataclass(frozen=True, kw_only=True)
class WosConfig:
    """WoS settings of the benchmark; None takes the robot's default of ``wosmanip plan``
    (``wosmanip.planning.default_settings``: guided ascent for 7-DoF arms)."""

    strategy: str | None = None
    n_walks: int | None = None
    eps: float | None = None
    screening: float | None = None
    goal_radius: float | None = None
    step_max: float | None = None
    step_fraction: float | None = None

    def overrides(self) -> dict[str, Any]:
        """These fields as ``wosmanip.planning.settings_for`` overrides (None: the default)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True, kw_only=True)
class PlanBenchConfig:
    """What to run.

    Attributes:
        problems: problems per robot, spread evenly over the scenes.
        robots: robot names.
        scenes: scene names.
        time_budget: per plan and planner, [s].
        edge_resolution: RRT-Connect's discrete motion check spacing, [rad].
        verify_resolution: spacing of the certified re-check of every path, [rad].
        seed: seed of the problem set and of both planners.
        wos: WoS settings.
        planners: which planners to run.
    """

    problems: dict[str, int] = field(default_factory=lambda: {"panda": 51, "xarm7": 21})
    scenes: tuple[str, ...] = SCENES
    time_budget: float = 30.0
    edge_resolution: float = 0.05
    verify_resolution: float = 0.01
    seed: int = 0
    wos: WosConfig = field(default_factory=WosConfig)
    planners: tuple[str, ...] = ("wos", "rrt_connect")


def _scene_path(name: str) -> Path:
    return ROBOTS_DIR / "scenes" / f"{name}.yaml"


def make_problems(
    robot_name: str,
    scenes: Sequence[str],
    count: int,
    seed: int,
    *,
    min_clearance: float = 0.02,
    min_distance: float = 1.0,
    collide_share: float = 0.5,
) -> list[PlanProblem]:
    """A seeded set of start/goal pairs, collision-free with margin, spread over the scenes.

    Args:
        robot_name: the robot.
        scenes: scene names; problems are split evenly among them.
        count: number of problems.
        seed: seed of the sampler.
        min_clearance: least sphere-cover C-space clearance of start and goal, [rad].
        min_distance: least joint-space distance between start and goal, [rad].
        collide_share: at least this share of each scene's problems has a colliding straight line.
    """
    from ..domains.spheres import SphereCoverDomain
    from ..robot import load_robot
    from ..scene import load_scene

    robot = load_robot(robot_name)
    rng_seed = seed
    lo, hi = robot.lower, robot.upper
    margin = 0.05 * (hi - lo)
    problems: list[PlanProblem] = []
    per_scene = [count // len(scenes) + (k < count % len(scenes)) for k in range(len(scenes))]
    for scene_index, (scene_name, n_scene) in enumerate(zip(scenes, per_scene, strict=True)):
        rng = np.random.default_rng([rng_seed, scene_index])
        domain = SphereCoverDomain(robot, load_scene(_scene_path(scene_name)))
        want_collide = int(np.ceil(collide_share * n_scene))
        made: list[PlanProblem] = []
        n_collide = 0
        for _ in range(200 * n_scene):  # bounded: a scene too cluttered to sample ends here
            if len(made) == n_scene:
                break
            q = rng.uniform(lo + margin, hi - margin, size=(2, robot.dim))
            if np.linalg.norm(q[1] - q[0]) < min_distance:
                continue
            if np.any(domain.clearance(q) < min_clearance):
                continue
            line = q[0] + np.linspace(0, 1, 200)[:, None] * (q[1] - q[0])
            collides = bool(np.any(domain.clearance(line) <= 0))
            need_collide = want_collide - n_collide
            if not collides and n_scene - len(made) <= need_collide:
                continue  # keep room for the colliding share
            n_collide += collides
            made.append(PlanProblem(robot_name, scene_name, len(made), q[0], q[1], collides))
        problems += made
    return problems


def _exact_validity(robot, scene) -> Callable[[NDArray[np.float64]], bool]:
    """RRT-Connect's state check: exact Coal, obstacles and allowed self pairs."""
    from ..planning import COLLISION_TOLERANCE
    from ..robot.distance import ExactDistance

    exact = ExactDistance(robot, scene)

    def is_valid(q: NDArray[np.float64]) -> bool:
        return exact.task_distance(q) > COLLISION_TOLERANCE

    return is_valid


def _run_wos(problem: PlanProblem, robot, scene, domain, config: PlanBenchConfig) -> dict:
    from ..planning import RobotProblem, plan_robot, settings_for

    # The goal-ball model with importance sampling, whatever the robot's defaults say.
    s = settings_for(robot, {**config.wos.overrides(), "goal_model": "ball", "importance": True,
                             "time_budget": config.time_budget}, seed=config.seed)  # fmt: skip
    rp = RobotProblem(
        robot=robot,
        scene=scene,
        scene_path=_scene_path(problem.scene),
        start=problem.start,
        goals=problem.goal[None, :],
    )
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WosmanipWarning)
        result = plan_robot(rp, distance="spheres", goal_model=s.goal_model,
                            goal_radius=s.goal_radius, walk=s.walk, planner=s.planner,
                            domain=domain)  # fmt: skip
    seconds = time.perf_counter() - t0
    return {
        "status": str(result.status),
        "reason": result.reason,
        "method": str(result.method),
        "seconds": seconds,
        "length": result.length if result.success else None,
        "raw_length": result.metadata.get("stats", {}).get("raw_length"),
        "waypoints": result.waypoints,
        "distance_queries": result.n_distance_queries,
        "steps": len(result.waypoints) - 1,
        "certified": result.certified,
    }


def _run_rrt(problem: PlanProblem, robot, is_valid, config: PlanBenchConfig) -> dict:
    from ..baselines import rrt_connect

    t0 = time.perf_counter()
    res = rrt_connect(
        is_valid,
        robot.lower,
        robot.upper,
        problem.start,
        problem.goal,
        time_budget=config.time_budget,
        edge_resolution=config.edge_resolution,
        seed=config.seed + problem.index,
    )
    seconds = time.perf_counter() - t0
    return {
        "status": res.status,
        "reason": res.reason,
        "seconds": seconds,
        "length": res.length if res.success else None,
        "waypoints": res.waypoints,
        "distance_queries": res.n_validity_checks + res.n_motion_checks,
        "steps": None,
        "certified": False,
    }


def run_plan_benchmark(
    config: PlanBenchConfig, progress: Callable[[int, int, str], None] | None = None
) -> dict[str, Any]:
    """Run every planner on every problem; returns the JSON document (rows and summary)."""
    from ..domains.spheres import SphereCoverDomain
    from ..robot import load_robot
    from ..scene import load_scene
    from ..verify import verify_waypoints

    t_all = time.perf_counter()
    problems = [
        p
        for name, n in config.problems.items()
        for p in make_problems(name, config.scenes, n, config.seed)
    ]
    total = len(problems) * len(config.planners)
    rows: list[dict[str, Any]] = []
    cache: dict[tuple[str, str], tuple] = {}
    done = 0
    for problem in problems:
        key = (problem.robot, problem.scene)
        if key not in cache:
            robot = load_robot(problem.robot)
            scene = load_scene(_scene_path(problem.scene))
            cache[key] = (
                robot,
                scene,
                SphereCoverDomain(robot, scene),
                _exact_validity(robot, scene),
            )
        robot, scene, domain, is_valid = cache[key]
        for planner in config.planners:
            if progress is not None:
                progress(done, total, f"{planner} {problem.robot}/{problem.scene}#{problem.index}")
            if planner == "wos":
                out = _run_wos(problem, robot, scene, domain, config)
            else:
                out = _run_rrt(problem, robot, is_valid, config)
            waypoints = out.pop("waypoints")
            if out["status"] == "reached" and len(waypoints):
                report = verify_waypoints(
                    robot, scene, waypoints, resolution=config.verify_resolution
                )
                # A WoS path counts only when certified; RRT-Connect does not certify its edges.
                out["verified_free"] = report.ok and (planner != "wos" or out["certified"])
                out["min_clearance"] = report.min_clearance
            else:
                out["verified_free"] = None
                out["min_clearance"] = None
            rows.append(
                {
                    "planner": planner,
                    "robot": problem.robot,
                    "scene": problem.scene,
                    "problem": problem.index,
                    "straight_line_collides": problem.straight_line_collides,
                    "start": problem.start.tolist(),
                    "goal": problem.goal.tolist(),
                    **out,
                }
            )
            done += 1
    step_cost = [walk_step_cost(name, config.scenes[0], config.seed) for name in config.problems]
    return {
        "config": _config_dict(config),
        "walk_step_cost": step_cost,
        "rows": rows,
        "summary": summarize(rows),
        "wall_seconds": time.perf_counter() - t_all,
    }


def _config_dict(config: PlanBenchConfig) -> dict[str, Any]:
    return json.loads(json.dumps(dataclasses.asdict(config), default=str))


def walk_step_cost(robot_name: str, scene_name: str, seed: int = 0) -> dict[str, Any]:
    """Seconds per walk step with the compiled sphere cover and with exact Coal distances.

    Both estimate the same gradient (goal ball, importance sampling) at the same free
    configuration, side by side; the exact path runs the lockstep driver, one batched Coal call
    per step, over fewer walks.
    """
    from ..domains.lipschitz import LipschitzDomain
    from ..domains.spheres import SphereCoverDomain
    from ..goals import GoalBall
    from ..robot import load_robot
    from ..scene import load_scene
    from ..walk import WalkSettings, estimate

    robot = load_robot(robot_name)
    scene = load_scene(_scene_path(scene_name))
    problem = make_problems(robot_name, (scene_name,), 1, seed)[0]
    goal = GoalBall(problem.goal, 0.1)
    box = robot.joint_box()
    out: dict[str, Any] = {"robot": robot_name, "scene": scene_name}
    for name, domain, n_walks in (
        ("spheres", SphereCoverDomain(robot, scene), 2_000),
        ("exact_coal", LipschitzDomain(robot, scene), 50),
    ):
        settings = WalkSettings(
            n_walks=n_walks, eps=1e-3, screening=1.0, importance=True, seed=seed, n_threads=1
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", WosmanipWarning)
            estimate(domain, problem.start, goal, settings, box=box)  # warm-up (compilation)
            t0 = time.perf_counter()
            est = estimate(domain, problem.start, goal, settings, box=box)
        seconds = time.perf_counter() - t0
        steps = max(est.stats.total_steps, 1)
        out[name] = {
            "n_walks": n_walks,
            "steps": steps,
            "seconds": seconds,
            "seconds_per_step": seconds / steps,
        }
    out["exact_over_spheres"] = (
        out["exact_coal"]["seconds_per_step"] / out["spheres"]["seconds_per_step"]
    )
    return out


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (robot, planner): success rate, times, lengths, clearance, queries."""
    out = []
    keys = sorted({(r["robot"], r["planner"]) for r in rows})
    for robot, planner in keys:
        sel = [r for r in rows if r["robot"] == robot and r["planner"] == planner]
        ok = [r for r in sel if r["status"] == "reached"]
        times = np.array([r["seconds"] for r in sel])
        lengths = np.array([r["length"] for r in ok], dtype=float)
        clear = np.array([r["min_clearance"] for r in ok if r["min_clearance"] is not None])
        queries = np.array([r["distance_queries"] for r in sel], dtype=float)
        out.append(
            {
                "robot": robot,
                "planner": planner,
                "problems": len(sel),
                "success_rate": len(ok) / len(sel) if sel else float("nan"),
                "median_time_s": float(np.median(times)) if sel else None,
                "p95_time_s": float(np.percentile(times, 95)) if sel else None,
                "median_length": float(np.median(lengths)) if ok else None,
                "median_min_clearance_m": float(np.median(clear)) if clear.size else None,
                "worst_min_clearance_m": float(np.min(clear)) if clear.size else None,
                "median_distance_queries": float(np.median(queries)) if sel else None,
                "verified_free": sum(bool(r["verified_free"]) for r in ok),
                "verified_rate": sum(bool(r["verified_free"]) for r in ok) / len(sel)
                if sel
                else None,
                "methods": {
                    m: sum(r.get("method") == m for r in ok)
                    for m in sorted({r.get("method") for r in ok if r.get("method")})
                },
                "straight_line_collides": sum(r["straight_line_collides"] for r in sel),
            }
        )
    return out


def format_report(doc: dict[str, Any]) -> str:
    """The printed table."""
    cols = (
        "robot",
        "planner",
        "problems",
        "success",
        "median s",
        "p95 s",
        "length",
        "min clear m",
        "queries",
        "verified",
    )
    lines = ["  ".join(f"{c:>11s}" for c in cols)]
    for s in doc["summary"]:

        def fmt(v, spec):
            return f"{v:{spec}}" if v is not None else "-"

        lines.append(
            "  ".join(
                f"{x:>11s}"
                for x in (
                    s["robot"],
                    s["planner"],
                    str(s["problems"]),
                    f"{s['success_rate']:.0%}",
                    fmt(s["median_time_s"], ".2f"),
                    fmt(s["p95_time_s"], ".2f"),
                    fmt(s["median_length"], ".2f"),
                    fmt(s["worst_min_clearance_m"], ".4f"),
                    fmt(s["median_distance_queries"], ".3g"),
                    f"{s['verified_free']}/{s['problems']}",
                )
            )
        )
    for c in doc.get("walk_step_cost", []):
        lines.append(
            f"walk step on {c['robot']}/{c['scene']}: compiled sphere cover "
            f"{c['spheres']['seconds_per_step'] * 1e9:.0f} ns, exact Coal "
            f"{c['exact_coal']['seconds_per_step'] * 1e6:.0f} us "
            f"({c['exact_over_spheres']:.0f}x slower), 1 thread"
        )
    lines.append(
        f"wall time {doc['wall_seconds']:.0f} s; min clear = worst path's minimum "
        "clearance by the certified dense re-check"
    )
    return "\n".join(lines)
