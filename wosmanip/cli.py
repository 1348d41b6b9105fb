"""The ``wosmanip`` command line.

Every subcommand is a ``Command``: a function that adds its arguments and a function that runs it
and returns the exit code. ``COMMANDS`` maps names to commands, or to a ``Group`` of them for
two-word commands such as ``bench engine``; ``main`` builds the parser from it. Adding ``plan``,
``time``, ``replay``, ``verify``, ``robots``, ``figures`` or ``bench plan`` is one entry and two
functions.

Exit codes: 0 success; 1 a run failed (with a traceback: it is a bug or an environment problem);
2 bad input (bad options, invalid values, an output path that cannot be written: OSErrors there are
turned into ``UsageError``, and a ``plan --out`` folder another plan is writing into),
reported as one line ``wosmanip: error: ...`` on stderr; 130 interrupted by Ctrl-C (SIGINT), 143
terminated by SIGTERM, which is handled as Ctrl-C is (``plan`` writes the path so far).

Library code never prints; this module does.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .errors import InvalidInputError, WosmanipError

__all__ = ["COMMANDS", "Command", "Group", "main"]

PROG = "wosmanip"
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_TERMINATED = 128 + 15  # SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would raise KeyboardInterrupt, so that every path that
    handles Ctrl-C (a partial path written, walks stopped) handles it too."""


#: Set by the SIGTERM handler ``main`` installs: the run ends with ``EXIT_TERMINATED``.
_signals = {"terminated": False}


class UsageError(Exception):
    """Bad command-line input; ``main`` reports it in one line and returns 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises ``UsageError`` instead of printing usage and exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


@dataclass(frozen=True)
class Command:
    """A subcommand.

    Attributes:
        help: one-line summary shown in the parent's ``--help``.
        add_arguments: adds the subcommand's options to its parser.
        run: runs it on the parsed arguments; returns the exit code.
        description: longer text for the subcommand's own ``--help``.
    """

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    description: str = ""


@dataclass(frozen=True)
class Group:
    """A command with subcommands (``bench engine``, later ``bench plan``)."""

    help: str
    commands: dict[str, Command | Group] = field(default_factory=dict)


# --------------------------------------------------------------------------- bench engine
def _walk_count(text: str) -> int:
    """argparse type: a walk count written as 1000, 1e5 or 10**5, at most ``MAX_WALKS``."""
    from .walk.settings import MAX_WALKS

    try:
        value = _parse_number(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"not a walk count: {text!r}") from None
    if not value.is_integer() or value < 1:
        raise argparse.ArgumentTypeError(f"a walk count must be an integer >= 1, got {text!r}")
    if value > MAX_WALKS:
        raise argparse.ArgumentTypeError(
            f"{text} walks is more than the limit of {MAX_WALKS:.0e} walks per estimate (the "
            "engine runs walks in constant memory, so only time bounds them: that many take "
            "hours)"
        )
    return int(value)


def _parse_number(text: str) -> float:
    """Parse "1000", "1e5" or "10**5" / "10^5" as a number (no eval)."""
    for op in ("**", "^"):
        if op in text:
            base, _, exp = text.partition(op)
            return float(base) ** float(exp)
    return float(text)


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not value > 0:  # also refuses NaN
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0, got {text!r}")
    return value


def _joint_value(text: str) -> float:
    """argparse type: a joint value [rad]; NaN and infinities are named as such."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a joint value: {text!r}") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"{text!r} is NaN, not a joint value")
    if math.isinf(value):
        raise argparse.ArgumentTypeError(f"{text!r} is infinite, not a joint value")
    return value


def _bench_engine_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json",
        metavar="PATH",
        type=Path,
        default=None,
        help="also write the results as JSON to PATH (parent folders are created)",
    )
    p.add_argument(
        "--walks",
        metavar="N",
        type=_walk_count,
        nargs="+",
        default=None,
        help="walk counts to time (default 1e3 1e4 1e5 1e6; --quick: 1e3 5e3)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="a smoke run: small walk counts, one timed run per case",
    )
    p.add_argument(
        "--numpy-limit",
        metavar="SECONDS",
        type=_positive_seconds,
        default=60.0,
        help="skip numpy cases estimated to take longer than this (default 60)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--rr-path-walks",
        metavar="N",
        type=_walk_count,
        default=None,
        help="walks per estimate of the RR-path row, the paper's RR path planned with the grid "
        "search and with the scan of the IK points (default 1e5; --quick: 2000)",
    )
    p.add_argument("--no-rr-path", action="store_true", help="skip the RR-path row")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _run_bench_engine(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .bench import engine as bench

    walks = args.walks or (bench.QUICK_WALKS if args.quick else bench.DEFAULT_WALKS)
    config = bench.BenchConfig(
        walks=tuple(walks),
        repeats=1 if args.quick else None,
        numpy_limit_s=args.numpy_limit,
        seed=args.seed,
        rr_path_walks=None
        if args.no_rr_path
        else args.rr_path_walks or (2_000 if args.quick else 10**5),
    )
    if args.json is not None:
        _check_writable(args.json)

    bar = tqdm(
        total=bench.n_cases(config), file=sys.stderr, disable=args.quiet, unit="case", leave=False
    )

    def progress(index: int, total: int, label: str) -> None:
        bar.update(index - bar.n)
        bar.set_description_str(label)

    try:
        result = bench.run_benchmark(config, progress=progress)
    finally:
        bar.close()

    print(bench.format_report(result))
    if args.json is not None:
        _write_json(args.json, result.to_json())
        print(f"wrote {args.json}")
    return EXIT_OK


# --------------------------------------------------------------------------- bench plan
def _bench_plan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--json",
        metavar="PATH",
        type=Path,
        default=None,
        help="also write every row and the summary as JSON to PATH",
    )
    p.add_argument("--panda", type=int, default=51, help="Panda problems (default 51)")
    p.add_argument("--xarm7", type=int, default=21, help="xArm7 problems (default 21)")
    p.add_argument(
        "--time-budget",
        type=_positive_seconds,
        default=20.0,
        help="per plan and planner [s] (default 20)",
    )
    p.add_argument("--quick", action="store_true", help="2 problems per robot, 10 s budget")
    p.add_argument("--seed", type=int, default=0, help="problem-set and planner seed")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _run_bench_plan(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .bench import plan as bench

    if args.json is not None:
        _check_writable(args.json)
    counts = {"panda": 2, "xarm7": 2} if args.quick else {"panda": args.panda, "xarm7": args.xarm7}
    config = bench.PlanBenchConfig(
        problems={k: v for k, v in counts.items() if v > 0},
        time_budget=10.0 if args.quick else args.time_budget,
        seed=args.seed,
    )
    bar = tqdm(total=1, file=sys.stderr, disable=args.quiet, unit="plan", leave=False)

    def progress(index: int, total: int, label: str) -> None:
        bar.total = total
        bar.update(index - bar.n)
        bar.set_description_str(label)

    try:
        doc = bench.run_plan_benchmark(config, progress=progress)
    finally:
        bar.close()
    print(bench.format_report(doc))
    if args.json is not None:
        _write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


# --------------------------------------------------------------------------- bench mbm, startup
def _bench_mbm_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "folder",
        nargs="?",
        type=Path,
        default=None,
        help="folder of scene folders with sceneNNNN.yaml/requestNNNN.yaml pairs (default: the "
        "robot's shipped MotionBenchMaker development subset, robots/mbm/<robot>)",
    )
    p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write JSON to PATH")
    p.add_argument(
        "--robot",
        default="panda",
        help="robot name (default panda; panda-mbm, ur5, fetch and baxter are the robots the "
        "problems were made for): it plans each request's group_name and holds every other "
        "joint at its start_state",
    )
    p.add_argument(
        "--planners",
        nargs="+",
        choices=("wos", "tree", "ascent", "rrt_connect", "vamp"),
        default=["wos", "rrt_connect"],
        help="planners to run side by side (default wos rrt_connect); tree is the certified "
        "ball-tree guide without the WoS ascent, ascent the plain ascent on the goal's "
        "potential with the former 7-DoF settings, vamp VAMP's RRT-Connect and simplifier "
        "(optional: `make vamp` builds it; skipped with a note where it cannot be imported)",
    )
    p.add_argument(
        "--time-budget",
        type=_positive_seconds,
        default=None,
        help="per plan and planner [s] (default: each request's allowed_planning_time, as "
        "`wosmanip plan --request` uses it; 60 where a request has none)",
    )
    p.add_argument("--scenes", nargs="+", default=None, help="only these scene folders")
    p.add_argument("--limit", type=int, default=None, help="first N problems of each scene")
    p.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    p.add_argument(
        "--cluster",
        metavar="ADDRESS",
        default=None,
        help="run the problems on a Dask scheduler at ADDRESS (pip install 'wosmanip[cluster]')",
    )
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _run_bench_mbm(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .bench import mbm as bench

    if args.cluster is not None:
        bench.check_cluster_address(args.cluster)
    if args.json is not None:
        _check_writable(args.json)
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be >= 1, got {args.limit}")
    config = bench.MbmConfig(
        folder=args.folder,
        robot=args.robot,
        planners=tuple(args.planners),
        time_budget=args.time_budget,
        scenes=tuple(args.scenes) if args.scenes else None,
        limit=args.limit,
        workers=args.workers,
        seed=args.seed,
    )
    bar = tqdm(total=1, file=sys.stderr, disable=args.quiet, unit="problem", leave=False)

    def progress(done: int, total: int, label: str) -> None:
        bar.total = total
        bar.update(done - bar.n)
        bar.set_description_str(label)

    try:
        doc = bench.run_mbm_benchmark(config, progress=progress, cluster=args.cluster)
    finally:
        bar.close()
    print(bench.format_report(doc))
    if args.json is not None:
        _write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def _bench_startup_arguments(p: argparse.ArgumentParser) -> None:
    from .bench.mbm import DEFAULT_FOLDER

    p.add_argument("--robot", default="panda", help="robot name (default panda)")
    p.add_argument("--scene", type=Path, default=DEFAULT_FOLDER / "box" / "scene0001.yaml")
    p.add_argument("--request", type=Path, default=DEFAULT_FOLDER / "box" / "request0001.yaml")
    p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write JSON to PATH")


def _run_bench_startup(args: argparse.Namespace) -> int:
    from .bench.startup import startup_times

    if args.json is not None:
        _check_writable(args.json)
    doc = startup_times(args.robot, args.scene, args.request)
    print(f"import wosmanip              {doc['import_s']:.2f} s")
    print(f"plan command to first walk   {doc['first_walk_s']:.2f} s ({args.robot}, warm caches)")
    if args.json is not None:
        _write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def _bench_covers_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot",
        nargs="+",
        default=["panda", "ur5", "fetch", "panda-mbm", "baxter"],
        help="robot names or URDF paths (default panda ur5 fetch panda-mbm baxter)",
    )
    p.add_argument(
        "--spheres",
        nargs="+",
        type=int,
        default=[128, 256],
        help="max_spheres of the covers (default 128 256: the walks' and the guide's)",
    )
    p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write JSON to PATH")


def _run_bench_covers(args: argparse.Namespace) -> int:
    from .bench.covers import cover_times, format_cover_report

    bad = [n for n in args.spheres if n < 1]
    if bad:
        raise UsageError(f"--spheres must be integers >= 1, got {bad[0]}")
    if args.json is not None:
        _check_writable(args.json)
    from .robot import load_robot

    for name in args.robot:
        load_robot(name)  # a bad name or path: load_robot's one line, before any probe runs
    doc = cover_times(list(args.robot), list(args.spheres))
    print(format_cover_report(doc))
    if args.json is not None:
        _write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


# --------------------------------------------------------------------------- plan
def _plan_arguments(p: argparse.ArgumentParser) -> None:
    from .planning import ARM_DEFAULTS, DISTANCES, GOAL_MODELS, PAPER_DEFAULTS, STRATEGIES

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
        "--start", type=_joint_value, nargs="+", metavar="Q", help="start joint values [rad]"
    )
    p.add_argument(
        "--goal", type=_joint_value, nargs="+", metavar="Q", help="goal joint values [rad]"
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
        choices=GOAL_MODELS,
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
        "--walks", type=_walk_count, default=None, help="walks per estimate " + both("n_walks")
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
        type=_positive_seconds,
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
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/plan"),
        help="output folder for path.json (default out/plan)",
    )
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
    _timing_arguments(p)


def _timing_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by ``time`` and ``plan --timing``."""
    p.add_argument(
        "--timing-method",
        choices=("toppra", "trapezoid"),
        default="toppra",
        help="toppra: TOPP-RA along the path (default); trapezoid: the baseline, a synchronized "
        "trapezoid per segment stopping at every waypoint",
    )
    p.add_argument(
        "--velocity-limits",
        type=float,
        nargs="+",
        metavar="V",
        default=None,
        help="joint velocity limits [rad/s], one for all joints or one per joint (default: the "
        "URDF's)",
    )
    p.add_argument(
        "--acceleration-limits",
        type=float,
        nargs="+",
        metavar="A",
        default=None,
        help="joint acceleration limits [rad/s^2], one for all joints or one per joint (default: "
        "the robot's, see README; the Panda's are MoveIt's panda_moveit_config values)",
    )
    p.add_argument(
        "--velocity-scale",
        type=float,
        default=1.0,
        help="factor in (0, 1] on the velocity limits (default 1)",
    )
    p.add_argument(
        "--acceleration-scale",
        type=float,
        default=1.0,
        help="factor in (0, 1] on the acceleration limits (default 1)",
    )
    p.add_argument(
        "--dt", type=float, default=0.01, help="sample period of the trajectory [s] (default 0.01)"
    )
    p.add_argument(
        "--corner-tolerance",
        type=float,
        default=1e-6,
        metavar="RAD_PER_S",
        help="largest joint velocity jump where the path turns [rad/s], > 0: sharper corners "
        "are stops, nearly collinear ones are passed (default 1e-6)",
    )


def _timing_settings(args: argparse.Namespace, robot):
    """TimingSettings from the options, checked against the robot before any long run."""
    from .trajectory.timing import TimingSettings, joint_limits

    settings = TimingSettings(
        method=args.timing_method,
        velocity_limits=None if args.velocity_limits is None else tuple(args.velocity_limits),
        acceleration_limits=(
            None if args.acceleration_limits is None else tuple(args.acceleration_limits)
        ),
        velocity_scale=args.velocity_scale,
        acceleration_scale=args.acceleration_scale,
        dt=args.dt,
        corner_tolerance=args.corner_tolerance,
    )
    joint_limits(robot, settings)  # raises on missing or bad limits
    return settings


def _write_timed(result, robot, folder: Path) -> list[Path]:
    """Write trajectory.yaml, trajectory.csv and joint_space.png of a timed result."""
    from .plot import joint_space_png
    from .trajectory.export import write_csv, write_moveit_yaml

    root = robot.model.frames[1].name if len(robot.model.frames) > 1 else ""
    return [
        write_moveit_yaml(result.trajectory, folder / "trajectory.yaml", frame_id=root),
        write_csv(result.trajectory, folder / "trajectory.csv"),
        joint_space_png(result, folder / "joint_space.png", robot_name=robot.name),
    ]


def _print_timing(traj) -> None:
    v_use, a_use = traj.limit_usage()
    dv, da = traj.limit_excess()
    print(
        f"timing     {traj.method}: {traj.duration:.3f} s (trapezoid baseline "
        f"{traj.baseline_duration:.3f} s, stopping at every waypoint); {traj.info['stops']} "
        f"stops, {len(traj.times)} samples every <= {traj.info['dt']:g} s"
    )
    print(
        f"limits     peak {v_use:.1%} of a velocity limit, {a_use:.1%} of an acceleration "
        f"limit (largest excess {max(dv, 0.0):.2g} rad/s, {max(da, 0.0):.2g} rad/s^2)"
    )


def _planner_overrides(items: Sequence[str]) -> dict:
    """``--set KEY=VALUE`` items as PlannerSettings keyword arguments (``tree.KEY`` nested)."""
    import dataclasses

    from .planner.ball_tree import TreeSettings
    from .planner.settings import PlannerSettings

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
                value = int(_parse_number(text))
            elif kind is float:
                value = float(_parse_number(text))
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


#: Settings fields -> the ``wosmanip plan`` flag that sets them, for error messages.
_PLAN_FLAGS = {
    "n_walks": "--walks",
    "eps": "--eps",
    "screening": "--screening",
    "seed": "--seed",
    "n_threads": "--threads",
    "strategy": "--strategy",
    "step_max": "--step-max",
    "step_fraction": "--step-fraction",
    "max_steps": "--max-steps",
    "time_budget": "--time-budget",
    "goal_radius": "--goal-radius",
    "goal_model": "--goal-model",
    "distance": "--distance",
    # the IK of --goal-pose, the timing (plan --timing and time), verify
    "n_seeds": "--ik-seeds",
    "velocity_limits": "--velocity-limits",
    "acceleration_limits": "--acceleration-limits",
    "velocity_scale": "--velocity-scale",
    "acceleration_scale": "--acceleration-scale",
    "dt": "--dt",
    "corner_tolerance": "--corner-tolerance",
    "resolution": "--resolution",
    "cluster": "--cluster",
}

#: PlannerSettings fields that ``wosmanip plan`` sets with a flag of their own (not ``--set``).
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
_RUN_FILES = (
    "path.json",
    "replay.html",
    "verify.json",
    "joint_space.png",
    "trajectory.yaml",
    "trajectory.csv",
)


def _flagged(exc: WosmanipError, overrides: Sequence[str] = ()) -> WosmanipError | UsageError:
    """The error with the settings field it names replaced by its command-line flag."""
    import re

    from .errors import InvalidInputError

    name = getattr(exc, "name", None)
    text = str(exc)
    if not isinstance(exc, InvalidInputError) or name is None or not text.startswith(name):
        return exc
    given = {item.partition("=")[0].strip() for item in overrides}
    flag = f"--set {name}" if name in given else _PLAN_FLAGS.get(name)
    if flag is None:
        return exc
    rest = text[len(name) :]
    item = re.match(r"\[(\d+)\]", rest)  # velocity_limits[0] = ... -> value 1 of the flag
    if item:
        rest = f" value {int(item.group(1)) + 1}{rest[item.end() :]}"
    return UsageError(flag + rest)


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _robot_key(robot) -> str:
    """How path.json names ``robot`` (``metadata["robot"]``)."""
    from .robot import available_robots

    return robot.name if robot.name in available_robots() else str(robot.urdf_path)


def _check_out(folder: Path, robot, force: bool) -> None:
    """Check that ``folder`` can take this run's results; remove and create nothing. The files
    of a previous run (``_RUN_FILES``) stay until the new ones are written (``_write_run``):
    bad input, a crash or a kill leave them as they were.

    Raises:
        UsageError: the folder cannot be written, or it holds another robot's results (or an
            unreadable path.json) and ``force`` is not set.
    """
    _check_dir_creatable(folder)
    previous = folder / "path.json"
    if previous.is_file() and not force:
        try:
            doc = json.loads(previous.read_text())
            theirs = doc.get("metadata", {}).get("robot")
        except (OSError, ValueError, AttributeError):
            theirs = None
        if theirs is None:
            raise UsageError(
                f"--out {folder} holds a path.json that is not a wosmanip result; give another "
                "--out, or --force to replace it"
            )
        if theirs != _robot_key(robot):
            raise UsageError(
                f"--out {folder} holds the results of robot {theirs!r}, not {_robot_key(robot)!r}; "
                "give another --out, or --force to replace them"
            )


#: The lock file of a ``plan --out`` folder: one plan writes into a folder at a time.
LOCK_NAME = ".wosmanip.lock"


class _OutLock:
    """Hold the lock of a ``plan --out`` folder for one run (fail fast: a second run into the
    same folder stops at once with one line, exit 2, naming the first run's process).

    The lock is ``fcntl.flock`` on ``folder/.wosmanip.lock``: the kernel drops it when the
    holder exits, killed or not, so a stale file never blocks. On release the file is removed,
    and the folders too that this run created and left empty (bad input leaves nothing).
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / LOCK_NAME
        self.created = []  # the folders this run creates, deepest first
        parent = folder
        while not parent.exists() and parent != parent.parent:
            self.created.append(parent)
            parent = parent.parent
        self.fd: int | None = None

    def __enter__(self) -> _OutLock:
        import fcntl

        for _ in range(20):  # another run may remove the file (or the folder) meanwhile
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except FileNotFoundError:
                continue
            except OSError as exc:
                raise UsageError(f"cannot write into {self.folder}: {exc}") from exc
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise UsageError(
                    f"--out {self.folder} is in use: another wosmanip plan (pid {holder}) is "
                    "writing into it; wait for it to end, or give another --out"
                ) from None
            try:  # the file we locked must still be the one at the path
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                self.fd = fd
                return self
            os.close(fd)
        raise UsageError(f"cannot lock {self.path}: it keeps being replaced")

    def __exit__(self, *exc_info) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)  # releases the lock
        self.fd = None
        for created in self.created:
            try:
                created.rmdir()  # only if empty
            except OSError:
                break


def _warn_model_name(path: Path, robot, what: str) -> None:
    """One warning line when a MoveIt scene or request names another robot
    (``robot_model_name``) than the one planned: its obstacles and joint values were made for
    that robot."""
    from .scene.scene import read_yaml

    try:
        doc = read_yaml(path)
    except Exception:  # the loaders report unreadable files; this is only a hint
        return
    named = doc.get("robot_model_name") if isinstance(doc, dict) else None
    own = {robot.name.lower(), str(robot.model.name).lower()}  # its name, its URDF's name
    if isinstance(named, str) and named and named.lower() not in own:
        print(
            f"{PROG}: warning: {what} {path} was made for robot {named!r} (robot_model_name), "
            f"not {robot.name!r}, which is planned",
            file=sys.stderr,
        )


def _run_plan(args: argparse.Namespace) -> int:
    try:
        return _plan_command(args)
    except WosmanipError as exc:
        flagged = _flagged(exc, args.overrides)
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
            value = _joint_value(text.strip()) if eq and name else None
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
    from .robot import load_robot
    from .robot.model import has_srdf, packaged_path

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
    from .robot.model import packaged_path

    request = None
    if args.request is not None:
        from .scene import load_motion_request

        request = load_motion_request(packaged_path(args.request))
    if args.hold and args.group is None and (request is None or not request.group_name):
        raise UsageError("--hold holds joints outside a planning group: give --group (or a "
                         "--request with a group_name)")  # fmt: skip
    robot = load_planned_robot(args, request)
    _check_out(args.out, robot, args.force)
    with _OutLock(args.out):
        return _plan_locked(args, robot, request)


def _plan_locked(args: argparse.Namespace, robot, request=None) -> int:
    """``plan`` once its ``--out`` folder is locked."""
    from .planning import (
        RobotProblem,
        configuration_vector,
        default_settings,
        plan_robot,
        settings_for,
    )
    from .robot.model import default_scene, packaged_path
    from .scene import load_scene

    folder = args.out
    _check_out(folder, robot, args.force)  # again, under the lock
    timing = _timing_settings(args, robot) if args.timing else None
    scene_path = default_scene(robot) if args.scene is None else packaged_path(args.scene)
    if scene_path is None:
        raise UsageError(f"--scene is required for robot {robot.name!r}")
    scene = load_scene(scene_path)
    _warn_model_name(scene_path, robot, "scene")
    request_time = None
    goal_pose = None
    if args.goal_frame is not None and args.goal_pose is None:
        raise UsageError("--goal-frame names the frame of --goal-pose; give --goal-pose too")
    if args.request is not None:
        if args.start is not None or args.goal is not None or args.goal_pose is not None:
            raise UsageError(
                "give either --request or --start with --goal or --goal-pose, not both"
            )
        _warn_model_name(packaged_path(args.request), robot, "request")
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
            from .pose import PoseGoal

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
        problem = RobotProblem(robot=robot, scene=scene, scene_path=scene_path, start=start,
                               goals=goals, goal_pose=goal_pose)  # fmt: skip
    goal_set = None
    if goal_pose is not None:
        from .goal_set import GoalSetSettings
        from .robot.ik import IKSettings

        goal_set = GoalSetSettings(
            ik=IKSettings(n_seeds=args.ik_seeds, seed=args.seed), order=args.goal_order
        )
    threads = args.threads
    if threads is not None and threads > _cores():
        print(
            f"{PROG}: warning: --threads {threads} is more than the {_cores()} cores; "
            f"using {_cores()}",
            file=sys.stderr,
        )
        threads = _cores()
    goal_model = args.goal_model or default_settings(robot)["goal_model"]
    if args.goal_radius is not None and goal_model == "source":
        raise UsageError(
            f"--goal-radius {args.goal_radius:g} is the radius of a goal ball; the point source "
            "(--goal-model source) has none: add --goal-model ball, or drop --goal-radius"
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
    if _signals["terminated"] and result.status == "interrupted":
        import dataclasses

        result = dataclasses.replace(result, reason=result.reason.replace("Ctrl-C", "SIGTERM"))
    if timing is not None and result.success:
        from .trajectory.timing import time_result

        result = time_result(result, robot, timing)
    out = folder / "path.json"
    written = _write_run(result, robot, folder, html=args.html)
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
    pose = result.metadata.get("pose_goal")
    if pose is not None:
        _print_pose_goal(pose, result)
    print(f"wrote      {out}")
    if result.trajectory is not None:
        _print_timing(result.trajectory)
    elif timing is not None:
        print("timing     skipped: the plan did not reach its goal")
    for extra in written[1:]:
        print(f"wrote      {extra}")
    if result.status == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_OK if result.success else EXIT_FAILED


def _write_run(result, robot, folder: Path, *, html: bool) -> list[Path]:
    """Write path.json (and the timed files, and replay.html) into a staging folder inside
    ``folder``, then rename each into place: an interrupted or failed write leaves none of
    them, and the previous run's files as they were. Once renamed, the previous run's files
    this run did not write (``_RUN_FILES``: an old replay or trajectory) are removed, so no
    older result stays beside the new one. Returns the paths written, path.json first."""
    import shutil

    stage = folder / f".wosmanip-{os.getpid()}.partial"
    try:
        stage.mkdir(parents=True, exist_ok=True)
        files = [result.to_json(stage / "path.json")]
        if result.trajectory is not None:
            files += _write_timed(result, robot, stage)
        if html:
            from .replay import write_replay

            files.append(write_replay(result, stage / "replay.html"))
        final = []
        for f in files:
            os.replace(f, folder / f.name)
            final.append(folder / f.name)
        for name in _RUN_FILES:
            if name not in {f.name for f in final}:
                (folder / name).unlink(missing_ok=True)
        return final
    except OSError as exc:
        raise UsageError(f"cannot write {folder}: {exc}") from exc
    finally:
        shutil.rmtree(stage, ignore_errors=True)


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


# --------------------------------------------------------------------------- time
def _time_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "path", type=Path, help="path.json written by 'wosmanip plan', or the folder holding it"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: the folder of path.json, whose path.json is updated)",
    )
    _force_argument(p, "time")
    _timing_arguments(p)


def _force_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help=f"{what} a path that is not certified (an approximate distance, safe radii that "
        "verify does not recompute, 0 segments) or that verify finds in collision, with a "
        "warning; without it such a path is refused (one line, exit 2)",
    )


def _refuse_uncertified(path: Path, what: str, force: bool, report=None):
    """Verify ``path`` (unless ``report`` is given) and refuse it, unless ``force``, when it is
    not certified or collides: a ``UsageError`` (exit 2) naming why; with ``force`` a one-line
    warning. Returns the report (None when verification could not run and ``force`` is set)."""
    from .verify import verify_path

    if report is None:
        try:
            report = verify_path(path)
        except InvalidInputError as exc:
            why = f"it cannot be verified ({_one_line(exc)})"
            if not force:
                raise UsageError(f"refusing to {what} {path}: {why}; --force to {what} it "
                                 "anyway") from exc  # fmt: skip
            print(f"{PROG}: warning: {what} {path} although {why} (--force)", file=sys.stderr)
            return None
    if not report.collision_free:
        why = f"verify finds it IN COLLISION on segments {list(report.collisions)} (clearance " \
              f"{report.min_clearance:.3g} m)"  # fmt: skip
    elif not report.certified:
        why = f"it is not certified: {report.uncertified_reason}"
    else:
        return report
    if not force:
        raise UsageError(f"refusing to {what} {path}: {why}; --force to {what} it anyway")
    print(f"{PROG}: warning: {what} {path} although {why} (--force)", file=sys.stderr)
    return report


def _run_time(args: argparse.Namespace) -> int:
    from .plan_metadata import metadata_robot
    from .planner import PlanResult
    from .trajectory.timing import time_result

    source = args.path / "path.json" if args.path.is_dir() else args.path  # or plan's folder
    result = PlanResult.from_json(source)
    if "robot" not in result.metadata:
        raise UsageError(f"{source} names no robot (metadata['robot']); plan it with wosmanip")
    robot = metadata_robot(result.metadata, source_dir=source.parent)
    settings = _timing_settings(args, robot)
    folder = source.parent if args.out is None else args.out
    out = folder / "path.json"
    _check_writable(out)
    if result.success:  # a failed plan is refused by time_result, with its reason
        _refuse_uncertified(source, "time", args.force)
    timed = time_result(result, robot, settings)
    try:
        timed.to_json(out)
    except OSError as exc:
        raise UsageError(f"cannot write {out}: {exc}") from exc
    _print_timing(timed.trajectory)
    print(f"wrote      {out}")
    for written in _write_timed(timed, robot, folder):
        print(f"wrote      {written}")
    return EXIT_OK


# --------------------------------------------------------------------------- verify, robots
def _verify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", type=Path, help="path.json written by 'wosmanip plan'")
    p.add_argument(
        "--resolution",
        type=float,
        default=0.005,
        help="largest joint-space spacing between checks [rad] (default 0.005)",
    )
    p.add_argument("--json", type=Path, default=None, help="also write the report as JSON")


def _run_verify(args: argparse.Namespace) -> int:
    from .verify import verify_path

    if args.json is not None:
        _check_writable(args.json)
    path = args.path / "path.json" if args.path.is_dir() else args.path  # or plan's folder
    report = verify_path(path, resolution=args.resolution)
    verdict = "passed" if report.ok else "FAILED"
    collision = "collision-free" if report.collision_free else "IN COLLISION"
    certified = str(report.certified) + ("" if report.lower_bound is not False else
                                         " (approximate distance, none claimed)")  # fmt: skip
    print(
        f"verdict        {verdict}: {collision} ({report.n_checked} configurations, spacing <= "
        f"{report.resolution:g} rad), within limits: {report.within_limits}, certified: "
        f"{certified}, reaches goal: {report.reaches_goal}"
    )
    print(
        f"min clearance  {report.min_clearance:.6f} m on segment {report.segment} "
        f"between {report.pair[0]!r} and {report.pair[1]!r}"
    )
    for problem in report.problems:
        print(f"problem        {problem}")
    if args.json is not None:
        _write_json(args.json, report.to_dict())
    return EXIT_OK if report.ok else EXIT_FAILED


def _robots_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default=None, help="show one robot in detail")


def _run_robots(args: argparse.Namespace) -> int:
    from .robot import available_robots, load_robot
    from .robot.model import robot_spec

    names = [args.name] if args.name else available_robots()
    for name in names:
        robot = load_robot(name)
        print(
            f"{robot.name}: {robot.dim} planning joints, {len(robot.collision_model.geometryObjects)}"
            f" collision geometries ({robot.urdf_path.name})"
        )
        spec = robot_spec(robot.name)
        if spec is not None:
            facts = [f"group {spec.group}" if spec.group else "",
                     f"end effector {spec.ee_frame}" if spec.ee_frame else "",
                     f"MBM problems robots/{spec.mbm}" if spec.mbm else "", spec.notes]  # fmt: skip
            print("  " + "; ".join(f for f in facts if f))
        for j, joint in enumerate(robot.planning_joints):
            print(f"  {joint:28s} [{robot.lower[j]: .4f}, {robot.upper[j]: .4f}]")
        for joint, value in robot.locked.items():
            print(f"  {joint:28s} locked at {value:g}")
    return EXIT_OK


# --------------------------------------------------------------------------- replay
def _replay_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "path", type=Path, help="path.json written by 'wosmanip plan', or the folder holding it"
    )
    p.add_argument(
        "--html",
        type=Path,
        default=None,
        help="output HTML file (default: replay.html next to path.json)",
    )
    p.add_argument("--visual", action="store_true", help="draw visual meshes, not collision ones")
    p.add_argument(
        "--safe-balls",
        action="store_true",
        help="draw the safe balls in task space (swept arm over each ball's boundary)",
    )
    p.add_argument(
        "--verify",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="verify the path first (as 'wosmanip verify') and show the verdict in the legend; "
        "an uncertified or colliding path is refused unless --force, any other failure is a "
        "warning (default on; --no-verify trusts the certificate stored in path.json)",
    )
    _force_argument(p, "replay")


def _run_replay(args: argparse.Namespace) -> int:
    from .replay import write_replay

    path = args.path / "path.json" if args.path.is_dir() else args.path  # or plan's folder
    html = args.html or path.with_name("replay.html")
    _check_writable(html)
    verification = None
    if args.verify:
        from .verify import verify_path

        report = verify_path(path)
        verification = report.summary()
        _refuse_uncertified(path, "replay", args.force, report)
        if not report.collision_free:
            print(
                f"{PROG}: warning: {path} is IN COLLISION "
                f"({'; '.join(report.problems)}); the replay shows it so",
                file=sys.stderr,
            )
        elif not report.ok:
            print(
                f"{PROG}: warning: {path} failed verification: {'; '.join(report.problems)}",
                file=sys.stderr,
            )
    else:
        from .planner import PlanResult

        stored = PlanResult.from_json(path)
        if not stored.certified:
            why = f"it is not certified: {stored.uncertified_reason}"
            if not args.force:
                raise UsageError(f"refusing to replay {path}: {why}; --force to replay it anyway")
            print(f"{PROG}: warning: replay {path} although {why} (--force)", file=sys.stderr)
    out = write_replay(
        path,
        html,
        geometry="visual" if args.visual else "collision",
        safe_balls=args.safe_balls,
        verification=verification,
    )
    print(
        f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB); open it in a browser, no server needed"
    )
    return EXIT_OK


# --------------------------------------------------------------------------- figures
def _demos_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "demos"


def _figures_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        default=None,
        help="run only these scripts (e.g. fig06 fig12); default all",
    )
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="tiny runs (seconds each)")
    size.add_argument("--full", action="store_true", help="paper-sized runs (slow)")
    p.add_argument("--out", type=Path, default=Path("out/figures"), help="output folder")


def _run_figures(args: argparse.Namespace) -> int:
    import runpy

    demos = _demos_dir()
    scripts = sorted(demos.glob("fig*.py"))
    if not scripts:
        raise UsageError(
            f"no figure scripts in {demos}: `wosmanip figures` runs demos/fig*.py of a source "
            "checkout of wosmanip, which an installed wheel does not include; run it from a "
            "clone of the repository"
        )
    if args.only:
        scripts = [s for s in scripts if any(s.stem.startswith(o) for o in args.only)]
        if not scripts:
            names = sorted(s.stem for s in demos.glob("fig*.py"))
            raise UsageError(f"no figure matches {args.only}; figures are {names}")
    flags = (
        ["--out", str(args.out)]
        + (["--quick"] if args.quick else [])
        + (["--full"] if args.full else [])
    )
    sys.path.insert(0, str(demos))
    failed = []
    for script in scripts:
        print(f"== {script.stem}", flush=True)
        module = runpy.run_path(str(script), run_name=f"wosmanip_figure_{script.stem}")
        try:
            module["main"](flags)
        except Exception as exc:  # one broken figure must not hide the others
            failed.append(script.stem)
            print(f"{script.stem} failed: {exc.__class__.__name__}: {exc}", file=sys.stderr)
    if failed:
        print(f"failed figures: {failed}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


# --------------------------------------------------------------------------- the command table
COMMANDS: dict[str, Command | Group] = {
    "plan": Command(
        help="plan a path for a robot and write path.json",
        description="Plan from --start to --goal (joint values), --goal-pose (a pose of a "
        "frame, solved by IK into a goal set) or a MoveIt --request, with WoS, and write "
        "OUT/path.json (a previous run's files in OUT are replaced once the new ones are "
        "written; bad input leaves them as they were); --timing also writes the trajectory. "
        "The time budget covers the whole plan (IK, escape, tree, ascent, shortcuts). One plan "
        "writes into OUT at a time: a second one fails at once (exit 2). Exit 0 when the goal "
        "is reached, 1 when planning failed or timed out (with the reason), 2 on bad input, "
        "130 on Ctrl-C and 143 on SIGTERM (path.json then holds the path so far, or nothing "
        "was written).",
        add_arguments=_plan_arguments,
        run=_run_plan,
    ),
    "time": Command(
        help="time a path.json: a trajectory within the joint limits, as MoveIt YAML and CSV",
        description="Time the certified path of a path.json along the same polyline (toppra by "
        "default) within the URDF's velocity limits and the robot's acceleration limits; "
        "path.json gains the trajectory, and trajectory.yaml (a MoveIt RobotTrajectory), "
        "trajectory.csv and joint_space.png are written next to it. The path is verified first "
        "(as 'wosmanip verify'): one that is not certified or is in collision is refused (exit "
        "2) unless --force. Exit 2 on bad input.",
        add_arguments=_time_arguments,
        run=_run_time,
    ),
    "replay": Command(
        help="write a standalone offline HTML replay of a path.json",
        description="Write one HTML file with the viewer and all geometry inline: the robot, the "
        "obstacles, the end-effector trace, start and goal ghosts, play and scrub controls. The "
        "path is verified first: one that is not certified or is in collision is refused (exit "
        "2) unless --force.",
        add_arguments=_replay_arguments,
        run=_run_replay,
    ),
    "verify": Command(
        help="re-check a path.json densely with exact Coal distances",
        description="Rebuild the robot and scene named in path.json and check configurations at "
        "most --resolution apart along every segment; check the limits, the certificate and the "
        "goal. Exit 0 if every check passes, 1 otherwise (each failure named).",
        add_arguments=_verify_arguments,
        run=_run_verify,
    ),
    "robots": Command(
        help="list the available robots and their joints",
        add_arguments=_robots_arguments,
        run=_run_robots,
    ),
    "figures": Command(
        help="reproduce the paper's figures (PNG + JSON under out/figures)",
        description="Run the figure scripts in demos/ (see demos/README.md).",
        add_arguments=_figures_arguments,
        run=_run_figures,
    ),
    "bench": Group(
        help="benchmarks",
        commands={
            "engine": Command(
                help="time the walk engine against the plain-numpy reference",
                description="Time value-and-gradient estimates on the paper's planar problem "
                "(k_r=0.3, eps=0.01, c=1, source (8,0), query (-8,0)) for the engine on 1 and "
                "all threads and for the plain-numpy reference, and check the speed targets.",
                add_arguments=_bench_engine_arguments,
                run=_run_bench_engine,
            ),
            "mbm": Command(
                help="WoS against RRT-Connect on MotionBenchMaker problems, every path verified",
                description="Decide each problem's validity by exact Coal, plan it with WoS "
                "(the robot's default settings) and OMPL's RRT-Connect under the same collision "
                "model and time budget, and verify every path; print per-scene and overall "
                "success, time, length, clearance, how each path was found and the failures.",
                add_arguments=_bench_mbm_arguments,
                run=_run_bench_mbm,
            ),
            "startup": Command(
                help="time 'import wosmanip' and a plan command up to its first walk",
                add_arguments=_bench_startup_arguments,
                run=_run_bench_startup,
            ),
            "covers": Command(
                help="time a robot's sphere-cover first build, cached load and shipped load",
                description="In fresh interpreters with empty user caches, time "
                "SphereCoverDomain's cover for each robot and ball count: built from the meshes "
                "(the shipped covers hidden), read back from the user cache, and read from the "
                "package's shipped covers; against issue 22's budgets (60 s, 1 s).",
                add_arguments=_bench_covers_arguments,
                run=_run_bench_covers,
            ),
            "plan": Command(
                help="WoS against RRT-Connect on seeded Panda and xArm7 table-top problems",
                description="Plan a fixed, seeded problem set (table, shelf, clutter) with WoS "
                "(sphere-cover distance) and OMPL's RRT-Connect (exact Coal checks at 0.05 rad) "
                "under the same time budget; re-check every path with the certified verifier.",
                add_arguments=_bench_plan_arguments,
                run=_run_bench_plan,
            ),
        },
    ),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser for ``COMMANDS``."""
    parser = _Parser(prog=PROG, description="Walk-on-Spheres path planning for robot manipulators.")
    _add_commands(parser, COMMANDS, depth=0)
    return parser


def _add_commands(
    parser: argparse.ArgumentParser, commands: dict[str, Command | Group], depth: int
) -> None:
    sub = parser.add_subparsers(
        dest=f"command_{depth}", metavar="COMMAND", required=True, title="commands"
    )
    for name, cmd in commands.items():
        if isinstance(cmd, Group):
            child = sub.add_parser(name, help=cmd.help, description=cmd.help)
            _add_commands(child, cmd.commands, depth + 1)
        else:
            child = sub.add_parser(name, help=cmd.help, description=cmd.description or cmd.help)
            cmd.add_arguments(child)
            child.set_defaults(run=cmd.run)


# --------------------------------------------------------------------------- output files
def _check_dir_creatable(folder: Path) -> None:
    """Check, without creating anything, that ``folder`` is or can be made a writable folder.

    Raises:
        UsageError: naming the path and why not.
    """
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"cannot write into {folder}: it is not a folder")
    parent = folder
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"cannot write into {folder}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write into {folder}: permission denied in {parent}")


def _check_writable(path: Path) -> None:
    """Check that ``path`` can be written, before a long run, creating nothing (an argument
    error leaves no empty folder behind).

    Raises:
        UsageError: if it cannot.
    """
    if path.is_dir():
        raise UsageError(f"cannot write {path}: it is a folder")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"cannot write {path}: permission denied")
    _check_dir_creatable(path.parent)


def _write_json(path: Path, doc: dict) -> None:
    """Write ``doc`` as strict JSON (non-finite numbers as null) under a temporary name, then
    rename it into place; raises UsageError if the file cannot be written."""
    from .planner.result import strict_json, write_atomic

    plain = json.loads(json.dumps(doc, default=_json_default))  # numpy values made plain
    text = json.dumps(strict_json(plain), indent=2, allow_nan=False) + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, text)
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc}") from exc


# --------------------------------------------------------------------------- entry point
def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``wosmanip`` command line.

    Args:
        argv: arguments without the program name; None reads ``sys.argv[1:]``.

    Returns:
        The exit code: 0 success, 1 a run failed, 2 bad input, 130 interrupted.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help and --version exit through argparse
        return int(exc.code or 0)
    previous = _on_sigterm()
    try:
        code = int(args.run(args))
        if _signals["terminated"] and code == EXIT_INTERRUPTED:
            code = EXIT_TERMINATED
        return code
    except (InvalidInputError, UsageError) as exc:
        flagged = _flagged(exc) if isinstance(exc, InvalidInputError) else exc
        print(f"{PROG}: error: {_one_line(flagged)}", file=sys.stderr)
        return EXIT_USAGE
    except WosmanipError as exc:  # not the input's fault (say, a dependency missing): no traceback
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        if _signals["terminated"]:
            print(f"{PROG}: terminated (SIGTERM)", file=sys.stderr)
            return EXIT_TERMINATED
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception:
        traceback.print_exc()
        print(f"{PROG}: error: the run failed (traceback above)", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if previous is not None:
            import signal

            signal.signal(signal.SIGTERM, previous)


def _on_sigterm():
    """Handle SIGTERM as Ctrl-C for the run (``Terminated``, a KeyboardInterrupt, raised in the
    main thread, once: a second SIGTERM while the partial path is written is ignored). Returns
    the previous handler, or None where none can be installed (not the main thread)."""
    import signal
    import threading

    _signals["terminated"] = False
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        if _signals["terminated"]:
            return
        _signals["terminated"] = True
        raise Terminated

    return signal.signal(signal.SIGTERM, handler)


if __name__ == "__main__":
    sys.exit(main())
