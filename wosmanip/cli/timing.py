"""Timing a certified path: the timing flags of ``plan --timing`` and ``wosmanip time``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InvalidInputError
from ._common import EXIT_OK, PROG, UsageError, check_writable, one_line


def timing_arguments(p: argparse.ArgumentParser) -> None:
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


def timing_settings(args: argparse.Namespace, robot):
    """TimingSettings from the options, checked against the robot before any long run."""
    from ..trajectory.timing import TimingSettings, joint_limits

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


def write_timed(result, robot, folder: Path) -> list[Path]:
    """Write trajectory.yaml, trajectory.csv and joint_space.png of a timed result."""
    from ..plot import joint_space_png
    from ..trajectory.export import write_csv, write_moveit_yaml

    root = robot.model.frames[1].name if len(robot.model.frames) > 1 else ""
    return [
        write_moveit_yaml(result.trajectory, folder / "trajectory.yaml", frame_id=root),
        write_csv(result.trajectory, folder / "trajectory.csv"),
        joint_space_png(result, folder / "joint_space.png", robot_name=robot.name),
    ]


def print_timing(traj) -> None:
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


# --------------------------------------------------------------------------- time
def time_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "path", type=Path, help="path.json written by 'wosmanip plan', or the folder holding it"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default: the folder of path.json, whose path.json is updated)",
    )
    force_argument(p, "time")
    timing_arguments(p)


def force_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument(
        "--force",
        action="store_true",
        help=f"{what} a path that is not certified (an approximate distance, safe radii that "
        "verify does not recompute, 0 segments) or that verify finds in collision, with a "
        "warning; without it such a path is refused (one line, exit 2)",
    )


def refuse_uncertified(path: Path, what: str, force: bool, report=None):
    """Verify ``path`` (unless ``report`` is given) and refuse it, unless ``force``, when it is
    not certified or collides: a ``UsageError`` (exit 2) naming why; with ``force`` a one-line
    warning. Returns the report (None when verification could not run and ``force`` is set)."""
    from ..verify import verify_path

    if report is None:
        try:
            report = verify_path(path)
        except InvalidInputError as exc:
            why = f"it cannot be verified ({one_line(exc)})"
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


def run_time(args: argparse.Namespace) -> int:
    from ..plan_metadata import metadata_robot
    from ..planner import PlanResult
    from ..trajectory.timing import time_result

    source = args.path / "path.json" if args.path.is_dir() else args.path  # or plan's folder
    result = PlanResult.from_json(source)
    if "robot" not in result.metadata:
        raise UsageError(f"{source} names no robot (metadata['robot']); plan it with wosmanip")
    robot = metadata_robot(result.metadata, source_dir=source.parent)
    settings = timing_settings(args, robot)
    folder = source.parent if args.out is None else args.out
    out = folder / "path.json"
    check_writable(out)
    if result.success:  # a failed plan is refused by time_result, with its reason
        refuse_uncertified(source, "time", args.force)
    timed = time_result(result, robot, settings)
    try:
        timed.to_json(out)
    except OSError as exc:
        raise UsageError(f"cannot write {out}: {exc}") from exc
    print_timing(timed.trajectory)
    print(f"wrote      {out}")
    for written in write_timed(timed, robot, folder):
        print(f"wrote      {written}")
    return EXIT_OK
