"""Budgets hold: walk counts have a named limit, and deadlines and Ctrl-C act inside an estimate."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import wosmanip as wm
from wosmanip.cli import main
from wosmanip.errors import InvalidInputError, TimeBudgetExceeded
from wosmanip.planner import PlannerSettings, PlanStatus, plan
from wosmanip.walk import MAX_WALKS

#: A 3-D ball from near its centre: about 20 steps per walk, so 10^9 walks take minutes.
DOMAIN = wm.BallDomain(np.zeros(3), 1.0)
X0 = np.array([0.1, 0.0, 0.0])
GOAL = wm.PointSource([0.5, 0.0, 0.0])
HUGE = wm.WalkSettings(n_walks=10**9, eps=1e-4, seed=0)
#: A plan that needs many steps: from one side of the ball to the other.
FAR_START, FAR_GOAL = np.array([0.6, 0.0, 0.0]), wm.PointSource([-0.6, 0.0, 0.0])


def _sigint_after(seconds: float) -> list[float]:
    """Send SIGINT to this process after ``seconds``; returns a list that gets the send time."""
    sent: list[float] = []

    def fire() -> None:
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    threading.Timer(seconds, fire).start()
    return sent


def test_a_walk_count_above_the_limit_is_refused_with_the_limit_named(tmp_path, capsys):
    """10^12 walks died of a MemoryError traceback; now one line names the flag and the limit."""
    with pytest.raises(InvalidInputError, match=r"at most 1e\+10 walks"):
        wm.WalkSettings(n_walks=10**12)
    wm.WalkSettings(n_walks=MAX_WALKS)
    code = main(["plan", "--robot", "rr", "--start", "0.785", "0.8", "--goal", "2.042", "0.2",
                 "--walks", "1e12", "--out", str(tmp_path / "w")])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert "argument --walks: 1e12 walks is more than the limit of 1e+10" in err
    assert not (tmp_path / "w").exists()


def test_a_deadline_stops_an_estimate_between_batches_with_the_walks_done():
    """A 10^9-walk estimate with a 0.3 s deadline stops within a second, with a usable partial
    estimate of whole blocks."""
    t0 = time.monotonic()
    with pytest.raises(TimeBudgetExceeded) as info:
        wm.estimate(DOMAIN, X0, GOAL, HUGE, deadline=t0 + 0.3)
    late = time.monotonic() - (t0 + 0.3)
    assert late < 1.0, f"stopped {late:.2f} s after the deadline"
    partial = info.value.partial
    assert 0 < partial.stats.n_walks < HUGE.n_walks
    assert partial.stats.n_walks % 256 == 0
    assert np.isfinite(partial.value) and partial.value > 0


def test_ctrl_c_interrupts_an_estimate_within_a_second():
    """SIGINT reaches Python between two batches, not after 10^9 walks."""
    sent = _sigint_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        wm.estimate(DOMAIN, X0, GOAL, HUGE)
    assert sent, "the estimate ended before the signal was sent"
    assert time.monotonic() - sent[0] < 1.0


def test_the_planner_time_budget_holds_inside_an_estimate():
    """time_budget 0.5 s with 10^9 walks per estimate: status timeout within about a second."""
    t0 = time.monotonic()
    result = plan(DOMAIN, FAR_START, FAR_GOAL, walk=HUGE, planner=PlannerSettings(time_budget=0.5))
    assert time.monotonic() - t0 < 1.5
    assert result.status == PlanStatus.TIMEOUT
    assert "inside a gradient estimate" in result.reason
    assert result.n_walks < HUGE.n_walks
    assert len(result.waypoints) == 1 and np.array_equal(result.waypoints[0], FAR_START)


def test_ctrl_c_ends_a_plan_with_status_interrupted_and_the_path_so_far():
    """The planner keeps its whole steps and says why it stopped."""
    walk = wm.WalkSettings(n_walks=2000, eps=1e-4, seed=0)
    calls = {"n": 0}
    original = wm.Walker.estimate

    def slow_after_two(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    wm.Walker.estimate = slow_after_two
    try:
        result = plan(DOMAIN, FAR_START, FAR_GOAL, walk=walk, planner=PlannerSettings())
    finally:
        wm.Walker.estimate = original
    assert result.status == PlanStatus.INTERRUPTED
    assert "interrupted" in result.reason
    assert len(result.waypoints) == 3 and len(result.safe_radii) == 3
    assert result.gradients.shape == (2, 3) and result.certified


def test_the_guided_ascent_budget_holds_inside_an_estimate():
    """The guided planner's gradient estimate with 10^9 walks and 0.5 s left: it stops within
    about a second and says "time budget", so the ascent falls back to its certified guide."""
    from wosmanip.planner.certify import RadiusFunction
    from wosmanip.planner.subgoal_ascent import SubgoalAscent

    box = wm.Box(-np.ones(3), np.ones(3))
    guide = np.array([[0.6, 0.0, 0.0], [0.0, 0.0, 0.0], [-0.6, 0.0, 0.0]])
    radii = DOMAIN.clearance(guide)
    target = wm.GoalBall(guide[2], 0.3)
    warm = SubgoalAscent(
        DOMAIN,
        RadiusFunction(DOMAIN.clearance),
        guide,
        radii,
        box,
        wm.WalkSettings(n_walks=256, seed=0),
        PlannerSettings(),
        lambda: 1.0,
    )
    warm._direction(
        guide[0], warm._walker(target)
    )  # compiles and loads the engine: not part of the budget
    end = time.monotonic() + 0.5
    ascent = SubgoalAscent(DOMAIN, RadiusFunction(DOMAIN.clearance), guide, radii, box, HUGE,
                           PlannerSettings(), lambda: end - time.monotonic())  # fmt: skip
    t0 = time.monotonic()
    direction, why = ascent._direction(guide[0], ascent._walker(target))
    assert time.monotonic() - t0 < 1.5
    assert direction is None and why == "time budget"
    assert 0 < ascent.n_walks < HUGE.n_walks


def test_ctrl_c_in_the_guided_ascent_ends_with_status_interrupted(monkeypatch):
    """No half-built path is passed off as a plan: status interrupted, the start only."""
    from wosmanip.planner import guided

    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(guided.SubgoalAscent, "run", interrupted)
    box = wm.Box(-np.ones(3), np.ones(3))
    result = guided.plan_guided(DOMAIN, FAR_START, wm.GoalBall(-FAR_START, 0.1), box=box,
                                walk=wm.WalkSettings(n_walks=64, seed=0),
                                planner=PlannerSettings(strategy="guided"))  # fmt: skip
    assert result.status == PlanStatus.INTERRUPTED
    assert "interrupted (Ctrl-C) during the guided ascent" in result.reason
    assert len(result.waypoints) == 1 and not result.success
    assert result.metadata["lower_bound"] is True
