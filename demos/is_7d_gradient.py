"""Importance sampling in 7-D: gradient-direction error with and without the h-transform.

A 7-D absorbing box [-2, 2]^7 with spherical obstacles; the distance is shrunk 0.5x (as a
Lipschitz bound would), the goal is a ball of radius 0.3, screening c = 1. At random free query
points the gradient direction is estimated by plain WoS, by WoS with importance sampling toward
the goal, and with the paper's point source; the error is the angle to a reference estimate from
importance sampling with many more walks (its own angular standard error is recorded).

    .venv/bin/python demos/is_7d_gradient.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import time
import warnings

import _common as C
import numpy as np
from matplotlib.figure import Figure

import wosmanip as wm
from wosmanip.domains import CompiledDistance, distance_function

NAME = "is_7d_gradient"
DIM = 7
GOAL = np.full(DIM, 1.0)
GOAL_RADIUS = 0.3
SHRINK = 0.5


@distance_function
def _spheres_distance(x, data):
    # data = [k, n, shrink, (c_0 .. c_{n-1}, r) * k]
    k, n, shrink = int(data[0]), int(data[1]), data[2]
    best = np.inf
    for i in range(k):
        base = 3 + i * (n + 1)
        d2 = 0.0
        for a in range(n):
            diff = x[a] - data[base + a]
            d2 += diff * diff
        best = min(best, np.sqrt(d2) - data[base + n])
    return shrink * best


class SphereObstacles:
    """Spherical obstacles in R^n with a shrunk (conservative) distance."""

    def __init__(self, centers: np.ndarray, radii: np.ndarray, shrink: float) -> None:
        self.dim = centers.shape[1]
        data = np.r_[len(radii), self.dim, shrink, np.c_[centers, radii].ravel()]
        self.compiled = CompiledDistance(_spheres_distance, data)

    def clearance(self, points: np.ndarray) -> np.ndarray:
        return wm.domains.batched(self.compiled)(points)


def _timed(domain, q, goal, settings, box):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", wm.WosmanipWarning)  # the point source is heavy-tailed
        t = time.perf_counter()
        est = wm.estimate(domain, q, goal, settings, box=box)
        return est, time.perf_counter() - t


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        return 90.0
    return float(np.degrees(np.arccos(np.clip(a @ b / (na * nb), -1, 1))))


def main(argv=None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    n_points = C.pick(args, quick=2, default=6, full=12)
    walks = C.pick(args, quick=(1_000,), default=(10_000, 100_000), full=(10_000, 100_000))
    truth_walks = C.pick(args, quick=20_000, default=1_000_000, full=4_000_000)
    centers = rng.uniform(-1.5, 1.5, size=(10, DIM))
    keep = np.linalg.norm(centers - GOAL, axis=1) > 1.3  # keep the goal region free
    centers = centers[keep]
    radii = rng.uniform(0.5, 0.8, size=len(centers))
    domain = SphereObstacles(centers, radii, SHRINK)
    box = wm.Box(np.full(DIM, -2.0), np.full(DIM, 2.0))
    goal_ball = wm.GoalBall(GOAL, GOAL_RADIUS)
    points = []
    while len(points) < n_points:
        q = rng.uniform(-1.8, 1.8, size=DIM)
        if domain.clearance(q[None])[0] > 0.05 and np.linalg.norm(q - GOAL) > 1.5:
            points.append(q)
    rows = []
    for p_index, q in enumerate(points):
        ref, _ = _timed(
            domain,
            q,
            goal_ball,
            wm.WalkSettings(
                n_walks=truth_walks, eps=1e-3, screening=1.0, importance=True, seed=args.seed + 999
            ),
            box,
        )
        straight = _angle(ref.gradient, GOAL - q)
        for method in ("plain", "importance", "point_source"):
            for n in walks:
                goal = wm.PointSource(GOAL) if method == "point_source" else goal_ball
                settings = wm.WalkSettings(
                    n_walks=n,
                    eps=1e-3,
                    screening=1.0,
                    seed=args.seed,
                    importance=method == "importance",
                )
                est, seconds = _timed(domain, q, goal, settings, box)
                rows.append(
                    {
                        "point": p_index,
                        "method": method,
                        "n_walks": n,
                        "angle_error_deg": _angle(est.gradient, ref.gradient),
                        "contributed_fraction": est.stats.contributed_fraction,
                        "seconds": seconds,
                        "reference_direction_se_deg": float(np.degrees(ref.direction_se)),
                        "reference_vs_straight_deg": straight,
                    }
                )
        print(
            f"point {p_index}: reference SE {np.degrees(ref.direction_se):.2f} deg, "
            f"{straight:.1f} deg from the straight line to the goal"
        )
    summary = []
    for method in ("plain", "importance", "point_source"):
        for n in walks:
            sel = [r for r in rows if r["method"] == method and r["n_walks"] == n]
            summary.append(
                {
                    "method": method,
                    "n_walks": n,
                    "median_angle_error_deg": float(np.median([r["angle_error_deg"] for r in sel])),
                    "mean_contributed_fraction": float(
                        np.mean([r["contributed_fraction"] for r in sel])
                    ),
                    "median_seconds": float(np.median([r["seconds"] for r in sel])),
                }
            )
            s = summary[-1]
            print(
                f"{method:12s} N={n:>7d}: median error {s['median_angle_error_deg']:6.1f} deg, "
                f"{100 * s['mean_contributed_fraction']:.3f} % of walks contribute, "
                f"{s['median_seconds'] * 1e3:.0f} ms"
            )
    straight = float(np.median([r["reference_vs_straight_deg"] for r in rows]))
    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.subplots()
    for k, method in enumerate(("plain", "importance", "point_source")):
        errs = [
            [r["angle_error_deg"] for r in rows if r["method"] == method and r["n_walks"] == n]
            for n in walks
        ]
        pos = np.arange(len(walks)) + 0.25 * (k - 1)
        ax.boxplot(
            errs,
            positions=pos,
            widths=0.2,
            patch_artist=True,
            boxprops={"facecolor": ("tab:gray", "tab:green", "tab:red")[k]},
            label=method,
        )
    ax.axhline(straight, ls="--", color="k", lw=1, label="straight line to the goal")
    ax.set_xticks(range(len(walks)), [f"N = {n:g}" for n in walks])
    ax.set_ylabel("gradient direction error [deg]")
    ax.set_title("7-D box, spherical obstacles, distance shrunk 0.5x, goal ball 0.3")
    ax.legend(fontsize=8)
    data = {
        "dim": DIM,
        "goal": GOAL,
        "goal_radius": GOAL_RADIUS,
        "shrink": SHRINK,
        "screening": 1.0,
        "eps": 1e-3,
        "reference_walks": truth_walks,
        "obstacles": {"centers": centers, "radii": radii},
        "box": [-2.0, 2.0],
        "median_reference_vs_straight_deg": straight,
        "summary": summary,
        "rows": rows,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
