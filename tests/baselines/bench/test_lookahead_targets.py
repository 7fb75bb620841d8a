"""``mrta bench lookahead-targets`` judges the 3% fallback in the kinematic model, also for a
physics table: from the kinematic rows of the same runs.csv."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from baselines.bench import lookahead_targets as targets

FIELDS = ("allocator", "robots", "tasks", "world", "motion", "coordination", "failures",
          "completion_time", "error")


def _runs(path: Path, lookahead_kinematic_over: float | None) -> None:
    """10 robots x 6 tasks, 10 worlds: in physics the four at 100 s and lookahead at 95 s
    (5% below: short of 10%); in the kinematic model (unless None) lookahead at its env-rule
    optimum times ``lookahead_kinematic_over``."""
    hold = targets.optima(targets.HOLD_OPTIMA)
    rows = []
    for w in range(10):
        best, _, proven = hold[10, 6, w]
        assert proven  # the 6-task tier of the env rule is proven on every world
        for name in (*targets.FOUR, "lookahead"):
            rows.append((name, 10, 6, w, "physics", "ideal", 0,
                         95.0 if name == "lookahead" else 100.0, ""))
            if lookahead_kinematic_over is not None:
                kin = best * lookahead_kinematic_over if name == "lookahead" else 200.0
                rows.append((name, 10, 6, w, "kinematic", "ideal", 0, kin, ""))
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(FIELDS)
        writer.writerows(rows)


@pytest.mark.parametrize("over, verdict", [(1.01, 1), (1.05, 0), (None, 0)],
                         ids=["within-3", "beyond-3", "no-kinematic-rows"])
def test_physics_target_with_the_kinematic_fallback(tmp_path, capsys, over, verdict):
    runs = tmp_path / "runs.csv"
    _runs(runs, over)
    assert targets.main(["--runs", str(runs), "--motion", "physics", "--points", "10x6"]) == 0
    out = capsys.readouterr().out
    assert "points >= 10% below the best of the four: 0 of 1" in out
    assert f"against the env rule: {verdict}" in out
    assert "against section 4: 0" in out  # 1% above the env rule is far above section 4's
