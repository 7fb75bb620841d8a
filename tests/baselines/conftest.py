"""Shared fixtures: one tiny grid (2 allocators x 5 robots x 6 tasks x 2 worlds), run once."""

from __future__ import annotations

import pytest

from baselines.evaluate import Outputs, evaluate
from baselines.grid import GridSpec

TINY = GridSpec(policies=("greedy", "hungarian"), robots=(5,), tasks=(6,), worlds=2)


@pytest.fixture(scope="session")
def tiny_outputs(tmp_path_factory: pytest.TempPathFactory) -> Outputs:
    """The tiny grid evaluated end to end (serial) into a temporary folder."""
    out = tmp_path_factory.mktemp("tiny")
    return evaluate(TINY, out, jobs=1, backend="serial", progress=False)


@pytest.fixture
def fixed_code(monkeypatch: pytest.MonkeyPatch) -> None:
    """Pin the code fingerprint, so that edits to the tree during a test change no key."""
    monkeypatch.setattr("baselines.grid.code_fingerprint", lambda: "0123456789ab")
