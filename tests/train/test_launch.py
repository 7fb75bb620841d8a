"""The ``mrta`` console script's entry point (:mod:`train.launch`): it runs the command line
when ``baselines`` is mrta's, and says plainly when another package of that import name (OpenAI
Baselines) is what Python imports. Needs no torch."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import baselines
from train.launch import foreign_baselines, main

ROOT = Path(__file__).resolve().parents[2]


def test_mrtas_baselines_is_recognised(capsys):
    assert baselines.MRTA_PACKAGE == "mrta" and foreign_baselines() is None
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("mrta ")


def test_the_console_script_enters_through_the_launcher():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert 'mrta = "train.launch:main"' in text


@pytest.mark.parametrize("init", ["", "# OpenAI Baselines\nimport os\n"])
def test_another_baselines_first_on_the_path_fails_with_a_clear_message(tmp_path, init):
    """A ``baselines`` package ahead of mrta's on ``sys.path`` (as a ``PYTHONPATH`` entry or
    site-packages is ahead of an editable install)."""
    (tmp_path / "baselines").mkdir()
    (tmp_path / "baselines" / "__init__.py").write_text(init)
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from train.launch import main; "
            "raise SystemExit(main(['--version']))")
    ran = subprocess.run([sys.executable, "-c", code, str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert ran.returncode == 2, ran.stderr
    assert ran.stdout == ""
    err = ran.stderr.strip()
    assert err.startswith("mrta: the package 'baselines' that Python imports (")
    assert str(tmp_path / "baselines") in err and "OpenAI Baselines" in err
    assert "pip uninstall baselines" in err and len(err.splitlines()) == 1
