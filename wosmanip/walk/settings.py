"""Walk settings: how many walks, how they end, and how they sample."""

from __future__ import annotations

from dataclasses import dataclass

from .._validate import positive, positive_int
from ..errors import InvalidInputError

__all__ = ["MAX_WALKS", "WalkSettings"]

#: Most walks one estimate runs. The engine runs them in batches in constant memory, so only time
#: bounds the count: 10^10 walks take hours on any backend (the RR arm runs about 10^7 walks/s per
#: core), and the float64 sums of walk and step counts stay exact integers (n_walks * max_steps
#: < 2^53 for max_steps up to 9*10^5). A larger count is a typo, refused up front.
MAX_WALKS = 10**10


@dataclass(frozen=True, kw_only=True)
class WalkSettings:
    """Settings of one WoS estimate.

    Attributes:
        n_walks: number of walks N (the standard error falls like 1/√N), at most ``MAX_WALKS``.
        eps: width of the ε-shell: a walk ends when its safe radius drops below eps, [length].
        max_steps: steps after which a walk is truncated (its boundary term counts as 0).
        screening: c ≥ 0 of -Δu + c·u = f, [1/length²]. 0 gives the harmonic potential.
        seed: seed of the counter-based streams; walk i always draws the same numbers.
        importance: draw sphere points ∝ the goal's free-space Green's function (Doob h-transform).
            Needs a ``GoalBall`` goal and n ≥ 3.
        control_variate: subtract the optimal multiple of the zero-mean first-step direction term
            from the gradient; lowers its variance at an O(1/N) bias.
        max_radius: a walk whose safe radius exceeds this has escaped to infinity, where u = 0,
            [length]. Only unbounded domains need it.
        n_threads: worker threads for the compiled engine; None uses every core.
        batch_size: walks advanced in lockstep per call of a Python distance function.
        backend: who runs the walks: a name of ``wosmanip.walk.backends.BACKENDS``
            ("compiled": one parallel numba loop, where the domain has a compiled distance;
            "lockstep": a batched Python distance call per step); None takes the first that
            applies. Every backend gives the same bits.
    """

    n_walks: int = 10_000
    eps: float = 1e-3
    max_steps: int = 10_000
    screening: float = 0.0
    seed: int = 0
    importance: bool = False
    control_variate: bool = True
    max_radius: float = float("inf")
    n_threads: int | None = None
    batch_size: int = 16_384
    backend: str | None = None

    def __post_init__(self) -> None:
        positive_int(self.n_walks, "n_walks")
        if self.n_walks > MAX_WALKS:
            raise InvalidInputError(
                f"n_walks must be at most {MAX_WALKS:.0e} walks per estimate (the engine's limit), "
                f"got {self.n_walks:.3g}",
                name="n_walks",
                value=self.n_walks,
            )
        positive(self.eps, "eps")
        positive_int(self.max_steps, "max_steps")
        positive(self.screening, "screening", allow_zero=True)
        positive(self.max_radius, "max_radius", allow_inf=True)
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise InvalidInputError(
                f"seed must be an integer >= 0, got {self.seed!r}", name="seed", value=self.seed
            )
        if self.n_threads is not None:
            positive_int(self.n_threads, "n_threads")
        positive_int(self.batch_size, "batch_size")
        if self.backend is not None and (not isinstance(self.backend, str) or not self.backend):
            raise InvalidInputError(
                f"backend must be a backend name or None, got {self.backend!r}",
                name="backend",
                value=self.backend,
            )
