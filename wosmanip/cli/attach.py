"""``plan --attach``: plan holding a scene object (``wosmanip.robot.attached``)."""

from __future__ import annotations

import argparse
import dataclasses

from ._common import UsageError


def attach_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--attach",
        metavar="OBJECT",
        default=None,
        help="plan holding the scene's object OBJECT, grasped where it lies at the start: it "
        "leaves the world and moves with --attach-link (path.json records it; verify and the "
        "replay check and draw it)",
    )
    p.add_argument(
        "--attach-link",
        metavar="LINK",
        default=None,
        help="the link that holds --attach's object (default: the first link with geometry at "
        "or above the end-effector frame, the Panda's panda_hand)",
    )
    p.add_argument(
        "--touch-links",
        metavar="LINK",
        nargs="+",
        default=None,
        help="links the held object may touch (default: the links below --attach-link, the "
        "fingers)",
    )


def attached_problem(args: argparse.Namespace, problem):
    """``problem`` with ``--attach``'s object held (taken from the scene where it lies at the
    start), or as it is without ``--attach``."""
    if args.attach is None:
        if args.attach_link is not None or args.touch_links is not None:
            raise UsageError("--attach-link and --touch-links go with --attach OBJECT")
        return problem
    from ..robot.attached import take_from_scene

    held, rest = take_from_scene(problem.robot, problem.scene, args.attach, problem.start,
                                 link=args.attach_link, touch_links=args.touch_links)  # fmt: skip
    return dataclasses.replace(problem, robot=held, scene=rest)
