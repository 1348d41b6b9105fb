"""Paper Fig. 6: the screening coefficient c interpolates between shortest and harmonic paths.

c ∈ [10, 1, 0.1] and k_v = k_r = 0.4 (paper); start, goal, n_walks, ε and step are ours. The
paper's claim, "the path length monotonically decreases with an increase of the screening
coefficient", is checked on the mean length over independent repeats and printed either way.

    .venv/bin/python demos/fig06_screening_sweep.py [--quick | --full] [--seed S] [--out DIR]
"""

from __future__ import annotations

import itertools
import time

import _common as C
import numpy as np

import wosmanip as wm

NAME = "fig06_screening_sweep"
K_R = 0.4
SCREENINGS = (10.0, 1.0, 0.1)
COLORS = ("tab:red", "tab:green", "tab:blue")


def _tangent_wrap(a: np.ndarray, b: np.ndarray, centre: np.ndarray, r: float, side: int):
    """The a→b path hugging the disk (centre, r): tangent, arc, tangent; side +1 runs
    counter-clockwise around the centre, -1 clockwise. Returns (length, polyline) or None when a
    or b lies inside the disk."""
    ends = []
    for p in (a, b):
        v = p - centre
        dist = float(np.linalg.norm(v))
        if dist <= r:
            return None
        ends.append((np.arctan2(v[1], v[0]), np.arccos(r / dist), dist))
    (beta_a, alpha_a, da), (beta_b, alpha_b, db) = ends
    theta_a = beta_a + side * alpha_a  # tangent point where the path meets the disk
    theta_b = beta_b - side * alpha_b  # and where it leaves it
    sweep = (side * (theta_b - theta_a)) % (2 * np.pi)
    angles = theta_a + side * np.linspace(0.0, sweep, 64)
    arc = centre + r * np.c_[np.cos(angles), np.sin(angles)]
    length = np.sqrt(da**2 - r**2) + np.sqrt(db**2 - r**2) + r * sweep
    return float(length), np.vstack([a, arc, b])


def shortest_path_length(k_r: float, start, goal) -> tuple[float, np.ndarray | None]:
    """Length of the shortest free path (the c → ∞ limit), when it is a straight line or wraps
    the lower obstacle once; NaN otherwise. Checked against the environment's clearance."""
    env = wm.PlanarEnvironment(k_r=k_r)
    a, b = np.asarray(start, float), np.asarray(goal, float)
    t = np.linspace(0, 1, 400)[:, None]
    line = a + t * (b - a)
    if np.all(env.clearance(line) > C.EPS):  # a line through the cusp (clearance 0) is blocked
        return float(np.linalg.norm(b - a)), line
    best = (float("nan"), None)
    for side in (1, -1):
        wrap = _tangent_wrap(a, b, np.array([0.0, -env.r_l]), env.r_l, side)
        if wrap is None:
            continue
        length, poly = wrap
        dense = np.vstack([p + t * (q - p) for p, q in itertools.pairwise(poly)])
        if np.all(env.clearance(dense) > -1e-3) and not length >= best[0]:
            best = (length, poly)
    return best


def main(argv: list[str] | None = None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    n_walks = C.pick(args, quick=3_000, default=100_000, full=1_000_000)
    repeats = C.pick(args, quick=1, default=2, full=3)
    start, goal = C.X_START, tuple(args.goal)

    fig, ax = C.new_figure(size=(6.0, 6.0))
    C.draw_environment(ax, K_R)
    geodesic, geo_poly = shortest_path_length(K_R, start, goal)
    if geo_poly is not None:
        ax.plot(geo_poly[:, 0], geo_poly[:, 1], "k--", lw=1, label=f"shortest ({geodesic:.2f})")
    rows = []
    for c, color in zip(SCREENINGS, COLORS, strict=True):
        paths = []
        for rep in range(repeats):
            result = C.plan_path(
                K_R, start, goal, screening=c, n_walks=n_walks, seed=args.seed + rep
            )
            paths.append(C.path_record(result))
            C.draw_path(
                ax,
                result,
                color=color,
                alpha=1.0 if rep == 0 else 0.45,
                lw=1.4,
                label=f"c = {c:g}" if rep == 0 else None,
            )
        lengths = [p["length"] for p in paths if p["reached"]]
        row = {
            "screening": c,
            "lengths": [p["length"] for p in paths],
            "statuses": [p["status"] for p in paths],
            "mean_length": float(np.mean(lengths)) if lengths else float("nan"),
            "std_length": float(np.std(lengths, ddof=1)) if len(lengths) > 1 else float("nan"),
            "n_reached": len(lengths),
            "paths": paths,
        }
        rows.append(row)
        print(
            f"c = {c:5g}: lengths {np.round(row['lengths'], 3).tolist()} "
            f"(mean {row['mean_length']:.3f}), statuses {row['statuses']}"
        )

    # The claim: length decreases as c increases. SCREENINGS runs 10, 1, 0.1, i.e. c decreasing,
    # so the lengths in that order must increase.
    means = [r["mean_length"] for r in rows]
    holds = C.trend(means) == "increasing"
    reached = [[p["length"] if p["reached"] else np.nan for p in r["paths"]] for r in rows]
    per_seed = [
        C.trend([lengths[k] for lengths in reached]) == "increasing" for k in range(repeats)
    ]
    all_reached = all(r["n_reached"] == repeats for r in rows)
    verdict = "HOLDS" if holds else "DOES NOT HOLD"
    print(
        f"paper claim 'length decreases monotonically as c increases': {verdict} on the means "
        f"(c = {list(SCREENINGS)} -> {np.round(means, 3).tolist()}); per seed: {per_seed}; "
        f"shortest path {geodesic:.3f}"
    )
    if not all_reached:
        print("note: not every path reached the goal; means use the reached ones only")

    C.mark_points(ax, [start], goal)
    C.square_axes(ax)
    ax.set_title(f"Fig. 6: $c$ = {list(SCREENINGS)}, $k_r$={K_R}, $n$={n_walks:.0e} walks")
    ax.legend(loc="upper left", fontsize=8)
    data = {
        "paper_claim": "path length decreases monotonically as the screening coefficient increases",
        "claim_holds": holds,
        "claim_holds_per_seed": per_seed,
        "all_reached": all_reached,
        "parameters": {
            "k_r": K_R,
            "screenings": list(SCREENINGS),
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
        "shortest_path_length": geodesic,
        "mean_lengths": dict(zip([str(c) for c in SCREENINGS], means, strict=True)),
        "sweep": rows,
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
