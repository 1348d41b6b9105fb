"""The walk engine's side of ``CompiledDistance.memo``: each walk's memo follows its point.

A compiled distance of the unit ball that keeps, as its memo, the point of its last call and
checks on every call that the move slot holds the distance walked since then (+inf on the
first call of a walk) and that the shared data still reads as packed; it returns NaN
otherwise, which the engine turns into an error. Estimates with the memo then equal those of
the same distance without it, bit for bit, and the shared data is never written.
"""

from __future__ import annotations

import numpy as np
import pytest

import wosmanip
from wosmanip import InvalidInputError, PointSource, WalkSettings
from wosmanip.domains import CompiledDistance, batched
from wosmanip.domains.base import distance_function

N = 3
X0 = np.array([0.2, 0.1, -0.1])
SRC = PointSource(np.zeros(N))
SETTINGS = WalkSettings(n_walks=512, eps=1e-4, max_steps=500, seed=7)


@distance_function
def _ball_keeping_its_last_point(x, data):  # pragma: no cover - compiled
    n = int(data[0])
    r2 = 0.0
    for a in range(n):
        r2 += x[a] * x[a]
    if data[1] != 1234.5:
        return np.nan  # the shared data was written
    if x.shape[0] == n:
        return 1.0 - np.sqrt(r2)
    if x.shape[0] != 2 * n + 1:
        return np.nan
    move = x[2 * n]
    if move != np.inf:
        walked = 0.0
        for a in range(n):
            walked += (x[a] - x[n + a]) ** 2
        if abs(np.sqrt(walked) - move) > 1e-12:
            return np.nan
    for a in range(n):
        x[n + a] = x[a]
    return 1.0 - np.sqrt(r2)


class _Ball:
    dim = N

    def __init__(self, memo: int) -> None:
        self.data = np.array([float(N), 1234.5])
        self.compiled = CompiledDistance(_ball_keeping_its_last_point, self.data, memo=memo)

    def clearance(self, points):
        return batched(self.compiled)(points)


def test_each_walk_gets_its_memo_after_its_point_and_the_same_bits():
    with_memo, plain = _Ball(memo=N + 1), _Ball(memo=0)
    a = wosmanip.estimate(with_memo, X0, SRC, SETTINGS)
    b = wosmanip.estimate(plain, X0, SRC, SETTINGS)
    assert 0.0 < a.value < 1.0 and a.value == b.value and a.value_se == b.value_se
    np.testing.assert_array_equal(a.gradient, b.gradient)
    np.testing.assert_array_equal(with_memo.compiled.data, [float(N), 1234.5])
    # The checks can fire: a move slot that does not match the step, or a point of another
    # length, reads NaN.
    fn, data = with_memo.compiled.fn, with_memo.compiled.data
    x = np.concatenate([X0, X0 + 0.01, [0.5]])
    assert np.isnan(fn(x, data)) and np.isnan(fn(np.zeros(N + 1), data))


@pytest.mark.parametrize("memo", [-1, 1.5, True, "2"])
def test_a_memo_that_is_not_a_count_is_refused(memo):
    with pytest.raises(InvalidInputError, match="memo must be an int >= 0"):
        CompiledDistance(_ball_keeping_its_last_point, np.zeros(2), memo=memo)
