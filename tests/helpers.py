"""The one statistical check every estimator test uses, and small shared utilities."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import wosmanip
from wosmanip import green

#: Default number of standard errors allowed. With a few hundred compared numbers in the suite, a
#: two-sided 4σ band gives an expected ~0.02 false failures for Gaussian errors; seeds are fixed.
K_SE = 4.0


def assert_within_se(estimate, se, exact, *, k: float = K_SE, bias=0.0, what: str = "") -> None:
    """Assert |estimate - exact| <= k·se + bias, elementwise.

    Args:
        estimate: Monte Carlo estimate(s), scalar or array.
        se: their standard errors (must be finite and > 0, else the check would be vacuous or
            impossible).
        exact: exact value(s).
        k: number of standard errors allowed.
        bias: documented deterministic bias allowance (e.g. eps-shell bias), scalar or array.
        what: label for the failure message.
    """
    est = np.atleast_1d(np.asarray(estimate, dtype=float))
    se = np.broadcast_to(np.asarray(se, dtype=float), est.shape)
    ex = np.broadcast_to(np.asarray(exact, dtype=float), est.shape)
    bias = np.broadcast_to(np.asarray(bias, dtype=float), est.shape)
    assert np.all(np.isfinite(est)), f"{what}: non-finite estimate {est}"
    assert np.all(np.isfinite(se) & (se > 0)), f"{what}: standard error not finite and > 0: {se}"
    err = np.abs(est - ex)
    tol = k * se + bias
    bad = err > tol
    if np.any(bad):
        z = (est - ex) / se
        lines = [
            f"  [{i}] estimate={est[i]:.6g} exact={ex[i]:.6g} err={err[i]:.3g} se={se[i]:.3g} "
            f"z={z[i]:+.2f} bias_allow={bias[i]:.2g}"
            for i in np.flatnonzero(bad)
        ]
        raise AssertionError(f"{what}: outside {k}·SE + bias:\n" + "\n".join(lines))


def check_estimate(
    est: wosmanip.Estimate, u, grad, *, k: float = K_SE, bias_u=0.0, bias_grad=0.0, what: str = ""
) -> None:
    """``assert_within_se`` on an Estimate's value and each gradient component (reports both)."""
    errors = []
    for label, args in (
        ("value", (est.value, est.value_se, u, bias_u)),
        ("gradient", (est.gradient, est.gradient_se, grad, bias_grad)),
    ):
        try:
            assert_within_se(args[0], args[1], args[2], k=k, bias=args[3], what=f"{what} {label}")
        except AssertionError as exc:
            errors.append(str(exc))
    if errors:
        raise AssertionError("\n".join(errors))


def gradient_ratio(r0: float, n: int, c: float) -> float:
    """W(R0)/C(R0): the factor by which a value bias in U becomes a gradient bias."""
    return float(green.gradient_weight(r0, n, c) / green.poisson_kernel_mass(r0, n, c))


def make_result(start, goal, n: int, metadata: dict, radius=0.2):
    """A PlanResult with n straight-line waypoints from start to goal (no planner involved).

    ``radius`` is the safe radius at every waypoint, a number or an array of shape (n,).
    """
    from wosmanip.planner.result import PlanResult

    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    k, d = n - 1, start.size
    return PlanResult(
        status="reached",
        reason="straight line (test)",
        waypoints=np.linspace(start, goal, n),
        safe_radii=np.broadcast_to(np.asarray(radius, dtype=float), (n,)).copy(),
        gradients=np.zeros((k, d)),
        gradient_se=np.zeros((k, d)),
        direction_se=np.zeros(k),
        start=start,
        goal=goal[None],
        goal_index=0,
        timings={},
        n_walks=0,
        n_distance_queries=0,
        settings={},
        metadata=metadata,
    )


def path_doc(waypoints, metadata: dict, *, safe_radius: float = 0.1) -> dict:
    """A minimal ``path.json`` document (status "reached") along ``waypoints`` (k, n)."""
    w = np.asarray(waypoints, dtype=float)
    n = w.shape[1]
    return {
        "status": "reached",
        "reason": "test",
        "waypoints": w.tolist(),
        "safe_radii": [safe_radius] * len(w),
        "gradients": np.zeros((len(w) - 1, n)).tolist(),
        "gradient_se": np.zeros((len(w) - 1, n)).tolist(),
        "direction_se": [0.0] * (len(w) - 1),
        "start": w[0].tolist(),
        "goal": [w[-1].tolist()],
        "goal_index": 0,
        "timings": {},
        "n_walks": 0,
        "n_distance_queries": 0,
        "settings": {},
        "metadata": metadata,
    }


def running_cli(argv: list[str], *, module: str = "wosmanip",
                wait: float = 15.0) -> subprocess.Popen:  # fmt: skip
    """``python -m module ARGV`` from this checkout in a subprocess (stdout and stderr piped,
    text), checked to be still running after ``wait`` seconds (imports and the first batches):
    for the tests that signal a plan while it runs."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    proc = subprocess.Popen([sys.executable, "-m", module, *argv], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    time.sleep(wait)
    assert proc.poll() is None
    return proc
