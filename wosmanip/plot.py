"""The joint-space figure of a path (``joint_space.png``): joints against arc length, or, for a
timed path, positions, velocities and accelerations against time with the limits.

Matplotlib's object API only (no pyplot state), so it is safe in scripts, tests and servers.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import InvalidInputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .planner.result import PlanResult

__all__ = ["joint_space_figure", "joint_space_png"]


def joint_space_figure(
    result: PlanResult,
    *,
    robot_name: str | None = None,
    draw_plane: Callable[[Axes], None] | None = None,
) -> Figure:
    """The figure of a path.

    Args:
        result: the plan; with a trajectory, three panels against time (positions, velocities,
            accelerations, the limits dotted in each joint's colour).
        robot_name: for the title; None: ``metadata["robot"]``.
        draw_plane: for a 2-joint path, draws the (q1, q2) plane's background (limits,
            collision curve); the path is then also drawn in that plane.
    """
    from matplotlib.figure import Figure

    name = robot_name or str(result.metadata.get("robot", "path"))
    traj = result.trajectory
    plane = draw_plane is not None and result.dim == 2
    rows = [["q"], ["v"], ["a"]] if traj is not None else [["q"]]
    if plane:
        rows = [["plane", *r] for r in rows] if traj is not None else [["plane"]]
    fig = Figure(
        figsize=(11 if plane and traj is not None else 7, 8 if traj is not None else 4.5),
        layout="constrained",
    )
    axes = fig.subplot_mosaic(rows)
    w = result.waypoints
    if plane:
        ax = axes["plane"]
        draw_plane(ax)
        ax.plot(w[:, 0], w[:, 1], color="tab:blue", lw=1.8, label=f"path ({result.length:.2f} rad)")
        ax.legend(fontsize=8, loc="upper right")
    if traj is None:
        if not plane:
            ax = axes["q"]
            s = np.r_[0.0, np.cumsum(result.segment_lengths)]
            for j in range(w.shape[1]):
                ax.plot(s, w[:, j], marker=".", ms=3, label=f"$q_{j + 1}$")
            ax.set_xlabel("arc length in joint space [rad]")
            ax.set_ylabel("joint value [rad]")
            ax.legend(fontsize=8, ncol=4)
        title = f"{name}: {result.status}, length {result.length:.3f} rad"
    else:
        colors = [f"C{j % 10}" for j in range(result.dim)]
        panels = (
            ("q", traj.positions, None, "position [rad]"),
            ("v", traj.velocities, traj.velocity_limits, "velocity [rad/s]"),
            ("a", traj.accelerations, traj.acceleration_limits, "acceleration [rad/s²]"),
        )
        for key, values, limits, label in panels:
            ax = axes[key]
            for j in range(result.dim):
                ax.plot(traj.times, values[:, j], color=colors[j], lw=1.2, label=f"$q_{j + 1}$")
                if limits is not None:
                    for sign in (-1.0, 1.0):
                        ax.axhline(sign * limits[j], color=colors[j], ls=":", lw=0.8)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes["a"].set_xlabel("time [s]")
        axes["q"].legend(fontsize=8, ncol=min(result.dim, 7), loc="best")
        v_use, a_use = traj.limit_usage()
        title = (
            f"{name}: {result.status}, length {result.length:.3f} rad; {traj.method} "
            f"{traj.duration:.2f} s (trapezoid baseline {traj.baseline_duration:.2f} s)\n"
            f"peak {v_use:.0%} of a velocity limit, {a_use:.0%} of an acceleration limit "
            "(limits dotted)"
        )
    fig.suptitle(title, fontsize=10)
    return fig


def joint_space_png(
    result: PlanResult,
    path: str | Path,
    *,
    robot_name: str | None = None,
    draw_plane: Callable[[Axes], None] | None = None,
    dpi: int = 120,
) -> Path:
    """Write ``joint_space_figure`` as a PNG; returns the path.

    Raises:
        InvalidInputError: the file cannot be written.
    """
    path = Path(path)
    fig = joint_space_figure(result, robot_name=robot_name, draw_plane=draw_plane)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    except OSError as exc:
        raise InvalidInputError(
            f"cannot write {path}: {exc.strerror or exc}", name="path", value=str(path)
        ) from exc
    return path
