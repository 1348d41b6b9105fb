"""Paper Fig. 10: angle error and time of one gradient estimate vs walks, in dimensions 2-7.

Point x_start,1 = (-8, 0, 0, ...), c = 1, k_r = 0.3; the planar environment is extruded along the
third axis and the further axes are unbounded. Error e = arccos(ĝ·g / |ĝ||g|) against a ground
truth from truth_factor × (largest N) walks (the paper used 10^8), averaged over independent
repeats. Two series:

- ``point_source``: the paper's unit impulse at the goal. Its variance is infinite for n ≥ 4
  (heavy tails), so the O(1/√N) rate is not expected there;
- ``goal_ball``: u = 1 on the ball B(goal, 0.5), with importance sampling for n ≥ 3 (the engine
  does not support it in 2-D), which is what the product uses in high dimension.

    .venv/bin/python demos/fig10_dimension_sweep.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C
import numpy as np
from matplotlib import colormaps

import wosmanip as wm

NAME = "fig10_dimension_sweep"
K_R = 0.3
SCREENING = 1.0
GOAL_RADIUS = 0.5
#: A walk whose ball grows past this has escaped (u = 0 at infinity). The planar clearance never
#: exceeds r_o = 10, so no walk escapes here; the walks end on the extruded boundary instead.
MAX_RADIUS = 100.0
#: The error is fitted where the estimate is in its small-angle regime and never zero.
FIT_MAX_ERROR = 0.5
FIT_MIN_N_TIME = 1_000
#: ... and where it exceeds this many times the ground truth's own angular SE.
TRUTH_MARGIN = 3.0

SERIES = {
    "point_source": "PointSource at the goal (the paper's unit impulse), no importance sampling",
    "goal_ball": f"GoalBall(goal, {GOAL_RADIUS}); importance sampling for n >= 3, none in 2-D",
}


def _goal(series: str, z: np.ndarray):
    return wm.PointSource(z) if series == "point_source" else wm.GoalBall(z, GOAL_RADIUS)


def _settings(series: str, dim: int, n_walks: int, seed: int) -> wm.WalkSettings:
    importance = series == "goal_ball" and dim >= 3
    return C.walk_settings(n_walks, SCREENING, seed, max_radius=MAX_RADIUS, importance=importance)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if not (na > 0 and nb > 0 and np.isfinite(na)):
        return float("nan")
    return float(np.arccos(np.clip(a @ b / (na * nb), -1.0, 1.0)))


def _points(dim: int, goal2d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x_start,1 and the goal, padded with zeros to dimension dim."""
    x0, z = np.zeros(dim), np.zeros(dim)
    x0[:2], z[:2] = C.X_START, goal2d
    return x0, z


def ground_truth(series: str, dim: int, goal2d: np.ndarray, n_walks: int, seed: int) -> dict:
    """The reference gradient. By the reflection symmetry x_k -> -x_k (k >= 3) of the domain, the
    point and the goal, the exact gradient has no component along the extra axes: they are set
    to zero, and the angular SE is that of the in-plane direction."""
    env = wm.PlanarEnvironment(k_r=K_R, dim=dim)
    x0, z = _points(dim, goal2d)
    est, seconds = C.timed_estimate(
        env, x0, _goal(series, z), _settings(series, dim, n_walks, seed)
    )
    g = np.zeros(dim)
    g[:2] = est.gradient[:2]
    norm = float(np.linalg.norm(g))
    if norm > 0:
        perp = np.array([-g[1], g[0]]) / norm
        angle_se = float(np.sqrt(np.sum((perp * est.gradient_se[:2]) ** 2)) / norm)
    else:
        angle_se = float("nan")
    return {
        "n_walks": n_walks,
        "seed": seed,
        "gradient": g,
        "raw_gradient": est.gradient,
        "gradient_se": est.gradient_se,
        "angle_se": angle_se,
        "time_s": seconds,
        "contributed_fraction": est.stats.contributed_fraction,
        "max_weight_share": est.stats.max_weight_share,
        "outcomes": est.stats.outcomes,
        "defined": norm > 0,
    }


def sweep_dimension(
    series: str,
    dim: int,
    goal2d: np.ndarray,
    n_list: list[int],
    repeats: int,
    truth: dict,
    seed: int,
) -> dict:
    env = wm.PlanarEnvironment(k_r=K_R, dim=dim)
    x0, z = _points(dim, goal2d)
    goal = _goal(series, z)
    # Fixed cost of one estimate (packing, the first clearance query, thread start): 1 walk.
    one_walk = _settings(series, dim, 1, seed)
    overhead = float(np.median([C.timed_estimate(env, x0, goal, one_walk)[1] for _ in range(5)]))
    rows = []
    for i, n in enumerate(n_list):
        errors, times = [], []
        for rep in range(repeats):
            s = _settings(series, dim, n, seed + 1_000 * (i + 1) + rep)
            est, seconds = C.timed_estimate(env, x0, goal, s)
            errors.append(_angle(est.gradient, truth["gradient"]) if truth["defined"] else np.nan)
            times.append(seconds)
        e = np.array(errors)
        ok = np.isfinite(e)
        rows.append(
            {
                "n_walks": n,
                "mean_error": float(e[ok].mean()) if ok.any() else float("nan"),
                "sem_error": float(e[ok].std(ddof=1) / np.sqrt(ok.sum()))
                if ok.sum() > 1
                else float("nan"),
                "undefined_fraction": float(1 - ok.mean()),
                "mean_time_s": float(np.mean(times)),
                "errors": e.tolist(),
                "times_s": times,
            }
        )
    ns = np.array([r["n_walks"] for r in rows], float)
    err = np.array([r["mean_error"] for r in rows])
    # Fit where every repeat is defined, the angle is small, and the truth's own error is small.
    fit_err = (
        np.array([r["undefined_fraction"] == 0 for r in rows])
        & (err < FIT_MAX_ERROR)
        & (err > TRUTH_MARGIN * truth["angle_se"])
    )
    t = np.array([r["mean_time_s"] for r in rows])
    # Time: the sweep's N >= FIT_MIN_N_TIME plus the ground-truth run, where the fixed cost of an
    # estimate (overhead_s) no longer matters.
    fit_t = ns >= min(FIT_MIN_N_TIME, ns[-2])
    t_ns = np.r_[ns[fit_t], truth["n_walks"]]
    t_fit = np.r_[t[fit_t], truth["time_s"]]
    return {
        "dim": dim,
        "error_slope": C.loglog_slope(ns[fit_err], err[fit_err]),
        "error_fit_n": ns[fit_err].astype(int).tolist(),
        "time_slope": C.loglog_slope(t_ns, t_fit),
        "time_fit_n": t_ns.astype(int).tolist(),
        "time_slope_sweep_only": C.loglog_slope(ns[fit_t], t[fit_t]),
        "overhead_s": overhead,
        "truth": truth,
        "sweep": rows,
    }


def _plot(fig_axes, results: dict, n_list: list[int]) -> None:
    fig, axes = fig_axes
    axes = np.asarray(axes).reshape(2, -1)
    dims = sorted({d["dim"] for s in results.values() for d in s})
    colors = dict(zip(dims, colormaps["viridis"](np.linspace(0, 0.9, len(dims))), strict=True))
    ns = np.array(n_list, float)
    for col, (series, per_dim) in enumerate(results.items()):
        ax_t, ax_e = axes[0, col], axes[1, col]
        for d in per_dim:
            rows = d["sweep"]
            n = [r["n_walks"] for r in rows]
            lab = f"n={d['dim']}"
            ax_t.loglog(
                n,
                [r["mean_time_s"] for r in rows],
                "o--",
                color=colors[d["dim"]],
                label=f"{lab}: slope {d['time_slope']:.2f}",
            )
            truth = d["truth"]  # the ground-truth run is one more timing sample
            ax_t.loglog(truth["n_walks"], truth["time_s"], "D", color=colors[d["dim"]], ms=5)
            ax_e.errorbar(
                n,
                [r["mean_error"] for r in rows],
                [r["sem_error"] for r in rows],
                fmt="o--",
                color=colors[d["dim"]],
                capsize=2,
                label=f"{lab}: slope {d['error_slope']:.2f}",
            )
        n_all = np.r_[ns, max(d["truth"]["n_walks"] for d in per_dim)]
        ax_t.loglog(n_all, 1e-5 * n_all, "k:", lw=1, label="∝ N (diamonds: truth runs)")
        ax_e.loglog(ns, 1.0 / np.sqrt(ns), "k:", lw=1, label="∝ 1/√N")
        ax_e.set_xscale("log")
        ax_e.set_yscale("log")
        ax_t.set_title(f"{series}: time per estimate")
        ax_e.set_title(f"{series}: angle error vs ground truth")
        ax_t.set_ylabel("time per estimate [s]")
        ax_e.set_ylabel("mean angle error e [rad]")
        ax_e.set_xlabel("walks per estimate N")
        for ax in (ax_t, ax_e):
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle(
        f"Fig. 10: $k_r$={K_R}, $c$={SCREENING:g}, point $x_{{start,1}}$=(-8, 0, 0, …); "
        "point_source: the paper's unit impulse; goal_ball: u = 1 on a ball of radius "
        f"{GOAL_RADIUS}, importance sampling for n ≥ 3",
        fontsize=10,
    )


def main(argv: list[str] | None = None) -> dict:
    parser = C.make_parser(__doc__.splitlines()[0])
    parser.add_argument("--dims", type=int, nargs="+", help="dimensions (default 2..7)")
    parser.add_argument("--series", choices=list(SERIES), nargs="+", help="series (default both)")
    parser.add_argument(
        "--truth-factor",
        type=int,
        default=30,
        help="ground truth walks = this x the largest N (default 30)",
    )
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    goal2d = np.asarray(args.goal, float)
    dims = args.dims or C.pick(
        args, quick=[2, 3], default=list(range(2, 8)), full=list(range(2, 8))
    )
    n_list = C.pick(
        args,
        quick=[300, 1_000, 3_000],
        default=[100, 300, 1_000, 3_000, 10_000],
        full=[100, 300, 1_000, 3_000, 10**4, 30_000, 10**5, 300_000, 10**6],
    )
    repeats = C.pick(args, quick=4, default=10, full=10)
    truth_factor = args.truth_factor
    n_truth = truth_factor * max(n_list)

    results: dict[str, list[dict]] = {}
    for series in args.series or list(SERIES):
        results[series] = []
        for dim in dims:
            truth = ground_truth(series, dim, goal2d, n_truth, args.seed + 10**6 + dim)
            res = sweep_dimension(
                series, dim, goal2d, n_list, repeats, truth, args.seed + 10_000 * dim
            )
            results[series].append(res)
            print(
                f"{series:12s} n={dim}: error slope {res['error_slope']:6.2f} "
                f"(fit N {res['error_fit_n']}), time slope {res['time_slope']:5.2f} "
                f"(sweep only {res['time_slope_sweep_only']:5.2f}, 1-walk overhead "
                f"{res['overhead_s'] * 1e3:.1f} ms); truth "
                f"N={n_truth:.1e} angle SE {truth['angle_se']:.2g} rad, max weight share "
                f"{truth['max_weight_share']:.2g}, errors "
                f"{np.round([r['mean_error'] for r in res['sweep']], 3).tolist()}"
            )

    fig_axes = C.new_figure(2, len(results), size=(6.0 * len(results), 9.0))
    _plot(fig_axes, results, n_list)
    slopes = {
        s: {
            str(d["dim"]): {
                "error": d["error_slope"],
                "time": d["time_slope"],
                "time_sweep_only": d["time_slope_sweep_only"],
            }
            for d in per_dim
        }
        for s, per_dim in results.items()
    }
    data = {
        "paper_claim": "error ∝ 1/√N (slope -0.5) with a dimension-dependent factor; time ∝ N "
        "(slope 1) with a factor growing with the dimension",
        "parameters": {
            "k_r": K_R,
            "screening": SCREENING,
            "eps": C.EPS,
            "max_radius": MAX_RADIUS,
            "point": list(C.X_START),
            "goal": goal2d.tolist(),
            "dims": dims,
            "n_walks": n_list,
            "repeats": repeats,
            "truth_factor": truth_factor,
            "n_truth": n_truth,
            "goal_radius": GOAL_RADIUS,
            "fit_max_error_rad": FIT_MAX_ERROR,
            "fit_min_n_time": FIT_MIN_N_TIME,
            "fit_truth_margin": TRUTH_MARGIN,
            "threads": "all cores (n_threads=None)",
        },
        "series": {k: SERIES[k] for k in results},
        "definitions": {
            "error": "e = arccos(ĝ·g/|ĝ||g|) [rad]; NaN for a zero estimate (no walk contributed)",
            "error_slope": "log-log slope of the mean error vs N over error_fit_n: every repeat "
            "defined, mean error < fit_max_error_rad and > fit_truth_margin x the "
            "truth's angular SE",
            "time_slope": "log-log slope of the time per estimate vs N over time_fit_n: the "
            "sweep's N >= fit_min_n_time (mean over repeats) and the single ground-truth run",
            "time_slope_sweep_only": "the same without the ground-truth run",
            "overhead_s": "median time of a 1-walk estimate: the fixed cost per estimate",
            "truth": "gradient from n_truth walks, components along the extra axes set to 0 "
            "(exact by symmetry); angle_se is its in-plane angular standard error",
        },
        "slopes": slopes,
        "results": results,
    }
    C.save_outputs(fig_axes[0], data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
