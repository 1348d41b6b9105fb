"""Paper Fig. 7: less visibility (larger k_r) gives noisier step-wise gradient directions.

k_r ∈ [0.3, 0.45, 0.6], c = 1, n = 10^5 walks (paper); start, goal, ε and step are ours. The
variance of the step-wise gradient directions is measured on the planned paths (see
``_common.direction_variance``), pooled over independent repeats.

    .venv/bin/python demos/fig07_kr_sweep.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C

import wosmanip as wm

NAME = "fig07_kr_sweep"
K_RS = (0.3, 0.45, 0.6)
SCREENING = 1.0


def main(argv: list[str] | None = None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_walks = C.pick(args, quick=3_000, default=100_000, full=100_000)
    repeats = C.pick(args, quick=1, default=2, full=10)
    start, goal = C.X_START, tuple(args.goal)

    fig, ax = C.new_figure(size=(6.0, 6.0))
    rows = []
    for k_r, color in zip(K_RS, C.KR_COLORS, strict=True):
        C.draw_environment(ax, k_r, color=color, fill_alpha=0.12, label=f"$k_r$ = {k_r:g}")
        results = [
            C.plan_path(
                k_r, start, goal, screening=SCREENING, n_walks=n_walks, seed=args.seed + rep
            )
            for rep in range(repeats)
        ]
        for rep, result in enumerate(results):
            C.draw_path(ax, result, color=color, alpha=1.0 if rep == 0 else 0.4)
        # Visibility proxy: share of walks from the start whose value sample is nonzero.
        est, _ = C.timed_estimate(
            wm.PlanarEnvironment(k_r=k_r),
            start,
            wm.PointSource(goal),
            C.walk_settings(n_walks, SCREENING, args.seed),
        )
        row = {
            "k_r": k_r,
            **C.direction_variance(results),
            "start_contributed_fraction": est.stats.contributed_fraction,
            "start_direction_se": est.direction_se,
            "n_reached": sum(r.success for r in results),
            "lengths": [r.length for r in results],
            "paths": [C.path_record(r) for r in results],
        }
        rows.append(row)
        print(
            f"k_r = {k_r:4g}: dir_var {row['dir_var']:.4g} rad^2 (robust "
            f"{row['dir_var_robust']:.4g}), turn_msq {row['turn_msq']:.4g} rad^2, reached "
            f"{row['n_reached']}/{repeats}, "
            f"walks reaching the source from the start {row['start_contributed_fraction']:.2e}"
        )

    trend = C.trend([r["dir_var"] for r in rows])
    trend_robust = C.trend([r["dir_var_robust"] for r in rows])
    print(
        f"paper claim 'direction variance increases with k_r': "
        f"{'HOLDS' if trend == 'increasing' else 'DOES NOT HOLD'} (dir_var {trend}, "
        f"robust {trend_robust})"
    )
    C.mark_points(ax, [start], goal)
    C.square_axes(ax)
    ax.set_title(f"Fig. 7: $k_r$ = {list(K_RS)}, $c$={SCREENING:g}, $n$={n_walks:.0e} walks")
    ax.legend(loc="upper left", fontsize=8)
    data = {
        "paper_claim": "the variance of the step-wise gradient estimates increases with k_r",
        "claim_holds": trend == "increasing",
        "dir_var_trend": trend,
        "dir_var_robust_trend": trend_robust,
        "parameters": {
            "k_rs": list(K_RS),
            "screening": SCREENING,
            "n_walks": n_walks,
            "repeats": repeats,
            "eps": C.EPS,
            "step_max": C.STEP_MAX,
            "step_fraction": C.STEP_FRACTION,
            "max_steps": C.MAX_STEPS,
            "start": list(start),
            "goal": list(goal),
            "goal_model": "PointSource",
            "seeds": [args.seed + k for k in range(repeats)],
        },
        "variance_definitions": C.direction_variance.__doc__,
        "dir_var": {str(r["k_r"]): r["dir_var"] for r in rows},
        "dir_var_robust": {str(r["k_r"]): r["dir_var_robust"] for r in rows},
        "sweep": rows,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
