"""Bad input fails loudly: an InvalidInputError (a ValueError) whose message names the bad value."""

from __future__ import annotations

import numpy as np
import pytest

import wosmanip
from wosmanip import GoalBall, InvalidInputError, PointSource, WalkSettings
from wosmanip.domains import CompiledDistance, batched
from wosmanip.domains.base import distance_function

N = 3
DOM = wosmanip.BallDomain(np.zeros(N), 1.0)
X0 = np.array([0.2, 0.1, -0.1])
SRC = PointSource(np.zeros(N))
OK = WalkSettings(n_walks=256, eps=1e-4, seed=0)


def _nan_far_from_centre(points):
    d = 1.0 - np.linalg.norm(points, axis=1)
    d[np.linalg.norm(points, axis=1) > 0.5] = np.nan
    return d


def test_invalid_input_error_is_a_value_error():
    """Callers may catch ValueError: InvalidInputError must subclass it (and WosmanipError)."""
    assert issubclass(InvalidInputError, ValueError)
    assert issubclass(InvalidInputError, wosmanip.WosmanipError)


# (id, call, expected .name, regex the message must match)
ESTIMATE_CASES = [
    (
        "x0 shorter than domain.dim",
        lambda: wosmanip.estimate(DOM, [0.1, 0.2], SRC, OK),
        "x0",
        r"x0 has 2 components, expected 3",
    ),
    (
        "x0 longer than domain.dim",
        lambda: wosmanip.estimate(DOM, [0.1, 0.2, 0.0, 0.0], SRC, OK),
        "x0",
        r"x0 has 4 components, expected 3",
    ),
    (
        "goal ball of other dimension",
        lambda: wosmanip.estimate(DOM, X0, GoalBall([0.0, 0.0], 0.1), OK),
        "goal",
        r"goal has dimension 2, expected 3",
    ),
    (
        "point source of other dimension",
        lambda: wosmanip.estimate(DOM, X0, PointSource([0.0, 0.0, 0.0, 0.0]), OK),
        "goal",
        r"goal has dimension 4, expected 3",
    ),
    (
        "box of other dimension",
        lambda: wosmanip.estimate(DOM, X0, SRC, OK, box=wosmanip.Box([-1, -1], [1, 1])),
        "box",
        r"box has dimension 2, expected 3",
    ),
    (
        "NaN in x0",
        lambda: wosmanip.estimate(DOM, [0.1, np.nan, 0.0], SRC, OK),
        "x0",
        r"x0 must be finite, got \[0\.1, nan, 0\.0\]",
    ),
    (
        "inf in x0",
        lambda: wosmanip.estimate(DOM, [0.1, np.inf, 0.0], SRC, OK),
        "x0",
        r"x0 must be finite, got \[0\.1, inf, 0\.0\]",
    ),
    (
        "x0 outside the domain",
        lambda: wosmanip.estimate(DOM, [1.5, 0.0, 0.0], SRC, OK),
        "x0",
        r"x0 = \[1\.5, 0\.0, 0\.0\] has safe radius -0\.5 <= 0: it lies outside the domain",
    ),
    (
        "x0 on the boundary",
        lambda: wosmanip.estimate(DOM, [1.0, 0.0, 0.0], SRC, OK),
        "x0",
        r"x0 = \[1\.0, 0\.0, 0\.0\] has safe radius 0 <= 0: it lies outside the domain or on its "
        r"boundary",
    ),
    (
        "x0 inside the goal set",
        lambda: wosmanip.estimate(DOM, [0.05, 0.0, 0.0], GoalBall(np.zeros(N), 0.1), OK),
        "x0",
        r"x0 = \[0\.05, 0\.0, 0\.0\] has safe radius .* inside the goal set",
    ),
    (
        "x0 outside the box",
        lambda: wosmanip.estimate(DOM, X0, SRC, OK, box=wosmanip.Box([0.5] * 3, [0.9] * 3)),
        "x0",
        r"x0 = \[0\.2, 0\.1, -0\.1\] lies outside the box",
    ),
    (
        "point source with importance sampling",
        lambda: wosmanip.estimate(DOM, X0, SRC, WalkSettings(n_walks=256, importance=True)),
        "importance",
        r"importance sampling needs a GoalBall",
    ),
    (
        "importance sampling in 2-D",
        lambda: wosmanip.estimate(
            wosmanip.BallDomain(np.zeros(2), 1.0),
            [0.5, 0.0],
            GoalBall(np.zeros(2), 0.1),
            WalkSettings(importance=True),
        ),
        "importance",
        r"needs dimension n >= 3 .*got n = 2",
    ),
    (
        "distance returns NaN at x0",
        lambda: wosmanip.estimate(lambda p: np.full(p.shape[0], np.nan), X0, SRC, OK),
        "domain",
        r"the distance function returned NaN at \[0\.2, 0\.1, -0\.1\]",
    ),
    (
        "distance returns NaN during the walk",
        lambda: wosmanip.estimate(_nan_far_from_centre, X0, SRC, OK),
        "domain",
        r"the distance function returned NaN at \[",
    ),
    (
        "distance returns shape (m, 2)",
        lambda: wosmanip.estimate(lambda p: np.ones((p.shape[0], 2)), X0, SRC, OK),
        "domain",
        r"returned shape \(1, 2\) for 1 points, expected \(1,\)",
    ),
    (
        "distance returns a scalar",
        lambda: wosmanip.estimate(lambda p: 0.5, X0, SRC, OK),
        "domain",
        r"returned shape \(\) for 1 points, expected \(1,\)",
    ),
    (
        "domain neither callable nor clearance",
        lambda: wosmanip.estimate(42, X0, SRC, OK),
        "domain",
        r"domain must have a clearance\(points\) method or be callable, got int",
    ),
    (
        "settings of the wrong type",
        lambda: wosmanip.estimate(DOM, X0, SRC, {"n_walks": 5}),
        "settings",
        r"settings must be a WalkSettings, got dict",
    ),
    (
        "goal of the wrong type",
        lambda: wosmanip.estimate(DOM, X0, np.zeros(N), OK),
        "goal",
        r"goal must be a PointSource or a GoalBall",
    ),
    (
        "1-D problem",
        lambda: wosmanip.estimate(lambda p: 1 - np.abs(p[:, 0]), [0.1], PointSource([0.0]), OK),
        "goal",
        r"dimension must be >= 2, got 1",
    ),
]


@pytest.mark.parametrize(
    ("call", "name", "pattern"), [c[1:] for c in ESTIMATE_CASES], ids=[c[0] for c in ESTIMATE_CASES]
)
def test_estimate_rejects_bad_input_naming_the_value(call, name, pattern):
    """estimate() raises InvalidInputError naming the parameter and the offending value."""
    with pytest.raises(InvalidInputError, match=pattern) as info:
        call()
    assert isinstance(info.value, ValueError)
    assert info.value.name == name


SETTINGS_CASES = [
    ("eps = 0", {"eps": 0.0}, "eps", r"eps must be a finite number > 0, got 0\.0"),
    ("eps < 0", {"eps": -1e-3}, "eps", r"eps must be a finite number > 0, got -0\.001"),
    ("eps NaN", {"eps": float("nan")}, "eps", r"eps must be a finite number > 0, got nan"),
    ("n_walks = 0", {"n_walks": 0}, "n_walks", r"n_walks must be an integer >= 1, got 0"),
    ("n_walks < 0", {"n_walks": -5}, "n_walks", r"n_walks must be an integer >= 1, got -5"),
    (
        "n_walks fractional",
        {"n_walks": 2.5},
        "n_walks",
        r"n_walks must be an integer >= 1, got 2\.5",
    ),
    (
        "negative screening",
        {"screening": -1.0},
        "screening",
        r"screening must be a finite number >= 0, got -1\.0",
    ),
    (
        "infinite screening",
        {"screening": float("inf")},
        "screening",
        r"screening must be a finite number >= 0, got inf",
    ),
    ("max_steps = 0", {"max_steps": 0}, "max_steps", r"max_steps must be an integer >= 1, got 0"),
    ("negative seed", {"seed": -1}, "seed", r"seed must be an integer >= 0, got -1"),
    ("n_threads = 0", {"n_threads": 0}, "n_threads", r"n_threads must be an integer >= 1, got 0"),
    (
        "batch_size = 0",
        {"batch_size": 0},
        "batch_size",
        r"batch_size must be an integer >= 1, got 0",
    ),
    (
        "max_radius = 0",
        {"max_radius": 0.0},
        "max_radius",
        r"max_radius must be a finite number > 0",
    ),
]


@pytest.mark.parametrize(
    ("kwargs", "name", "pattern"),
    [c[1:] for c in SETTINGS_CASES],
    ids=[c[0] for c in SETTINGS_CASES],
)
def test_walk_settings_reject_bad_values_naming_them(kwargs, name, pattern):
    """WalkSettings validates at construction, so a bad budget never reaches the engine."""
    with pytest.raises(InvalidInputError, match=pattern) as info:
        WalkSettings(**kwargs)
    assert info.value.name == name


def test_walk_settings_are_keyword_only_and_frozen():
    """Positional or mutated settings would silently change meaning: both are refused."""
    with pytest.raises(TypeError):
        WalkSettings(100)  # type: ignore[misc]
    s = WalkSettings()
    with pytest.raises(AttributeError):
        s.n_walks = 5  # type: ignore[misc]


GOAL_CASES = [
    (
        "goal radius 0",
        lambda: GoalBall(np.zeros(N), 0.0),
        "radius",
        r"radius must be a finite number > 0, got 0\.0",
    ),
    ("goal radius NaN", lambda: GoalBall(np.zeros(N), float("nan")), "radius", r"got nan"),
    ("goal centre NaN", lambda: GoalBall([0.0, np.nan, 0.0], 0.1), "centers", r"must be finite"),
    (
        "goal value inf",
        lambda: GoalBall(np.zeros(N), 0.1, value=np.inf),
        "value",
        r"value must be finite, got inf",
    ),
    (
        "source strength 0",
        lambda: PointSource(np.zeros(N), strength=0.0),
        "strength",
        r"strength must be finite and nonzero, got 0\.0",
    ),
    (
        "source position NaN",
        lambda: PointSource([np.nan, 0.0, 0.0]),
        "position",
        r"position must be finite",
    ),
    (
        "box lower >= upper",
        lambda: wosmanip.Box([0.0, 1.0], [1.0, 1.0]),
        "lower",
        r"need lower < upper",
    ),
    (
        "reflecting unbounded axis",
        lambda: wosmanip.Box([0.0, -np.inf], [1.0, np.inf], reflecting=True),
        "reflecting",
        r"axes \[1\] are unbounded",
    ),
    (
        "ball domain radius < 0",
        lambda: wosmanip.BallDomain(np.zeros(N), -1.0),
        "radius",
        r"radius must be a finite number > 0, got -1\.0",
    ),
]


@pytest.mark.parametrize(
    ("call", "name", "pattern"), [c[1:] for c in GOAL_CASES], ids=[c[0] for c in GOAL_CASES]
)
def test_goals_boxes_and_domains_reject_bad_values_naming_them(call, name, pattern):
    """Goal, box and domain constructors validate their numbers and say which one is wrong."""
    with pytest.raises(InvalidInputError, match=pattern) as info:
        call()
    assert info.value.name == name


def test_safe_radius_rejects_the_same_bad_input():
    """safe_radius shares estimate's checks: a wrong-dimension query is refused there too."""
    with pytest.raises(InvalidInputError, match="x0 has 2 components"):
        wosmanip.safe_radius(DOM, [0.1, 0.2], SRC)


@distance_function
def _compiled_nan_far_from_centre(x, data):
    r2 = 0.0
    for a in range(x.shape[0]):
        r2 += x[a] * x[a]
    if r2 > 0.25:
        return np.nan
    return 1.0 - np.sqrt(r2)


class _CompiledNanDomain:
    dim = N
    compiled = CompiledDistance(_compiled_nan_far_from_centre, np.zeros(1))

    def clearance(self, points):
        return batched(self.compiled)(points)


def test_compiled_distance_returning_nan_during_the_walk_is_an_error():
    """A compiled distance giving NaN mid-walk must fail like the Python driver, not return NaN."""
    with pytest.raises(InvalidInputError, match="NaN"):
        wosmanip.estimate(
            _CompiledNanDomain(), X0, SRC, WalkSettings(n_walks=256, eps=1e-4, max_steps=200)
        )
