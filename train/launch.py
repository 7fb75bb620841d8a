"""The ``mrta`` console script's entry point: it checks that the ``baselines`` package Python
imports is mrta's before handing over to :func:`baselines.cli.main`.

mrta's evaluation package is named ``baselines``, which is also the import name of OpenAI
Baselines (``pip install baselines``). With both in one environment Python imports one of
them (a ``PYTHONPATH`` entry or site-packages before an editable install, or a merged
folder where the one installed last overwrote the other's ``__init__.py``), and the command
would fail deep inside with ``No module named 'baselines.cli'`` or some import of gym.
This module lives outside ``baselines`` so that it can say so plainly instead. It is in
:mod:`train`, the top layer, which may import every other package.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

__all__ = ["foreign_baselines", "main"]

MARKER = "MRTA_PACKAGE"  # the attribute of mrta's baselines/__init__.py
EXIT_FOREIGN = 2  # exit status when the wrong baselines is found


def foreign_baselines() -> str | None:
    """None when ``import baselines`` gives mrta's package (its ``__init__`` defines
    ``MRTA_PACKAGE = "mrta"``); else a message that says which one was found and what to do."""
    try:
        import baselines
    except ImportError as exc:  # pragma: no cover - the wheel always ships it
        return f"mrta's package baselines cannot be imported ({exc}); reinstall mrta"
    if getattr(baselines, MARKER, None) == "mrta":
        return None
    where = getattr(baselines, "__file__", None) or ", ".join(
        str(p) for p in getattr(baselines, "__path__", []))
    return (f"the package 'baselines' that Python imports ({where}) is not mrta's: another "
            "distribution with the same import name, most likely OpenAI Baselines (pip "
            "install baselines), hides or overwrote it. mrta's evaluation package is called "
            "baselines too, so the two cannot share an environment: use a venv without "
            "OpenAI Baselines (pip uninstall baselines, then reinstall mrta)")


def main(argv: Sequence[str] | None = None) -> int:
    """``mrta ...``: :func:`baselines.cli.main` after :func:`foreign_baselines` found
    mrta's package; exit status 2 with one line on stderr otherwise."""
    problem = foreign_baselines()
    if problem is not None:
        print(f"mrta: {problem}", file=sys.stderr)
        return EXIT_FOREIGN
    from baselines.cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    raise SystemExit(main())
