"""`mrta train` forwards every option, --help included, to train.cli."""

import pytest

from baselines.cli import main

pytest.importorskip("sb3_contrib")


def test_mrta_train_help_is_the_training_help(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["train", "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "mrta train" in out and "--steps" in out


def test_mrta_train_rejects_bad_flags(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["train", "--steps", "lots"])
    assert stop.value.code == 2
    assert "--steps" in capsys.readouterr().err
