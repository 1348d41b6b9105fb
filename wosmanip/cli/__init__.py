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
import gc
import sys
import traceback
from collections.abc import Sequence

from ..errors import InvalidInputError, WosmanipError
from ._common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    EXIT_USAGE,
    PROG,
    Command,
    Group,
    Parser,
    Terminated,
    UsageError,
    flag_error,
    one_line,
    signals,
)
from .bench import (
    bench_covers_arguments,
    bench_engine_arguments,
    bench_mbm_arguments,
    bench_plan_arguments,
    bench_points_arguments,
    bench_startup_arguments,
    run_bench_covers,
    run_bench_engine,
    run_bench_mbm,
    run_bench_plan,
    run_bench_points,
    run_bench_startup,
)
from .info import figures_arguments, robots_arguments, run_figures, run_robots
from .pick_place import pick_place_arguments, run_pick_place
from .plan import plan_arguments, run_plan
from .results import replay_arguments, run_replay, run_verify, verify_arguments
from .timing import run_time, time_arguments

# --------------------------------------------------------------------------- the command table
__all__ = ["COMMANDS", "Command", "Group", "console_main", "main"]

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
        add_arguments=plan_arguments,
        run=run_plan,
    ),
    "pick-place": Command(
        help="plan a pick and place: approach, carry the object, retreat",
        description="Plan start -> grasp with the object in the world, attach it where it lies "
        "and plan grasp -> place holding it (the certificate covers the object), detach it at "
        "its new pose and plan place -> retreat (the start by default). Writes OUT/approach, "
        "OUT/carry and OUT/retreat (a path.json each, which 'wosmanip verify' checks), "
        "OUT/pick_place.json, with --timing one trajectory of the whole sequence, with --html "
        "one replay with the object riding in the gripper. Exit 0 when every leg reached its "
        "goal, 1 when one failed (the legs after it are not planned), 2 on bad input.",
        add_arguments=pick_place_arguments,
        run=run_pick_place,
    ),
    "time": Command(
        help="time a path.json: a trajectory within the joint limits, as MoveIt YAML and CSV",
        description="Time the certified path of a path.json along the same polyline (toppra by "
        "default) within the URDF's velocity limits and the robot's acceleration limits; "
        "path.json gains the trajectory, and trajectory.yaml (a MoveIt RobotTrajectory), "
        "trajectory.csv and joint_space.png are written next to it. The path is verified first "
        "(as 'wosmanip verify'): one that is not certified or is in collision is refused (exit "
        "2) unless --force. Exit 2 on bad input.",
        add_arguments=time_arguments,
        run=run_time,
    ),
    "replay": Command(
        help="write a standalone offline HTML replay of a path.json",
        description="Write one HTML file with the viewer and all geometry inline: the robot, the "
        "obstacles, the end-effector trace, start and goal ghosts, play and scrub controls. The "
        "path is verified first: one that is not certified or is in collision is refused (exit "
        "2) unless --force.",
        add_arguments=replay_arguments,
        run=run_replay,
    ),
    "verify": Command(
        help="re-check a path.json densely with exact Coal distances",
        description="Rebuild the robot and scene named in path.json and check configurations at "
        "most --resolution apart along every segment; check the limits, the certificate and the "
        "goal. Exit 0 if every check passes, 1 otherwise (each failure named).",
        add_arguments=verify_arguments,
        run=run_verify,
    ),
    "robots": Command(
        help="list the available robots and their joints",
        add_arguments=robots_arguments,
        run=run_robots,
    ),
    "figures": Command(
        help="reproduce the paper's figures (PNG + JSON under out/figures)",
        description="Run the figure scripts in demos/ (see demos/README.md).",
        add_arguments=figures_arguments,
        run=run_figures,
    ),
    "bench": Group(
        help="benchmarks",
        commands={
            "engine": Command(
                help="time the walk engine against the plain-numpy reference",
                description="Time value-and-gradient estimates on the paper's planar problem "
                "(k_r=0.3, eps=0.01, c=1, source (8,0), query (-8,0)) for the engine on 1 and "
                "all threads and for the plain-numpy reference, and check the speed targets.",
                add_arguments=bench_engine_arguments,
                run=run_bench_engine,
            ),
            "mbm": Command(
                help="WoS against RRT-Connect on MotionBenchMaker problems, every path verified",
                description="Decide each problem's validity by exact Coal, plan it with WoS "
                "(the robot's default settings) and OMPL's RRT-Connect under the same collision "
                "model and time budget, and verify every path; print per-scene and overall "
                "success, time, length, clearance, how each path was found and the failures.",
                add_arguments=bench_mbm_arguments,
                run=run_bench_mbm,
            ),
            "startup": Command(
                help="time 'import wosmanip' and a plan command up to its first walk",
                add_arguments=bench_startup_arguments,
                run=run_bench_startup,
            ),
            "covers": Command(
                help="time a robot's sphere-cover first build, cached load and shipped load",
                description="In fresh interpreters with empty user caches, time "
                "SphereCoverDomain's cover for each robot and ball count: built from the meshes "
                "(the shipped covers hidden), read back from the user cache, and read from the "
                "package's shipped covers; against issue 22's budgets (60 s, 1 s).",
                add_arguments=bench_covers_arguments,
                run=run_bench_covers,
            ),
            "points": Command(
                help="point-cloud obstacles: load times, and plans against the same scenes "
                "as boxes",
                description="Write 100,000 surface points as .npy, .ply and .pcd and time "
                "loading them ready to plan; plan MotionBenchMaker problems with WoS on their "
                "scenes as boxes and as surface points, verify every path, and report the "
                "planning-time ratio (issue 24's targets: 5 s, 2x).",
                add_arguments=bench_points_arguments,
                run=run_bench_points,
            ),
            "plan": Command(
                help="WoS against RRT-Connect on seeded Panda and xArm7 table-top problems",
                description="Plan a fixed, seeded problem set (table, shelf, clutter) with WoS "
                "(sphere-cover distance) and OMPL's RRT-Connect (exact Coal checks at 0.05 rad) "
                "under the same time budget; re-check every path with the certified verifier.",
                add_arguments=bench_plan_arguments,
                run=run_bench_plan,
            ),
        },
    ),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser for ``COMMANDS``."""
    parser = Parser(prog=PROG, description="Walk-on-Spheres path planning for robot manipulators.")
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


def console_main() -> int:
    """The ``wosmanip`` console script (and ``python -m wosmanip``): ``main`` on ``sys.argv``,
    for a process that exits next.

    The heap is frozen before the exit: the interpreter's last collections would otherwise
    walk every object the run made (0.15-0.25 s after a Panda plan on the 2-core machine, a
    fifth of the command's start-up). Finalizers and atexit handlers still run, and every
    output file is closed before ``main`` returns; in-process callers use ``main``.
    """
    code = main()
    gc.freeze()
    return code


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
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help and --version exit through argparse
        return int(exc.code or 0)
    previous = _on_sigterm()
    try:
        code = int(args.run(args))
        if signals["terminated"] and code == EXIT_INTERRUPTED:
            code = EXIT_TERMINATED
        return code
    except (InvalidInputError, UsageError) as exc:
        flagged = flag_error(exc) if isinstance(exc, InvalidInputError) else exc
        print(f"{PROG}: error: {one_line(flagged)}", file=sys.stderr)
        return EXIT_USAGE
    except WosmanipError as exc:  # not the input's fault (say, a dependency missing): no traceback
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        if signals["terminated"]:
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

    signals["terminated"] = False
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        if signals["terminated"]:
            return
        signals["terminated"] = True
        raise Terminated

    return signal.signal(signal.SIGTERM, handler)
