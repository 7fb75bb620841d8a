"""What the harness tests share: the root, a command's environment, a failing command's error."""

from __future__ import annotations

import os
from pathlib import Path

from baselines.cli import main as mrta

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}


def one_line_error(capsys, *argv: str) -> str:
    """The error line of a command that must fail with status 2 (argparse's usage line
    may come before it)."""
    try:
        code = mrta(list(argv))
    except SystemExit as exc:  # argparse rejected a flag
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    return err.splitlines()[-1]
