"""What each WoS choice does to 7-DoF planning: success and time on a fixed Panda problem set.

The same seeded problems as `wosmanip bench plan` (table, shelf, clutter), planned with the
sphere-cover distance under a 20 s budget, for several settings of the walk and the planner:
screening c, goal-ball radius, eps, importance sampling, and adaptive walk budgets.

    .venv/bin/python demos/panda_choices.py [--quick] [--out DIR]
"""

from __future__ import annotations

import time
import warnings

import _common as C
import numpy as np

from wosmanip.bench.plan import SCENES, _scene_path, make_problems
from wosmanip.domains import SphereCoverDomain
from wosmanip.errors import WosmanipWarning
from wosmanip.goals import GoalBall
from wosmanip.planner import PlannerSettings, plan
from wosmanip.robot import load_robot
from wosmanip.scene import load_scene
from wosmanip.walk import WalkSettings

NAME = "panda_choices"
#: (label, walk settings, goal radius, max_walks)
VARIANTS = (
    ("c=1, rho=0.1, eps=1e-3, IS", dict(screening=1.0, eps=1e-3, importance=True), 0.1, None),
    ("c=1, rho=0.3, eps=0.02, IS", dict(screening=1.0, eps=0.02, importance=True), 0.3, None),
    ("c=10, rho=0.3, eps=0.02, IS", dict(screening=10.0, eps=0.02, importance=True), 0.3, None),
    ("c=10, rho=0.3, eps=0.02, no IS", dict(screening=10.0, eps=0.02, importance=False), 0.3, None),
    (
        "c=10, rho=0.3, eps=0.02, IS, adaptive 8k",
        dict(screening=10.0, eps=0.02, importance=True),
        0.3,
        8_000,
    ),
)


def main(argv=None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    per_scene = C.pick(args, quick=1, default=4, full=17)
    robot = load_robot("panda")
    problems = make_problems("panda", SCENES, per_scene * len(SCENES), args.seed)
    domains = {s: SphereCoverDomain(robot, load_scene(_scene_path(s))) for s in SCENES}
    rows, summary = [], []
    for label, walk_kw, radius, max_walks in VARIANTS:
        results = []
        for p in problems:
            walk = WalkSettings(n_walks=2_000, seed=args.seed, **walk_kw)
            planner = PlannerSettings(
                step_max=0.5, step_fraction=0.9, time_budget=20.0, max_walks=max_walks
            )
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", WosmanipWarning)
                r = plan(
                    domains[p.scene],
                    p.start,
                    GoalBall(p.goal, radius),
                    walk=walk,
                    planner=planner,
                    box=robot.joint_box(),
                )
            results.append(r)
            rows.append(
                {
                    "variant": label,
                    "scene": p.scene,
                    "problem": p.index,
                    "straight_line_collides": p.straight_line_collides,
                    "status": r.status,
                    "length": r.length,
                    "seconds": r.timings["total_s"],
                    "walks": r.n_walks,
                }
            )
        ok = [r for r in results if r.success]
        times = [r.timings["total_s"] for r in results]
        summary.append(
            {
                "variant": label,
                "problems": len(results),
                "success_rate": len(ok) / len(results),
                "median_seconds": float(np.median(times)),
                "median_length": float(np.median([r.length for r in ok])) if ok else None,
                "statuses": {
                    s: sum(r.status == s for r in results)
                    for s in sorted({r.status for r in results})
                },
            }
        )
        s = summary[-1]
        print(
            f"{label:42s} success {s['success_rate']:.0%}, median {s['median_seconds']:.1f} s, "
            f"{s['statuses']}",
            flush=True,
        )
    fig, ax = C.new_figure(1, 1, size=(8, 4))
    ax.barh([s["variant"] for s in summary], [100 * s["success_rate"] for s in summary])
    ax.set_xlabel("success [%] (20 s budget)")
    ax.set_title(f"Panda, {len(problems)} problems over {len(SCENES)} scenes")
    data = {"problems": len(problems), "summary": summary, "rows": rows}
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
