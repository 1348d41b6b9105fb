"""Paper Fig. 5: the navigation landscape seen through paths from several starts to one goal.

k_r = 0.2, c = 1 (paper); n_walks, ε, step and the start points are ours (see demos/README.md).

    .venv/bin/python demos/fig05_multistart.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C
import numpy as np

import wosmanip as wm

NAME = "fig05_multistart"
K_R = 0.2
SCREENING = 1.0
#: Spread around the environment: both cusps next to the obstacles' contact point, above the
#: upper obstacle, below the lower one, and on the goal's side.
STARTS = [
    (-8.0, 0.0),
    (-5.0, 6.0),
    (-5.0, -6.0),
    (-1.0, 8.0),
    (0.0, -7.0),
    (-1.5, 0.0),
    (1.5, 0.0),
    (5.0, 5.0),
]


def main(argv: list[str] | None = None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_walks = C.pick(args, quick=2_000, default=100_000, full=1_000_000)
    starts = C.pick(args, quick=STARTS[:3], default=STARTS, full=STARTS)
    goal = tuple(args.goal)
    env = wm.PlanarEnvironment(k_r=K_R)
    if np.any(env.clearance(np.array(starts)) <= C.EPS):
        raise ValueError("a start point lies in an obstacle or its eps-shell")

    fig, ax = C.new_figure(size=(6.0, 6.0))
    C.draw_environment(ax, K_R)
    colors = [f"C{i % 10}" for i in range(len(starts))]
    records = []
    for i, (start, color) in enumerate(zip(starts, colors, strict=True)):
        result = C.plan_path(
            K_R, start, goal, screening=SCREENING, n_walks=n_walks, seed=args.seed + i
        )
        rec = {"start": list(start), **C.path_record(result)}
        records.append(rec)
        print(f"start {start}: {rec['status']}, length {rec['length']:.2f}, {rec['steps']} steps")
        C.draw_path(ax, result, color=color)
    C.mark_points(ax, starts, goal)
    C.square_axes(ax)
    ax.set_title(
        f"Fig. 5: {len(starts)} starts, $k_r$={K_R}, $c$={SCREENING:g}, $n$={n_walks:.0e} walks"
    )
    ax.legend(loc="lower left", fontsize=8)

    n_reached = sum(r["reached"] for r in records)
    print(f"{n_reached}/{len(records)} paths reached the goal")
    data = {
        "paper_claim": "paths from every start reach the goal (global, local-minimum free)",
        "parameters": {
            "k_r": K_R,
            "screening": SCREENING,
            "n_walks": n_walks,
            "eps": C.EPS,
            "step_max": C.STEP_MAX,
            "step_fraction": C.STEP_FRACTION,
            "max_steps": C.MAX_STEPS,
            "goal": list(goal),
            "goal_model": "PointSource",
            "seeds": [args.seed + i for i in range(len(starts))],
        },
        "n_reached": n_reached,
        "n_starts": len(records),
        "paths": records,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
