"""``mrta bench distributed-targets planner``: merging the CSVs of bench parts (a later row
replaces an earlier one, cells not run whole are left out), writing them back in the bench's
order, and the targets' verdicts."""

from __future__ import annotations

from baselines.bench import distributed_targets as dt

RUNS = [("ideal", "lookahead"), ("loss0", "dplan"), ("loss0.2-fail", "dplan"),
        ("loss0.2-fail", "cbba"), *(("loss0.2-fail", t) for t in dt.THESIS)]


def _cell(world, robots, times):
    """The rows of one (world, team) cell, completion times ``times`` in :data:`RUNS` order."""
    return [[c, n, robots, world, t, True, 0, False, 0, 0.5] for (c, n), t in zip(RUNS, times)]


def test_later_rows_replace_earlier_ones_and_partial_cells_are_left_out(tmp_path):
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    dt.write_rows(_cell("t06_w00", 10, [70, 80, 90, 95, 100, 100, 100, 100])
                  + _cell("t12_w00", 10, [70] * 8)[:5], str(first))
    dt.write_rows([["loss0", "dplan", 10, "t06_w00", 72.0, True, 0, False, 0, 0.5]],
                  str(second))
    rows = dt.read_rows(f"{first},{second}")
    assert {r[3] for r in rows} == {"t06_w00"}  # t12_w00 ran 5 of its 8 runs
    assert [r[4] for r in rows if r[:2] == ["loss0", "dplan"]] == [72.0]
    out = tmp_path / "merged.csv"
    dt.write_rows(rows, str(out))
    again = dt.read_rows(str(out))
    assert [(r[0], r[1]) for r in again] == RUNS  # the bench's order
    assert again == sorted(rows, key=again.index)


def test_the_summary_says_which_targets_are_met(capsys):
    # loss 0: +2.9% (met); with loss and a failure dplan 90 s against the best thesis 100 s
    rows = _cell("t06_w00", 20, [70, 72.0, 90, 95, 100, 110, 120, 130])
    dt.summarize(rows)
    out = capsys.readouterr().out
    assert "(+2.9%; target <= +5%: met)" in out
    assert "-10.0%; target <= -10% and every task complete: met" in out
    rows[2][5] = False  # a task left undone
    dt.summarize(rows)
    assert "every task complete: NOT met" in capsys.readouterr().out
