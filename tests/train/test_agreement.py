"""train.agreement: the teacher's labels against copies of it at the same state."""

from __future__ import annotations

import pytest

from train.agreement import agreement, main


def test_a_teacher_without_memory_or_draws_agrees_with_itself_fully():
    a = agreement("greedy", robots=5, tasks=6, episodes=1, copies=1)
    assert a["labels"] > 0 and a["kept"] == a["fresh"] == 1.0


def test_a_planner_without_annealing_draws_is_reproduced_by_its_kept_plan():
    # no annealing steps: a copy that keeps the plan has nothing left to draw differently;
    # a fresh copy builds its plan from the present board instead
    a = agreement("lookahead[plan_iterations=0,iterations=0]", robots=5, tasks=12,
                  episodes=1, copies=1)
    assert a["labels"] > 0 and a["kept"] == 1.0 and 0.0 <= a["fresh"] <= 1.0


def test_bad_input_is_refused_by_name(capsys):
    with pytest.raises(ValueError, match="episodes"):
        agreement("greedy", robots=5, tasks=6, episodes=0)
    with pytest.raises(SystemExit):
        main(["--episodes", "0"])
    assert "--episodes" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--teacher", "nosuch"])
    assert "--teacher 'nosuch'" in capsys.readouterr().err
