"""Walk backends: who runs the walks of a packed problem.

A backend answers one call, ``run(problem, distance, x0, n_walks, seed, offset, deadline)``: run
walks [offset, offset + n_walks) of the estimate at x0 and return their per-block sums (rows of
256 walks, columns as in ``_engine``), or None when the deadline stopped them. Every walk draws
from its own counter-based stream, so every backend gives the same bits for the same distances.

- ``compiled``: the domain carries a numba ``CompiledDistance``; the walks run in one parallel
  compiled loop on a worker thread, without the GIL, while the calling thread keeps the deadline
  and Ctrl-C. Problems with two joints and no reflecting axis run the loop of ``_engine2d``,
  the others the generic one.
- ``lockstep``: any batched Python distance (Coal, say); all active walks advance one step per
  distance call.

``BACKENDS`` is the registry; ``select_backend`` picks the first that applies. A GPU backend is a
class with the same ``run`` and an entry in ``BACKENDS``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numba
import numpy as np
from numpy.typing import NDArray

from ..errors import InvalidInputError
from . import _engine as E
from . import _engine2d as E2

if TYPE_CHECKING:
    from .walker import Distance, PackedProblem

__all__ = [
    "BACKENDS",
    "BLOCK",
    "CompiledBackend",
    "LockstepBackend",
    "WalkBackend",
    "select_backend",
]

BLOCK = 256  # walks per accumulation block; fixed, so results do not depend on threads or batches
_POLL = 0.05  # [s] how often the calling thread looks at the clock while walks run


class WalkBackend(Protocol):
    """Runs walks of a packed problem (module docstring)."""

    name: str

    def applies(self, distance: Distance) -> bool:
        """Whether this backend can run walks with ``distance``."""
        ...

    def run(
        self,
        problem: PackedProblem,
        distance: Distance,
        x0: NDArray[np.float64],
        n_walks: int,
        seed: int,
        offset: int,
        deadline: float | None = None,
    ) -> NDArray[np.float64] | None:
        """Block sums (⌈n_walks/256⌉, width) of walks [offset, offset + n_walks), or None."""
        ...


@contextlib.contextmanager
def _threads(n_threads: int | None) -> Iterator[None]:
    old = numba.get_num_threads()
    want = (
        numba.config.NUMBA_NUM_THREADS
        if n_threads is None
        else min(n_threads, numba.config.NUMBA_NUM_THREADS)
    )
    numba.set_num_threads(want)
    try:
        yield
    finally:
        numba.set_num_threads(old)


_pool: ThreadPoolExecutor | None = None


def _walk_thread() -> ThreadPoolExecutor:
    """The one thread compiled walks run on (one, so its OpenMP team is made once)."""
    global _pool
    if _pool is None:
        _pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="wosmanip-walks")
    return _pool


def _watched(job: Callable[[], NDArray[np.float64]], stop, deadline: float | None):
    """Run ``job`` (compiled walks that poll ``stop[0]``) on the walk thread while this thread
    keeps the clock and Ctrl-C: past the deadline, or on KeyboardInterrupt (re-raised once the
    walks have stopped, within one walk step), it sets ``stop[0]``."""
    future = _walk_thread().submit(job)
    try:
        while True:
            try:
                return future.result(timeout=_POLL)
            except concurrent.futures.TimeoutError:
                if deadline is not None and time.monotonic() >= deadline:
                    stop[0] = 1
    except BaseException:
        # Ctrl-C, or anything else that ends the wait (a signal handler's SystemExit, say):
        # the walks must not outlive their caller, or the one walk thread stays busy with
        # them and the next estimate waits behind them forever.
        stop[0] = 1
        concurrent.futures.wait([future])
        raise


@dataclass(frozen=True)
class CompiledBackend:
    """Walks in one parallel numba loop with the domain's compiled distance.

    Attributes:
        specialize: run problems with two joints and no reflecting axis in the loop written
            for them (``_engine2d.run_compiled_2d``: the same bits, a faster step); False runs
            every problem in the generic ``_engine.run_compiled`` (to compare the two).
    """

    name: str = "compiled"
    specialize: bool = True

    def applies(self, distance: Distance) -> bool:
        return distance.compiled is not None

    def loop(self, problem: PackedProblem) -> Callable[..., NDArray[np.float64]]:
        """The compiled driver that runs ``problem``'s walks."""
        if self.specialize and E2.applies(problem.args):
            return E2.run_compiled_2d
        return E.run_compiled

    def run(self, problem, distance, x0, n_walks, seed, offset, deadline=None):
        compiled = distance.compiled
        stop = np.zeros(1, dtype=np.int64)
        loop = self.loop(problem)

        def job() -> NDArray[np.float64]:
            with _threads(problem.n_threads):  # thread-local in numba: set on the walk thread
                return loop(compiled.pointer, compiled.data, x0, n_walks, BLOCK, np.uint64(seed),
                            offset, problem.args, stop, compiled.memo)  # fmt: skip

        rows = _watched(job, stop, deadline)
        return None if stop[0] else rows


@dataclass(frozen=True)
class LockstepBackend:
    """Walks in lockstep: one batched Python distance call per step for every active walk.

    Attributes:
        batch_size: walks advanced together, rounded down to whole blocks (at least one); None
            takes the walk settings' ``batch_size``.
    """

    name: str = "lockstep"
    batch_size: int | None = None

    def applies(self, distance: Distance) -> bool:
        return True

    def run(self, problem, distance, x0, n_walks, seed, offset, deadline=None):
        size = problem.batch_size if self.batch_size is None else self.batch_size
        batch = max(BLOCK, (size // BLOCK) * BLOCK)
        rows = []
        with _threads(problem.n_threads):
            for first in range(offset, offset + n_walks, batch):
                m = min(batch, offset + n_walks - first)
                part = self._batch(problem, distance, x0, m, seed, first, deadline)
                if part is None:
                    return None
                rows.append(part)
        return np.vstack(rows)

    @staticmethod
    def _batch(problem, distance, x0, m, seed, offset, deadline):
        """Walks [offset, offset + m) in lockstep; their block sums (None: deadline)."""
        walks = E.new_batch(x0, m, np.uint64(seed), offset, problem.args)
        pos, status = walks.pos, walks.status
        # Each pass advances every active walk by one step or ends it; max_steps + 2 suffice.
        for _ in range(problem.max_steps + 2):
            active = np.flatnonzero(status == E.ACTIVE)
            if active.size == 0:
                break
            if deadline is not None and time.monotonic() >= deadline:
                return None
            radii = distance.clearance(pos[active])
            E.advance_batch(active, radii, walks, problem.args)
        return E.accumulate_blocks(walks, BLOCK)


#: The walk backends, by name, in the order ``select_backend`` tries them.
BACKENDS: dict[str, WalkBackend] = {"compiled": CompiledBackend(), "lockstep": LockstepBackend()}


def select_backend(distance: Distance, name: str | WalkBackend | None = None) -> WalkBackend:
    """The backend called ``name`` (or given), or the first of ``BACKENDS`` that applies.

    Raises:
        InvalidInputError: an unknown name, or a backend that cannot run this distance.
    """
    if name is None:
        return next(b for b in BACKENDS.values() if b.applies(distance))
    if isinstance(name, str):
        if name not in BACKENDS:
            raise InvalidInputError(
                f"unknown walk backend {name!r}; expected one of {sorted(BACKENDS)}",
                name="backend",
                value=name,
            )
        backend = BACKENDS[name]
    else:
        backend = name
    if not backend.applies(distance):
        usable = [k for k, b in BACKENDS.items() if b.applies(distance)]
        raise InvalidInputError(
            f"walk backend {backend.name!r} cannot run this domain (it has no compiled "
            f"distance); usable backends: {usable}",
            name="backend",
            value=backend.name,
        )
    return backend
