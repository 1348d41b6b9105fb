"""The plain-numpy reference estimator against the exact ball solution and against the engine.

The two implementations share no random numbers, so each comparison is a test between independent
estimates: |a - b| ≤ 4·√(se_a² + se_b²), per component. Seeds are fixed, so the tests are
deterministic.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from wosmanip import (
    BallDomain,
    InvalidInputError,
    PlanarEnvironment,
    PointSource,
    WalkSettings,
    WosmanipWarning,
    estimate,
    green,
)
from wosmanip.bench import ReferenceEstimate, numpy_estimate

K_SE = 4.0
PLANAR = PlanarEnvironment(k_r=0.3)
SOURCE = PointSource([8.0, 0.0])
EPS, C = 0.01, 1.0


def _engine(domain, x0, source, *, n_walks, eps, screening, seed):
    settings = WalkSettings(n_walks=n_walks, eps=eps, screening=screening, seed=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", WosmanipWarning)
        return estimate(domain, x0, source, settings)


def _assert_close(a, a_se, b, b_se, what: str) -> None:
    a, a_se, b, b_se = map(np.atleast_1d, (a, a_se, b, b_se))
    tol = K_SE * np.hypot(a_se, b_se)
    z = np.abs(a - b) / np.where(tol > 0, tol / K_SE, 1.0)
    assert np.all(np.abs(a - b) <= tol), f"{what}: {a} vs {b}, {z} combined SE apart"


def _assert_agree(ref: ReferenceEstimate, est, where: str) -> None:
    _assert_close(ref.value, ref.value_se, est.value, est.value_se, f"value at {where}")
    _assert_close(
        ref.gradient, ref.gradient_se, est.gradient, est.gradient_se, f"gradient at {where}"
    )


def _ball_exact(x: np.ndarray, radius: float, c: float) -> tuple[float, np.ndarray]:
    """u and ∇u for a unit source at the centre of the ball: u = G_B(|x|, R)."""
    n, r = x.shape[0], float(np.linalg.norm(x))
    h = 1e-6 * r
    value = float(green.green_ball(r, radius, n, c))
    slope = float(green.green_ball(r + h, radius, n, c) - green.green_ball(r - h, radius, n, c))
    return value, (slope / (2 * h)) * x / r


# --------------------------------------------------------------------------- ball: exact solution
BALL_CASES = [
    # (dimension, screening, query); |x| > R/2 puts the source outside the first ball.
    (2, 1.0, [0.6, 0.0]),
    (2, 1.0, [0.2, -0.1]),  # source inside the first ball: the exact step-0 term counts
    (3, 0.0, [0.3, -0.4, 0.2]),
    (3, 4.0, [0.0, 0.55, 0.1]),
]


@pytest.mark.parametrize(("n", "c", "x0"), BALL_CASES)
def test_ball_reference_matches_exact_solution(n, c, x0):
    x0 = np.array(x0)
    ball = BallDomain(np.zeros(n), 1.0)
    value, grad = _ball_exact(x0, 1.0, c)
    ref = numpy_estimate(
        ball, x0, PointSource(np.zeros(n)), n_walks=50_000, eps=1e-4, screening=c, seed=1
    )
    _assert_close(ref.value, ref.value_se, value, 0.0, "value")
    _assert_close(ref.gradient, ref.gradient_se, grad, 0.0, "gradient")
    # The estimate is informative: the standard errors are small against the solution.
    assert ref.value_se < 0.05 * value
    assert np.all(ref.gradient_se < 0.1 * np.linalg.norm(grad))


@pytest.mark.parametrize(("n", "c", "x0"), BALL_CASES)
def test_ball_reference_and_engine_agree(n, c, x0):
    ball = BallDomain(np.zeros(n), 1.0)
    source = PointSource(np.zeros(n))
    ref = numpy_estimate(ball, x0, source, n_walks=50_000, eps=1e-4, screening=c, seed=2)
    est = _engine(ball, x0, source, n_walks=50_000, eps=1e-4, screening=c, seed=2)
    _assert_agree(ref, est, str(x0))
    assert ref.total_steps / 50_000 == pytest.approx(est.stats.mean_steps, rel=0.03)


# --------------------------------------------------------------------------- planar environment
@pytest.mark.parametrize("x0", [[4.0, 2.0], [0.0, -5.0]])
def test_planar_reference_and_engine_agree(x0):
    n_walks = 100_000
    ref = numpy_estimate(PLANAR, x0, SOURCE, n_walks=n_walks, eps=EPS, screening=C, seed=3)
    est = _engine(PLANAR, x0, SOURCE, n_walks=n_walks, eps=EPS, screening=C, seed=3)
    _assert_agree(ref, est, str(x0))
    assert ref.value_se < 0.1 * ref.value
    # Same walk geometry: the mean number of steps agrees to well within 2 % (SE ≈ 0.3 %).
    assert ref.total_steps / n_walks == pytest.approx(est.stats.mean_steps, rel=0.02)


@pytest.mark.slow
def test_planar_far_query_agrees():
    """The benchmark's query (-8, 0): a rare-event estimate (about 1 walk in 2000 contributes)."""
    n_walks = 1_000_000
    ref = numpy_estimate(PLANAR, [-8.0, 0.0], SOURCE, n_walks=n_walks, eps=EPS, screening=C, seed=4)
    est = _engine(PLANAR, [-8.0, 0.0], SOURCE, n_walks=n_walks, eps=EPS, screening=C, seed=4)
    _assert_agree(ref, est, "(-8, 0)")
    assert 0 < ref.value < 1e-8 and 0 < est.value < 1e-8
    assert ref.total_steps / n_walks == pytest.approx(est.stats.mean_steps, rel=0.01)


# --------------------------------------------------------------------------- behaviour
def test_result_unpacks_and_is_reproducible():
    kwargs = dict(n_walks=2_000, eps=EPS, screening=C, seed=5)
    value, value_se, grad, grad_se, steps = numpy_estimate(PLANAR, [4.0, 2.0], SOURCE, **kwargs)
    again = numpy_estimate(PLANAR, [4.0, 2.0], SOURCE, **kwargs)
    assert again.value == value and np.array_equal(again.gradient, grad)
    assert grad.shape == grad_se.shape == (2,)
    assert value_se > 0 and steps >= 2_000
    other = numpy_estimate(PLANAR, [4.0, 2.0], SOURCE, **{**kwargs, "seed": 6})
    assert other.value != value


def test_query_in_eps_shell_takes_no_step():
    ball = BallDomain(np.zeros(2), 1.0)
    ref = numpy_estimate(
        ball, [0.99995, 0.0], PointSource([0.0, 0.0]), n_walks=100, eps=1e-4, screening=1.0
    )
    assert ref.total_steps == 0 and ref.value == 0.0 and np.all(ref.gradient == 0.0)


@pytest.mark.parametrize("x0", [[0.0, 3.0], [20.0, 0.0]])
def test_rejects_query_outside_the_domain(x0):
    with pytest.raises(InvalidInputError):
        numpy_estimate(PLANAR, x0, SOURCE, n_walks=10, eps=EPS, screening=C)


def test_rejects_bad_arguments():
    with pytest.raises(InvalidInputError):
        numpy_estimate(PLANAR, [4.0, 2.0], SOURCE, n_walks=0, eps=EPS, screening=C)
    with pytest.raises(InvalidInputError):
        numpy_estimate(PLANAR, [4.0, 2.0], SOURCE, n_walks=10, eps=EPS, screening=-1.0)
    with pytest.raises(InvalidInputError):
        numpy_estimate(
            PLANAR, [4.0, 2.0], PointSource([1.0, 0.0, 0.0]), n_walks=10, eps=EPS, screening=C
        )
