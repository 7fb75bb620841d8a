"""Shared fixtures: small worlds and env factories."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

WORLDS = Path(__file__).resolve().parents[1] / "baselines" / "worlds"


@pytest.fixture
def world_file() -> Path:
    """A shipped 6-task world."""
    return WORLDS / "t06_w00.csv"


@pytest.fixture
def three_tasks() -> list[dict]:
    """A small hand-made world: three tasks, 1-2 inspections."""
    return [
        {"x": 0.0, "y": -5.0, "inspections": 2},
        {"x": 4.0, "y": 0.0, "inspections": 1},
        {"x": -4.0, "y": 3.0, "inspections": 2},
    ]
