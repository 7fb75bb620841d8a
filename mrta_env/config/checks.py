"""Validation helpers shared by the config sections; every failure is a :class:`ConfigError`
whose message names the key."""

from __future__ import annotations

import math


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


def check(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


def finite(name: str, value: float) -> None:
    check(
        isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value),
        f"{name} must be a finite number, got {value!r}",
    )


def positive(name: str, value: float) -> None:
    finite(name, value)
    check(value > 0, f"{name} must be > 0, got {value!r}")


def non_negative(name: str, value: float) -> None:
    finite(name, value)
    check(value >= 0, f"{name} must be >= 0, got {value!r}")


def probability(name: str, value: float) -> None:
    finite(name, value)
    check(0.0 <= value < 1.0, f"{name} must lie in [0, 1), got {value!r}")
