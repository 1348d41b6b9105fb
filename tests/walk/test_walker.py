"""The prepared Walker, its backends and the goal-model interface."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

import wosmanip
from wosmanip import GoalBall, InvalidInputError, PointSource, WalkSettings
from wosmanip.box import Box
from wosmanip.domains.analytic import BallDomain
from wosmanip.goals import GoalModel
from wosmanip.planner import planning_radius
from wosmanip.walk import BACKENDS, Walker, estimate

from .. import exact

PACKAGE = Path(wosmanip.__file__).resolve().parent
DOM = BallDomain(np.zeros(3), 1.0)
X0 = np.array([0.3, -0.2, 0.1])
GOAL = GoalBall([-0.4, 0.3, 0.0], 0.15)
SETTINGS = WalkSettings(n_walks=2000, eps=1e-3, screening=1.0, seed=4, importance=True)


def _same(a, b) -> None:
    assert a.value == b.value and a.value_se == b.value_se
    np.testing.assert_array_equal(a.gradient, b.gradient)
    np.testing.assert_array_equal(a.gradient_se, b.gradient_se)
    np.testing.assert_array_equal(a.batch.sums, b.batch.sums)


def test_a_walker_gives_the_bits_of_one_shot_estimates_at_every_point():
    """A planner's Walker is prepared once; its estimates must not differ from estimate()'s."""
    walker = Walker(DOM, GOAL, SETTINGS, box=Box([-0.9] * 3, [0.9] * 3))
    for x in (X0, [0.1, 0.1, 0.1], [-0.2, 0.0, 0.4]):
        one_shot = estimate(DOM, x, GOAL, SETTINGS, box=walker.box, walk_offset=512)
        _same(walker.estimate(x, walk_offset=512), one_shot)


def test_estimate_overrides_of_walks_and_seed_equal_those_settings():
    """estimate(x, n_walks, seed) is the estimate with those settings, so one Walker serves
    every budget."""
    walker = Walker(DOM, GOAL, SETTINGS)
    other = dataclasses.replace(SETTINGS, n_walks=700, seed=9)
    _same(walker.estimate(X0, 700, 9), estimate(DOM, X0, GOAL, other))


def test_lockstep_and_compiled_backends_agree_bit_for_bit():
    """Every backend draws the same streams: forcing lockstep on a compiled domain changes
    nothing but the speed."""
    compiled = Walker(DOM, GOAL, SETTINGS)
    lockstep = Walker(DOM, GOAL, SETTINGS, backend="lockstep")
    assert (compiled.backend.name, lockstep.backend.name) == ("compiled", "lockstep")
    _same(compiled.estimate(X0), lockstep.estimate(X0))


def test_backends_are_chosen_from_the_registry_with_clear_errors():
    """An unknown backend lists the known ones; one that cannot run the domain says why."""
    assert set(BACKENDS) == {"compiled", "lockstep"}
    with pytest.raises(InvalidInputError, match=r"unknown walk backend 'gpu'.*\['compiled'"):
        Walker(DOM, GOAL, SETTINGS, backend="gpu")
    with pytest.raises(InvalidInputError, match=r"'compiled' cannot run.*\['lockstep'\]"):
        Walker(DOM.clearance, GOAL, SETTINGS, backend="compiled")
    assert Walker(DOM.clearance, GOAL, SETTINGS).backend.name == "lockstep"


def test_the_walkers_radii_are_the_walks_and_the_planners():
    """Both radii come from one place: R_0 sees the goal set and absorbing faces only, the
    planning radius every face and not the goal."""
    box = Box([-0.9, -0.9, -0.9], [0.35, 0.9, 0.9], reflecting=[True, False, False])
    walker = Walker(DOM, GOAL, SETTINGS, box=box)
    clearance = 1.0 - np.linalg.norm(X0)
    goal_gap = np.linalg.norm(X0 - GOAL.centers[0]) - GOAL.radius
    assert walker.safe_radius(X0) == pytest.approx(min(clearance, goal_gap), rel=1e-14)
    assert walker.planning_radius(X0) == pytest.approx(min(clearance, 0.35 - X0[0]), rel=1e-14)
    assert walker.planning_radius(X0) == planning_radius(DOM, X0, box)
    assert walker.safe_radius(X0) == wosmanip.safe_radius(DOM, X0, GOAL, box=box)


@dataclasses.dataclass(frozen=True)
class _TwiceTheBall(GoalModel):
    """A test-only goal model: u = 2 on a ball, run by the existing ``balls`` kernel."""

    center: NDArray[np.float64]
    radius: float
    kernel = "balls"

    @property
    def centers(self) -> NDArray[np.float64]:
        return np.asarray(self.center, dtype=float)[None, :]

    def parameters(self) -> NDArray[np.float64]:
        return np.array([self.radius, 2.0])

    def distance(self, q) -> float:
        return float(np.linalg.norm(np.asarray(q) - self.center)) - self.radius


def test_a_new_goal_model_needs_no_change_to_the_engine():
    """A GoalModel subclass packs itself: the engine runs it without knowing its class, and its
    estimate matches the exact solution (u = 2 on the inner ball, 0 on the outer sphere)."""
    goal = _TwiceTheBall(np.zeros(3), 0.2)
    x = np.array([0.5, 0.0, 0.0])
    est = estimate(DOM, x, goal, WalkSettings(n_walks=20_000, eps=1e-4, seed=1))
    want = 2.0 * exact.annulus(0.5, 0.2, 1.0, 3, 0.0)[0]
    assert abs(est.value - want) < 4 * est.value_se


class _UnknownKernel(_TwiceTheBall):
    kernel = "mixture"


def test_a_goal_model_without_a_compiled_kernel_is_refused_by_name():
    """A goal model naming a kernel the engine lacks fails at once, listing the kernels."""
    with pytest.raises(InvalidInputError, match=r"goal kernel 'mixture' is not compiled.*'balls'"):
        Walker(DOM, _UnknownKernel(np.zeros(3), 0.2), WalkSettings(n_walks=256))


ENGINE_FILES = ["walk/_engine.py", "walk/walker.py", "walk/estimate.py", "walk/backends.py",
                "walk/engine.py", "planner/gradient_ascent.py"]  # fmt: skip


@pytest.mark.parametrize("path", ENGINE_FILES)
def test_the_engine_and_planner_never_test_for_a_goal_models_class(path):
    """Goal models are open: no isinstance test of PointSource or GoalBall outside goals.py, so a
    new model touches goals.py and walk/_goals.py only."""
    tree = ast.parse((PACKAGE / path).read_text())
    named = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    named |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert not named & {"PointSource", "GoalBall", "POINT_SOURCE", "BALLS"}, path


def test_point_source_rejects_importance_sampling_by_its_own_rule():
    """Each goal model says whether it can guide importance sampling."""
    with pytest.raises(InvalidInputError, match="importance sampling needs a GoalBall"):
        Walker(DOM, PointSource(np.zeros(3)), SETTINGS)
