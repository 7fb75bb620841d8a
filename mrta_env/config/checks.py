"""Validation helpers shared by the config sections; every failure is a :class:`ConfigError`
whose message names the key."""

from __future__ import annotations

import math
import numbers
import os


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


def check(cond: bool, msg: str) -> None:
    """Raise :class:`ConfigError` with ``msg`` unless ``cond``."""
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


# ---------------------------------------------------------------- type coercion
# What a plain config value may be, by annotation: Python numbers and numpy scalars are
# accepted for numbers (numpy ones become Python numbers, so that a config stays
# JSON-serialisable and hashes like one written by hand); os.PathLike is accepted for str.
# Anything else (a bool or a string for a number, a complex number, a container) is a
# ConfigError naming the key.


def _is_bool(value: object) -> bool:
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def as_int(name: str, value: object) -> int:
    """``value`` as a Python int: an int or a numpy integer (not a bool, not a float)."""
    if isinstance(value, numbers.Integral) and not _is_bool(value):
        return int(value)
    raise ConfigError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")


def as_float(name: str, value: object) -> float:
    """``value`` as a Python float: an int, a float or a numpy real scalar (not a bool, a
    string or a complex number)."""
    if isinstance(value, numbers.Real) and not _is_bool(value):
        return float(value)
    raise ConfigError(f"{name} must be a number, got {value!r} ({type(value).__name__})")


def as_str(name: str, value: object) -> str:
    """``value`` as a str: a str or an ``os.PathLike`` (a path)."""
    if isinstance(value, str):
        return value
    if isinstance(value, os.PathLike):
        text = os.fspath(value)
        if isinstance(text, str):
            return text
    raise ConfigError(f"{name} must be a string or a path, got {value!r} "
                      f"({type(value).__name__})")


def as_sequence(name: str, value: object) -> list[object]:
    """``value`` as a list: a list, a tuple or a 1-D numpy array (not a string or a
    mapping)."""
    if isinstance(value, (list, tuple)):
        return list(value)
    if type(value).__name__ == "ndarray" and getattr(value, "ndim", None) == 1:
        return list(value)  # type: ignore[call-overload]
    raise ConfigError(f"{name} must be a list, got {value!r} ({type(value).__name__})")
