"""The paper's RR IK path, planned by two source trees side by side: the planning time before
and after a change, and the brute-force scan of the after tree in the same run.

Every tree plans the RR reference path of arXiv:2406.01713 with the ``wosmanip plan --robot rr``
defaults (start (0.785, 0.8), goal (2.042, 0.2), point source, c = 0, 10^5 walks per estimate,
seed 0) on the conservative IK points. Rows:

- ``before``: the ``--before`` tree's default IK-points search;
- ``after``: this tree's default (the grid of Voronoi cell lists, if the tree has one);
- ``after-scan``: this tree with ``cells=0``, the brute-force minimum over the 200 points;
- ``after-generic``: this tree's default search, its walks in the generic compiled loop instead
  of the one written for two joints (``CompiledBackend(specialize=False)``).

Each figure is the planning time alone (``plan_robot``; not the imports, the domain build or the
files), the best of ``--repeats`` runs after one warm-up, in fresh interpreters alternating
between the rows. The paths are compared waypoint for waypoint. ::

    git worktree add /tmp/wosmanip-before e465611
    .venv/bin/python demos/rr_path_before_after.py --before /tmp/wosmanip-before

It prints a table and writes ``out/rr_path_before_after.json``.
"""

from __future__ import annotations

import json
import sys

from _trees import check_trees, run_probe, tree_parser

# Only names both older and newer trees have: plan_robot, RobotProblem, PAPER_DEFAULTS and
# IKPointsDomain.from_robot (whose ``cells`` is newer).
_PROBE = """
import hashlib, inspect, json, sys, time
from pathlib import Path
import numpy as np
import wosmanip
from wosmanip.domains.ik_points import IKPointsDomain
from wosmanip.planner import PlannerSettings
from wosmanip.planning import PAPER_DEFAULTS, RobotProblem, plan_robot
from wosmanip.robot import load_robot
from wosmanip.scene import load_scene
from wosmanip.walk import WalkSettings
tree, search = sys.argv[1], sys.argv[2]
assert wosmanip.__file__.startswith(tree), wosmanip.__file__
robot = load_robot("rr")
try:
    from wosmanip.robot.model import default_scene
    scene_path = default_scene(robot)
except ImportError:
    scene_path = Path(tree) / "robots" / "rr_scene.yaml"
scene = load_scene(scene_path)
kwargs = {"cells": 0} if search == "scan" else {}
if search == "generic":
    from wosmanip.walk import backends
    backends.BACKENDS["compiled"] = backends.CompiledBackend(specialize=False)
domain = IKPointsDomain.from_robot(robot, scene, conservative=True, **kwargs)
cells = getattr(domain, "cells", 0)
d = PAPER_DEFAULTS
problem = RobotProblem(robot=robot, scene=scene, scene_path=scene_path,
                       start=np.array([0.785, 0.8]), goals=np.array([[2.042, 0.2]]))
walk = WalkSettings(n_walks=d["n_walks"], eps=d["eps"], screening=d["screening"], seed=0)
planner = PlannerSettings(step_max=d["step_max"], step_fraction=d["step_fraction"])
t = time.perf_counter()
result = plan_robot(problem, goal_model=d["goal_model"], goal_radius=d["goal_radius"],
                    walk=walk, planner=planner, domain=domain, distance="ik-conservative")
seconds = time.perf_counter() - t
w = np.ascontiguousarray(result.waypoints, dtype=np.float64)
print(json.dumps({"seconds": seconds, "steps": len(w) - 1, "length": float(result.length),
                  "status": str(getattr(result.status, "value", result.status)), "cells": cells,
                  "waypoints_sha1": hashlib.sha1(w.tobytes()).hexdigest()}))
"""


def main(argv: list[str] | None = None) -> int:
    parser = tree_parser(__doc__.split("\n\n")[0], repeats_help="timed plans per row",
                         json_name="rr_path_before_after.json")  # fmt: skip
    args = parser.parse_args(argv)
    check_trees(parser, args)
    rows_in = {
        "before": (args.before.resolve(), "default"),
        "after": (args.after.resolve(), "default"),
        "after-scan": (args.after.resolve(), "scan"),
        "after-generic": (args.after.resolve(), "generic"),
    }

    def run(label: str) -> dict:
        tree, search = rows_in[label]
        return json.loads(run_probe(tree, _PROBE, str(tree), search))

    for label in rows_in:  # warm-up: numba's disk cache
        run(label)
    runs: dict[str, list[dict]] = {label: [] for label in rows_in}
    for _ in range(args.repeats):
        for label in rows_in:
            runs[label].append(run(label))
    rows = {}
    for label, rs in runs.items():
        best = min(rs, key=lambda r: r["seconds"])
        rows[label] = {**best, "tree": str(rows_in[label][0]), "search": rows_in[label][1],
                       "runs": [r["seconds"] for r in rs]}  # fmt: skip
    base = rows["before"]
    print(f"{'row':<13} {'best s':>8} {'runs s':<26} {'steps':>5} {'length rad':>11} {'cells':>5} "
          f"{'before/row':>10}  same path as before")  # fmt: skip
    for label, r in rows.items():
        r["before_over_row"] = base["seconds"] / r["seconds"]
        r["same_path_as_before"] = r["waypoints_sha1"] == base["waypoints_sha1"]
        runs_s = " ".join(f"{s:.2f}" for s in r["runs"])
        print(f"{label:<13} {r['seconds']:8.2f} {runs_s:<26} {r['steps']:>5} {r['length']:11.6f} "
              f"{r['cells']:>5} {r['before_over_row']:10.2f}  {r['same_path_as_before']}")  # fmt: skip
    scan_over_after = rows["after-scan"]["seconds"] / rows["after"]["seconds"]
    print(f"after: {base['seconds'] / rows['after']['seconds']:.2f}x faster than before, "
          f"{scan_over_after:.2f}x faster than its own scan")  # fmt: skip
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"repeats": args.repeats, "rows": rows,
                                     "scan_over_after": scan_over_after}, indent=2))  # fmt: skip
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
