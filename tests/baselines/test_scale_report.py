"""The report's scale section, from hand-built rows of ``mrta bench lookahead-scale --csv``."""

from __future__ import annotations

import csv

from baselines.report import build_report
from baselines.scale_report import (
    read_scale,
    scale_figures,
    scale_section,
    scale_table,
    scale_targets,
)
from baselines.summary import summarize

from .synthetic import rows as grid_rows


def _row(case, seed, policy, decisions=10, mean=0.01, top=0.1, wall=1.0, ct=50.0,
         complete=True):
    return {"case": case, "seed": seed, "policy": policy, "decisions": decisions,
            "mean_decision_s": mean, "max_decision_s": top,
            "mean_decision_cpu_s": mean / 2, "max_decision_cpu_s": top / 2, "wall_s": wall,
            "episode_cpu_s": wall / 2, "completion_time": ct, "all_tasks_complete": complete,
            "work_units": "", "work_steps": ""}


def _rows():
    return [
        _row("100x100@20", 0, "lookahead", decisions=10, mean=0.04, top=0.3, ct=40.0),
        _row("100x100@20", 1, "lookahead", decisions=30, mean=0.08, top=0.6, ct=44.0),
        _row("100x100@20", 0, "hungarian_online", mean=0.001, top=0.01, ct=41.0),
        _row("100x100@20", 1, "hungarian_online", mean=0.001, top=0.01, ct=45.0),
        _row("100x100@20", 0, "greedy", mean=0.002, top=0.02, ct=50.0),
        _row("100x100@20", 1, "greedy", mean=0.002, top=0.02, ct=52.0),
        _row("1000x1000@200", 0, "lookahead", mean=0.5, top=4.0, wall=700.0, ct=400.0),
        _row("1000x1000@200", 0, "greedy", mean=0.01, top=0.5, wall=30.0, ct=420.0),
        _row("1000x1000@200", 1, "lookahead", mean=0.5, top=4.0, wall=500.0, ct=1.0),
        _row("50x50@20", 0, "lookahead", ct=60.0, complete=False),
        _row("50x50@20", 0, "greedy", ct=55.0),
    ]


def test_the_figures_pool_the_decisions_of_every_episode():
    f = scale_figures([r for r in _rows() if r["case"] == "100x100@20"
                       and r["policy"] == "lookahead"])
    assert f["decisions"] == 40 and f["worlds"] == 2
    assert abs(f["mean"] - (10 * 0.04 + 30 * 0.08) / 40) < 1e-12  # not the mean of means
    assert f["max"] == 0.6 and f["ct"] == 42.0 and f["complete"] == 1.0


def test_the_table_orders_cases_by_size_and_divides_by_greedys_times():
    lines = scale_table(_rows())
    body = lines[2:]
    assert [line.split(" | ")[0] for line in body][::3][:2] == ["| 50 x 50 @ 20 m",
                                                                "| 100 x 100 @ 20 m"]
    look = next(line for line in body if "100 x 100" in line and "lookahead" in line)
    assert "| 70.0 / 35.0 |" in look  # pooled mean, wall / CPU (ms)
    assert "x35 / x30; x35 / x30" in look  # 70 ms / 2 ms; 0.6 s / 0.02 s
    assert "(not all complete)" in next(line for line in body if "50 x 50" in line)


def test_the_targets_are_checked_against_the_rows():
    text = "\n".join(scale_targets(_rows()))
    line100 = next(t for t in text.splitlines() if "100 x 100" in t)
    # completion 42.0 against the online Hungarian's 43.0: met; mean 70 ms wall: not met,
    # 35 ms CPU: met; largest 0.6 s wall: not met, 0.3 s CPU: met
    assert "42.0 s against 43.0 s (hungarian_online" in line100 and "-2.3%, met" in line100
    assert "no worse than both on 2 of the 2 worlds" in line100
    assert "70.0 ms wall (**not met**), 35.0 ms CPU (met)" in line100
    assert "0.60 s wall (**not met**), 0.30 s CPU (met)" in line100
    line1000 = next(t for t in text.splitlines() if "1000 x 1000" in t)
    # only world 0 has both allocators: lookahead's 400 s against greedy's 420 s
    assert "400.0 s against 420.0 s (greedy" in line1000 and "on 1 worlds" in line1000
    assert "4.00 s wall (met)" in line1000 and "700 s wall (**not met**)" in line1000
    table = "\n".join(scale_table(_rows()))
    assert "| 1000 x 1000 @ 200 m | lookahead | 1 | 10 |" in table  # world 1 left out
    line50 = next(t for t in text.splitlines() if "50 x 50" in t)
    assert "60.0 s against 55.0 s" in line50 and "**not met**" in line50
    assert "on 0 of the 1 worlds" in line50


def test_the_csv_round_trips_and_the_report_gets_the_section(tmp_path):
    path = tmp_path / "scale.csv"
    rows = _rows()
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    back = read_scale(path)
    assert back == rows
    data = grid_rows()
    with_scale = build_report(data, summarize(data), scale=back)
    assert "## Scale: lookahead at 50 to 1,000 robots" in with_scale
    assert "\n".join(scale_section(back)) in with_scale
    assert "## Scale" not in build_report(data, summarize(data))
