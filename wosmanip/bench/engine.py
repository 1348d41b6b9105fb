"""Benchmark of the compiled walk engine against the plain-numpy reference.

Problem (the paper's planar test): ``PlanarEnvironment(k_r=0.3)``, eps = 0.01, screening c = 1, a
unit point source at (8, 0) and the query point (-8, 0), on the far side of both obstacles. Each
case is one value-and-gradient estimate (the engine computes both in one run) with N walks, for the
engine on 1 thread and on all threads, and for ``numpy_reference.numpy_estimate`` in the same run.
Then the RR-path row (``wosmanip.bench.rr_path``): the paper's RR path planned with the grid
search of the IK points and with the scan of every point, side by side.

Timing: ``time.perf_counter`` around the whole call, after a warm-up call of each implementation
(the numba code is compiled or loaded from its disk cache then). Small cases are repeated and the
best (minimum) time is kept, the usual choice on a shared machine where noise only adds time.

Nothing here prints: ``run_benchmark`` returns a ``BenchResult`` and ``format_report`` a string; the
CLI (``wosmanip bench engine``) does the printing and writes the JSON.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import platform
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numba
import numpy as np
import scipy

from ..domains.analytic import PlanarEnvironment
from ..errors import InvalidInputError, WosmanipWarning
from ..goals import PointSource
from ..walk.engine import estimate
from ..walk.settings import WalkSettings
from .numpy_reference import numpy_estimate
from .rr_path import RRPathResult, run_rr_path

__all__ = [
    "DEFAULT_WALKS",
    "QUICK_WALKS",
    "BenchConfig",
    "BenchResult",
    "Row",
    "Skipped",
    "Target",
    "all_threads",
    "format_report",
    "n_cases",
    "run_benchmark",
]

DEFAULT_WALKS = (10**3, 10**4, 10**5, 10**6)
QUICK_WALKS = (10**3, 5 * 10**3)

# The problem.
K_R = 0.3
EPS = 0.01
SCREENING = 1.0
SOURCE = (8.0, 0.0)
QUERY = (-8.0, 0.0)
MAX_STEPS = 10_000

# Targets.
TARGET_SPEEDUP = 3.0  # engine on all threads vs numpy, same run
TARGET_WALKS_PER_S = 3.0e6  # i.e. a 10^5-walk gradient in about 33 ms
TARGET_WALKS_AT = 10**5

_WARMUP_WALKS = 1_000

#: progress(index, total, label): called before each case; index counts from 0.
ProgressFn = Callable[[int, int, str], None]


@dataclass(frozen=True)
class BenchConfig:
    """What to run.

    Attributes:
        walks: walk counts N, each ≥ 1.
        repeats: timed runs per case, best kept; None picks 5 for N ≤ 10^4, 3 for N ≤ 10^5 and 1
            above.
        numpy_limit_s: skip a numpy case whose time, extrapolated linearly from the largest numpy
            case already run, exceeds this, [s].
        seed: seed of both implementations.
        rr_path_walks: walks per estimate of the RR-path row (``wosmanip.bench.rr_path``: the
            paper's RR path with the grid search and the scan of the IK points); None skips it.
    """

    walks: tuple[int, ...] = DEFAULT_WALKS
    repeats: int | None = None
    numpy_limit_s: float = 60.0
    seed: int = 0
    rr_path_walks: int | None = 10**5

    def __post_init__(self) -> None:
        if not self.walks:
            raise InvalidInputError(
                "walks must list at least one walk count", name="walks", value=self.walks
            )
        for n in self.walks:
            if isinstance(n, bool) or int(n) != n or n < 1:
                raise InvalidInputError(
                    f"walk counts must be integers >= 1, got {n!r}", name="walks", value=n
                )
        if self.repeats is not None and (int(self.repeats) != self.repeats or self.repeats < 1):
            raise InvalidInputError(
                f"repeats must be an integer >= 1, got {self.repeats!r}",
                name="repeats",
                value=self.repeats,
            )
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise InvalidInputError(
                f"seed must be an integer >= 0, got {self.seed!r}", name="seed", value=self.seed
            )
        if not self.numpy_limit_s > 0:
            raise InvalidInputError(
                f"numpy_limit_s must be > 0, got {self.numpy_limit_s!r}",
                name="numpy_limit_s",
                value=self.numpy_limit_s,
            )
        object.__setattr__(self, "walks", tuple(sorted({int(n) for n in self.walks})))
        if self.rr_path_walks is not None and (
            isinstance(self.rr_path_walks, bool) or int(self.rr_path_walks) != self.rr_path_walks
            or self.rr_path_walks < 1
        ):  # fmt: skip
            raise InvalidInputError(
                f"rr_path_walks must be an integer >= 1 or None, got {self.rr_path_walks!r}",
                name="rr_path_walks",
                value=self.rr_path_walks,
            )

    def repeats_for(self, n_walks: int) -> int:
        """Timed runs of a case with ``n_walks`` walks."""
        if self.repeats is not None:
            return int(self.repeats)
        return 5 if n_walks <= 10**4 else 3 if n_walks <= 10**5 else 1


@dataclass(frozen=True)
class Row:
    """One timed case.

    Attributes:
        implementation: "engine" or "numpy".
        threads: worker threads.
        n_walks: walks N.
        seconds: best wall time of ``repeats`` runs, [s].
        repeats: timed runs.
        total_steps: sphere steps of all walks (of one run).
        value, value_se: estimate of u(query) and its standard error.
        gradient, gradient_se: estimate of ∇u(query) and its standard errors, length 2 each.
        speedup_vs_numpy: numpy seconds / these seconds at the same N; None without a numpy case.
    """

    implementation: str
    threads: int
    n_walks: int
    seconds: float
    repeats: int
    total_steps: int
    value: float
    value_se: float
    gradient: tuple[float, ...]
    gradient_se: tuple[float, ...]
    speedup_vs_numpy: float | None = None

    @property
    def walks_per_s(self) -> float:
        return self.n_walks / self.seconds

    @property
    def steps_per_s(self) -> float:
        return self.total_steps / self.seconds

    def to_json(self) -> dict:
        return {
            "implementation": self.implementation,
            "threads": self.threads,
            "n_walks": self.n_walks,
            "seconds": self.seconds,
            "walks_per_s": self.walks_per_s,
            "steps_per_s": self.steps_per_s,
            "repeats": self.repeats,
            "total_steps": self.total_steps,
            "mean_steps": self.total_steps / self.n_walks,
            "speedup_vs_numpy": self.speedup_vs_numpy,
            "value": self.value,
            "value_se": self.value_se,
            "gradient": list(self.gradient),
            "gradient_se": list(self.gradient_se),
        }


@dataclass(frozen=True)
class Skipped:
    """A case that was not run.

    Attributes:
        implementation: "numpy".
        threads: threads it would have used.
        n_walks: walks N.
        estimated_seconds: extrapolated run time, [s].
        reason: why it was skipped.
    """

    implementation: str
    threads: int
    n_walks: int
    estimated_seconds: float
    reason: str

    def to_json(self) -> dict:
        return {
            "implementation": self.implementation,
            "threads": self.threads,
            "n_walks": self.n_walks,
            "estimated_seconds": self.estimated_seconds,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class Target:
    """A performance target and whether this run met it.

    Attributes:
        name: short identifier.
        description: the target in words.
        measured: the measured number, None if it could not be measured.
        threshold: the number to reach.
        met: True/False, None if not measured.
        note: where it was measured.
    """

    name: str
    description: str
    measured: float | None
    threshold: float
    met: bool | None
    note: str

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "measured": self.measured,
            "threshold": self.threshold,
            "met": self.met,
            "note": self.note,
        }


@dataclass(frozen=True)
class BenchResult:
    """Everything one benchmark run measured.

    Attributes:
        problem: the benchmark problem, JSON-ready.
        machine: CPU count, thread count, versions, load average, JSON-ready.
        rows: timed cases in run order.
        skipped: cases not run.
        targets: the performance targets.
        wall_seconds: wall time of the whole run, warm-up included, [s].
        rr_path: the RR-path row, None when it was skipped.
    """

    problem: dict
    machine: dict
    rows: list[Row]
    skipped: list[Skipped]
    targets: list[Target]
    wall_seconds: float
    rr_path: RRPathResult | None = None
    timing: str = field(
        default="best (minimum) of `repeats` runs with time.perf_counter, after "
        "one warm-up call per implementation"
    )

    def to_json(self) -> dict:
        """The JSON document: ``{"rows": [...], ...}`` with non-finite floats as null."""
        doc = {
            "rows": [r.to_json() for r in self.rows],
            "skipped": [s.to_json() for s in self.skipped],
            "targets": [t.to_json() for t in self.targets],
            "problem": self.problem,
            "machine": self.machine,
            "timing": self.timing,
            "wall_seconds": self.wall_seconds,
            "rr_path": None if self.rr_path is None else self.rr_path.to_json(),
        }
        return _finite(doc)


def _finite(obj: object) -> object:
    """Replace inf/nan floats by None, recursively (strict JSON has neither)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def all_threads() -> int:
    """Threads of the "all threads" cases: os.cpu_count(), capped by numba's thread pool."""
    return max(1, min(os.cpu_count() or 1, numba.config.NUMBA_NUM_THREADS))


@contextlib.contextmanager
def _numba_threads(n: int) -> Iterator[None]:
    old = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(old)


@dataclass(frozen=True)
class _Problem:
    env: PlanarEnvironment
    source: PointSource
    x0: np.ndarray


def _make_problem() -> _Problem:
    return _Problem(PlanarEnvironment(k_r=K_R), PointSource(SOURCE), np.array(QUERY))


def _run_engine(prob: _Problem, n_walks: int, threads: int, seed: int) -> tuple:
    settings = WalkSettings(
        n_walks=n_walks,
        eps=EPS,
        max_steps=MAX_STEPS,
        screening=SCREENING,
        seed=seed,
        n_threads=threads,
    )
    with warnings.catch_warnings():
        # The far query is a rare-event estimate: small N trips the heavy-tail warning.
        warnings.simplefilter("ignore", WosmanipWarning)
        est = estimate(prob.env, prob.x0, prob.source, settings)
    return (est.value, est.value_se, est.gradient, est.gradient_se, est.stats.total_steps)


def _run_numpy(prob: _Problem, n_walks: int, seed: int) -> tuple:
    # Single thread, also for the numba-batched distance call inside ``domain.clearance``.
    with _numba_threads(1):
        est = numpy_estimate(
            prob.env,
            prob.x0,
            prob.source,
            n_walks=n_walks,
            eps=EPS,
            screening=SCREENING,
            max_steps=MAX_STEPS,
            seed=seed,
        )
    return tuple(est)


def _time_case(fn: Callable[[], tuple], repeats: int) -> tuple[float, tuple]:
    best, out = math.inf, ()
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _make_row(impl: str, threads: int, n: int, seconds: float, repeats: int, out: tuple) -> Row:
    value, value_se, grad, grad_se, steps = out
    return Row(
        impl,
        threads,
        n,
        seconds,
        repeats,
        int(steps),
        float(value),
        float(value_se),
        tuple(float(g) for g in grad),
        tuple(float(g) for g in grad_se),
    )


def _machine() -> dict:
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {
        "cpu_count": os.cpu_count(),
        "numba_threads": all_threads(),
        "numba_threading_layer_max": numba.config.NUMBA_NUM_THREADS,
        "load_average_1min": load,
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
    }


def _problem_json() -> dict:
    return {
        "domain": f"PlanarEnvironment(k_r={K_R})",
        "dim": 2,
        "eps": EPS,
        "screening": SCREENING,
        "source": list(SOURCE),
        "query": list(QUERY),
        "max_steps": MAX_STEPS,
        "estimate": "value and gradient in one run",
        "sampling": "uniform",
        "engine_control_variate": True,
    }


def _thread_counts() -> list[int]:
    return sorted({1, all_threads()})


def n_cases(config: BenchConfig) -> int:
    """Number of cases ``run_benchmark`` goes through (skipped ones included)."""
    return len(config.walks) * (len(_thread_counts()) + 1) + (config.rr_path_walks is not None)


def run_benchmark(
    config: BenchConfig | None = None, progress: ProgressFn | None = None
) -> BenchResult:
    """Run the benchmark.

    Args:
        config: what to run; defaults to ``BenchConfig()`` (N = 10^3 … 10^6).
        progress: called as ``progress(index, total, label)`` before each case.

    Returns:
        The timed rows, the skipped cases and the targets.
    """
    config = BenchConfig() if config is None else config
    t_start = time.perf_counter()
    machine = _machine()
    threads = _thread_counts()
    total = n_cases(config)
    prob = _make_problem()

    # Warm-up: compile (or load the numba disk cache) and touch every code path once.
    for th in threads:
        _run_engine(prob, _WARMUP_WALKS, th, config.seed)
    _run_numpy(prob, _WARMUP_WALKS, config.seed)

    rows: list[Row] = []
    skipped: list[Skipped] = []
    last_numpy: Row | None = None
    index = 0
    for n in config.walks:
        reps = config.repeats_for(n)
        for th in threads:
            if progress is not None:
                progress(index, total, f"engine, {th} thread{'s' if th > 1 else ''}, N={n:,}")
            index += 1
            secs, out = _time_case(lambda n=n, th=th: _run_engine(prob, n, th, config.seed), reps)
            rows.append(_make_row("engine", th, n, secs, reps, out))
        if progress is not None:
            progress(index, total, f"numpy, 1 thread, N={n:,}")
        index += 1
        if last_numpy is not None:
            guess = last_numpy.seconds * n / last_numpy.n_walks
            if guess > config.numpy_limit_s:
                reason = (
                    f"estimated {guess:.3g} s (from the {last_numpy.n_walks}-walk run) > "
                    f"{config.numpy_limit_s:g} s"
                )
                skipped.append(Skipped("numpy", 1, n, guess, reason))
                continue
        secs, out = _time_case(lambda n=n: _run_numpy(prob, n, config.seed), reps)
        last_numpy = _make_row("numpy", 1, n, secs, reps, out)
        rows.append(last_numpy)

    rr_path = None
    if config.rr_path_walks is not None:
        if progress is not None:
            progress(index, total, f"RR path, {config.rr_path_walks:,} walks, grid and scan")
        rr_path = run_rr_path(config.rr_path_walks, repeats=1 if config.repeats == 1 else 2,
                              seed=config.seed)  # fmt: skip

    rows = _with_speedups(rows)
    return BenchResult(
        problem=_problem_json(),
        machine=machine,
        rows=rows,
        skipped=skipped,
        targets=_targets(rows, all_threads()),
        wall_seconds=time.perf_counter() - t_start,
        rr_path=rr_path,
    )


def _with_speedups(rows: list[Row]) -> list[Row]:
    numpy_secs = {r.n_walks: r.seconds for r in rows if r.implementation == "numpy"}
    out = []
    for r in rows:
        ref = numpy_secs.get(r.n_walks)
        speedup = ref / r.seconds if ref is not None else None
        out.append(dataclasses.replace(r, speedup_vs_numpy=speedup))
    return out


def _targets(rows: list[Row], n_all: int) -> list[Target]:
    engine_all = {r.n_walks: r for r in rows if r.implementation == "engine" and r.threads == n_all}
    numpy_ns = {r.n_walks for r in rows if r.implementation == "numpy"}

    common = sorted(numpy_ns & engine_all.keys())
    if common:
        row = engine_all[common[-1]]
        speed = Target(
            name="speedup_vs_numpy",
            description=f"engine on {n_all} threads >= {TARGET_SPEEDUP:g}x numpy in the same run",
            measured=row.speedup_vs_numpy,
            threshold=TARGET_SPEEDUP,
            met=row.speedup_vs_numpy >= TARGET_SPEEDUP,
            note=f"at n_walks={row.n_walks}, the largest N with both",
        )
    else:
        speed = Target(
            "speedup_vs_numpy",
            f"engine >= {TARGET_SPEEDUP:g}x numpy",
            None,
            TARGET_SPEEDUP,
            None,
            "no numpy case ran",
        )

    at = TARGET_WALKS_AT if TARGET_WALKS_AT in engine_all else max(engine_all)
    row = engine_all[at]
    note = f"at n_walks={at}, {row.seconds * 1e3:.1f} ms"
    if at != TARGET_WALKS_AT:
        note += f" (the target refers to n_walks={TARGET_WALKS_AT})"
    budget_ms = TARGET_WALKS_AT / TARGET_WALKS_PER_S * 1e3
    rate = Target(
        name="walks_per_s",
        description=f"engine on {n_all} threads >= {TARGET_WALKS_PER_S:.0e} walks/s (a "
        f"{TARGET_WALKS_AT}-walk gradient in <= {budget_ms:.0f} ms)",
        measured=row.walks_per_s,
        threshold=TARGET_WALKS_PER_S,
        met=row.walks_per_s >= TARGET_WALKS_PER_S,
        note=note,
    )
    return [speed, rate]


def format_report(result: BenchResult) -> str:
    """The human-readable table, skipped cases and targets, as one string (no trailing newline)."""
    p = result.problem
    m = result.machine
    load = m["load_average_1min"]
    lines = [
        f"wosmanip bench engine: {p['domain']}, eps={p['eps']:g}, c={p['screening']:g}, "
        f"source {tuple(p['source'])}, query {tuple(p['query'])}, value+gradient per run",
        f"machine: {m['cpu_count']} CPUs, all threads = {m['numba_threads']} numba threads, "
        f"1-min load {'?' if load is None else f'{load:.2f}'}; "
        "seconds = best of `rep` runs (perf_counter, after warm-up)",
        "",
    ]
    header = (
        f"{'implementation':<14} {'threads':>7} {'n_walks':>9} {'rep':>3} {'seconds':>9} "
        f"{'walks/s':>9} {'steps/s':>9} {'vs numpy':>9}  value ± se"
    )
    lines += [header, "-" * len(header)]
    skipped = {(s.implementation, s.n_walks): s for s in result.skipped}
    for n in sorted({r.n_walks for r in result.rows} | {s.n_walks for s in result.skipped}):
        for r in (r for r in result.rows if r.n_walks == n):
            ratio = "-" if r.speedup_vs_numpy is None else f"{r.speedup_vs_numpy:.2f}x"
            lines.append(
                f"{r.implementation:<14} {r.threads:>7} {r.n_walks:>9} {r.repeats:>3} "
                f"{r.seconds:>9.4f} {r.walks_per_s:>9.3g} {r.steps_per_s:>9.3g} {ratio:>9}  "
                f"{r.value:.3e} ± {r.value_se:.1e}"
            )
        s = skipped.get(("numpy", n))
        if s is not None:
            lines.append(f"{'numpy':<14} {s.threads:>7} {s.n_walks:>9}   skipped: {s.reason}")
    lines.append(
        "(u(-8, 0) is a rare-event estimate, about 1 walk in 2000 reaches the source's "
        "ball: small-N values are noisy)"
    )
    if result.rr_path is not None:
        lines += ["", *result.rr_path.report_lines()]
    lines += ["", "targets:"]
    for t in result.targets:
        status = "not measured" if t.met is None else "MET" if t.met else "NOT MET"
        measured = "-" if t.measured is None else f"{t.measured:.3g}"
        lines.append(f"  [{status}] {t.description}: measured {measured} ({t.note})")
    lines.append(f"wall time {result.wall_seconds:.1f} s (warm-up included)")
    return "\n".join(lines)
