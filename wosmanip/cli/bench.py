"""``wosmanip bench engine|plan|mbm|startup|covers|points``: arguments, runs and tables."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import (
    EXIT_OK,
    UsageError,
    check_writable,
    positive_seconds,
    walk_count,
    write_json,
)


def _with_bar(run, *, quiet: bool, unit: str, total: int = 1):
    """``run(progress)`` with a tqdm bar on stderr (none with ``quiet``): ``progress(done,
    total, label)`` moves it, the bar is closed however ``run`` ends; ``run``'s result."""
    from tqdm import tqdm

    bar = tqdm(total=total, file=sys.stderr, disable=quiet, unit=unit, leave=False)

    def progress(done: int, total: int, label: str) -> None:
        bar.total = total
        bar.update(done - bar.n)
        bar.set_description_str(label)

    try:
        return run(progress)
    finally:
        bar.close()


def bench_engine_arguments(p: argparse.ArgumentParser) -> None:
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
        type=walk_count,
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
        type=positive_seconds,
        default=60.0,
        help="skip numpy cases estimated to take longer than this (default 60)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--rr-path-walks",
        metavar="N",
        type=walk_count,
        default=None,
        help="walks per estimate of the RR-path row, the paper's RR path planned with the grid "
        "search and with the scan of the IK points (default 1e5; --quick: 2000)",
    )
    p.add_argument("--no-rr-path", action="store_true", help="skip the RR-path row")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run_bench_engine(args: argparse.Namespace) -> int:

    from ..bench import engine as bench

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
        check_writable(args.json)

    result = _with_bar(lambda progress: bench.run_benchmark(config, progress=progress),
                       quiet=args.quiet, unit="case", total=bench.n_cases(config))  # fmt: skip

    print(bench.format_report(result))
    if args.json is not None:
        write_json(args.json, result.to_json())
        print(f"wrote {args.json}")
    return EXIT_OK


# --------------------------------------------------------------------------- bench plan
def bench_plan_arguments(p: argparse.ArgumentParser) -> None:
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
        type=positive_seconds,
        default=20.0,
        help="per plan and planner [s] (default 20)",
    )
    p.add_argument("--quick", action="store_true", help="2 problems per robot, 10 s budget")
    p.add_argument("--seed", type=int, default=0, help="problem-set and planner seed")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run_bench_plan(args: argparse.Namespace) -> int:

    from ..bench import plan as bench

    if args.json is not None:
        check_writable(args.json)
    counts = {"panda": 2, "xarm7": 2} if args.quick else {"panda": args.panda, "xarm7": args.xarm7}
    config = bench.PlanBenchConfig(
        problems={k: v for k, v in counts.items() if v > 0},
        time_budget=10.0 if args.quick else args.time_budget,
        seed=args.seed,
    )
    doc = _with_bar(lambda progress: bench.run_plan_benchmark(config, progress=progress),
                    quiet=args.quiet, unit="plan")  # fmt: skip
    print(bench.format_report(doc))
    if args.json is not None:
        write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


# --------------------------------------------------------------------------- bench mbm, startup
def bench_mbm_arguments(p: argparse.ArgumentParser) -> None:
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
        type=positive_seconds,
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
    p.add_argument(
        "--retreat",
        action="store_true",
        help="plan each problem back from its grasp with the object: start at the request's "
        "goal holding the scene object nearest the gripper (taken out of the world), lift it "
        "off what it rests on (a certified lift, wosmanip.lift), and plan to the request's "
        "start",
    )
    p.add_argument(
        "--point-cloud",
        metavar="SPACING",
        type=float,
        default=None,
        help="replace every obstacle by points sampled on its surface every SPACING m (e.g. "
        "0.005), same start and goal: planners and verification see the points",
    )
    p.add_argument(
        "--point-radius",
        metavar="R",
        type=float,
        default=0.0,
        help="with --point-cloud: radius of each point's ball [m] (default 0)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run_bench_mbm(args: argparse.Namespace) -> int:

    from ..bench import mbm as bench

    if args.cluster is not None:
        bench.check_cluster_address(args.cluster)
    if args.json is not None:
        check_writable(args.json)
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
        retreat=args.retreat,
        point_cloud=args.point_cloud,
        point_radius=args.point_radius,
    )
    doc = _with_bar(lambda progress: bench.run_mbm_benchmark(config, progress=progress,
                                                             cluster=args.cluster),
                    quiet=args.quiet, unit="problem")  # fmt: skip
    print(bench.format_report(doc))
    if args.json is not None:
        write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def bench_startup_arguments(p: argparse.ArgumentParser) -> None:
    from ..bench.mbm import DEFAULT_FOLDER

    p.add_argument("--robot", default="panda", help="robot name (default panda)")
    p.add_argument("--scene", type=Path, default=DEFAULT_FOLDER / "box" / "scene0001.yaml")
    p.add_argument("--request", type=Path, default=DEFAULT_FOLDER / "box" / "request0001.yaml")
    p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write JSON to PATH")


def run_bench_startup(args: argparse.Namespace) -> int:
    from ..bench.startup import startup_times

    if args.json is not None:
        check_writable(args.json)
    doc = startup_times(args.robot, args.scene, args.request)
    print(f"import wosmanip              {doc['import_s']:.2f} s")
    print(f"plan command to first walk   {doc['first_walk_s']:.2f} s ({args.robot}, warm caches)")
    print(
        f"plan command minus planning  {doc['cli_overhead_s']:.2f} s (wall less the plan's total_s)"
    )
    if args.json is not None:
        write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def bench_points_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--points", type=int, default=100_000,
                   help="points of the load test (default 100000)")  # fmt: skip
    p.add_argument("--spacing", type=float, default=0.005,
                   help="surface sampling of the clouds [m] (default 0.005)")  # fmt: skip
    p.add_argument("--scenes", nargs="+", default=["box", "bookshelf_small", "table_pick"],
                   help="MotionBenchMaker scene folders of the Panda subset (default box "
                   "bookshelf_small table_pick)")  # fmt: skip
    p.add_argument("--limit", type=int, default=2, help="problems per scene (default 2)")
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write JSON to PATH")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def run_bench_points(args: argparse.Namespace) -> int:

    from ..bench.points import PointsConfig, format_points_report, run_points_benchmark

    if args.json is not None:
        check_writable(args.json)
    config = PointsConfig(n_points=args.points, spacing=args.spacing, scenes=tuple(args.scenes),
                          limit=args.limit, seed=args.seed)  # fmt: skip
    doc = _with_bar(lambda progress: run_points_benchmark(config, progress=progress),
                    quiet=args.quiet, unit="problem")  # fmt: skip
    print(format_points_report(doc))
    if args.json is not None:
        write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK


def bench_covers_arguments(p: argparse.ArgumentParser) -> None:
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


def run_bench_covers(args: argparse.Namespace) -> int:
    from ..bench.covers import cover_times, format_cover_report

    bad = [n for n in args.spheres if n < 1]
    if bad:
        raise UsageError(f"--spheres must be integers >= 1, got {bad[0]}")
    if args.json is not None:
        check_writable(args.json)
    from ..robot import load_robot

    for name in args.robot:
        load_robot(name)  # a bad name or path: load_robot's one line, before any probe runs
    doc = cover_times(list(args.robot), list(args.spheres))
    print(format_cover_report(doc))
    if args.json is not None:
        write_json(args.json, doc)
        print(f"wrote {args.json}")
    return EXIT_OK
