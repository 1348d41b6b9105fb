"""Bit-for-bit reproducibility of the walk engine: seeds, threads, batches, drivers and merges.

Every walk draws from its own counter-based stream (seed, global walk index) and block sums are
accumulated in walk order, so the estimate may not depend on how walks are scheduled.
"""

from __future__ import annotations

import numpy as np
import pytest

import wosmanip
from tests import exact
from wosmanip.walk import WalkStats


def _problem(kind: str):
    """(domain, x0, goal, settings kwargs, box) of a few representative problems."""
    if kind == "point source 3-D c=1":
        n = 3
        return (
            wosmanip.BallDomain(np.zeros(n), 1.0),
            0.3 * exact.directions_fixed(n, 1),
            wosmanip.PointSource(0.2 * exact.directions_fixed(n, 2)),
            {"screening": 1.0},
            None,
        )
    if kind == "goal ball 5-D importance c=1":
        n = 5
        return (
            wosmanip.BallDomain(np.zeros(n), 1.0),
            0.6 * exact.directions_fixed(n, 1),
            wosmanip.GoalBall(np.zeros(n), 0.3),
            {"screening": 1.0, "importance": True},
            None,
        )
    if kind == "reflecting box goal set 3-D importance c=5":
        n = 3
        box = wosmanip.Box(
            [-np.inf, 0.0, -0.8], [np.inf, 1.0, 0.8], reflecting=[False, True, False]
        )
        goals = np.array([[0.0, 0.0, 0.0], [0.3, 0.5, 0.1]])
        return (
            wosmanip.BallDomain(np.zeros(n), 1.0),
            np.array([-0.4, 0.05, 0.3]),
            wosmanip.GoalBall(goals, 0.15),
            {"screening": 5.0, "importance": True},
            box,
        )
    if kind == "planar environment 2-D source":
        env = wosmanip.PlanarEnvironment(k_r=0.3, dim=2)
        return (env, np.array([5.0, 1.0]), wosmanip.PointSource([4.0, -3.0]), {}, None)
    raise KeyError(kind)


PROBLEMS = [
    "point source 3-D c=1",
    "goal ball 5-D importance c=1",
    "reflecting box goal set 3-D importance c=5",
    "planar environment 2-D source",
]


def _run(kind, domain=None, n_walks=1000, seed=3, walk_offset=0, **extra):
    dom, x0, goal, kw, box = _problem(kind)
    settings = wosmanip.WalkSettings(n_walks=n_walks, eps=1e-4, seed=seed, **kw, **extra)
    return wosmanip.estimate(
        dom if domain is None else domain, x0, goal, settings, box=box, walk_offset=walk_offset
    )


def _assert_identical(a: wosmanip.Estimate, b: wosmanip.Estimate) -> None:
    assert a.value == b.value
    assert a.value_se == b.value_se
    assert np.array_equal(a.gradient, b.gradient)
    assert np.array_equal(a.gradient_se, b.gradient_se)
    assert np.array_equal(a.batch.sums, b.batch.sums)
    assert a.stats == b.stats


@pytest.mark.parametrize("kind", PROBLEMS)
def test_same_seed_gives_bit_identical_estimates_for_one_and_two_threads(kind):
    """n_threads = 1 and 2 give the same bits: results do not depend on the machine's core count."""
    _assert_identical(_run(kind, n_threads=1), _run(kind, n_threads=2))
    _assert_identical(_run(kind, n_threads=1), _run(kind))


@pytest.mark.parametrize("kind", PROBLEMS)
def test_python_distance_gives_bits_identical_to_compiled_distance(kind):
    """A bare callable (Python lockstep driver) reproduces the compiled driver bit for bit."""
    dom = _problem(kind)[0]
    compiled = _run(kind)

    def bare(points):
        return dom.clearance(points)

    class ClearanceOnly:  # a Domain without a ``compiled`` attribute
        dim = dom.dim

        def clearance(self, points):
            return dom.clearance(points)

    _assert_identical(compiled, _run(kind, domain=bare))
    _assert_identical(compiled, _run(kind, domain=ClearanceOnly()))


@pytest.mark.parametrize("kind", PROBLEMS)
def test_python_driver_batch_size_does_not_change_the_bits(kind):
    """Lockstep batch sizes 1, 256, 1000, 16384 give identical bits: batches only schedule walks."""
    dom = _problem(kind)[0]
    runs = [
        _run(kind, domain=lambda p: dom.clearance(p), batch_size=b) for b in (1, 256, 1000, 16384)
    ]
    for other in runs[1:]:
        _assert_identical(runs[0], other)


@pytest.mark.parametrize("kind", PROBLEMS)
def test_different_seeds_give_different_estimates(kind):
    """Seeds select independent streams: a different seed must change the value and the gradient."""
    a, b = _run(kind, seed=3), _run(kind, seed=4)
    assert a.value != b.value
    assert np.all(a.gradient != b.gradient)


def test_repeated_call_is_deterministic():
    """The same call twice gives the same bits (no hidden global random state)."""
    _assert_identical(_run("point source 3-D c=1"), _run("point source 3-D c=1"))


@pytest.mark.parametrize("kind", PROBLEMS)
@pytest.mark.parametrize("python_driver", [False, True])
def test_disjoint_walk_ranges_merge_into_the_single_run(kind, python_driver):
    """Walks [0, N) and [N, 2N) merged equal one run of 2N walks (N = 2·256): budgets add up."""
    n_walks = 512
    dom = _problem(kind)[0]
    domain = (lambda p: dom.clearance(p)) if python_driver else None
    first = _run(kind, domain=domain, n_walks=n_walks, walk_offset=0)
    second = _run(kind, domain=domain, n_walks=n_walks, walk_offset=n_walks)
    single = _run(kind, domain=domain, n_walks=2 * n_walks)
    merged = first.batch.merge(second.batch)
    np.testing.assert_allclose(merged.total(), single.batch.total(), rtol=1e-12, atol=0.0)
    # Counts match exactly; ratios of sums added in another order, to rounding.
    got, want = WalkStats.from_batch(merged), single.stats
    assert (got.n_walks, got.max_steps, got.outcomes) == (
        want.n_walks,
        want.max_steps,
        want.outcomes,
    )
    for name in ("mean_steps", "contributed_fraction", "truncated_fraction", "max_weight_share"):
        assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-12, abs=0.0), name
    # Merging through the estimate (the planner's adaptive budgets) keeps the bits.
    dom_, x0, goal, kw, box = _problem(kind)
    settings = wosmanip.WalkSettings(n_walks=n_walks, eps=1e-4, seed=3, **kw)
    chained = wosmanip.estimate(
        dom_ if domain is None else domain, x0, goal, settings, box=box, walk_offset=n_walks,
        previous=first,
    )  # fmt: skip
    assert np.array_equal(chained.batch.total(), single.batch.total())
    assert chained.value == single.value and np.array_equal(chained.gradient, single.gradient)
    # and a shifted offset really draws other walks
    assert second.value != first.value


def test_merge_refuses_batches_of_different_dimension():
    """Merging sums of a 3-D and a 5-D problem is an error, not silent garbage."""
    a = _run("point source 3-D c=1", n_walks=256)
    b = _run("goal ball 5-D importance c=1", n_walks=256)
    with pytest.raises(ValueError, match="dimension"):
        a.batch.merge(b.batch)


@pytest.mark.parametrize("kind", PROBLEMS)
@pytest.mark.parametrize("python_driver", [False, True])
def test_batches_inside_an_estimate_do_not_change_the_bits(kind, python_driver, monkeypatch):
    """Walks run in batches of whole blocks, folded as they go: one block per batch gives the
    bits of one batch for all (memory stays constant without changing any result)."""
    from wosmanip.walk import walker as engine

    dom = _problem(kind)[0]
    domain = (lambda p: dom.clearance(p)) if python_driver else None
    whole = _run(kind, domain=domain, n_walks=5 * 256 + 17)
    monkeypatch.setattr(engine, "_FIRST_BATCH", 256)
    monkeypatch.setattr(engine, "_MAX_BATCH", 256)
    calls = []
    run = engine._run_batches

    def counting(run_batch, *args):
        return run(lambda start, m: calls.append(m) or run_batch(start, m), *args)

    monkeypatch.setattr(engine, "_run_batches", counting)
    batched = _run(kind, domain=domain, n_walks=5 * 256 + 17, batch_size=256)
    assert calls == [256] * 5 + [17]
    _assert_identical(whole, batched)


@pytest.mark.parametrize("kind", ["point source 3-D c=1", "goal ball 5-D importance c=1"])
def test_walk_tasks_and_groups_do_not_change_the_block_sums(kind):
    """The compiled loop runs walks in tasks of ``CHUNK`` inside groups of ``GROUP_BLOCKS``
    blocks: one call across a group boundary gives the block sums of two calls split there
    (each with its own walk offset), and a ragged last task (44 walks) is summed like the rest.
    An error in a task's or group's stream offset or block index changes the bits."""
    from wosmanip.walk import _engine as E
    from wosmanip.walk.backends import BLOCK

    dom, x0, goal, kw, box = _problem(kind)
    walker = wosmanip.Walker(dom, goal, wosmanip.WalkSettings(eps=1e-4, seed=3, **kw), box=box)
    backend, problem, distance = walker.backend, walker.problem, walker.distance
    group = E.GROUP_BLOCKS * BLOCK
    whole = backend.run(problem, distance, x0, group + 300, 3, 7)
    first = backend.run(problem, distance, x0, group, 3, 7)
    rest = backend.run(problem, distance, x0, 300, 3, 7 + group)
    assert whole.shape[0] == E.GROUP_BLOCKS + 2
    np.testing.assert_array_equal(whole, np.vstack([first, rest]))
    # the same walks, run one block per call: their own offsets, their own tasks
    for b in (0, E.GROUP_BLOCKS - 1, E.GROUP_BLOCKS + 1):
        m = min(BLOCK, group + 300 - b * BLOCK)
        one = backend.run(problem, distance, x0, m, 3, 7 + b * BLOCK)
        np.testing.assert_array_equal(whole[b], one[0])
