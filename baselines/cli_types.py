"""Argument types of the ``mrta`` command line: each raises ``ArgumentTypeError`` saying what
was expected, so that argparse prints one line naming the argument before anything runs."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def positive_float(text: str) -> float:
    """A number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def finite_positive_float(text: str) -> float:
    """A finite number > 0 (not ``nan`` or ``inf``)."""
    value = positive_float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite positive number, got {text!r}")
    return value


def _writable_parent(text: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder this user can write in."""
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} lies under {str(probe)!r}, which is a file")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text!r}: folder {str(probe)!r} is not writable")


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


def existing_file(text: str) -> str:
    """The path of an existing file."""
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"expected an existing file, got {text!r}")
    return text
