"""Every walk ends, and the walk statistics account for each one."""

from __future__ import annotations

import numpy as np
import pytest

import wosmanip
from tests import exact

N_WALKS = 1000  # deliberately not a multiple of the 256-walk block

# These tests count outcomes; with few contributing walks (max_steps = 3, c = 1e7) the engine
# rightly warns that one walk carries much of the estimate.
pytestmark = pytest.mark.filterwarnings("ignore::wosmanip.WosmanipWarning")


def _case(kind):
    n = 3
    ball = wosmanip.BallDomain(np.zeros(n), 1.0)
    x = 0.5 * exact.directions_fixed(n, 1)
    if kind == "point source":
        return ball, x, wosmanip.PointSource(np.zeros(n)), {}, None
    if kind == "goal ball":
        return ball, x, wosmanip.GoalBall(np.zeros(n), 0.3), {"screening": 1.0}, None
    if kind == "goal ball importance":
        return (
            ball,
            x,
            wosmanip.GoalBall(np.zeros(n), 0.3),
            {"screening": 1.0, "importance": True},
            None,
        )
    if kind == "free space escape":
        slab = wosmanip.SlabDomain(n, 0, -1e7, 1e7)
        return slab, x + 1.0, wosmanip.GoalBall(np.zeros(n), 0.3), {"max_radius": 50.0}, None
    if kind == "absorbing box":
        box = wosmanip.Box([-0.6, -np.inf, -np.inf], [0.6, np.inf, np.inf])
        return ball, x, wosmanip.PointSource(np.zeros(n)), {}, box
    if kind == "reflecting box":
        box = wosmanip.Box(
            [-np.inf, 0.0, -np.inf], [np.inf, 1.0, np.inf], reflecting=[False, True, False]
        )
        return ball, np.abs(x), wosmanip.GoalBall(np.zeros(n), 0.3), {"screening": 5.0}, box
    if kind == "huge screening (killed)":
        return ball, x, wosmanip.GoalBall(np.zeros(n), 0.3), {"screening": 1e7}, None
    raise KeyError(kind)


KINDS = [
    "point source",
    "goal ball",
    "goal ball importance",
    "free space escape",
    "absorbing box",
    "reflecting box",
    "huge screening (killed)",
]


def _run(kind, **extra):
    dom, x, goal, kw, box = _case(kind)
    settings = wosmanip.WalkSettings(n_walks=N_WALKS, eps=1e-4, seed=5, **{**kw, **extra})
    return wosmanip.estimate(dom, x, goal, settings, box=box)


@pytest.mark.parametrize("kind", KINDS)
def test_every_walk_ends_and_outcomes_sum_to_n_walks(kind):
    """Outcome counts add up to n_walks: no walk is lost or double-counted, whatever ends it."""
    st = _run(kind).stats
    assert st.n_walks == N_WALKS
    assert sum(st.outcomes.values()) == N_WALKS
    assert set(st.outcomes) == {o.name.lower() for o in wosmanip.WalkOutcome}
    assert 0.0 <= st.contributed_fraction <= 1.0
    assert 1.0 <= st.mean_steps <= st.max_steps
    assert st.truncated_fraction == st.outcomes["truncated"] / N_WALKS


@pytest.mark.parametrize(
    ("kind", "outcome"),
    [
        ("goal ball", "goal"),
        ("point source", "boundary"),
        ("free space escape", "escaped"),
        ("huge screening (killed)", "killed"),
    ],
)
def test_each_way_of_ending_is_reported(kind, outcome):
    """Goal hits, absorption, escapes and weight underflow each show up in the outcome counts."""
    assert _run(kind).stats.outcomes[outcome] > 0


@pytest.mark.parametrize("kind", KINDS)
def test_tiny_max_steps_truncates_walks_and_reports_it(kind):
    """With max_steps = 3 walks are cut and truncated_fraction says so; none runs past the cap."""
    st = _run(kind, max_steps=3).stats
    assert sum(st.outcomes.values()) == N_WALKS
    assert st.max_steps <= 3
    if kind != "huge screening (killed)":  # there every walk dies at its first step
        assert st.truncated_fraction > 0.0
    assert st.truncated_fraction == st.outcomes["truncated"] / N_WALKS


def test_huge_screening_gives_zero_not_nan():
    """A weight below e^-700 ends the walk with value 0: at c = 1e7 u is tiny, never NaN or inf."""
    est = _run("huge screening (killed)")
    assert np.isfinite(est.value) and 0.0 <= est.value < 1e-200
    assert np.all(np.isfinite(est.gradient))
