"""``wosmanip pick-place``: approach, carry and retreat (``wosmanip.planning.pick_place``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import EXIT_FAILED, EXIT_OK, UsageError, joint_value, positive_seconds


def pick_place_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--robot", required=True, help="robot name (see 'wosmanip robots') or a URDF path"
    )
    p.add_argument(
        "--scene", required=True, help="scene YAML (wosmanip or MoveIt) holding the object"
    )
    p.add_argument(
        "--request",
        default=None,
        help="MoveIt motion request whose start state is the start and whose joint goal is the "
        "grasp (instead of --start and --grasp); its group plans, the other joints are held",
    )
    p.add_argument("--start", nargs="+", type=joint_value, default=None, help="start joints [rad]")
    p.add_argument("--grasp", nargs="+", type=joint_value, default=None, help="grasp joints [rad]")
    p.add_argument(
        "--object",
        default=None,
        help="the scene object to pick (default: the one nearest the gripper at the grasp)",
    )
    place = p.add_mutually_exclusive_group(required=True)
    place.add_argument("--place", nargs="+", type=joint_value, help="place joints [rad]")
    place.add_argument(
        "--place-pose",
        nargs=7,
        type=float,
        metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
        help="world pose of the object's first shape at the place [m, unit quaternion]",
    )
    p.add_argument(
        "--retreat",
        nargs="+",
        type=joint_value,
        default=None,
        help="where the retreat ends [rad] (default: the start)",
    )
    p.add_argument("--attach-link", default=None, help="link that holds the object (default: "
                   "the first link with geometry at or above the end-effector frame)")  # fmt: skip
    p.add_argument("--touch-links", nargs="+", default=None,
                   help="links the held object may touch (default: those below --attach-link)")  # fmt: skip
    p.add_argument("--time-budget", type=positive_seconds, default=60.0,
                   help="per leg [s] (default 60)")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="base seed; leg k plans with seed + k")
    p.add_argument("--timing", action="store_true",
                   help="also time the whole sequence (trajectory.yaml and trajectory.csv), at "
                   "rest at the grasp and the place")  # fmt: skip
    p.add_argument("--html", action="store_true",
                   help="also write replay.html: the sequence, the object riding in the gripper")  # fmt: skip
    p.add_argument("--out", type=Path, default=Path("out/pick_place"),
                   help="output folder (default out/pick_place): approach/, lift/ (where the "
                   "object rests on something), carry/, lower/ (where it comes to rest on "
                   "something) and retreat/ (a path.json each) and pick_place.json")  # fmt: skip
    p.add_argument("--quiet", action="store_true", help="print only the summary line")


def run_pick_place(args: argparse.Namespace) -> int:
    import numpy as np

    from ..planning import RobotProblem
    from ..planning.pick_place import LEGS, ObjectPose, pick_place
    from ..robot import load_robot
    from ..robot.attached import grasped_object
    from ..robot.model import packaged_path
    from ..scene import load_motion_request, load_scene

    scene_path = packaged_path(args.scene)
    scene = load_scene(scene_path)
    if args.request is not None:
        if args.start is not None or args.grasp is not None:
            raise UsageError("give either --request or --start with --grasp, not both")
        request = load_motion_request(packaged_path(args.request))
        robot = load_robot(args.robot, group=request.group_name, start_state=request.start)
        problem = RobotProblem.from_request(request, robot, scene, scene_path=scene_path)
        if not len(problem.goals):
            raise UsageError("--request must have a joint goal (the grasp)")
        robot, start, grasp = problem.robot, problem.start, problem.goals[0]
    else:
        if args.start is None or args.grasp is None:
            raise UsageError("--start and --grasp are required (or --request)")
        robot = load_robot(args.robot)
        start, grasp = np.asarray(args.start, float), np.asarray(args.grasp, float)
        for name, q in (("--start", start), ("--grasp", grasp)):
            if q.shape != (robot.dim,):
                raise UsageError(f"{name} takes {robot.dim} joint values for robot "
                                 f"{robot.name!r}, got {q.size}")  # fmt: skip
    obj = args.object or grasped_object(robot, scene, grasp, link=args.attach_link)
    if args.place_pose is not None:
        place = ObjectPose(position=tuple(args.place_pose[:3]),
                           quaternion=tuple(args.place_pose[3:]))  # fmt: skip
    else:
        place = np.asarray(args.place, float)
    timing = None
    if args.timing:
        from ..trajectory.timing import TimingSettings

        timing = TimingSettings()
    result = pick_place(robot, scene, start, grasp, obj, place,
                        retreat=None if args.retreat is None else np.asarray(args.retreat, float),
                        link=args.attach_link, touch_links=args.touch_links,
                        scene_path=scene_path, overrides={"time_budget": args.time_budget,
                                                          "progress": False},
                        seed=args.seed, timing=timing)  # fmt: skip
    written = result.write(args.out)
    from ..verify import verify_path

    # Each leg as verify rebuilds it from its path.json (robot, held object, scene).
    verdicts = {leg: verify_path(args.out / leg / "path.json").ok for leg in result.legs}
    verified = ", ".join(f"{leg} {'passed' if ok else 'FAILED'}" for leg, ok in verdicts.items())
    if args.html and result.success:
        from ..replay import write_pick_place_replay

        written.append(write_pick_place_replay(result, args.out / "replay.html",
                                               verification=f"verify: {verified}"))  # fmt: skip
    if not args.quiet:
        for leg in LEGS:
            r = result.legs.get(leg)
            if r is None and ((leg == "lift" and "carry" in result.legs)
                              or (leg == "lower" and "retreat" in result.legs)):  # fmt: skip
                continue  # the object rested on nothing there: no such leg was needed
            if r is None:
                print(f"{leg:<10} not planned")
                continue
            print(f"{leg:<10} {r.status}: {r.length:.4f} rad over {len(r.waypoints) - 1} "
                  f"segments (certified: {r.certified}), {r.timings['total_s']:.2f} s")  # fmt: skip
        if result.held is not None:
            print(f"{'held':<10} {result.held.name} on {result.held.link}")
        if result.trajectory is not None:
            print(f"{'timed':<10} {result.trajectory.duration:.3f} s in all")
        print(f"{'verify':<10} {verified}")
        for path in written:
            print(f"{'wrote':<10} {path}")
    ok = result.success and all(verdicts.values())
    print(f"pick-place {result.status}: {result.reason} (certified: {result.certified}; "
          f"verified: {all(verdicts.values()) and bool(verdicts)})")  # fmt: skip
    return EXIT_OK if ok else EXIT_FAILED
