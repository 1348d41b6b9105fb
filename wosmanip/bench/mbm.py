"""``wosmanip bench mbm``: WoS, RRT-Connect and VAMP on MotionBenchMaker problems, every path verified.

Each problem is a MoveIt planning scene (``sceneNNNN.yaml``) and motion-plan request
(``requestNNNN.yaml``) in a scene folder (default: the robot's development subset shipped under
``robots/mbm/<robot>``: ``panda`` for ``panda`` and ``panda-mbm``, ``ur5``, ``fetch``,
``baxter``). The robot plans the request's ``group_name`` (its SRDF group) and holds every other
joint at the request's ``start_state`` (``load_robot(..., group=, start_state=)``); start-state
joints the model fixes or lacks are recorded per problem (``start_state_ignored``). For each
problem, in this order:

1. **Validity**, decided by exact Coal on the robot's own meshes with the scene's allowed
   collisions (``wosmanip.planning.check_free``): start and goal in the closed joint limits and
   clear of every obstacle and allowed self pair. Invalid problems are listed with the reason and
   not counted.
2. **WoS** with the defaults of ``wosmanip plan`` for the robot (``default_settings``), no
   tuning flag, and the time budget of the benchmark.
3. **RRT-Connect** (OMPL) with the same collision model (the same ``ExactDistance``, the same
   allowed pairs and tolerance), the same time budget, discrete edge checks at
   ``edge_resolution`` and OMPL's simplifier.
4. **VAMP** (optional, ``--planners vamp``; ``make vamp`` builds it): VAMP's RRT-Connect and
   simplifier with its default settings, on VAMP's primitives made from the same MoveIt scene
   (``wosmanip.baselines.vamp``) and VAMP's own spherized robot (``VAMP_ROBOTS``). Its time is the wall time
   around the planning and simplification calls (VAMP's own count is in the JSON). Where
   ``vamp`` cannot be imported the row is skipped with a one-line note.
5. **Verification** of every returned path by ``wosmanip.verify`` (limits, dense exact check
   certified between samples) on our robot model. A WoS success counts only when it also
   passes; RRT-Connect and VAMP do not certify their edges, so their paths count when the
   verification passes.

Per scene and overall the report gives valid problems, solved, verified, median and p95 time,
raw and simplified length, minimum clearance, how each WoS path was found, and the failure
statuses. ``--workers N`` spreads problems over processes; ``--cluster ADDRESS`` over a Dask
cluster (the ``cluster`` extra). Rows are the same however they are run: each problem's seeds
depend on the problem only.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import os
import re
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidInputError, WosmanipError, WosmanipWarning
from ..robot.model import ROBOTS_DIR

__all__ = [
    "MbmConfig",
    "discover",
    "format_report",
    "run_mbm_benchmark",
    "run_problem",
    "summarize",
]

#: The shipped development subset (problems 1-10 of each scene).
DEFAULT_FOLDER = ROBOTS_DIR / "mbm" / "panda"

#: Plain ascent on the goal's potential with the 7-DoF settings wosmanip used before the guided
#: planner (the README's former Panda example): the baseline of the comparison.
ASCENT_SETTINGS = {
    "strategy": "ascent",
    "goal_model": "ball",
    "n_walks": 2_000,
    "eps": 0.02,
    "screening": 10.0,
    "goal_radius": 0.3,
    "step_max": 0.5,
    "step_fraction": 0.9,
}

#: Planners that do not certify their edges: a path of theirs counts when verify passes.
UNCERTIFIED = ("rrt_connect", "vamp")

#: The "middle" of a path for ``mid_clearance``: between these fractions of its length.
MID_PATH = (0.1, 0.9)


@dataclass(frozen=True, kw_only=True)
class MbmConfig:
    """What to run.

    Attributes:
        folder: a folder of scene folders (or one scene folder) holding sceneNNNN.yaml and
            requestNNNN.yaml pairs; None: the robot's shipped subset (``mbm_folder``).
        robot: robot name (or a URDF path, with ``folder``).
        planners: "wos" (the default planner), "tree" (the same certified ball-tree guide and
            shortcutting without the WoS ascent: the design it is compared with), "ascent"
            (plain gradient ascent on the goal's potential with the former 7-DoF settings,
            ``ASCENT_SETTINGS``), "rrt_connect" and/or "vamp" (VAMP's RRT-Connect, when
            ``vamp`` is importable).
        time_budget: per plan and planner [s]; None (the default) takes each request's
            allowed_planning_time, as ``wosmanip plan --request`` does (60 s where it has none).
        edge_resolution: RRT-Connect's discrete edge-check spacing [rad].
        verify_resolution: spacing of the dense re-check of every path [rad].
        seed: base seed; problem k of a scene plans with seed + k.
        scenes: only these scene folders (None: all).
        limit: only the first ``limit`` problems of each scene (None: all).
        workers: processes (1: in this process).
        retreat: plan each problem backwards with the object in the gripper (``retreat``):
            from the grasp (the request's goal), holding the scene object nearest the gripper
            (removed from the world), back to the request's start.
        point_cloud: None, or a spacing [m]: every obstacle of each scene is replaced by points
            sampled on its surface at most this far apart (``as_point_cloud_scene``), with the
            same start and goal; every planner and the verification see the points.
        point_radius: the radius of each point's ball [m] with ``point_cloud``.
    """

    folder: Path | None = None
    robot: str = "panda"
    planners: tuple[str, ...] = ("wos", "rrt_connect")
    #: Every planner the benchmark knows.
    KNOWN = ("wos", "tree", "ascent", "rrt_connect", "vamp")
    time_budget: float | None = None
    edge_resolution: float = 0.05
    verify_resolution: float = 0.01
    seed: int = 0
    scenes: tuple[str, ...] | None = None
    limit: int | None = None
    workers: int = 1
    retreat: bool = False
    point_cloud: float | None = None
    point_radius: float = 0.0

    def __post_init__(self) -> None:
        _check_point_cloud(self.point_cloud, self.point_radius)
        bad = [p for p in self.planners if p not in self.KNOWN]
        if bad or not self.planners:
            raise InvalidInputError(
                f"planners must be among {list(self.KNOWN)}, got {list(self.planners)}",
                name="planners",
                value=self.planners,
            )
        if self.workers < 1:
            raise InvalidInputError(
                f"workers must be >= 1, got {self.workers}", name="workers", value=self.workers
            )
        if self.folder is None:
            object.__setattr__(self, "folder", mbm_folder(self.robot))


def mbm_folder(robot: str) -> Path:
    """The shipped MotionBenchMaker development subset of a named robot.

    Raises:
        InvalidInputError: a robot with no shipped problems (give a folder).
    """
    from ..robot.model import available_robots, robot_spec

    spec = robot_spec(robot)
    if spec is None or spec.mbm is None:
        with_mbm = [n for n in available_robots() if getattr(robot_spec(n), "mbm", None)]
        raise InvalidInputError(
            f"robot {robot!r} has no shipped MotionBenchMaker problems (robots with them: "
            f"{with_mbm}); give the folder of its problems",
            name="robot",
            value=robot,
        )
    return ROBOTS_DIR / spec.mbm


@dataclass(frozen=True)
class ProblemSpec:
    """One problem: its scene folder name, index and files."""

    scene_name: str
    index: int
    scene: Path
    request: Path


def discover(config: MbmConfig) -> list[ProblemSpec]:
    """Every scene/request pair under ``config.folder``, sorted by scene and number.

    Raises:
        InvalidInputError: a missing folder, a scene without its request, or no problem at all.
    """
    root = Path(config.folder)
    if not root.is_dir():
        raise InvalidInputError(
            f"benchmark folder {str(root)!r} does not exist", name="folder", value=str(root)
        )
    scene_files = sorted(root.glob("*/scene*.yaml")) or sorted(root.glob("scene*.yaml"))
    specs = []
    for path in scene_files:
        name = path.parent.name
        if config.scenes is not None and name not in config.scenes:
            continue
        request = path.with_name(path.name.replace("scene", "request", 1))
        if not request.is_file():
            raise InvalidInputError(
                f"{path} has no request file {request.name} beside it",
                name="folder",
                value=str(path),
            )
        digits = "".join(c for c in path.stem if c.isdigit())
        specs.append(ProblemSpec(name, int(digits) if digits else 0, path, request))
    if config.limit is not None:
        counts: dict[str, int] = {}
        kept = []
        for spec in specs:
            counts[spec.scene_name] = counts.get(spec.scene_name, 0) + 1
            if counts[spec.scene_name] <= config.limit:
                kept.append(spec)
        specs = kept
    if not specs:
        raise InvalidInputError(
            f"no sceneNNNN.yaml/requestNNNN.yaml pairs under {str(root)!r}"
            + (f" for scenes {list(config.scenes)}" if config.scenes else ""),
            name="folder",
            value=str(root),
        )
    return specs


# ------------------------------------------------------------------------------ one problem
def run_problem(spec: ProblemSpec, config: MbmConfig) -> dict[str, Any]:
    """Validity, then each planner and the verification of its path; one row per planner."""
    from ..planning import COLLISION_TOLERANCE, RobotProblem, check_free, robot_in_scene
    from ..scene import load_motion_request, load_scene

    base = {"scene": spec.scene_name, "problem": spec.index, "file": str(spec.scene)}
    scene = load_scene(spec.scene)
    if config.point_cloud is not None:
        scene, base["point_cloud"] = as_point_cloud_scene(scene, config)
    request = load_motion_request(spec.request)
    try:
        robot = robot_in_scene(_request_robot(config.robot, request.group_name, request.start),
                               scene)  # fmt: skip
        problem = RobotProblem.from_request(request, robot, scene, scene_path=spec.scene)
    except InvalidInputError as exc:  # a request this robot cannot hold: reported, not hidden
        return {**base, "valid": False, "invalid_reason": str(exc), "rows": []}
    if robot.state_notes:
        base["start_state_ignored"] = dict(robot.state_notes)
    if problem.adjusted:
        base["request_adjusted"] = list(problem.adjusted)
    try:
        lift = None
        if config.retreat:
            problem, lift = retreat(problem)
            robot, scene = problem.robot, problem.scene
            base["held"] = problem.robot.attached[-1].name
            if lift is not None:
                base["lift"] = lift.to_dict()
        # A lift that is not certified fails the rows below, whatever its end collides with.
        exact = check_free(problem) if lift is None or lift.ok else None
    except InvalidInputError as exc:
        return {**base, "valid": False, "invalid_reason": str(exc), "rows": []}
    budget = config.time_budget or request.allowed_planning_time or 60.0
    seed = config.seed + spec.index
    rows = []
    for planner in config.planners:
        if lift is not None and not lift.ok:  # our failure, not the problem's: counted
            rows.append({"planner": planner, **_no_lift(lift)})
            continue
        if planner in ("wos", "tree", "ascent"):
            row = _run_wos(problem, budget, seed, variant=planner)
        elif planner == "vamp":
            if _vamp_missing() is not None:
                continue  # the driver notes it once
            row = _run_vamp(problem, spec.scene_name, config.robot, seed)
        else:

            def is_valid(q, exact=exact):
                return exact.task_distance(q) > COLLISION_TOLERANCE

            row = _run_rrt(problem, is_valid, budget, seed, config.edge_resolution)
        waypoints = row.pop("waypoints")
        row.update(_verify(robot, scene, waypoints, row, config.verify_resolution))
        if lift is not None:  # every planner's path starts after the same certified lift
            row["verified"] = bool(row["verified"] and lift.ok)
        rows.append({"planner": planner, **row})
    return {**base, "valid": True, "invalid_reason": None, "time_budget": budget, "rows": rows}


def retreat(problem):
    """The way back from a grasp with the object (``MbmConfig.retreat``): from the problem's
    first goal, holding the scene object nearest the gripper there (``grasped_object``, taken
    out of the world), to the problem's start; where the object rests on something at the
    grasp (a can on a shelf board), from the end of its certified lift off it
    (``wosmanip.lift.lift_off``, MoveIt's post-grasp retreat).

    Returns:
        (the problem from the grasp or the lift's end, the lift or None).

    Raises:
        InvalidInputError: a problem without a joint goal, a grasp in collision without the
            object (with itself or the rest of the scene: no lift can start there), or a lift
            that cannot be made.
    """
    from ..lift import lift_off
    from ..planning import RobotProblem, check_free
    from ..robot.attached import grasped_object, take_from_scene

    if not len(problem.goals):
        raise InvalidInputError("a retreat starts at a joint goal; the problem has none",
                                name="goals", value=None)  # fmt: skip
    grasp = problem.goals[0]
    name = grasped_object(problem.robot, problem.scene, grasp)
    robot, scene = take_from_scene(problem.robot, problem.scene, name, grasp)
    # The request's own grasp, the object aside: a lift that fails because the arm already
    # collides there (Fetch's bookshelf_tall #3: head and upper arm) is not our failure.
    try:
        check_free(RobotProblem(robot=problem.robot, scene=scene, scene_path=None,
                                start=grasp, goals=problem.start[None, :]))  # fmt: skip
    except InvalidInputError as exc:
        raise InvalidInputError(f"without the held object {name!r}: {exc}", name="goals",
                                value=grasp.tolist()) from exc  # fmt: skip
    lift = lift_off(robot, scene, grasp, name)
    start = grasp if lift is None else lift.end
    return RobotProblem(robot=robot, scene=scene, scene_path=problem.scene_path, start=start,
                        goals=problem.start[None, :]), lift  # fmt: skip


def _no_lift(lift) -> dict[str, Any]:
    """The row of a planner that could not start: the held object's lift was not certified."""
    problems = [p for r in lift.reports for p in r.problems]
    return {"status": "failed", "method": "none", "seconds": 0.0, "length": None,
            "raw_length": None, "certified": False, "distance_queries": 0, "timings": None,
            "reason": f"no certified lift off {list(lift.supports)}: {'; '.join(problems)}",
            "verified": False, "min_clearance": None, "mid_clearance": None,
            "verify_problems": problems}  # fmt: skip


def _check_point_cloud(spacing: float | None, radius: float) -> None:
    from .._validate import positive

    if spacing is not None:
        positive(spacing, "point_cloud")
    positive(radius, "point_radius", allow_zero=True)


def as_point_cloud_scene(scene, config: MbmConfig):
    """The scene as a depth camera would give it: each obstacle sampled on its surface every
    ``config.point_cloud`` metres (``wosmanip.scene.sampling.scene_as_points``: one cloud, and
    a cloud of its own for an obstacle the allowed collisions name), and what was made
    (points, seconds) for the row."""
    from ..scene.sampling import scene_as_points

    t0 = time.perf_counter()
    clouds = scene_as_points(scene, config.point_cloud, point_radius=config.point_radius)
    n = sum(len(o.cloud) for o in clouds.obstacles if o.type == "points")
    info = {"spacing": config.point_cloud, "point_radius": config.point_radius, "points": n,
            "kept": [o.name for o in clouds.obstacles if o.type != "points"],
            "sample_seconds": time.perf_counter() - t0}  # fmt: skip
    return clouds, info


def _request_robot(robot: str, group: str | None, start: dict[str, float]):
    """The robot of a request: its group (where the robot has an SRDF) planned, every other
    joint held at the start state. Loaded once per worker thread for each (robot, group) and
    held values: a user planning many problems loads the robot once, and what derives from
    the robot alone (Lipschitz radii, hulls, sphere covers: ``Robot.derived``) is then
    computed once, not in every problem's timed plan. The problems of a robot differ in
    their planning joints' start values, which do not change the robot."""
    from ..robot import load_robot
    from ..robot.model import has_srdf

    group = group if group and has_srdf(robot) else None
    loaded = _ROBOTS.__dict__.setdefault("robots", {}).setdefault((robot, group), [])

    def held(r) -> dict[str, float]:
        return {j: v for j, v in start.items() if j not in r.planning_joints}

    for values, r in loaded:
        if values == held(r):
            return r
    r = load_robot(robot, group=group, start_state=start)
    loaded.append((held(r), r))
    del loaded[:-4]  # a few held-value sets per robot and group
    return r


#: The robots a worker has loaded, per thread (a ``Robot`` is not thread-safe).
_ROBOTS = threading.local()


def _run_wos(problem, budget: float, seed: int, *, variant: str = "wos") -> dict[str, Any]:
    from ..planning import plan_robot, settings_for

    s = settings_for(problem.robot, {"time_budget": budget, "ascent": variant != "tree"},
                     seed=seed, defaults=ASCENT_SETTINGS if variant == "ascent" else None)  # fmt: skip
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WosmanipWarning)
        try:
            result = plan_robot(problem, goal_model=s.goal_model, goal_radius=s.goal_radius,
                                walk=s.walk, planner=s.planner)  # fmt: skip
        except InvalidInputError as exc:
            # The plain ascent counts the limit faces in its radius: a start or goal on a limit
            # is refused there (the guided planner takes them).
            return {"status": "refused", "reason": str(exc), "method": "none",
                    "seconds": time.perf_counter() - t0, "length": None, "raw_length": None,
                    "certified": False, "distance_queries": 0, "waypoints": None}  # fmt: skip
    seconds = time.perf_counter() - t0
    stats = result.metadata.get("stats", {})
    return {
        "status": str(result.status),
        "reason": result.reason,
        "method": str(result.method),
        "seconds": seconds,
        "length": result.length if result.success else None,
        "raw_length": stats.get("raw_length") if result.success else None,
        "wos_fraction": stats.get("wos_fraction"),
        "wos_fraction_open": stats.get("wos_fraction_open"),
        "ascent_fallbacks": stats.get("ascent_fallbacks"),
        "certified": bool(result.certified) if result.success else False,
        "distance_queries": result.n_distance_queries,
        "timings": result.timings,
        "waypoints": result.waypoints if result.success else None,
    }


def _run_rrt(problem, is_valid, budget: float, seed: int, edge_resolution: float) -> dict:
    from ..baselines import rrt_connect

    t0 = time.perf_counter()
    res = rrt_connect(is_valid, problem.robot.lower, problem.robot.upper, problem.start,
                      problem.goals[0], time_budget=budget, edge_resolution=edge_resolution,
                      seed=seed, simplify=True)  # fmt: skip
    seconds = time.perf_counter() - t0
    return {
        "status": res.status,
        "reason": res.reason,
        "method": "rrt_connect",
        "seconds": seconds,
        "length": res.length if res.success else None,
        "raw_length": res.raw_length if res.success else None,
        "certified": False,
        "distance_queries": res.n_validity_checks,
        "waypoints": res.waypoints if res.success else None,
    }


def _vamp_missing() -> str | None:
    from ..baselines.vamp import vamp_missing

    return vamp_missing()


def _run_vamp(problem, scene_name: str, robot_name: str, seed: int) -> dict[str, Any]:
    from ..baselines.vamp import mbm_cylinder_as, vamp_primitives, vamp_rrtc

    # VAMP's own MBM conversion: cylinders as capsules, as bounding cuboids in the box scene.
    cylinders = mbm_cylinder_as(scene_name)
    base = {"method": "vamp_rrtc", "certified": False, "distance_queries": None,
            "vamp_cylinders": cylinders}  # fmt: skip
    try:
        primitives = vamp_primitives(problem.scene, cylinder_as=cylinders)
    except InvalidInputError as exc:
        return {**base, "status": "refused", "reason": str(exc), "seconds": 0.0,
                "length": None, "raw_length": None, "waypoints": None}  # fmt: skip
    res = vamp_rrtc(robot_name, problem.robot.planning_joints, problem.start, problem.goals[0],
                    primitives, skip=seed)  # fmt: skip
    return {**base, **res, "vamp_seed_skip": seed}


def _verify(robot, scene, waypoints, row, resolution: float) -> dict[str, Any]:
    from ..verify import verify_waypoints

    if waypoints is None or row["status"] != "reached":
        return {"verified": False, "min_clearance": None, "mid_clearance": None,
                "verify_problems": []}  # fmt: skip
    report = verify_waypoints(robot, scene, waypoints, resolution=resolution)
    mid = report.clearance_between(waypoints, MID_PATH[0], MID_PATH[1])
    return {
        "verified": report.ok,
        "min_clearance": report.min_clearance,
        # The ends of every planner's path are the same near-contact grasp and start; the middle
        # is where planners differ.
        "mid_clearance": mid if np.isfinite(mid) else None,
        "verify_problems": list(report.problems),
    }


# ---------------------------------------------------------------------------------- driver
def run_mbm_benchmark(
    config: MbmConfig,
    progress: Callable[[int, int, str], None] | None = None,
    *,
    cluster: str | None = None,
) -> dict[str, Any]:
    """Run every problem; returns the JSON document (problems, summary, start-up times).

    Args:
        config: what to run.
        progress: called as progress(done, total, label) after each problem.
        cluster: address of a Dask scheduler to run the problems on (``pip install
            "wosmanip[cluster]"``); None runs them here (``config.workers`` processes).
    """
    t0 = time.perf_counter()
    specs = discover(config)
    notes: dict[str, str] = {}
    if config.retreat:
        notes["retreat"] = ("each problem is planned back from its grasp (the request's goal) "
                            "holding the scene object nearest the gripper, taken out of the "
                            "world, to the request's start")  # fmt: skip
    if config.retreat and "vamp" in config.planners:
        # VAMP's scenes have no held objects: its path would ignore the object.
        rest = tuple(p for p in config.planners if p != "vamp")
        if not rest:
            raise InvalidInputError("--retreat needs a planner besides vamp (VAMP's scenes "
                                    "hold no attached object)", name="planners", value="vamp")  # fmt: skip
        notes["vamp"] = "vamp row skipped: VAMP's scenes hold no attached object (--retreat)"
        config = dataclasses.replace(config, planners=rest)
    if "vamp" in config.planners:
        from ..baselines.vamp import vamp_missing, vamp_model_note

        missing = vamp_missing()
        if missing is not None:
            rest = tuple(p for p in config.planners if p != "vamp")
            if not rest:  # not the input's fault: exit 1 through the CLI, one line
                raise WosmanipError(f"nothing to run: {missing}")
            notes["vamp"] = f"vamp row skipped: {missing}"
            config = dataclasses.replace(config, planners=rest)
        else:
            notes["vamp"] = vamp_model_note(config.robot)
    total = len(specs)
    results: list[dict[str, Any]] = []
    warm_up = _warm_up(specs, config) if cluster is None else None
    if cluster is not None:
        results = _run_on_cluster(cluster, specs, config, progress)
    elif config.workers == 1:
        for k, spec in enumerate(specs):
            results.append(run_problem(spec, config))
            if progress is not None:
                progress(k + 1, total, f"{spec.scene_name}#{spec.index}")
    else:
        # Spawned, not forked: a process whose walks have run holds numba's OpenMP threads,
        # and a forked child's walks then give invalid values or hang (libgomp: "fork()
        # called from a process already using GNU OpenMP, this is unsafe").
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=config.workers, mp_context=spawn) as pool:
            futures = [pool.submit(run_problem, spec, config) for spec in specs]
            for k, (spec, fut) in enumerate(zip(specs, futures, strict=True)):
                results.append(fut.result())
                if progress is not None:
                    progress(k + 1, total, f"{spec.scene_name}#{spec.index}")
    doc = {
        "config": json.loads(json.dumps(dataclasses.asdict(config), default=str)),
        "problems": results,
        "summary": summarize(results, config.planners),
        "notes": notes,
        "vamp": _vamp_info(config.robot) if "vamp" in config.planners else None,
        "startup": _startup(config.robot, specs),
        "warm_up": warm_up,
        "wall_seconds": time.perf_counter() - t0,
        "cpu_count": os.cpu_count(),
    }
    from ..planner.result import strict_json

    # Strict JSON: a NaN or inf (a failed plan's length, an empty mean) becomes null.
    return strict_json(json.loads(json.dumps(doc, default=_jsonable)))


#: Budget of the untimed warm-up plan (``_warm_up``) [s].
WARM_UP_BUDGET = 1.0


def _warm_up(specs: list[ProblemSpec], config: MbmConfig) -> dict[str, Any] | None:
    """Plan the first valid problem (among the first three) once, untimed, with
    ``WARM_UP_BUDGET``, so that a cold numba cache compiles before the timed rows instead of
    inside the first one's budget (a fresh checkout's first Fetch row spent 30 s of wall time
    against 10 s, its tree never started); worker processes then read the compiled code from
    the disk cache. Returns the problem and the seconds, or None where no WoS planner runs or
    none of those problems is valid."""
    if not any(p in ("wos", "tree", "ascent") for p in config.planners):
        return None
    quick = dataclasses.replace(config, time_budget=WARM_UP_BUDGET, planners=("wos",))
    for spec in specs[:3]:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", WosmanipWarning)
            done = run_problem(spec, quick)
        if done["valid"]:
            return {"problem": f"{spec.scene_name}#{spec.index}",
                    "seconds": time.perf_counter() - t0}  # fmt: skip
    return None


#: Problems the start-up probe tries, in order, for one whose start or goal the walks' sphere
#: cover reads free.
STARTUP_TRIES = 5


def _startup(robot: str, specs: Sequence[ProblemSpec]) -> dict[str, Any]:
    """The start-up times on the first problem whose start or goal the sphere cover reads free
    (a first walk cannot start outside the domain: Fetch's folded start reads in contact, and
    its first problem's goal too), named as ``problem``; or why the probe failed on each of the
    first ``STARTUP_TRIES`` problems: the rows still count."""
    from .startup import startup_times

    error = "no problem"
    for spec in specs[:STARTUP_TRIES]:
        try:
            return {**startup_times(robot, spec.scene, spec.request),
                    "problem": f"{spec.scene_name}#{spec.index}"}  # fmt: skip
        except RuntimeError as exc:
            error = str(exc)
    return {"robot": robot, "error": error}


#: Seconds a Dask scheduler has to answer before ``--cluster`` gives up.
CLUSTER_CONNECT_TIMEOUT = 10.0

#: Dask scheduler addresses: [protocol://]host:port.
_CLUSTER_ADDRESS = re.compile(
    r"^(?:(?:tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:.]+\]|[\w.-]+):(\d{1,5})$"
)


def check_cluster_address(address: str) -> str:
    """The address of a Dask scheduler, checked for form only: ``[protocol://]host:port`` with
    protocol tcp, tls, ws, wss or ucx and a port in 1..65535 (``tcp://10.0.0.5:8786``).

    Raises:
        InvalidInputError: any other string, named with the expected form.
    """
    match = _CLUSTER_ADDRESS.match(str(address))
    if match is None or not 1 <= int(match.group(2)) <= 65535:
        raise InvalidInputError(
            f"cluster {address!r} is not a Dask scheduler address: expected "
            "[protocol://]host:port, e.g. tcp://10.0.0.5:8786 (protocol tcp, tls, ws, wss or "
            "ucx; port 1 to 65535)",
            name="cluster",
            value=address,
        )
    return str(address)


def _vamp_info(robot: str) -> dict[str, Any]:
    """VAMP's version, robot model and settings, for the JSON."""
    from importlib.metadata import PackageNotFoundError, version

    from ..baselines.vamp import vamp_model_note

    try:
        ver = version("vamp-planner")
    except PackageNotFoundError:
        ver = None
    return {
        "version": ver,
        "planner": "rrtc and simplify, vamp.configure_robot_and_planner_with_kwargs defaults, "
        "Halton sampler skipped by each problem's seed",
        "time": "seconds = wall time around vamp's rrtc and simplify calls; vamp_seconds = "
        "VAMP's own nanoseconds of both",
        "model": vamp_model_note(robot),
    }


def _run_on_cluster(address, specs, config, progress) -> list[dict[str, Any]]:
    check_cluster_address(address)
    try:
        from distributed import Client
    except ImportError as exc:
        raise InvalidInputError(
            "--cluster needs Dask's distributed scheduler: pip install 'wosmanip[cluster]'",
            name="cluster",
            value=address,
        ) from exc
    try:
        client = Client(address, timeout=CLUSTER_CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as exc:  # refused, unknown host, no answer in time
        raise WosmanipError(
            f"--cluster {address}: no Dask scheduler answered within "
            f"{CLUSTER_CONNECT_TIMEOUT:g} s ({type(exc).__name__}); start one there "
            "(dask scheduler) or check the address"
        ) from None
    with client:
        futures = client.map(run_problem, specs, config=config, pure=False)
        results = []
        for k, fut in enumerate(futures):
            results.append(fut.result())
            if progress is not None:
                progress(k + 1, len(specs), f"{specs[k].scene_name}#{specs[k].index}")
    return results


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return str(obj)


# --------------------------------------------------------------------------------- summary
def summarize(results: Sequence[dict[str, Any]], planners: Sequence[str]) -> list[dict[str, Any]]:
    """One row per (scene, planner) and per planner over all scenes ("all")."""
    scenes = sorted({r["scene"] for r in results})
    out = []
    for planner in planners:
        for scene in [*scenes, "all"]:
            probs = [r for r in results if scene in ("all", r["scene"])]
            valid = [r for r in probs if r["valid"]]
            rows = [row for r in valid for row in r["rows"] if row["planner"] == planner]
            out.append(_summary_row(scene, planner, len(probs), rows))
    return out


def _stat(values, fn) -> float | None:
    vals = [v for v in values if v is not None]
    return float(fn(vals)) if vals else None


def _summary_row(scene: str, planner: str, n_problems: int, rows: list[dict]) -> dict[str, Any]:
    solved = [r for r in rows if r["status"] == "reached"]
    verified = [r for r in solved if r["verified"] and (planner in UNCERTIFIED or r["certified"])]
    times = [r["seconds"] for r in rows]
    statuses: dict[str, int] = {}
    for r in rows:
        if not (r["status"] == "reached" and r["verified"]):
            key = r["status"] if r["status"] != "reached" else "not verified"
            statuses[key] = statuses.get(key, 0) + 1
    methods: dict[str, int] = {}
    for r in verified:
        methods[r["method"]] = methods.get(r["method"], 0) + 1
    return {
        "scene": scene,
        "planner": planner,
        "problems": n_problems,
        "valid": len(rows),
        "solved": len(solved),
        "verified": len(verified),
        "success_rate": len(verified) / len(rows) if rows else None,
        "median_time_s": _stat(times, np.median),
        "p95_time_s": _stat(times, lambda v: np.percentile(v, 95)),
        "median_raw_length": _stat([r["raw_length"] for r in verified], np.median),
        "median_length": _stat([r["length"] for r in verified], np.median),
        "median_min_clearance_m": _stat([r["min_clearance"] for r in verified], np.median),
        "worst_min_clearance_m": _stat([r["min_clearance"] for r in verified], np.min),
        "median_mid_clearance_m": _stat([r.get("mid_clearance") for r in verified], np.median),
        "methods": methods,
        "median_wos_fraction": _stat([r.get("wos_fraction") for r in verified], np.median),
        "median_phase_s": _phases(rows),
        "median_vamp_time_s": _stat([r.get("vamp_seconds") for r in rows], np.median),
        "failures": statuses,
    }


#: The planner's phases (``PlanResult.timings`` keys) in the cost table, in planning order.
PHASES = ("escape_s", "tree_s", "guide_shortcut_s", "ascent_s", "walks_s", "shortcut_s")


def _phases(rows: list[dict]) -> dict[str, float | None]:
    """Median seconds of each phase over the rows that report timings (WoS planners), and
    ``setup_s``: the row's time outside the planner (validity check, domain build), so that
    the phases and the setup add up to about the row's time. ``walks_s`` is inside
    ``ascent_s``."""
    timed = [r for r in rows if r.get("timings")]
    out = {k: _stat([r["timings"].get(k, 0.0) for r in timed], np.median) for k in PHASES}
    out["setup_s"] = _stat([r["seconds"] - r["timings"]["total_s"] for r in timed], np.median)
    return out


def format_report(doc: dict[str, Any]) -> str:
    """The printed table."""
    head = _point_cloud_line(doc)
    cols = ("scene", "planner", "valid", "verified", "median s", "p95 s", "raw len", "len",
            "clear mm", "mid mm", "how found / failures")  # fmt: skip
    widths = (17, 11, 5, 8, 8, 8, 7, 6, 8, 6, 0)
    lines = ["  ".join(f"{c:>{w}s}" if w else c for c, w in zip(cols, widths, strict=True))]

    def fmt(v, spec, scale=1.0):
        return f"{v * scale:{spec}}" if v is not None else "-"

    def secs(v):
        # VAMP plans in well under a millisecond: small times in ms rather than "0.00".
        if v is not None and v < 0.01:
            return f"{v * 1e3:.2f}ms"
        return fmt(v, ".2f")

    for s in doc["summary"]:
        how = ", ".join(f"{k} {v}" for k, v in sorted(s["methods"].items()))
        fail = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items()))
        text = "; ".join(t for t in (how, fail and f"failed: {fail}") if t)
        cells = (
            s["scene"],
            s["planner"],
            str(s["valid"]),
            f"{s['verified']}/{s['valid']}",
            secs(s["median_time_s"]),
            secs(s["p95_time_s"]),
            fmt(s["median_raw_length"], ".2f"),
            fmt(s["median_length"], ".2f"),
            fmt(s["median_min_clearance_m"], ".1f", 1000.0),
            fmt(s["median_mid_clearance_m"], ".1f", 1000.0),
            text,
        )
        lines.append(
            "  ".join(f"{c:>{w}s}" if w else c for c, w in zip(cells, widths, strict=True))
        )
    for s in doc["summary"]:
        phases = s.get("median_phase_s") or {}
        if s["scene"] == "all" and any(v is not None for v in phases.values()):
            lines.append(
                f"{s['planner']} median phase times [s]: "
                + ", ".join(f"{k[:-2]} {v:.3f}" for k, v in phases.items() if v is not None)
                + " (walks are part of the ascent)"
            )
    for s in doc["summary"]:
        if s["scene"] == "all" and s.get("median_vamp_time_s") is not None:
            lines.append(
                f"{s['planner']}: times are wall time around VAMP's planning + simplification "
                f"calls; VAMP's own count has median {s['median_vamp_time_s'] * 1e3:.3f} ms"
            )
    lines += [f"note ({k}): {v}" for k, v in sorted((doc.get("notes") or {}).items())]
    held = [p["held"] for p in doc["problems"] if p.get("held")]
    if held:
        counts = {h: held.count(h) for h in dict.fromkeys(held)}
        lines.append("held objects: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    lifts = [p["lift"] for p in doc["problems"] if p.get("lift")]
    if lifts:
        ok = [x for x in lifts if x["verified"]]
        heights = sorted(x["height_m"] for x in lifts)
        lines.append(
            f"lifted off their supports first (the object resting on them at the grasp): "
            f"{len(lifts)}, {len(ok)} certified with the object-support contact allowed, "
            f"{heights[0] * 1e3:.0f} to {heights[-1] * 1e3:.0f} mm; the paths start after it"
        )
    invalid = [p for p in doc["problems"] if not p["valid"]]
    if invalid:
        lines.append(f"invalid problems (not counted): {len(invalid)}")
        lines += [f"  {p['scene']}#{p['problem']}: {p['invalid_reason']}" for p in invalid]
    warm = doc.get("warm_up")
    if warm:
        lines.append(
            f"warm-up: {warm['problem']} planned once untimed in {warm['seconds']:.1f} s "
            f"(a {WARM_UP_BUDGET:g} s budget; on a cold cache it compiles), not counted"
        )
    st = doc.get("startup") or {}
    if st.get("error"):
        lines.append(f"start-up: not measured ({st['error']})")
    elif st:
        lines.append(
            f"start-up ({st.get('problem', 'the first problem')}): import wosmanip "
            f"{st['import_s']:.2f} s; plan command to first walk {st['first_walk_s']:.2f} s; "
            f"plan command minus planning {st.get('cli_overhead_s', float('nan')):.2f} s "
            "(warm cache)"
        )
    lines.append(
        f"wall time {doc['wall_seconds']:.0f} s on {doc['cpu_count']} cores; verified = the path "
        "passed wosmanip verify (WoS and tree: and is certified; rrt_connect and vamp: verify "
        "alone); clear = median minimum "
        "clearance; mid = the same over the middle 80 % of the path's length"
    )
    return "\n".join([*head, *lines])


def _point_cloud_line(doc: dict[str, Any]) -> list[str]:
    """The header line of a ``--point-cloud`` run: the spacing, radius and cloud sizes."""
    config = doc.get("config") or {}
    if config.get("point_cloud") is None:
        return []
    n = [p["point_cloud"]["points"] for p in doc["problems"] if p.get("point_cloud")]
    size = f"{int(np.median(n)):,} points median ({min(n):,} to {max(n):,})" if n else "no scene"
    return [f"point clouds: every obstacle sampled on its surface every "
            f"{config['point_cloud'] * 1000:g} mm, point radius "
            f"{config['point_radius'] * 1000:g} mm; {size}; verified against the points"]  # fmt: skip
