"""Start-up before and after a change, side by side: ``import wosmanip`` and a Panda plan command
up to its first walk, each in fresh interpreters, for two source trees.

The probe uses only calls that older versions have too (the shipped table scene and Panda
request), so an older checkout can be measured the same way::

    git worktree add /tmp/wosmanip-old f8347eb
    .venv/bin/python demos/startup_before_after.py --before /tmp/wosmanip-old

Each figure is the best of a few runs after one warm-up run, which fills the disk caches
(numba's compiled code and, where the tree has one, the sphere-cover cache): the warm machine
a user sees from the second command on. ``wosmanip bench startup`` measures the current tree
alone, on any scene.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from _trees import check_trees, run_probe, tree_parser

_IMPORT = """
import sys, time
t = time.perf_counter()
import wosmanip
elapsed = time.perf_counter() - t
assert wosmanip.__file__.startswith(sys.argv[1]), wosmanip.__file__
print(elapsed)
"""

_FIRST_WALK = """
import sys, time
launched = float(sys.argv[1])
from wosmanip.cli import main
from wosmanip.planning import RobotProblem, check_free, make_domain
from wosmanip import GoalBall  # any tree's public name
from wosmanip.robot import load_robot
from wosmanip.scene import load_motion_request, load_scene
from wosmanip.walk import WalkSettings, estimate
robot = load_robot("panda")
scene = load_scene(sys.argv[2] + "/robots/scenes/table.yaml")
request = load_motion_request(sys.argv[2] + "/robots/scenes/panda_request.yaml")
start, goals = request.to_vectors(robot.planning_joints, ignore=robot.locked)
check_free(RobotProblem(robot=robot, scene=scene, scene_path=None, start=start, goals=goals))
domain = make_domain(robot, scene, "spheres")
walk = WalkSettings(n_walks=64, eps=2e-3, screening=10.0, importance=True)
estimate(domain, start, GoalBall(goals[0], 0.1), walk, box=robot.joint_box(reflecting=True))
print(time.time() - launched)
"""


def _run(tree: Path, code: str, *args: str) -> float:
    return float(run_probe(tree, code, *args))


def measure(tree: Path, repeats: int) -> dict[str, float]:
    """Best-of-``repeats`` seconds for the import and for launch-to-first-walk in ``tree``."""
    _run(tree, _FIRST_WALK, str(time.time()), str(tree))  # warm-up: fills the disk caches
    imports = [_run(tree, _IMPORT, str(tree)) for _ in range(repeats)]
    walks = [_run(tree, _FIRST_WALK, str(time.time()), str(tree)) for _ in range(repeats)]
    return {"import_s": min(imports), "first_walk_s": min(walks)}


def main() -> None:
    parser = tree_parser(__doc__.split("\n\n")[0], repeats_help="runs per figure",
                         json_name="startup_before_after.json")  # fmt: skip
    args = parser.parse_args()
    check_trees(parser, args)
    rows = {}
    for label, tree in (("before", args.before), ("after", args.after)):
        rows[label] = {"tree": str(tree), **measure(tree.resolve(), args.repeats)}
        print(
            f"{label:6s} {tree}: import wosmanip {rows[label]['import_s']:.2f} s, "
            f"plan command to first walk {rows[label]['first_walk_s']:.2f} s",
            flush=True,
        )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
