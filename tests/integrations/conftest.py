"""The integration examples of the README and of ``docs/`` (``docs/integrations.md``), run as
written from a temporary folder."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def readme_example(name: str) -> str:
    """The Python block that follows ``<!-- example: NAME -->`` in the README or a page of
    ``docs/``."""
    for page in PAGES:
        found = re.search(rf"<!-- example: {re.escape(name)} -->\s*```python\n(.*?)```",
                          page.read_text(encoding="utf-8"), re.DOTALL)
        if found is not None:
            return found.group(1)
    raise LookupError(f"neither README.md nor docs/*.md has an example {name!r}")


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
        exec(compile(readme_example(name), f"example[{name}]", "exec"), namespace)
        return namespace

    return run
