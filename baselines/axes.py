"""The grid's scenario axes: motion model, coordination mode, radio loss, latency and range,
and robot failures.

Each axis is a list of values in a :class:`baselines.grid.GridSpec`; the grid runs their
cartesian product with allocators, team sizes, task tiers and worlds. One combination is a
:class:`Setting`: it goes into the env config of each run (:meth:`Setting.env`), into the run
key (:meth:`Setting.key_suffix`) and into the row (:meth:`Setting.columns`).

The defaults (``physics``, ``ideal``, loss 0, latency 0, unlimited range, no failures) add
nothing to a run's env overrides or key, so the keys of grids that do not use the axes are
those they had before the axes existed.

Failures: with ``failures = k``, robots 1 .. k (``corobot_1`` .. ``corobot_k``; robot 0
stays, as it is the distributed mode's master at start-up) fail at ``failure_time`` (s,
default 30) through ``faults.schedule``: a failed robot stops where it is and sends nothing.
Three names, three things: the axis ``failures`` (robots scheduled to fail, a column of the
rows too), the row's ``robots_failed`` (robots that did fail before the episode ended, of any
cause) and the metrics' ``failure_events`` (each failure: robot, time s, reason).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

DEFAULT_FAILURE_TIME = 30.0  # s
AXES = ("motion", "coordination", "radio_loss", "radio_latency", "radio_range", "failures")
# the value of each axis that leaves a run as it was before the axes existed
DEFAULTS: dict[str, Any] = {"motion": "physics", "coordination": "ideal", "radio_loss": 0.0,
                            "radio_latency": 0.0, "radio_range": None, "failures": 0}
# env overrides that the axes set, so a grid's ``env`` may not set them itself
AXIS_ENV_KEYS = {"motion": "motion", "coordination": "coordination",
                 "radio.loss": "radio_loss", "radio.latency": "radio_latency",
                 "radio.range": "radio_range", "faults.schedule": "failures"}
_SHORT = {"kinematic": "kin", "physics": "phys", "distributed": "dist", "ideal": "ideal"}


class AxisError(ValueError):
    """A bad value of axis ``field`` (the grid field, e.g. ``radio_loss``); ``detail`` says
    what was expected. The command line names the flag (``--radio-loss``) instead."""

    def __init__(self, field: str, detail: str) -> None:
        super().__init__(f"{field}: {detail}")
        self.field = field
        self.detail = detail

    @property
    def flag(self) -> str:
        """The command-line flag of the field: ``--radio-loss``."""
        return "--" + self.field.replace("_", "-")


def _number(text: str) -> str:
    """A float as it appears in a key: ``0.2``, ``30``, ``1e-05`` (exact, file-name safe)."""
    out = repr(float(text))
    return out[:-2] if out.endswith(".0") else out


@dataclass(frozen=True)
class Setting:
    """One combination of the axes; units: ``radio_latency`` s, ``radio_range`` m (None:
    unlimited), ``failure_time`` s."""

    motion: str = "physics"
    coordination: str = "ideal"
    radio_loss: float = 0.0
    radio_latency: float = 0.0
    radio_range: float | None = None
    failures: int = 0
    failure_time: float = DEFAULT_FAILURE_TIME

    def failing(self) -> tuple[int, ...]:
        """Indices of the robots that fail: 1 .. ``failures``."""
        return tuple(range(1, self.failures + 1))

    def key_suffix(self) -> str:
        """The axes' part of a run key: empty at the defaults, else ``-kin``, ``-dist``,
        ``-loss0.2``, ``-lat0.5``, ``-range8``, ``-fail2at30`` for each axis off its
        default."""
        parts = []
        for axis in ("motion", "coordination"):
            if getattr(self, axis) != DEFAULTS[axis]:
                parts.append(_SHORT.get(getattr(self, axis), getattr(self, axis)))
        if self.radio_loss != 0:
            parts.append(f"loss{_number(self.radio_loss)}")
        if self.radio_latency != 0:
            parts.append(f"lat{_number(self.radio_latency)}")
        if self.radio_range is not None:
            parts.append(f"range{_number(self.radio_range)}")
        if self.failures:
            parts.append(f"fail{self.failures}at{_number(self.failure_time)}")
        return "".join(f"-{p}" for p in parts)

    def env(self, base: Mapping[str, Any]) -> dict[str, Any]:
        """The env overrides of a run: ``base`` (the grid's ``env``) with the axes off their
        defaults merged in (``radio`` and ``faults`` sections merged key by key)."""
        out = dict(base)
        if self.motion != DEFAULTS["motion"]:
            out["motion"] = self.motion
        if self.coordination != DEFAULTS["coordination"]:
            out["coordination"] = self.coordination
        radio = {k: v for k, v in (("loss", self.radio_loss), ("latency", self.radio_latency),
                                   ("range", self.radio_range)) if v != DEFAULTS[f"radio_{k}"]}
        if radio:
            out["radio"] = {**dict(base.get("radio", {})), **radio}
        if self.failures:
            schedule = tuple((float(self.failure_time), i) for i in self.failing())
            out["faults"] = {**dict(base.get("faults", {})), "schedule": schedule}
        return out

    def columns(self) -> dict[str, Any]:
        """The row columns: the axes, ``radio_range`` inf for unlimited, ``failure_time``
        inf when no robot fails (never; not NaN, so that equal rows compare equal)."""
        return {"motion": self.motion, "coordination": self.coordination,
                "radio_loss": float(self.radio_loss), "radio_latency": float(self.radio_latency),
                "radio_range": math.inf if self.radio_range is None else float(self.radio_range),
                "failures": int(self.failures),
                "failure_time": float(self.failure_time) if self.failures else math.inf}


def _list(field: str, values: Any) -> list[Any]:
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        values = [values]
    values = list(values)
    if not values:
        raise AxisError(field, "needs at least one value")
    return values


def _distinct(field: str, values: Sequence[Any]) -> tuple[Any, ...]:
    twice = sorted({str(v) for v in values if list(values).count(v) > 1})
    if twice:
        raise AxisError(field, f"values listed twice: {', '.join(twice)}")
    return tuple(values)


def _real(field: str, value: Any) -> float:
    if isinstance(value, bool):
        raise AxisError(field, f"expected a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise AxisError(field, f"expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise AxisError(field, f"expected a finite number, got {value!r}")
    return number


def check_choices(field: str, values: Any, allowed: Sequence[str]) -> tuple[str, ...]:
    """Names from ``allowed`` (``motion``, ``coordination``)."""
    out = []
    for v in _list(field, values):
        if v not in allowed:
            raise AxisError(field, f"expected {' or '.join(allowed)} (or a comma list of "
                            f"them), got {v!r}")
        out.append(str(v))
    return _distinct(field, out)


def check_loss(values: Any) -> tuple[float, ...]:
    """Loss probabilities in [0, 1)."""
    out = [_real("radio_loss", v) for v in _list("radio_loss", values)]
    for v in out:
        if not 0 <= v < 1:
            raise AxisError("radio_loss", f"a loss probability must be in [0, 1), got {v:g}")
    return _distinct("radio_loss", out)


def check_latency(values: Any) -> tuple[float, ...]:
    """Latencies (s) >= 0."""
    out = [_real("radio_latency", v) for v in _list("radio_latency", values)]
    for v in out:
        if v < 0:
            raise AxisError("radio_latency", f"a latency must be >= 0 s, got {v:g}")
    return _distinct("radio_latency", out)


def check_range(values: Any) -> tuple[float | None, ...]:
    """Ranges (m) > 0, None for unlimited."""
    out: list[float | None] = []
    for v in _list("radio_range", values):
        if v is None:
            out.append(None)
            continue
        number = _real("radio_range", v)
        if number <= 0:
            raise AxisError("radio_range", f"a range must be > 0 m (or unlimited), got "
                            f"{number:g}")
        out.append(number)
    return _distinct("radio_range", out)


def check_failures(values: Any, robots: Sequence[int]) -> tuple[int, ...]:
    """Counts of failing robots, each >= 0 and below the smallest team of ``robots`` (not
    checked against teams when ``robots`` is empty)."""
    out = []
    for v in _list("failures", values):
        if isinstance(v, bool) or not float(_real("failures", v)).is_integer():
            raise AxisError("failures", f"expected a whole number of robots, got {v!r}")
        out.append(int(float(v)))
    for v in out:
        if v < 0:
            raise AxisError("failures", f"a number of failing robots must be >= 0, got {v}")
    fewest = min(robots) if robots else None
    for v in out:
        if fewest is not None and v >= fewest:
            raise AxisError("failures", f"{v} failing robots leave none of the smallest team "
                            f"({fewest} robots) to finish the work; the count must be below "
                            "every team size")
    return _distinct("failures", out)


def check_failure_time(value: Any) -> float:
    """The failure time (s), finite and >= 0."""
    number = _real("failure_time", value)
    if number < 0:
        raise AxisError("failure_time", f"expected a time >= 0 s, got {number:g}")
    return number


def settings(motion: Sequence[str], coordination: Sequence[str], radio_loss: Sequence[float],
             radio_latency: Sequence[float], radio_range: Sequence[float | None],
             failures: Sequence[int], failure_time: float) -> list[Setting]:
    """The cartesian product of the axes, in the order given (motion outermost)."""
    return [Setting(mo, co, lo, la, ra, fa, failure_time)
            for mo in motion for co in coordination for fa in failures
            for lo in radio_loss for la in radio_latency for ra in radio_range]


def env_conflicts(env: Mapping[str, Any]) -> list[str]:
    """The env overrides that an axis sets (``motion``, ``radio.loss``, ...), which a grid's
    ``env`` may not set itself."""
    found = []
    for dotted in AXIS_ENV_KEYS:
        head, _, tail = dotted.partition(".")
        if head in env and (not tail or (isinstance(env[head], Mapping) and tail in env[head])):
            found.append(dotted)
    return found


def has_protocol(name: str) -> bool:
    """Whether allocator ``name``'s plug-in declares a distributed protocol (its spec's
    robot factory); a name that cannot be read passes (its runs become error rows)."""
    from policies import spec

    try:
        return spec(name).distributed
    except ValueError:
        return True
