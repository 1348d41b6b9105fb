"""``wosmanip plan``: its arguments, the problem and settings it hands to
``wosmanip.planning``, and what it prints."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

from ..errors import WosmanipError
from ._common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    PROG,
    UsageError,
    cpu_cores,
    flag_error,
    joint_value,
    parse_number,
    positive_seconds,
    signals,
    walk_count,
)
from .attach import attach_arguments, attached_problem
from .outputs import OutLock, check_out, warn_model_name, write_run
from .timing import print_timing, timing_arguments, timing_settings


# --------------------------------------------------------------------------- plan
def plan_arguments(p: argparse.ArgumentParser) -> None:
    from ..planning import ARM_DEFAULTS, DISTANCES, GOAL_MODELS, PAPER_DEFAULTS, STRATEGIES
    from ..walk.backends import BACKENDS

    def both(key: str, unit: str = "") -> str:
        return (
            f"(default {PAPER_DEFAULTS[key]:g}{unit} for the RR arm, "
            f"{ARM_DEFAULTS[key]:g}{unit} for 7-DoF arms)"
        )

    p.add_argument(
        "--robot", required=True, help="robot name (see 'wosmanip robots') or a URDF path"
    )
    p.add_argument(
        "--srdf",
        type=Path,
        default=None,
        metavar="PATH",
        help="SRDF whose disabled collision pairs leave the self-collision check (default: the "
        "named robot's; for a URDF without one, one is generated, as MoveIt's setup assistant "
        "does, and its path recorded in path.json)",
    )
    p.add_argument(
        "--group",
        default=None,
        metavar="NAME",
        help="SRDF planning group whose joints plan (a <chain>, <joint>s, <link>s or subgroups, "
        "as MoveIt reads them); every other 1-DoF joint is held at --hold's value, else the "
        "request's start_state value (default: the request's group_name; without either, every "
        "joint that is not locked plans)",
    )
    p.add_argument(
        "--package-dir",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help="a folder searched for package://NAME/... meshes (as DIR/NAME/...), before the "
        "URDF's own folder and its parents; may be repeated",
    )
    p.add_argument(
        "--hold",
        action="append",
        default=[],
        metavar="JOINT=VALUE",
        help="hold a joint outside the planning group at VALUE [rad or m] (in place of the "
        "request's start_state value); may be repeated",
    )
    p.add_argument(
        "--scene",
        type=Path,
        default=None,
        help="scene YAML (ours or MoveIt's); a path under robots/ that does not exist names the "
        "shipped file (robots/scenes/table.yaml works from any folder); the RR arm defaults to "
        "robots/rr_scene.yaml",
    )
    p.add_argument(
        "--start", type=joint_value, nargs="+", metavar="Q", help="start joint values [rad]"
    )
    p.add_argument(
        "--goal", type=joint_value, nargs="+", metavar="Q", help="goal joint values [rad]"
    )
    p.add_argument(
        "--goal-pose",
        type=float,
        nargs=7,
        metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
        default=None,
        help="a pose goal in place of --goal: position [m] and quaternion of --goal-frame in the "
        "robot's root frame; its collision-free IK solutions become the goal set",
    )
    p.add_argument(
        "--goal-frame",
        default=None,
        help="the frame --goal-pose places (default: the robot's end-effector frame, "
        "panda_hand_tcp for the Panda)",
    )
    p.add_argument(
        "--goal-position-tolerance",
        type=float,
        default=1e-4,
        metavar="M",
        help="pose goal: radius the frame origin must reach [m] (default 1e-4)",
    )
    p.add_argument(
        "--goal-orientation-tolerance",
        type=float,
        default=1e-3,
        metavar="RAD",
        help="pose goal: bound on each rotation-vector component of the orientation error "
        "[rad] (default 1e-3)",
    )
    p.add_argument(
        "--ik-seeds",
        type=int,
        default=64,
        metavar="N",
        help="pose goal: random IK seeds besides the start (default 64)",
    )
    p.add_argument(
        "--goal-order",
        choices=("distance", "clearance"),
        default="distance",
        help="pose goal: the IK solution planned to first: nearest the start in joint space "
        "(default) or with the largest exact clearance",
    )
    p.add_argument(
        "--request",
        type=Path,
        default=None,
        help="MoveIt motion-plan request YAML, in place of --start and --goal; its "
        "allowed_planning_time is the time budget unless --time-budget is given",
    )
    p.add_argument(
        "--strategy",
        choices=list(STRATEGIES),
        default=None,
        help="ascent: gradient ascent on the goal's potential (the paper's; default for the RR "
        "arm); guided: WoS ascent through sub-goals on a certified ball-tree guide, for goals "
        "behind obstacles (default for 7-DoF arms)",
    )
    p.add_argument(
        "--distance",
        choices=sorted(DISTANCES),
        default=None,
        help="C-space distance backend: "
        + "; ".join(
            f"{k}: {'a proven lower bound' if v.lower_bound else 'approximate, not certified'}"
            for k, v in sorted(DISTANCES.items())
        )
        + " (default: ik-conservative for the RR arm among one point obstacle, spheres "
        "otherwise; ik is the paper's)",
    )
    p.add_argument(
        "--goal-model",
        choices=list(GOAL_MODELS),
        default=None,
        help="point source (the paper's; default for the RR arm) or goal ball (default for "
        "7-DoF arms)",
    )
    p.add_argument(
        "--goal-radius",
        type=float,
        default=None,
        help="goal-ball radius [rad] " + both("goal_radius"),
    )
    p.add_argument(
        "--screening", type=float, default=None, help="screening c >= 0 " + both("screening")
    )
    p.add_argument(
        "--walks", type=walk_count, default=None, help="walks per estimate " + both("n_walks")
    )
    p.add_argument(
        "--eps", type=float, default=None, help="epsilon-shell width [rad] " + both("eps")
    )
    p.add_argument(
        "--importance",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="importance sampling toward the goal (default: on with a goal ball)",
    )
    p.add_argument("--reflecting", action="store_true", help="reflecting (Neumann) joint limits")
    p.add_argument(
        "--step-max", type=float, default=None, help="nominal step s_ub [rad] " + both("step_max")
    )
    p.add_argument(
        "--step-fraction",
        type=float,
        default=None,
        help="largest step as a fraction of the safe radius, in (0, 1) " + both("step_fraction"),
    )
    p.add_argument("--max-steps", type=int, default=2000, help="planner step budget")
    p.add_argument(
        "--time-budget",
        type=positive_seconds,
        default=None,
        help="planner time budget [s] (default: the request's allowed_planning_time, else none "
        "for the RR arm and 60 s for 7-DoF arms)",
    )
    p.add_argument(
        "--simplify",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="certified shortcutting of the guided path (default on)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="any other planner setting, e.g. --set lookahead=0.3 --set tree.max_nodes=20000 "
        "(the fields of PlannerSettings and TreeSettings, see 'wosmanip.planner')",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=None,
        help="walk threads (default: all cores; more than the cores are capped, with a warning)",
    )
    p.add_argument(
        "--backend",
        choices=sorted(BACKENDS),
        default=None,
        help="who runs the walks: compiled (one parallel numba loop; the default where the "
        "distance is compiled) or lockstep (a batched Python distance call per step); both "
        "give the same bits",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/plan"),
        help="output folder for path.json (default out/plan)",
    )
    attach_arguments(p)
    p.add_argument("--html", action="store_true", help="also write replay.html next to path.json")
    p.add_argument(
        "--force",
        action="store_true",
        help="replace the results of another robot (or an unreadable path.json) in --out",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--timing",
        action="store_true",
        help="also time the path (as 'wosmanip time' does): path.json gains the trajectory, "
        "and trajectory.yaml, trajectory.csv and joint_space.png are written next to it",
    )
    timing_arguments(p)


def _planner_overrides(items: Sequence[str]) -> dict:
    """``--set KEY=VALUE`` items as PlannerSettings keyword arguments (``tree.KEY`` nested)."""

    from ..planner.ball_tree import TreeSettings
    from ..planner.settings import PlannerSettings

    fields = {f.name: f for f in dataclasses.fields(PlannerSettings)}
    tree_fields = {f.name: f for f in dataclasses.fields(TreeSettings)}
    out: dict = {}
    tree: dict = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        table, name = (tree_fields, key[5:]) if key.startswith("tree.") else (fields, key)
        if not sep or name not in table or name == "tree":
            valid = sorted(k for k in fields if k != "tree") + [f"tree.{k}" for k in tree_fields]
            raise UsageError(f"--set {item!r}: expected KEY=VALUE with KEY one of {valid}")
        if table is fields and name in _OWN_FLAGS:
            raise UsageError(f"--set {item!r}: {name} has its own flag, use {_OWN_FLAGS[name]}")
        kind = type(table[name].default)
        try:
            if kind is bool:
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                value = text.lower() in ("true", "1", "yes")
            elif kind is int:
                value = int(parse_number(text))
            elif kind is float:
                value = float(parse_number(text))
            else:
                value = text
        except ValueError:
            raise UsageError(
                f"--set {item!r}: {name} takes a {kind.__name__}, got {text!r}"
            ) from None
        (tree if table is tree_fields else out)[name] = value
    if tree:
        out["tree"] = TreeSettings(**tree)
    return out


_OWN_FLAGS = {
    "strategy": "--strategy",
    "step_max": "--step-max",
    "step_fraction": "--step-fraction",
    "max_steps": "--max-steps",
    "time_budget": "--time-budget",
    "progress": "--quiet",
    "simplify": "--simplify/--no-simplify",
}

#: Files of a previous ``wosmanip plan`` (or ``make demo``) run, replaced (or removed) once the
#: new run's files are written.


def run_plan(args: argparse.Namespace) -> int:
    try:
        return _plan_command(args)
    except WosmanipError as exc:
        flagged = flag_error(exc, args.overrides)
        if flagged is exc:
            raise
        raise flagged from exc


def _holds(items: Sequence[str]) -> dict[str, float]:
    """``--hold JOINT=VALUE`` options as name -> value."""
    out: dict[str, float] = {}
    for item in items:
        name, eq, text = item.partition("=")
        name = name.strip()
        try:
            value = joint_value(text.strip()) if eq and name else None
        except argparse.ArgumentTypeError as exc:
            raise UsageError(f"--hold {item}: {exc}") from None
        if value is None:
            raise UsageError(f"--hold {item!r}: expected JOINT=VALUE, e.g. --hold head_pan=0.1")
        if name in out:
            raise UsageError(f"--hold {name} is given twice")
        out[name] = value
    return out


def load_planned_robot(args: argparse.Namespace, request=None):
    """The robot ``plan`` plans: ``--robot`` with ``--srdf``, ``--package-dir``, the group
    (``--group``, else the request's group_name where the robot has an SRDF) and the held
    joints (``--hold``, else the request's start_state)."""
    from ..robot import load_robot
    from ..robot.model import has_srdf, packaged_path

    srdf = None if args.srdf is None else packaged_path(args.srdf)
    group = args.group
    if group is None and request is not None and request.group_name:
        if has_srdf(args.robot, srdf):
            group = request.group_name
        else:
            print(f"{PROG}: warning: the request plans group {request.group_name!r}, but robot "
                  f"{args.robot!r} has no SRDF (--srdf): every joint plans", file=sys.stderr)  # fmt: skip
    holds = _holds(args.hold)
    return load_robot(
        args.robot,
        srdf=srdf,
        package_dirs=args.package_dir or None,
        group=group,
        locked=holds or None,
        start_state=None if request is None else request.start,
    )


def _print_held(robot) -> None:
    """The group planned, the joints held and the start-state joints not taken, one line each."""
    group = f"group {robot.group!r}: " if robot.group is not None else ""
    print(f"planned    {group}{robot.dim} joints; {len(robot.locked)} held")
    if robot.state_notes:
        reasons: dict[str, list[str]] = {}
        for joint, why in robot.state_notes.items():
            reasons.setdefault(why, []).append(joint)
        text = "; ".join(f"{', '.join(js)} ({why})" for why, js in reasons.items())
        print(f"start      not taken from start_state: {text}")


def _plan_command(args: argparse.Namespace) -> int:
    from ..robot.model import packaged_path

    request = None
    if args.request is not None:
        from ..scene import load_motion_request

        request = load_motion_request(packaged_path(args.request))
    if args.hold and args.group is None and (request is None or not request.group_name):
        raise UsageError("--hold holds joints outside a planning group: give --group (or a "
                         "--request with a group_name)")  # fmt: skip
    robot = load_planned_robot(args, request)
    check_out(args.out, robot, args.force)
    with OutLock(args.out):
        return _plan_locked(args, robot, request)


def _plan_locked(args: argparse.Namespace, robot, request=None) -> int:
    """``plan`` once its ``--out`` folder is locked."""
    from ..planning import (
        GOAL_MODELS,
        RobotProblem,
        configuration_vector,
        default_settings,
        plan_robot,
        settings_for,
    )
    from ..robot.model import default_scene, packaged_path
    from ..scene import load_scene

    folder = args.out
    check_out(folder, robot, args.force)  # again, under the lock
    timing = timing_settings(args, robot) if args.timing else None
    scene_path = default_scene(robot) if args.scene is None else packaged_path(args.scene)
    if scene_path is None:
        raise UsageError(f"--scene is required for robot {robot.name!r}")
    scene = load_scene(scene_path)
    warn_model_name(scene_path, robot, "scene")
    request_time = None
    goal_pose = None
    if args.goal_frame is not None and args.goal_pose is None:
        raise UsageError("--goal-frame names the frame of --goal-pose; give --goal-pose too")
    if args.request is not None:
        if args.start is not None or args.goal is not None or args.goal_pose is not None:
            raise UsageError(
                "give either --request or --start with --goal or --goal-pose, not both"
            )
        warn_model_name(packaged_path(args.request), robot, "request")
        problem = RobotProblem.from_request(request, robot, scene, scene_path=scene_path)
        goal_pose = problem.goal_pose
        request_time = request.allowed_planning_time or None
    else:
        if args.goal is not None and args.goal_pose is not None:
            raise UsageError("give --goal or --goal-pose, not both")
        if args.start is None or (args.goal is None and args.goal_pose is None):
            raise UsageError("--start and --goal are required (or --goal-pose, or --request)")
        start = configuration_vector(args.start, "start")
        if args.goal_pose is not None:
            from ..pose import PoseGoal

            goals = None
            goal_pose = PoseGoal(
                position=args.goal_pose[:3],
                quaternion=args.goal_pose[3:],
                frame=args.goal_frame,
                position_tolerance=args.goal_position_tolerance,
                orientation_tolerance=args.goal_orientation_tolerance,
            )
        else:
            goals = configuration_vector(args.goal, "goal")[None, :]
        if scene.attached:  # a MoveIt scene whose robot state holds objects
            from ..robot.attached import resolve_attached

            robot = robot.attach(resolve_attached(robot, scene.attached, start))
        problem = RobotProblem(robot=robot, scene=scene, scene_path=scene_path, start=start,
                               goals=goals, goal_pose=goal_pose)  # fmt: skip
    problem = attached_problem(args, problem)
    goal_set = None
    if goal_pose is not None:
        from ..goal_set import GoalSetSettings
        from ..robot.ik import IKSettings

        goal_set = GoalSetSettings(
            ik=IKSettings(n_seeds=args.ik_seeds, seed=args.seed), order=args.goal_order
        )
    threads = args.threads
    if threads is not None and threads > cpu_cores():
        print(
            f"{PROG}: warning: --threads {threads} is more than the {cpu_cores()} cores; "
            f"using {cpu_cores()}",
            file=sys.stderr,
        )
        threads = cpu_cores()
    goal_model = args.goal_model or default_settings(robot)["goal_model"]
    if args.goal_radius is not None and not GOAL_MODELS[goal_model].radius:
        with_radius = [k for k, v in GOAL_MODELS.items() if v.radius]
        raise UsageError(
            f"--goal-radius {args.goal_radius:g} is the radius of a goal ball; goal model "
            f"{goal_model!r} (--goal-model {goal_model}) has none: add --goal-model "
            f"{' or '.join(with_radius)}, or drop --goal-radius"
        )
    overrides = _planner_overrides(args.overrides)
    if args.simplify is not None:
        overrides["simplify"] = args.simplify
    settings = settings_for(
        robot,
        {
            "n_walks": args.walks,
            "eps": args.eps,
            "screening": args.screening,
            "importance": args.importance,
            "n_threads": threads,
            "backend": args.backend,
            "goal_model": args.goal_model,
            "goal_radius": args.goal_radius,
            "strategy": args.strategy,
            "step_max": args.step_max,
            "step_fraction": args.step_fraction,
            "max_steps": args.max_steps,
            "time_budget": args.time_budget or request_time,
            "progress": not args.quiet,
            **overrides,
        },
        seed=args.seed,
    )
    result = plan_robot(
        problem,
        distance=args.distance,
        goal_model=settings.goal_model,
        goal_radius=settings.goal_radius,
        reflecting=args.reflecting,
        walk=settings.walk,
        planner=settings.planner,
        metadata={"command": " ".join(sys.argv)},
        goal_set=goal_set,
    )
    if signals["terminated"] and result.status == "interrupted":
        result = dataclasses.replace(result, reason=result.reason.replace("Ctrl-C", "SIGTERM"))
    if timing is not None and result.success:
        from ..trajectory.timing import time_result

        result = time_result(result, robot, timing)
    out = folder / "path.json"
    written = write_run(result, robot, folder, html=args.html)
    t = result.timings
    print(f"status     {result.status}: {result.reason}")
    if result.certified:
        certificate = "certified: True"
    elif not result.lower_bound and len(result.waypoints) > 1:
        certificate = f"certified: False, approximate distance {result.metadata.get('distance')!r}"
        certificate += ", not certified"
    else:
        certificate = f"certified: False, {result.uncertified_reason}"
    print(
        f"length     {result.length:.4f} rad over {len(result.waypoints) - 1} segments "
        f"({certificate}; found by {result.method})"
    )
    raw = result.metadata.get("stats", {}).get("raw_length")
    if raw is not None:
        print(f"raw        {raw:.4f} rad before certified shortcutting")
    print(
        f"time       {t['total_s']:.2f} s ({t['walks_s']:.2f} s in walks, "
        f"{t['per_step_s'] * 1e3:.1f} ms per step)"
    )
    print(f"cost       {result.n_walks} walks, {result.n_distance_queries} distance queries")
    if robot.group is not None or robot.state_notes:
        _print_held(robot)
    for held in result.metadata.get("attached") or ():
        touch = ", ".join(held["touch_links"]) or "no other link"
        print(f"holding    {held['name']} on {held['link']} ({len(held['shapes'])} shape(s); "
              f"may touch {touch})")  # fmt: skip
    pose = result.metadata.get("pose_goal")
    if pose is not None:
        _print_pose_goal(pose, result)
    print(f"wrote      {out}")
    if result.trajectory is not None:
        print_timing(result.trajectory)
    elif timing is not None:
        print("timing     skipped: the plan did not reach its goal")
    for extra in written[1:]:
        print(f"wrote      {extra}")
    if result.status == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_OK if result.success else EXIT_FAILED


def _print_pose_goal(pose: dict, result) -> None:
    print(
        f"pose goal  {pose['frame']}: {pose['n_found']} distinct IK solutions from "
        f"{pose['n_seeds']} seeds, {pose['n_in_collision']} in collision, {pose['n_kept']} kept "
        f"(ordered by {pose['order']}); IK and checks {pose['goal_set_s']:.2f} s, planning "
        f"{result.timings['total_s']:.2f} s"
    )
    if pose.get("reached") is not None:
        k = pose["reached"]
        err = max(abs(x) for x in pose["reached_orientation_error_rad"])
        print(
            f"reached    goal {k} of {pose['n_kept']} ({pose['distances_rad'][k]:.3f} rad from "
            f"the start, clearance {pose['clearances_m'][k] * 1e3:.2f} mm); pose error by FK "
            f"{pose['reached_position_error_m']:.2g} m, {err:.2g} rad"
        )
