"""Paper Fig. 8: more walks per step give less variance in the step-wise gradient directions.

n_walks ∈ [10^3, 10^4, 10^5, 10^6], c = 1, k_v = k_r = 0.4 (paper); the default run stops at
10^5, --full adds 10^6. Start, goal, ε and step are ours.

    .venv/bin/python demos/fig08_nwalks_sweep.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C
import numpy as np
from matplotlib import colormaps

NAME = "fig08_nwalks_sweep"
K_R = 0.4
SCREENING = 1.0


def main(argv: list[str] | None = None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_list = C.pick(
        args, quick=[300, 3_000], default=[10**3, 10**4, 10**5], full=[10**3, 10**4, 10**5, 10**6]
    )
    repeats = C.pick(args, quick=1, default=3, full=3)
    start, goal = C.X_START, tuple(args.goal)

    fig, (ax, ax_var) = C.new_figure(1, 2, size=(11.0, 5.5))
    C.draw_environment(ax, K_R)
    colors = colormaps["viridis"](np.linspace(0.0, 0.85, len(n_list)))
    rows = []
    for n_walks, color in zip(n_list, colors, strict=True):
        results = [
            C.plan_path(
                K_R, start, goal, screening=SCREENING, n_walks=n_walks, seed=args.seed + rep
            )
            for rep in range(repeats)
        ]
        for rep, result in enumerate(results):
            C.draw_path(
                ax,
                result,
                color=color,
                alpha=1.0 if rep == 0 else 0.4,
                label=f"$n$ = {n_walks:.0e}" if rep == 0 else None,
            )
        row = {
            "n_walks": n_walks,
            **C.direction_variance(results),
            "n_reached": sum(r.success for r in results),
            "statuses": [r.status for r in results],
            "lengths": [r.length for r in results],
            "time_per_step_s": float(np.mean([r.timings["per_step_s"] for r in results])),
            "paths": [C.path_record(r) for r in results],
        }
        rows.append(row)
        print(
            f"n = {n_walks:8d}: dir_var {row['dir_var']:.4g} rad^2 (robust "
            f"{row['dir_var_robust']:.4g}), turn_msq "
            f"{row['turn_msq']:.4g} rad^2 over {row['n_turns']} turns, reached "
            f"{row['n_reached']}/{repeats} {row['statuses']}"
        )

    ns = [r["n_walks"] for r in rows]
    dir_var = [r["dir_var"] for r in rows]
    robust = [r["dir_var_robust"] for r in rows]
    slope, slope_robust = C.loglog_slope(ns, dir_var), C.loglog_slope(ns, robust)
    trend, trend_robust = C.trend(dir_var), C.trend(robust)
    print(
        f"paper claim 'direction variance decreases with n_walks': "
        f"{'HOLDS' if trend == 'decreasing' else 'DOES NOT HOLD'} (dir_var {trend}, robust "
        f"{trend_robust}); log-log slope vs n {slope:.2f} (robust {slope_robust:.2f}; 1/n is -1)"
    )

    C.mark_points(ax, [start], goal)
    C.square_axes(ax)
    ax.set_title(f"Fig. 8: paths, $k_r$={K_R}, $c$={SCREENING:g}")
    ax.legend(loc="upper left", fontsize=8)
    for key, marker, label in (
        ("dir_var", "o-", "second-difference variance"),
        ("dir_var_robust", "o-.", "the same, from the median"),
        ("turn_msq", "s--", "mean squared turning angle"),
        ("engine_dir_se2", "^:", "engine's mean SE$^2$"),
    ):
        ax_var.loglog(ns, [r[key] for r in rows], marker, label=label)
    ax_var.set_xlabel("walks per gradient estimate $n$")
    ax_var.set_ylabel("direction variance per step [rad$^2$]")
    ax_var.set_title(f"slope vs $n$: {slope:.2f} (robust {slope_robust:.2f})")
    ax_var.grid(True, which="both", alpha=0.3)
    ax_var.legend(fontsize=8)
    data = {
        "paper_claim": "the variance of the step-wise gradient estimates decreases as n grows",
        "claim_holds": trend == "decreasing",
        "dir_var_trend": trend,
        "dir_var_slope_vs_n": slope,
        "dir_var_robust_trend": trend_robust,
        "dir_var_robust_slope_vs_n": slope_robust,
        "parameters": {
            "k_r": K_R,
            "screening": SCREENING,
            "n_walks": n_list,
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
        "dir_var": {str(r["n_walks"]): r["dir_var"] for r in rows},
        "dir_var_robust": {str(r["n_walks"]): r["dir_var_robust"] for r in rows},
        "sweep": rows,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
