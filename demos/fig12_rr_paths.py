"""Paper Figs. 12-13: RR validation paths in joint space and task space.

Table I of the paper: q_start = (0.785, 0.800), q_goal = (2.042, 0.200), point obstacle (0, 1.3),
n_walks = 1e5, s_ub = 0.1, eps = 0.02, a unit point source at the goal; c = 0 and c = 5 with the
IK-based distance (Fig. 12) and c = 0 with the Lipschitz-based distance (Fig. 13). The paper
reports lengths 4.5 (c = 0) and 3.8 (c = 5), and that the Lipschitz path coincides with the IK one.

    .venv/bin/python demos/fig12_rr_paths.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C
import _rr as RR

import wosmanip as wm
from wosmanip.domains import IKPointsDomain, LipschitzDomain
from wosmanip.planner import PlannerSettings, plan
from wosmanip.robot import load_robot
from wosmanip.scene import load_scene

NAME = "fig12_rr_paths"
CASES = (("ik", 0.0, "tab:blue"), ("ik", 5.0, "tab:orange"), ("lipschitz", 0.0, "tab:green"))
PAPER_LENGTH = {("ik", 0.0): 4.5, ("ik", 5.0): 3.8, ("lipschitz", 0.0): 4.5}


def main(argv=None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_walks = C.pick(args, quick=2_000, default=100_000, full=100_000)
    robot = load_robot("rr")
    scene = load_scene(RR.SCENE)
    domains = {"ik": IKPointsDomain(), "lipschitz": LipschitzDomain(robot, scene)}
    fig, (ax_q, ax_x) = C.new_figure(1, 2, size=(12.0, 5.6))
    RR.draw_joint_space(ax_q)
    RR.draw_task_space(ax_x)
    records = []
    for distance, c, color in CASES:
        t = time.perf_counter()
        result = plan(
            domains[distance],
            RR.START,
            wm.PointSource(RR.GOAL),
            walk=wm.WalkSettings(n_walks=n_walks, eps=0.02, screening=c, seed=args.seed),
            planner=PlannerSettings(step_max=0.1),
            box=robot.joint_box(),
        )
        seconds = time.perf_counter() - t
        label = f"{distance}, c={c:g}: {result.length:.2f} (paper {PAPER_LENGTH[distance, c]})"
        C.draw_path(ax_q, result, color=color, label=label)
        tips = RR.arm_points(result.waypoints)[:, 2]
        ax_x.plot(tips[:, 0], tips[:, 1], color=color, lw=1.5, label=f"tip, {distance} c={c:g}")
        for q in result.waypoints[:: max(1, len(result.waypoints) // 8)]:
            RR.draw_arm(ax_x, q, color=color, alpha=0.35, lw=1.5)
        w = result.waypoints
        passing = w[(w[:, 0] > 0.9) & (w[:, 0] < 1.5), 1]
        records.append(
            {
                "distance": distance,
                "screening": c,
                "n_walks": n_walks,
                "paper_length": PAPER_LENGTH[distance, c],
                "q2_at_curve": float(passing.min()) if passing.size else None,
                "plan_seconds": seconds,
                **C.path_record(result),
            }
        )
        print(
            f"{distance:9s} c={c:<4g} {result.status:8s} length {result.length:.3f} "
            f"(paper {PAPER_LENGTH[distance, c]}) in {seconds:.1f} s"
        )
    RR.draw_arm(ax_x, RR.START, color="k", label="start")
    RR.draw_arm(ax_x, RR.GOAL, color="0.5", label="goal")
    ax_q.legend(loc="upper right", fontsize=8)
    ax_x.legend(loc="lower left", fontsize=7)
    ax_q.set_title("joint space")
    ax_x.set_title("task space")
    ik0, ik5, lip = (r["length"] for r in records)
    data = {
        "start": RR.START,
        "goal": RR.GOAL,
        "obstacle": RR.OBSTACLE,
        "eps": 0.02,
        "s_ub": 0.1,
        "paths": records,
        "screened_shorter_by": ik0 - ik5,
        "lipschitz_vs_ik_relative": (lip - ik0) / ik0,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
