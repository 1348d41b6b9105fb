"""Shared pieces of the RR-arm figures (paper Figs. 4, 12, 13): problem, kinematics, drawing."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle

from wosmanip.domains import IKPointsDomain, rr_collision_curve
from wosmanip.robot.model import ROBOTS_DIR

START = np.array([0.785, 0.800])  # paper, Table I
GOAL = np.array([2.042, 0.200])
OBSTACLE = np.array([0.0, 1.3])
LOWER = np.array([-0.5 * np.pi, 0.0])  # our reconstruction of the lower limits
UPPER = np.array([1.5 * np.pi, np.pi])
SCENE = ROBOTS_DIR / "rr_scene.yaml"


def arm_points(q: np.ndarray) -> np.ndarray:
    """Shoulder, elbow and tip of the unit-link RR arm, shape (..., 3, 2), [m]."""
    q = np.asarray(q, dtype=float)
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    elbow = np.stack([np.cos(q1), np.sin(q1)], axis=-1)
    tip = elbow + np.stack([np.cos(q12), np.sin(q12)], axis=-1)
    return np.stack([np.zeros_like(elbow), elbow, tip], axis=-2)


def draw_joint_space(ax: Axes) -> None:
    """Joint box and the C-space collision curve of the point obstacle."""
    ax.add_patch(Rectangle(LOWER, *(UPPER - LOWER), fill=False, ec="0.3", lw=1.2))
    curve = rr_collision_curve(tuple(OBSTACLE), 4000)
    ax.plot(curve[:, 0], curve[:, 1], color="crimson", lw=2.2, label="collision curve")
    pts = IKPointsDomain().points
    ax.plot(pts[:, 0], pts[:, 1], ".", color="crimson", ms=2)
    ax.plot(*START, "o", color="k", ms=5, label="start")
    ax.plot(*GOAL, "*", color="gold", mec="k", ms=13, label="goal", zorder=5)
    ax.set_xlim(LOWER[0] - 0.1, UPPER[0] + 0.1)
    ax.set_ylim(LOWER[1] - 0.1, UPPER[1] + 0.1)
    ax.set_xlabel("$q_1$ [rad]")
    ax.set_ylabel("$q_2$ [rad]")
    ax.set_aspect("equal")


def draw_task_space(ax: Axes) -> None:
    ax.plot(*OBSTACLE, "o", color="crimson", ms=7, label="obstacle", zorder=5)
    ax.plot(0, 0, "s", color="k", ms=6)
    ax.set_xlim(-2.2, 2.2)
    ax.set_ylim(-2.2, 2.2)
    ax.set_aspect("equal")
    ax.set_xlabel("$x$ [m]")
    ax.set_ylabel("$y$ [m]")


def draw_arm(
    ax: Axes,
    q: np.ndarray,
    *,
    color: str,
    alpha: float = 1.0,
    lw: float = 2.0,
    label: str | None = None,
) -> None:
    p = arm_points(q)
    ax.plot(
        p[:, 0], p[:, 1], "-", color=color, alpha=alpha, lw=lw, label=label, solid_capstyle="round"
    )
