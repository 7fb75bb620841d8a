"""The scenario-axis values of ``mrta evaluate`` as argparse types: comma-separated lists
of motion models, coordination modes, radio loss probabilities, latencies (s) and ranges
(m), failing-robot counts, and the failure time (s), each checked by :mod:`baselines.axes`
(an :class:`~baselines.axes.AxisError`'s detail becomes argparse's message)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from mrta_env.config import COORDINATION_MODES, motion_names

from . import axes as ax
from .axes import AxisError

__all__ = ["coordination_list", "failure_time", "failures_list", "latency_list", "loss_list",
           "motion_list", "range_list"]


def _items(text: str) -> list[str]:
    items = [v.strip() for v in text.split(",")]
    if not text.strip() or any(not v for v in items):
        raise ValueError(f"expected a comma-separated list, got {text!r}")
    return items


def _numbers(text: str, example: str, unlimited: bool = False) -> list[float | None]:
    out: list[float | None] = []
    for item in _items(text):
        if unlimited and item.lower() in ("inf", "unlimited", "none"):
            out.append(None)
            continue
        try:
            out.append(float(item))
        except ValueError:
            raise ValueError(f"expected comma-separated numbers such as {example}, got "
                             f"{text!r}") from None
    return out


def _axis(check: Callable[[Any], Any]) -> Callable[[Callable[[str], Any]], Any]:
    """An argparse type: ``read`` the text, then ``check`` the values (the AxisError's
    detail as the message)."""
    def wrap(read: Callable[[str], Any]) -> Callable[[str], Any]:
        def convert(text: str) -> Any:
            try:
                return check(read(text))
            except AxisError as exc:
                raise argparse.ArgumentTypeError(exc.detail) from None
            except ValueError as exc:
                raise argparse.ArgumentTypeError(str(exc)) from None
        convert.__name__ = read.__name__
        return convert
    return wrap


@_axis(lambda v: ax.check_choices("motion", v, motion_names()))
def motion_list(text: str) -> list[str]:
    """``physics,kinematic``."""
    return _items(text)


@_axis(lambda v: ax.check_choices("coordination", v, COORDINATION_MODES))
def coordination_list(text: str) -> list[str]:
    """``ideal,distributed``."""
    return _items(text)


@_axis(ax.check_loss)
def loss_list(text: str) -> list[float | None]:
    """``0,0.1,0.2``: loss probabilities in [0, 1)."""
    return _numbers(text, "0,0.1,0.2")


@_axis(ax.check_latency)
def latency_list(text: str) -> list[float | None]:
    """``0,0.5``: latencies in s, >= 0."""
    return _numbers(text, "0,0.5")


@_axis(ax.check_range)
def range_list(text: str) -> list[float | None]:
    """``8,inf``: ranges in m, > 0; ``inf`` (or ``unlimited``) for no limit."""
    return _numbers(text, "8,16,inf", unlimited=True)


def _whole(values: list[float | None]) -> list[int]:
    out = []
    for v in values:
        if v is None or not float(v).is_integer():
            raise AxisError("failures", f"expected whole numbers of robots such as 0,1, got "
                            f"{v}")
        if v < 0:
            raise AxisError("failures", f"a number of failing robots must be >= 0, got "
                            f"{int(v)}")
        out.append(int(v))
    return out


@_axis(lambda v: ax.check_failures(_whole(v), ()))
def failures_list(text: str) -> list[float | None]:
    """``0,1``: numbers of robots that fail (checked against the team sizes later)."""
    return _numbers(text, "0,1")


@_axis(ax.check_failure_time)
def failure_time(text: str) -> float:
    """A time in s, >= 0."""
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"expected a time in s such as 30, got {text!r}") from None
