"""What every ``wosmanip`` subcommand shares: the exit codes, the usage error and the
parser, the command table's entries, the number parsers, the error flags and the output-file
checks."""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InvalidInputError, WosmanipError

PROG = "wosmanip"
EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_TERMINATED = 128 + 15  # SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would raise KeyboardInterrupt, so that every path that
    handles Ctrl-C (a partial path written, walks stopped) handles it too."""


#: Set by the SIGTERM handler ``main`` installs: the run ends with ``EXIT_TERMINATED``.
signals = {"terminated": False}


class UsageError(Exception):
    """Bad command-line input; ``main`` reports it in one line and returns 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises ``UsageError`` instead of printing usage and exiting."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{message} (see '{self.prog} --help')")


@dataclass(frozen=True)
class Command:
    """A subcommand.

    Attributes:
        help: one-line summary shown in the parent's ``--help``.
        add_arguments: adds the subcommand's options to its parser.
        run: runs it on the parsed arguments; returns the exit code.
        description: longer text for the subcommand's own ``--help``.
    """

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    description: str = ""


@dataclass(frozen=True)
class Group:
    """A command with subcommands (``bench engine``, later ``bench plan``)."""

    help: str
    commands: dict[str, Command | Group] = field(default_factory=dict)


# --------------------------------------------------------------------------- bench engine
def walk_count(text: str) -> int:
    """argparse type: a walk count written as 1000, 1e5 or 10**5, at most ``MAX_WALKS``."""
    from ..walk.settings import MAX_WALKS

    try:
        value = parse_number(text)
    except (ValueError, OverflowError):
        raise argparse.ArgumentTypeError(f"not a walk count: {text!r}") from None
    if not value.is_integer() or value < 1:
        raise argparse.ArgumentTypeError(f"a walk count must be an integer >= 1, got {text!r}")
    if value > MAX_WALKS:
        raise argparse.ArgumentTypeError(
            f"{text} walks is more than the limit of {MAX_WALKS:.0e} walks per estimate (the "
            "engine runs walks in constant memory, so only time bounds them: that many take "
            "hours)"
        )
    return int(value)


def parse_number(text: str) -> float:
    """Parse "1000", "1e5" or "10**5" / "10^5" as a number (no eval)."""
    for op in ("**", "^"):
        if op in text:
            base, _, exp = text.partition(op)
            return float(base) ** float(exp)
    return float(text)


def positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not value > 0:  # also refuses NaN
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0, got {text!r}")
    return value


def joint_value(text: str) -> float:
    """argparse type: a joint value [rad]; NaN and infinities are named as such."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a joint value: {text!r}") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError(f"{text!r} is NaN, not a joint value")
    if math.isinf(value):
        raise argparse.ArgumentTypeError(f"{text!r} is infinite, not a joint value")
    return value


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return str(obj)


#: Settings fields -> the ``wosmanip plan`` flag that sets them, for error messages.
_PLAN_FLAGS = {
    "n_walks": "--walks",
    "eps": "--eps",
    "screening": "--screening",
    "seed": "--seed",
    "n_threads": "--threads",
    "backend": "--backend",
    "strategy": "--strategy",
    "step_max": "--step-max",
    "step_fraction": "--step-fraction",
    "max_steps": "--max-steps",
    "time_budget": "--time-budget",
    "goal_radius": "--goal-radius",
    "goal_model": "--goal-model",
    "distance": "--distance",
    # the IK of --goal-pose, the timing (plan --timing and time), verify
    "n_seeds": "--ik-seeds",
    "velocity_limits": "--velocity-limits",
    "acceleration_limits": "--acceleration-limits",
    "velocity_scale": "--velocity-scale",
    "acceleration_scale": "--acceleration-scale",
    "dt": "--dt",
    "corner_tolerance": "--corner-tolerance",
    "resolution": "--resolution",
    "cluster": "--cluster",
}

#: PlannerSettings fields that ``wosmanip plan`` sets with a flag of their own (not ``--set``).


def flag_error(exc: WosmanipError, overrides: Sequence[str] = ()) -> WosmanipError | UsageError:
    """The error with the settings field it names replaced by its command-line flag."""
    import re

    name = getattr(exc, "name", None)
    text = str(exc)
    if not isinstance(exc, InvalidInputError) or name is None or not text.startswith(name):
        return exc
    given = {item.partition("=")[0].strip() for item in overrides}
    flag = f"--set {name}" if name in given else _PLAN_FLAGS.get(name)
    if flag is None:
        return exc
    rest = text[len(name) :]
    item = re.match(r"\[(\d+)\]", rest)  # velocity_limits[0] = ... -> value 1 of the flag
    if item:
        rest = f" value {int(item.group(1)) + 1}{rest[item.end() :]}"
    return UsageError(flag + rest)


def cpu_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# --------------------------------------------------------------------------- output files
def check_dir_creatable(folder: Path) -> None:
    """Check, without creating anything, that ``folder`` is or can be made a writable folder.

    Raises:
        UsageError: naming the path and why not.
    """
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"cannot write into {folder}: it is not a folder")
    parent = folder
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"cannot write into {folder}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write into {folder}: permission denied in {parent}")


def check_writable(path: Path) -> None:
    """Check that ``path`` can be written, before a long run, creating nothing (an argument
    error leaves no empty folder behind).

    Raises:
        UsageError: if it cannot.
    """
    if path.is_dir():
        raise UsageError(f"cannot write {path}: it is a folder")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"cannot write {path}: permission denied")
    check_dir_creatable(path.parent)


def write_json(path: Path, doc: dict) -> None:
    """Write ``doc`` as strict JSON (non-finite numbers as null) under a temporary name, then
    rename it into place; raises UsageError if the file cannot be written."""
    from ..planner.result import strict_json, write_atomic

    plain = json.loads(json.dumps(doc, default=_json_default))  # numpy values made plain
    text = json.dumps(strict_json(plain), indent=2, allow_nan=False) + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, text)
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc}") from exc


# --------------------------------------------------------------------------- entry point
def one_line(text: str) -> str:
    return " ".join(str(text).split())
