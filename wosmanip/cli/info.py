"""``wosmanip robots`` and ``wosmanip figures``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import EXIT_FAILED, EXIT_OK, UsageError


def robots_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", default=None, help="show one robot in detail")


def run_robots(args: argparse.Namespace) -> int:
    from ..robot import available_robots, load_robot
    from ..robot.model import robot_spec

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


# --------------------------------------------------------------------------- figures
def _demos_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "demos"


def figures_arguments(p: argparse.ArgumentParser) -> None:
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


def run_figures(args: argparse.Namespace) -> int:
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
