"""Paper Fig. 4: Lipschitz safe disks of the RR arm drawn in task space.

For one configuration and four obstacle locations at increasing distance, the task-space
distance d_τ (red segment) gives the C-space safe disk of radius d_τ/K, K = √5; the arm is drawn
at 500 equidistant configurations on the disk's boundary circle (light green). The JSON records,
for each location, d_τ, the radius, and the smallest obstacle distance over the boundary
configurations: it must stay > 0 (the disk is safe), and its ratio to d_τ shows the slack.

    .venv/bin/python demos/fig04_lipschitz_disks.py [--quick] [--out DIR]
"""

from __future__ import annotations

import time

import _common as C
import _rr as RR
import numpy as np

from wosmanip.robot import fk_lipschitz_constant, load_robot

NAME = "fig04_lipschitz_disks"
Q = np.array([0.6, 0.9])
OBSTACLES = ((0.05, 0.55), (-0.25, 0.75), (-0.65, 1.0), (-1.2, 1.3))


def _segment_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    return np.linalg.norm(a + t[..., None] * ab - p, axis=-1)


def task_distance(q: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from p to the arm (both links) and the closest arm point, q shape (..., 2)."""
    pts = RR.arm_points(q)
    best, closest = None, None
    for a, b in ((pts[..., 0, :], pts[..., 1, :]), (pts[..., 1, :], pts[..., 2, :])):
        d = _segment_distance(a, b, p)
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
        c = a + t[..., None] * ab
        if best is None:
            best, closest = d, c
        else:
            closest = np.where((d < best)[..., None], c, closest)
            best = np.minimum(best, d)
    return best, closest


def main(argv=None) -> dict:
    args = C.make_parser(__doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    k = fk_lipschitz_constant(load_robot("rr"))
    n_boundary = C.pick(args, quick=100, default=500, full=500)
    fig, axes = C.new_figure(2, 2, size=(9.0, 9.0))
    records = []
    for ax, obstacle in zip(axes.ravel(), OBSTACLES, strict=True):
        p = np.array(obstacle)
        d_tau, closest = task_distance(Q, p)
        radius = float(d_tau) / k
        angles = np.linspace(0, 2 * np.pi, n_boundary, endpoint=False)
        ring = Q + radius * np.c_[np.cos(angles), np.sin(angles)]
        for q in ring:
            RR.draw_arm(ax, q, color="limegreen", alpha=0.08, lw=1.0)
        RR.draw_arm(ax, Q, color="k", lw=2.5)
        ax.plot([closest[0], p[0]], [closest[1], p[1]], color="crimson", lw=1.5)
        ax.plot(*p, "o", color="crimson", ms=7)
        ax.set_xlim(-2.2, 2.2)
        ax.set_ylim(-2.2, 2.2)
        ax.set_aspect("equal")
        ring_d, _ = task_distance(ring, p)
        ax.set_title(
            f"$d_\\tau$ = {float(d_tau):.3f} m, r = $d_\\tau/K$ = {radius:.3f} rad", fontsize=9
        )
        records.append(
            {
                "obstacle": obstacle,
                "d_tau": float(d_tau),
                "safe_radius": radius,
                "min_distance_on_boundary": float(ring_d.min()),
                "slack_ratio": float(ring_d.min() / d_tau),
            }
        )
        print(
            f"obstacle {obstacle}: d_tau {float(d_tau):.3f} m, r {radius:.3f} rad, min distance "
            f"on the disk boundary {ring_d.min():.3f} m"
        )
    data = {
        "q": Q,
        "lipschitz_constant": k,
        "n_boundary": n_boundary,
        "disks": records,
        "all_safe": all(r["min_distance_on_boundary"] > 0 for r in records),
    }
    C.save_outputs(fig, data, args.out, NAME, args, t0)
    return data


if __name__ == "__main__":
    main()
