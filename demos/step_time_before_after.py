"""Walk step time before and after a change, side by side: nanoseconds per walk step of one
``estimate`` on three problems, for two source trees, in alternating fresh interpreters.

The problems (the same in both trees; the probe uses only the public ``estimate`` call, which
older versions have too):

- ``planar``: the paper's planar environment (``PlanarEnvironment(k_r=0.3)``), a point source at
  (8, 0), query (-8, 0), eps = 0.01, screening c = 1 (the problem of ``wosmanip bench engine``);
- ``box7``: the absorbing box [-1.5, 1.5]^7 cut by the ball of radius 2.5 about 0, a goal ball of
  radius 0.1 at (0.6, …, 0.6), query (-0.6, …, -0.6), importance sampling, eps = 1e-3, c = 1;
- ``panda``: the Panda's compiled sphere cover on the shipped table scene, the shipped request's
  start and goal, a goal ball of radius 0.1, importance sampling, c = 10, reflecting limits
  (the walk of the 7-DoF planner).

Each figure is the best of ``--repeats`` runs after one warm-up run (numba's disk cache, the
sphere-cover cache). An older checkout is measured the same way::

    git worktree add /tmp/wosmanip-before aa5ce5f
    .venv/bin/python demos/step_time_before_after.py --before /tmp/wosmanip-before

It prints a table and writes ``out/step_time_before_after.json``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from _trees import check_trees, run_probe, tree_parser

PROBLEMS = ("planar", "box7", "panda")

_PROBE = """
import json, sys, time
import numpy as np
import wosmanip
from wosmanip.walk import WalkSettings, estimate
assert wosmanip.__file__.startswith(sys.argv[1]), wosmanip.__file__
name, n_walks = sys.argv[2], int(sys.argv[3])
if name == "planar":
    from wosmanip.domains.analytic import PlanarEnvironment
    from wosmanip import PointSource  # any tree's public name
    args = (PlanarEnvironment(k_r=0.3), np.array([-8.0, 0.0]), PointSource([8.0, 0.0]),
            WalkSettings(n_walks=n_walks, eps=0.01, screening=1.0, seed=0))
    box = None
elif name == "box7":
    from wosmanip.domains.analytic import BallDomain
    from wosmanip import Box
    from wosmanip import GoalBall  # any tree's public name
    args = (BallDomain(np.zeros(7), 2.5), np.full(7, -0.6), GoalBall(np.full(7, 0.6), 0.1),
            WalkSettings(n_walks=n_walks, eps=1e-3, screening=1.0, seed=0, importance=True))
    box = Box(np.full(7, -1.5), np.full(7, 1.5))
else:
    from wosmanip import GoalBall  # any tree's public name
    from wosmanip.planning import make_domain
    from wosmanip.robot import load_robot
    from wosmanip.scene import load_motion_request, load_scene
    robot = load_robot("panda")
    scene = load_scene(sys.argv[1] + "/robots/scenes/table.yaml")
    request = load_motion_request(sys.argv[1] + "/robots/scenes/panda_request.yaml")
    start, goals = request.to_vectors(robot.planning_joints, ignore=robot.locked)
    args = (make_domain(robot, scene, "spheres"), start, GoalBall(goals[0], 0.1),
            WalkSettings(n_walks=n_walks, eps=2e-3, screening=10.0, seed=0, importance=True))
    box = robot.joint_box(reflecting=True)
t = time.perf_counter()
est = estimate(*args, box=box)
seconds = time.perf_counter() - t
print(json.dumps({"seconds": seconds, "steps": int(est.stats.total_steps),
                  "value": float(est.value), "gradient": est.gradient.tolist()}))
"""

_WALKS = {"planar": 200_000, "box7": 20_000, "panda": 4_000}


def _run(tree: Path, name: str, n_walks: int) -> dict:
    return json.loads(run_probe(tree, _PROBE, str(tree), name, str(n_walks)))


def main(argv: list[str] | None = None) -> int:
    parser = tree_parser(__doc__.split("\n\n")[0], repeats_help="timed runs per tree and problem",
                         json_name="step_time_before_after.json")  # fmt: skip
    parser.add_argument("--scale", type=float, default=1.0, help="multiply the walk counts")
    args = parser.parse_args(argv)
    check_trees(parser, args)
    trees = {"before": args.before.resolve(), "after": args.after.resolve()}
    rows = {}
    for name in PROBLEMS:
        n_walks = max(256, int(_WALKS[name] * args.scale))
        for tree in trees.values():  # warm-up: numba's disk cache, the sphere-cover cache
            _run(tree, name, n_walks)
        runs: dict[str, list[dict]] = {label: [] for label in trees}
        for _ in range(max(1, args.repeats)):
            for label, tree in trees.items():
                runs[label].append(_run(tree, name, n_walks))
        best = {label: min(r, key=lambda r: r["seconds"]) for label, r in runs.items()}
        ns = {label: 1e9 * b["seconds"] / b["steps"] for label, b in best.items()}
        rows[name] = {
            "n_walks": n_walks,
            "steps": {label: b["steps"] for label, b in best.items()},
            "ns_per_step": ns,
            "seconds": {label: [r["seconds"] for r in rs] for label, rs in runs.items()},
            "same_estimate": best["before"]["value"] == best["after"]["value"]
            and best["before"]["gradient"] == best["after"]["gradient"],
            "after_over_before": ns["after"] / ns["before"],
        }
    print(f"{'problem':<8} {'walks':>8} {'steps':>10} {'before ns':>10} {'after ns':>9} "
          f"{'after/before':>12}  same estimate")  # fmt: skip
    for name, r in rows.items():
        print(f"{name:<8} {r['n_walks']:>8} {r['steps']['after']:>10} "
              f"{r['ns_per_step']['before']:>10.1f} {r['ns_per_step']['after']:>9.1f} "
              f"{r['after_over_before']:>12.3f}  {r['same_estimate']}")  # fmt: skip
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"trees": {k: str(v) for k, v in trees.items()},
                                     "repeats": args.repeats, "rows": rows}, indent=2))  # fmt: skip
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
