"""Exceptions and warnings of wosmanip. Every error shares the base class ``WosmanipError``."""

from __future__ import annotations

__all__ = ["InvalidInputError", "TimeBudgetExceeded", "WosmanipError", "WosmanipWarning"]


class WosmanipError(Exception):
    """Base class of every error raised by wosmanip."""


class InvalidInputError(WosmanipError, ValueError):
    """A value given by the caller is out of range, of the wrong shape, or not finite.

    Attributes:
        name: the parameter that was wrong.
        value: the offending value.
    """

    def __init__(self, message: str, *, name: str | None = None, value: object = None) -> None:
        super().__init__(message)
        self.name = name
        self.value = value


class TimeBudgetExceeded(WosmanipError):
    """A deadline passed inside a long computation, which stopped between two batches.

    Attributes:
        partial: what was computed before it stopped (an ``Estimate`` of the walks run so far,
            unbiased with fewer walks), or None.
    """

    def __init__(self, message: str, *, partial: object = None) -> None:
        super().__init__(message)
        self.partial = partial


class WosmanipWarning(UserWarning):
    """An estimate or plan that is likely unreliable (heavy-tailed weights, a risky combination)."""
