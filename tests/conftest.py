"""Shared fixtures: small worlds and env factories."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

import mrta_env  # noqa: E402


@pytest.fixture
def world_file() -> Path:
    """A shipped 6-task world."""
    return mrta_env.worlds.path("t06_w00")


@pytest.fixture
def three_tasks() -> list[dict]:
    """A small hand-made world: three tasks, 1-2 inspections."""
    return [
        {"x": 0.0, "y": -5.0, "inspections": 2},
        {"x": 4.0, "y": 0.0, "inspections": 1},
        {"x": -4.0, "y": 3.0, "inspections": 2},
    ]
