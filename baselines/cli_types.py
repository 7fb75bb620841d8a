"""Argument types of the ``mrta`` command line: each raises ``ArgumentTypeError`` saying what
was expected, so that argparse prints one line naming the argument (``argument --seed:
expected ...``) and exits with status 2 before anything runs.

Paths to write are probed, not guessed: the nearest existing folder above the path must take
a new entry (a temporary folder is made there and removed), so that a read-only mount, a
pseudo-filesystem such as ``/proc`` or a path under a file is refused at once, also for root
(whom permission bits do not stop).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

SEED_MAX = 2**32 - 1  # numpy's legacy seeding (SB3's set_random_seed) takes no more


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in [0, 2**32 - 1]."""
    value = non_negative_int(text)
    if value > SEED_MAX:
        raise argparse.ArgumentTypeError(f"expected a seed in [0, {SEED_MAX}], got {value}")
    return value


def int_at_most(limit: int, zero: bool = False) -> Callable[[str], int]:
    """A positive integer no larger than ``limit`` (with ``zero``, 0 too)."""
    def convert(text: str) -> int:
        value = non_negative_int(text) if zero else positive_int(text)
        if value > limit:
            kind = "an integer from 0" if zero else "a positive integer"
            raise argparse.ArgumentTypeError(f"expected {kind} up to {limit}, got {value}")
        return value
    convert.__name__ = "non_negative_int" if zero else "positive_int"
    return convert


def _number(text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def positive_float(text: str) -> float:
    """A number > 0."""
    value = _number(text, "a positive number")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def finite_positive_float(text: str) -> float:
    """A finite number > 0 (not ``nan`` or ``inf``)."""
    value = positive_float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {text!r}")
    return value


def finite_non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    value = _number(text, "a finite number >= 0")
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def unit_fraction(text: str) -> float:
    """A number in (0, 1] (a discount factor, for example)."""
    value = _number(text, "a number in (0, 1]")
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}")
    return value


def _writable_parent(text: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder that takes a new entry."""
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} lies under {str(probe)!r}, which is a file")
    try:
        made = tempfile.mkdtemp(prefix=".mrta-probe-", dir=probe)
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{text!r}: folder {str(probe)!r} is not writable ({exc.strerror or exc})"
        ) from None
    with contextlib.suppress(OSError):
        os.rmdir(made)


def output_folder(text: str) -> str:
    """A folder to write into: an existing folder this user can write in, or a path whose
    nearest existing ancestor is one (nothing is created here)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a folder path, got an empty string")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a file, expected a folder")
    _writable_parent(text, path)
    return text


def output_file(text: str) -> str:
    """A file to write (or to update in place): not a folder, in a folder that can be written
    or created."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file path, got an empty string")
    path = Path(text)
    if path.is_dir() or text.endswith(("/", os.sep)):
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, expected a file")
    _writable_parent(text, path.parent if str(path.parent) else Path("."))
    return text


VIDEO_SUFFIXES = (".gif", ".mp4")  # as mrta_env.render.video.SUFFIXES


def video_file(text: str) -> str:
    """A ``.gif`` or ``.mp4`` file to write, in a folder this user can write in."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, expected a .gif or .mp4 file")
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise argparse.ArgumentTypeError(f"expected a .gif or .mp4 file, got {text!r}")
    _writable_parent(text, path.parent if str(path.parent) else Path("."))
    return text


def optional_video_file(text: str) -> str:
    """:func:`video_file`, or the empty string for no video."""
    return text if text == "" else video_file(text)


def existing_file(text: str) -> str:
    """The path of an existing file."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"expected an existing file, got {text!r}")
    return text


def task_file(text: str) -> str:
    """A task file: the path of an existing file, or the name of a shipped world
    (``t12_w00``, with or without ``.csv``: :func:`mrta_env.worlds.path`), whatever the
    current folder. A file of that name in the current folder wins over the shipped world."""
    if Path(text).is_file():
        return text
    from mrta_env import worlds

    name = Path(text)
    if name.name == text and worlds.parse_world_name(
            text if text.endswith(".csv") else f"{text}.csv") is not None:
        try:
            return str(worlds.path(text))
        except FileNotFoundError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    names = worlds.names()
    raise argparse.ArgumentTypeError(f"expected an existing file or the name of a shipped "
                                     f"world ({names[0]} .. {names[-1]}), got {text!r}")


def existing_folder(text: str) -> str:
    """The path of an existing folder (not the empty string, which would mean the current
    folder)."""
    if not text.strip() or not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"expected an existing folder, got {text!r}")
    return text


def config_value(key: str, convert: Callable[[str], Any] = finite_positive_float,
                 **context: Any) -> Callable[[str], Any]:
    """A value for the env config key ``key``, converted by ``convert`` and then checked by
    the config itself (:func:`mrta_env.make_config` of a one-task world with ``context``), so
    that a value the config refuses (a period below its bound, say) is refused here, naming
    the flag."""
    def check(text: str) -> Any:
        value = convert(text)
        import mrta_env

        try:
            mrta_env.make_config(num_robots=1, tasks=[{"x": 0.0, "y": 0.0, "inspections": 1}],
                                 **context, **{key: value})
        except mrta_env.ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return value
    check.__name__ = convert.__name__
    return check


def name_flag(message: str, flags: dict[str, str]) -> str:
    """``message`` (of a :class:`mrta_env.ConfigError`, which names config keys) led by the
    command-line flag of the first key of ``flags`` (key -> flag) it names, so that the error
    line says which argument to change; unchanged when it names none."""
    found = [(message.find(key), flag) for key, flag in flags.items() if key in message]
    return f"{min(found)[1]}: {message}" if found else message
