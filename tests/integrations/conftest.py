"""The README's integration examples, run as written from a temporary folder."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_example(name: str) -> str:
    """The Python block that follows ``<!-- example: NAME -->`` in the README."""
    text = README.read_text(encoding="utf-8")
    found = re.search(rf"<!-- example: {re.escape(name)} -->\s*```python\n(.*?)```", text,
                      re.DOTALL)
    if found is None:
        raise LookupError(f"README.md has no example {name!r}")
    return found.group(1)


@pytest.fixture
def run_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                ) -> Callable[[str], dict[str, Any]]:
    """Run a README example in a fresh namespace with the working directory outside the
    repo; returns the namespace it leaves (its variables)."""
    try:  # torch's default threads spin on small machines (see the notes in the README)
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass

    def run(name: str) -> dict[str, Any]:
        monkeypatch.chdir(tmp_path)
        namespace: dict[str, Any] = {"__name__": f"readme_{name}"}
        exec(compile(readme_example(name), f"README.md[{name}]", "exec"), namespace)
        return namespace

    return run
