"""Shared helpers of the figure scripts in demos/ (written for the planar study, Figs. 5-10).

The scripts import this module as ``_common``: running ``python demos/fig_xx.py`` puts demos/ on
``sys.path``. Figures are drawn with the object-oriented matplotlib API (``Figure`` + the Agg
renderer behind ``savefig``), so no pyplot state or display backend is involved.

Reconstructed parameters (the paper gives the start/goal points only in a figure, and no ε or
step size for Figs. 5-8); every script writes the values it used into its JSON:

- start x_start,1 = (-8, 0) (the paper's CPU-study point, "as in previous single-particle paths");
- goal x_goal = (6, -6): beyond the lower obstacle, so that every setting of the paper gives a path
  (with a goal at (8, 0), k_r = 0.6 gives no path at all, see demos/README.md);
- ε = 0.01 (the paper's value in Fig. 9), step s = min(0.25, 0.5·d(q)).
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle

import wosmanip as wm
from wosmanip.errors import WosmanipWarning
from wosmanip.planner import PlannerSettings, PlanResult, plan

DEFAULT_OUT = Path("out/figures")
X_START = (-8.0, 0.0)
X_GOAL = (6.0, -6.0)
EPS = 0.01
STEP_MAX = 0.25
STEP_FRACTION = 0.5
MAX_STEPS = 600
R_O = 10.0

#: Colours of the paper's k_r overlay (Fig. 7): blue, orange, brown.
KR_COLORS = ("tab:blue", "tab:orange", "tab:brown")

# --------------------------------------------------------------------------------------------
# Command line


def make_parser(description: str) -> argparse.ArgumentParser:
    """The flags every script shares: --quick / --full, --seed, --out, --goal."""
    parser = argparse.ArgumentParser(description=description)
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="tiny run (seconds), for smoke tests")
    size.add_argument("--full", action="store_true", help="paper-sized run (slow)")
    parser.add_argument("--seed", type=int, default=0, help="base seed of the walk streams")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    parser.add_argument(
        "--goal",
        type=float,
        nargs=2,
        default=X_GOAL,
        metavar=("X", "Y"),
        help=f"goal point (first two coordinates), default {X_GOAL}",
    )
    return parser


def run_size(args: argparse.Namespace) -> str:
    """'quick', 'full' or 'default'."""
    return "quick" if args.quick else "full" if args.full else "default"


def pick(args: argparse.Namespace, *, quick: Any, default: Any, full: Any) -> Any:
    """The setting for this run size."""
    return {"quick": quick, "default": default, "full": full}[run_size(args)]


# --------------------------------------------------------------------------------------------
# Planning and estimating


def walk_settings(n_walks: int, screening: float, seed: int, **kw: Any) -> wm.WalkSettings:
    return wm.WalkSettings(n_walks=int(n_walks), eps=EPS, screening=screening, seed=seed, **kw)


def plan_path(
    k_r: float,
    start: Sequence[float],
    goal: Sequence[float],
    *,
    screening: float,
    n_walks: int,
    seed: int,
    step_max: float = STEP_MAX,
    max_steps: int = MAX_STEPS,
) -> PlanResult:
    """Gradient ascent from ``start`` to a unit point source at ``goal`` in the planar study."""
    env = wm.PlanarEnvironment(k_r=k_r)
    planner = PlannerSettings(step_max=step_max, step_fraction=STEP_FRACTION, max_steps=max_steps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WosmanipWarning)
        return plan(
            env,
            np.asarray(start, float),
            wm.PointSource(np.asarray(goal, float)),
            walk=walk_settings(n_walks, screening, seed),
            planner=planner,
        )


def timed_estimate(
    domain: Any, x0: Sequence[float], goal: Any, settings: wm.WalkSettings
) -> tuple[wm.Estimate, float]:
    """One WoS estimate and its wall-clock seconds (heavy-tail warnings silenced)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WosmanipWarning)
        t0 = time.perf_counter()
        est = wm.estimate(domain, np.asarray(x0, float), goal, settings)
        return est, time.perf_counter() - t0


def path_record(result: PlanResult) -> dict[str, Any]:
    """What the JSON keeps of one plan."""
    return {
        "status": result.status,
        "reached": result.success,
        "length": result.length,
        "steps": int(len(result.waypoints) - 1),
        "gradient_estimates": int(result.gradients.shape[0]),
        "reason": result.reason,
        "time_s": result.timings["total_s"],
        "waypoints": np.round(result.waypoints, 4).tolist(),
    }


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2 * np.pi) - np.pi


def direction_variance(results: Iterable[PlanResult], min_turns: int = 10) -> dict[str, float]:
    """Spread of the step-wise gradient directions of planar paths, pooled over the paths.

    With φ_k the angle of the k-th gradient estimate and d_k = φ_k - φ_{k-1} the turning angle:

    - ``turn_msq``: mean d_k² [rad²]; for independent per-step errors of variance σ² it is
      2σ² plus the path's own (small) curvature term (s·κ)²;
    - ``dir_var``: σ² from second differences, mean((d_k - d_{k+1})/2)² / 1.5 [rad²]; a
      constant curvature cancels, so this is the per-step direction variance;
    - ``dir_var_robust``: the same σ² from the median absolute second difference,
      (1.4826·median|(d_k - d_{k+1})/2|)² / 1.5 [rad²]: insensitive to the few large turns of
      heavy-tailed estimates (equal to ``dir_var`` for Gaussian errors);
    - ``engine_dir_se2``: mean of the engine's own squared angular SE [rad²] (unreliable when
      a few walks carry the estimate);
    - ``n_turns``: turning angles pooled; with fewer than ``min_turns`` (paths that failed at
      once) the numbers are NaN.
    """
    turns, second, se2 = [], [], []
    for r in results:
        g = r.gradients
        ok = np.linalg.norm(g, axis=1) > 0
        phi = np.arctan2(g[ok, 1], g[ok, 0])
        d = _wrap(np.diff(phi))
        turns.append(d)
        second.append(0.5 * (d[:-1] - d[1:]))
        s = r.direction_se[ok]
        se2.append(s[np.isfinite(s)] ** 2)
    turns_a, second_a, se2_a = (
        np.concatenate(x) if x else np.zeros(0) for x in (turns, second, se2)
    )

    enough = turns_a.size >= min_turns and second_a.size > 0

    def mean(x: np.ndarray) -> float:
        return float(np.mean(x)) if enough and x.size else float("nan")

    robust = (1.4826 * float(np.median(np.abs(second_a)))) ** 2 / 1.5 if enough else float("nan")

    return {
        "turn_msq": mean(turns_a**2),
        "dir_var": mean(second_a**2) / 1.5,
        "dir_var_robust": robust,
        "engine_dir_se2": mean(se2_a),
        "n_turns": int(turns_a.size),
    }


def loglog_slope(x: Sequence[float], y: Sequence[float]) -> float:
    """Least-squares slope of log y against log x over the finite positive pairs; NaN if < 2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def trend(values: Sequence[float]) -> str:
    """'increasing', 'decreasing' or 'not monotone' (strict) over the finite values, with
    ' over the defined values (k undefined)' appended when some are NaN; 'undefined' when fewer
    than two are finite. Only a bare 'increasing' / 'decreasing' confirms a monotone claim."""
    v = np.asarray(values, float)
    finite = np.isfinite(v)
    if finite.sum() < 2:
        return "undefined"
    d = np.diff(v[finite])
    word = "increasing" if np.all(d > 0) else "decreasing" if np.all(d < 0) else "not monotone"
    missing = int((~finite).sum())
    return word if missing == 0 else f"{word} over the defined values ({missing} undefined)"


# --------------------------------------------------------------------------------------------
# Drawing


def new_figure(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (6.0, 6.0)):
    """A Figure and its axes, squeezed as by ``plt.subplots``."""
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(nrows, ncols)


def draw_environment(
    ax: Axes, k_r: float, *, color: str = "0.35", fill_alpha: float = 0.35, label: str | None = None
) -> None:
    """Outer disk (outline) and the two touching obstacle disks (filled) of the planar study."""
    env = wm.PlanarEnvironment(k_r=k_r)
    outer = ax.add_patch(Circle((0, 0), env.r_o, fill=False, ec=color, lw=1.2))
    for centre, radius, lab in (((0, env.r_u), env.r_u, label), ((0, -env.r_l), env.r_l, None)):
        for patch in (
            Circle(centre, radius, fc=color, alpha=fill_alpha, ec="none"),
            Circle(centre, radius, fill=False, ec=color, lw=1.0, label=lab),
        ):
            ax.add_patch(patch).set_clip_path(outer)  # k_r > 0.5: the upper disk leaves the outer


def square_axes(ax: Axes, r_o: float = R_O) -> None:
    ax.set_aspect("equal")
    pad = 0.05 * r_o
    ax.set_xlim(-r_o - pad, r_o + pad)
    ax.set_ylim(-r_o - pad, r_o + pad)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")


def draw_path(
    ax: Axes,
    result: PlanResult,
    *,
    color: str,
    label: str | None = None,
    lw: float = 1.4,
    alpha: float = 1.0,
) -> None:
    """The waypoints as a line; a path that did not reach the goal ends in a cross."""
    w = result.waypoints
    ax.plot(w[:, 0], w[:, 1], color=color, lw=lw, alpha=alpha, label=label)
    if not result.success:
        ax.plot(w[-1, 0], w[-1, 1], "x", color=color, ms=8, mew=2)


def mark_points(ax: Axes, starts: Iterable[Sequence[float]], goal: Sequence[float]) -> None:
    for i, s in enumerate(starts):
        ax.plot(s[0], s[1], "o", color="k", ms=4, label="start" if i == 0 else None)
    ax.plot(goal[0], goal[1], "*", color="gold", mec="k", ms=14, label="goal", zorder=5)


# --------------------------------------------------------------------------------------------
# Output


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot serialize {type(obj).__name__}")


def _finite(obj: Any) -> Any:
    """NaN and inf become None, so the JSON stays standard."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def save_outputs(
    fig: Figure,
    data: dict[str, Any],
    out: Path,
    name: str,
    args: argparse.Namespace,
    t_start: float,
) -> dict[str, Path]:
    """Write ``out/name.png`` and ``out/name.json`` (run size, seed, command and runtime added)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png, js = out / f"{name}.png", out / f"{name}.json"
    fig.savefig(png, dpi=130)
    data = {
        "figure": name,
        "run_size": run_size(args),
        "seed": args.seed,
        "arguments": {k: v for k, v in vars(args).items()},
        "runtime_s": time.perf_counter() - t_start,
        **data,
    }
    text = json.dumps(_finite(json.loads(json.dumps(data, default=_jsonable))), indent=1)
    js.write_text(text + "\n")
    print(f"wrote {png} and {js} ({data['runtime_s']:.1f} s)")
    return {"png": png, "json": js}
