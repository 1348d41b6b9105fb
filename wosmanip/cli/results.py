"""``wosmanip verify`` and ``wosmanip replay``: commands over a written path.json."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import EXIT_FAILED, EXIT_OK, PROG, UsageError, check_writable, write_json
from .timing import force_argument, refuse_uncertified


# --------------------------------------------------------------------------- verify, robots
def verify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("path", type=Path, help="path.json written by 'wosmanip plan'")
    p.add_argument(
        "--resolution",
        type=float,
        default=0.005,
        help="largest joint-space spacing between checks [rad] (default 0.005)",
    )
    p.add_argument("--json", type=Path, default=None, help="also write the report as JSON")


def run_verify(args: argparse.Namespace) -> int:
    from ..verify import verify_path

    if args.json is not None:
        check_writable(args.json)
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
    if report.allowed_contact is not None:
        contact = report.allowed_contact
        print(f"allowed        {contact['object']!r} touching {contact['supports']} (checked "
              "without the object against them, and with it against the rest)")  # fmt: skip
    for problem in report.problems:
        print(f"problem        {problem}")
    if args.json is not None:
        write_json(args.json, report.to_dict())
    return EXIT_OK if report.ok else EXIT_FAILED


# --------------------------------------------------------------------------- replay
def replay_arguments(p: argparse.ArgumentParser) -> None:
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
    force_argument(p, "replay")


def run_replay(args: argparse.Namespace) -> int:
    from ..replay import write_replay

    path = args.path / "path.json" if args.path.is_dir() else args.path  # or plan's folder
    html = args.html or path.with_name("replay.html")
    check_writable(html)
    verification = None
    if args.verify:
        from ..verify import verify_path

        report = verify_path(path)
        verification = report.summary()
        refuse_uncertified(path, "replay", args.force, report)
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
        from ..planner import PlanResult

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
