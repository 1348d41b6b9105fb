"""Paper Fig. 9: computation time of one gradient estimate vs threads and walks per estimate.

2-D, k_r = 0.3, ε = 0.01, c = 1, point (-8, 0) (paper); the paper used numpy with 1-12
multiprocessing workers and 32 samples per setting, we use the compiled engine's numba threads
(1 .. os.cpu_count()) and fewer samples by default. The goal is ours.

    .venv/bin/python demos/fig09_threads.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import os
import time

import _common as C
import numba
import numpy as np

import wosmanip as wm

NAME = "fig09_threads"
K_R = 0.3
SCREENING = 1.0
EPS = 0.01


def main(argv: list[str] | None = None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_list = C.pick(
        args,
        quick=[10**3, 10**4],
        default=[10**3, 10**4, 10**5, 10**6],
        full=[10**3, 10**4, 10**5, 10**6, 10**7],
    )
    repeats = C.pick(args, quick=3, default=12, full=32)
    max_threads = min(os.cpu_count() or 1, numba.config.NUMBA_NUM_THREADS)
    threads = list(range(1, max_threads + 1))
    env = wm.PlanarEnvironment(k_r=K_R)
    point, goal = C.X_START, wm.PointSource(np.asarray(args.goal, float))

    def settings(n: int, t: int, seed: int) -> wm.WalkSettings:
        return wm.WalkSettings(n_walks=n, eps=EPS, screening=SCREENING, seed=seed, n_threads=t)

    samples = {n: {t: [] for t in threads} for n in n_list}
    # As in a planner, the thread count stays fixed over a block of estimates: switching it
    # between calls makes the next parallel launch pay for resizing the thread team. Within a
    # block the walk counts are interleaved, so drifting load on a shared machine hits all alike.
    for t in threads:
        for _ in range(3):  # compile, start and settle the thread team outside the timings
            C.timed_estimate(env, point, goal, settings(1_000, t, args.seed))
        for rep in range(repeats):
            for n in n_list:
                _, seconds = C.timed_estimate(env, point, goal, settings(n, t, args.seed + rep))
                samples[n][t].append(seconds)

    # The fixed cost behind small-n timings: an estimate of a single walk.
    fixed_s = {
        str(t): float(
            np.median([C.timed_estimate(env, point, goal, settings(1, t, k))[1] for k in range(20)])
        )
        for t in threads
    }
    print(f"fixed cost (1-walk estimate), median by threads: {fixed_s}")

    rows = []
    for n in n_list:
        for t in threads:
            s = np.array(samples[n][t])
            rows.append(
                {
                    "n_walks": n,
                    "threads": t,
                    "median_s": float(np.median(s)),
                    "mean_s": float(s.mean()),
                    "std_s": float(s.std(ddof=1)),
                    "samples_s": s.tolist(),
                }
            )
            print(
                f"n = {n:8d}, threads = {t}: median {np.median(s) * 1e3:9.2f} ms, "
                f"mean {s.mean() * 1e3:9.2f} ± {s.std(ddof=1) * 1e3:.2f} ms"
            )
    speedup = {
        str(n): float(np.median(samples[n][1]) / np.median(samples[n][max_threads])) for n in n_list
    }
    print(f"speed-up {max_threads} threads vs 1 (medians): {speedup}")

    fig, ax = C.new_figure(size=(8.0, 5.0))
    width = 0.8 / len(threads)
    for j, t in enumerate(threads):
        pos = np.arange(len(n_list)) + (j - (len(threads) - 1) / 2) * width
        box = ax.boxplot(
            [samples[n][t] for n in n_list],
            positions=pos,
            widths=0.9 * width,
            patch_artist=True,
            manage_ticks=False,
        )
        for patch in box["boxes"]:
            patch.set_facecolor(f"C{j}")
            patch.set_alpha(0.6)
        ax.plot([], [], "s", color=f"C{j}", label=f"{t} thread{'s' if t > 1 else ''}")
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(n_list)), [f"{n:.0e}" for n in n_list])
    ax.set_xlabel("walks per estimate $n$")
    ax.set_ylabel("time per step (one gradient estimate) [s]")
    ax.set_title(
        f"Fig. 9: $k_r$={K_R}, ε={EPS}, $c$={SCREENING:g}, point {point}, {repeats} samples per box"
    )
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend()
    data = {
        "paper_claim": "time falls with the number of CPU cores, most visibly at many walks; "
        "sub-linear speed-up from overheads",
        "parameters": {
            "k_r": K_R,
            "screening": SCREENING,
            "eps": EPS,
            "point": list(point),
            "goal": list(args.goal),
            "goal_model": "PointSource",
            "n_walks": n_list,
            "threads": threads,
            "repeats": repeats,
            "seeds": [args.seed + k for k in range(repeats)],
        },
        "machine": {
            "os_cpu_count": os.cpu_count(),
            "numba_num_threads": numba.config.NUMBA_NUM_THREADS,
            "note": "shared machine: other processes compete for the cores",
        },
        "speedup_max_threads_vs_1": speedup,
        "fixed_cost_s_by_threads": fixed_s,
        "timings": rows,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
