"""The domain interface: a certified lower bound on the distance to the obstacles.

A domain answers one question: "what lower bound on the clearance holds at these points?". The
walk engine never needs more, so it never imports Pinocchio, Coal or meshcat. A domain may also
carry a ``CompiledDistance``, a numba-compiled point function that the engine calls inside its
loop with no Python call per step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numba
import numpy as np
from numba import types
from numpy.typing import NDArray

from ..errors import InvalidInputError

__all__ = [
    "DISTANCE_SIGNATURE",
    "CompiledDistance",
    "Domain",
    "batched",
    "distance_function",
    "is_lower_bound",
]

#: Signature of every compiled distance: (point (n,), packed data) -> lower bound on the distance.
#: A fixed signature makes the function a first-class value, so the engine compiled against it is
#: cached on disk once for every domain instead of being recompiled per distance function.
DISTANCE_SIGNATURE = types.float64(types.float64[::1], types.float64[::1])
_DISTANCE_TYPE = types.FunctionType(DISTANCE_SIGNATURE)


def distance_function(fn):
    """Decorator: compile ``fn(x, data) -> float`` with ``DISTANCE_SIGNATURE`` (disk-cached)."""
    return numba.njit(DISTANCE_SIGNATURE, cache=True)(fn)


@dataclass(frozen=True)
class CompiledDistance:
    """A numba-compiled distance: ``fn(x, data) -> float``.

    Attributes:
        fn: function made by ``distance_function``: of a point x (float64, shape (n,)) and
            ``data``, it returns a lower bound on the distance from x to the obstacles (≤ 0 inside).
        data: packed parameters, float64 array of shape (k,), passed to every call.
        memo: floats that ``fn`` keeps as a walk's memo (0: none). The walk engine gives each
            walk its own, after its point: it calls ``fn`` with x of shape (n + memo,), and
            writes into the last float how far the walk moved since its last call [rad] (+inf:
            from scratch, and record). ``data`` is shared and only read, so no walk copies
            it. Called with x of shape (n,), ``fn`` is a plain function of x. The memo may only
            save work: ``fn`` returns the same value with it as without.
    """

    fn: Any
    data: NDArray[np.float64]
    memo: int = 0

    def __post_init__(self) -> None:
        if DISTANCE_SIGNATURE.args not in getattr(self.fn, "signatures", []):
            raise InvalidInputError(
                "CompiledDistance.fn must be compiled with wosmanip.domains.distance_function "
                f"(signature {DISTANCE_SIGNATURE}), got {self.fn!r}",
                name="fn",
                value=self.fn,
            )
        data = np.ascontiguousarray(self.data, dtype=np.float64).reshape(-1)
        object.__setattr__(self, "data", data)
        if not (isinstance(self.memo, int) and not isinstance(self.memo, bool) and self.memo >= 0):
            raise InvalidInputError(
                f"CompiledDistance.memo must be an int >= 0, got {self.memo!r}",
                name="memo",
                value=self.memo,
            )

    @cached_property
    def pointer(self) -> Any:
        """``fn`` as compiled code takes it, its address looked up once.

        A dispatcher passed to a compiled function is unboxed by numba at every call: its
        compile result and two function addresses are looked up again (~50-100 µs, twenty
        times a one-point query). This object (numba's wrapper address protocol) hands over
        the same compiled function's address, kept: the same code runs, with the same bits.
        """
        return _FunctionPointer.of(self.fn)


class _FunctionPointer(types.WrapperAddressProtocol):
    """A compiled distance function's cfunc-wrapper address, for compiled callers."""

    def __init__(self, fn: Any, address: int) -> None:
        self.fn = fn  # keeps the compiled code (and so the address) alive
        self._address = address

    @classmethod
    def of(cls, fn: Any) -> Any:
        """A pointer to ``fn``, or ``fn`` itself where numba offers no address lookup."""
        try:
            from numba.experimental.function_type import _get_wrapper_address

            return cls(fn, int(_get_wrapper_address(fn, DISTANCE_SIGNATURE)))
        except (ImportError, AttributeError, TypeError):  # another numba: the slow path works
            return fn

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self) -> Any:
        return DISTANCE_SIGNATURE


@runtime_checkable
class Domain(Protocol):
    """A region given by a distance-to-boundary function that never overestimates.

    A domain whose clearance is only an estimate (the paper's IK points) says so with a
    ``lower_bound`` attribute that is False; planners then claim no certificate
    (``is_lower_bound``).
    """

    @property
    def dim(self) -> int:
        """Dimension n of the configuration space."""
        ...

    def clearance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Lower bounds on the distance to the obstacles; points (m, n) -> (m,), [length]."""
        ...


_BATCH_SIGNATURE = types.float64[::1](_DISTANCE_TYPE, types.float64[::1], types.float64[:, ::1])
# Below this many points a parallel launch (thread wake-up, up to tens of ms on a loaded machine)
# costs more than the queries themselves.
_PARALLEL_MIN = 256


@numba.njit(_BATCH_SIGNATURE, cache=True, parallel=True)
def _batched_parallel(fn, data, points):
    m = points.shape[0]
    out = np.empty(m)
    for i in numba.prange(m):
        out[i] = fn(points[i], data)
    return out


@numba.njit(_BATCH_SIGNATURE, cache=True)
def _batched_serial(fn, data, points):
    m = points.shape[0]
    out = np.empty(m)
    for i in range(m):
        out[i] = fn(points[i], data)
    return out


def entry_point(dispatcher: Any) -> Callable[..., Any]:
    """The compiled code of a function compiled for one declared signature, called directly.

    A numba dispatcher types every argument at each call to pick an overload; with a function
    argument (a ``CompiledDistance.pointer``) that costs tens of µs, several times a one-point
    query. Compiled with one explicit signature, the function has one overload, and its entry
    point runs the same machine code (the same bits) without the lookup. The caller must pass
    exactly the declared types (contiguous float64 arrays, writeable). Any other dispatcher
    (lazily compiled, several overloads, another numba) is returned as it is.
    """
    overloads = getattr(dispatcher, "overloads", None)
    if not isinstance(overloads, dict) or len(overloads) != 1:
        return dispatcher
    return getattr(next(iter(overloads.values())), "entry_point", dispatcher)


def batched(compiled: CompiledDistance) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
    """Vectorized clearance from a compiled point distance; points (m, n) -> (m,)."""
    # Only the serial loop skips the dispatcher: a parallel function's dispatcher also sets up
    # the calling thread's share of numba's thread pool, and large batches do not feel it.
    serial, parallel = entry_point(_batched_serial), _batched_parallel

    def clearance(points: NDArray[np.float64]) -> NDArray[np.float64]:
        pts = np.ascontiguousarray(np.atleast_2d(points), dtype=float)
        if pts.ndim != 2:
            raise InvalidInputError(f"points must have shape (m, n), got {pts.shape}",
                                    name="points", value=points)  # fmt: skip
        if not pts.flags.writeable:  # the compiled signature takes writeable arrays
            pts = pts.copy()
        run = parallel if pts.shape[0] >= _PARALLEL_MIN else serial
        return run(compiled.pointer, compiled.data, pts)

    return clearance


def is_lower_bound(domain: object) -> bool:
    """Whether ``domain``'s clearance is a proven lower bound on the distance to the obstacles.

    A domain declares it with a boolean ``lower_bound`` attribute; one without the attribute (a
    bare function, a user's class) is taken at the word of the ``Domain`` protocol: True.
    """
    return bool(getattr(domain, "lower_bound", True))
