"""The scenario axes of the grid: motion, coordination, radio loss/latency/range, failures.

Their flags and bad values, run keys that stay as they were at the defaults, the new columns,
and a tiny kinematic grid in both coordination modes, end to end to the report's sections and
the completion_vs_loss figure.
"""

from __future__ import annotations

import json
import math

import pytest

from baselines.axes import AxisError, Setting
from baselines.axes_report import motion_section, read_config, with_axes
from baselines.cli import main
from baselines.cli_eval import default_out, failures_list, loss_list, range_list
from baselines.evaluate import Outputs, evaluate
from baselines.gap_report import OPTIMAL_CSV, OPTIMAL_HOLD_CSV, gap_section
from baselines.grid import GridSpec, expand, named_grid
from baselines.results import (
    AXIS_COLUMNS,
    COORDINATION_COLUMNS,
    ROBOT_COLUMNS,
    RUN_COLUMNS,
    ResultStore,
    make_rows,
    read_csv,
)
from baselines.runner import check_same_grid
from baselines.summary import at_reference, lookup, summarize, to_markdown

CODE = "0123456789ab"


# ------------------------------------------------------------------ flags and bad values
def test_axis_flags_parse_lists():
    assert loss_list("0,0.1,0.5") == (0.0, 0.1, 0.5)
    assert range_list("8,inf") == (8.0, None)
    assert failures_list("0,1") == (0, 1)
    spec = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                    motion=["kinematic"], radio_loss=[0, 0.2], failures=[0, 1])
    assert (spec.motion, spec.radio_loss, spec.failures) == (("kinematic",), (0.0, 0.2), (0, 1))
    assert len(spec.settings()) == 4


@pytest.mark.parametrize("argv, expected", [
    (["--radio-loss", "1"], "argument --radio-loss: a loss probability must be in [0, 1)"),
    (["--radio-loss", "-0.1"], "argument --radio-loss: a loss probability must be in [0, 1)"),
    (["--radio-loss", "0,much"], "argument --radio-loss: expected comma-separated numbers"),
    (["--radio-latency", "-1"], "argument --radio-latency: a latency must be >= 0 s"),
    (["--radio-range", "0"], "argument --radio-range: a range must be > 0 m"),
    (["--failures", "-1"], "argument --failures: a number of failing robots must be >= 0"),
    (["--failures", "0.5"], "argument --failures: expected whole numbers"),
    (["--motion", "teleport"], "argument --motion: expected physics or kinematic"),
    (["--coordination", "telepathy"], "argument --coordination: expected ideal or distributed"),
    (["--radio-loss", "0.1,0.1"], "argument --radio-loss: values listed twice: 0.1"),
    (["--failure-time", "-5"], "argument --failure-time: expected a time >= 0 s"),
])
def test_bad_axis_values_get_one_line_naming_the_flag(argv, expected, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["evaluate", *argv])
    assert exc.value.code == 2
    assert expected in capsys.readouterr().err


@pytest.mark.parametrize("argv, expected", [
    (["--robots", "5,10", "--failures", "0,5"],
     "mrta evaluate: --failures: 5 failing robots leave none of the smallest team (5 robots)"),
    (["--policies", "greedy,learned", "--coordination", "ideal,distributed"],
     "mrta evaluate: --coordination: distributed needs allocators with a distributed "
     "protocol; learned has none"),
])
def test_grid_wide_axis_errors_come_before_any_run(argv, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["evaluate", *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(expected) and len(err.splitlines()) == 1
    assert not out.exists()


def test_grid_spec_checks_the_axes_and_the_env_overrides_they_own():
    with pytest.raises(AxisError, match="radio_loss"):
        GridSpec(radio_loss=(1.0,))
    with pytest.raises(AxisError, match="failures"):
        GridSpec(robots=(3, 5), failures=(3,))
    with pytest.raises(AxisError, match="coordination"):
        GridSpec(policies=("learned",), coordination=("distributed",))
    with pytest.raises(ValueError, match="radio.loss"):
        GridSpec(env={"radio": {"loss": 0.1}})
    GridSpec(env={"radio": {"pose_period": 1.0}}, radio_loss=(0.1,))  # other radio keys: fine


# ------------------------------------------------------------------ keys and identity
# computed with the code before the axes existed (commit 7a1702f), code fingerprint pinned
KEYS_BEFORE_AXES = [
    "greedy-r10-t06-w00-s22378383-72b1b4749e-e2ae5464c-c01234567",
    "spatial_queue~matrix=own-r10-t06-w00-s22378383-72b1b4749e-e2ae5464c-c01234567",
    "greedy-r05-t06-w00-s3334114601-72b1b4749e-e2ae5464c-c01234567",
    "spatial_queue~matrix=own-r05-t06-w00-s3334114601-72b1b4749e-e2ae5464c-c01234567",
    "auction-r05-t12-w00-s4136083175-8d5197a9e5-c01234567",
    "auction-r05-t12-w01-s3965578875-1dc160946e-c01234567",
]


def test_default_grids_keep_their_run_keys_identity_and_out_folder(tmp_path):
    one = GridSpec(policies=("greedy", "spatial_queue[matrix=own]"), robots=(5, 10),
                   tasks=(6,), worlds=1, seed=3, env={"max_time": 900.0})
    two = GridSpec(policies=("auction",), robots=(5,), tasks=(12,), worlds=2)
    explicit = GridSpec(policies=("auction",), robots=(5,), tasks=(12,), worlds=2,
                        motion=("physics",), coordination=("ideal",), radio_loss=(0,),
                        radio_latency=(0.0,), radio_range=(None,), failures=(0,))
    keys = [r.key for spec in (one, two) for r in expand(spec, code=CODE)]
    assert keys == KEYS_BEFORE_AXES
    assert [r.key for r in expand(explicit, code=CODE)] == KEYS_BEFORE_AXES[4:]
    assert all(r.run_env() == r.env for r in expand(two, code=CODE))
    assert str(default_out(named_grid("small"), "small")) == "out/eval-small-1477667b"
    # (the thesis grid's folder name changed once more when it gained lookahead)
    assert str(default_out(named_grid("thesis"), "thesis")) == "out/eval-thesis-d3d098d3"
    assert str(default_out(two, "small")) == "out/eval-small-2702a68b"
    # a folder whose config.json was written before the axes is the same grid
    old = {k: v for k, v in two.to_dict().items() if k not in (*AXIS_COLUMNS, "radio_loss")}
    (tmp_path / "config.json").write_text(json.dumps({"grid": old}))
    check_same_grid(tmp_path, two)
    check_same_grid(tmp_path, explicit)


def test_settings_off_the_defaults_name_themselves_in_key_and_env():
    spec = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                    motion=("physics", "kinematic"), coordination=("distributed",),
                    radio_loss=(0.0, 0.2), radio_range=(None, 8.0), failures=(1,),
                    failure_time=20, env={"radio": {"pose_period": 1.0}})
    runs = expand(spec, code=CODE)
    assert len(runs) == 8 and len({r.key for r in runs}) == 8
    assert len({r.seed for r in runs}) == 1  # every setting sees the same episode
    last = runs[-1]
    assert last.key.endswith("-kin-dist-loss0.2-range8-fail1at20-c01234567")
    assert last.run_env() == {"motion": "kinematic", "coordination": "distributed",
                              "radio": {"pose_period": 1.0, "loss": 0.2, "range": 8.0},
                              "faults": {"schedule": ((20.0, 1),)}}
    assert Setting(failures=2).failing() == (1, 2)


# ------------------------------------------------------------------ rows
def test_rows_carry_the_axes_and_the_coordination_metrics(tmp_path):
    (spec,) = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                              coordination=("distributed",), radio_loss=(0.5,),
                              failures=(1,)), code=CODE)
    robots = [{"agent": f"corobot_{i}", "sim_time": 1.0, "failed_at": 30.0 if i == 1 else None}
              for i in range(5)]
    metrics = {"completion_time": 50.0, "all_tasks_complete": False, "truncated": False,
               "messages_lost": 7, "conflicts": 2, "refusals": 1, "wasted_travel": 3.5,
               "rebids": 4, "tasks_stranded": 1, "robots": robots,
               "failure_events": [{"robot": "corobot_1", "time": 30.0,
                                   "reason": "commanded"}],
               "tasks_released": [{"task": 2, "holder": "corobot_1", "time": 35.0}] * 2}
    run, rows = make_rows(spec, metrics, 0.1)
    assert set(AXIS_COLUMNS) | set(COORDINATION_COLUMNS) <= set(RUN_COLUMNS)
    assert {c: run[c] for c in AXIS_COLUMNS} == {
        "motion": "physics", "coordination": "distributed", "radio_loss": 0.5,
        "radio_latency": 0.0, "radio_range": math.inf, "failures": 1, "failure_time": 30.0}
    assert (run["messages_lost"], run["robots_failed"], run["tasks_released"],
            run["tasks_stranded"], run["wasted_travel"]) == (7, 1, 2, 1, 3.5)
    assert rows[1]["failed_at"] == 30.0 and rows[0]["failed_at"] == math.inf
    store = ResultStore(tmp_path)
    store.save(run, rows)
    store.write_tables()
    (back,) = read_csv(tmp_path / "runs.csv")
    assert back["radio_range"] == math.inf and back["coordination"] == "distributed"
    assert set(read_csv(tmp_path / "robots.csv")[0]) == set(ROBOT_COLUMNS)


def test_shards_written_before_the_axes_read_as_default_runs(tmp_path):
    (spec,) = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1),
                     code=CODE)
    metrics = {"completion_time": 9.0, "all_tasks_complete": True, "truncated": False,
               "robots": [{"agent": "corobot_0"}]}
    run, rows = make_rows(spec, metrics, 0.0)
    new = set(AXIS_COLUMNS) | set(COORDINATION_COLUMNS) | {"failed_at"}
    old_run = {k: v for k, v in run.items() if k not in new}
    old_rows = [{k: v for k, v in r.items() if k not in new} for r in rows]
    store = ResultStore(tmp_path)
    store.save(old_run, old_rows)
    assert store.done() == {spec.key}  # not quarantined
    (back,), _ = store.load()
    assert (back["motion"], back["coordination"], back["failures"]) == ("physics", "ideal", 0)
    assert math.isnan(back["messages_lost"])


# ------------------------------------------------------------------ summary and sections
def _row(allocator, motion="kinematic", coordination="ideal", loss=0.0, world=0, ct=100.0,
         **extra):
    return {"key": f"{allocator}-{motion}-{coordination}-{loss}-{world}",
            "allocator": allocator, "robots": 5, "tasks": 6, "world": world,
            "world_file": f"t06_w{world:02d}.csv", "motion": motion,
            "coordination": coordination, "radio_loss": loss, "completion_time": ct,
            "mean_distance": 1.0, "mean_idle_time": 0.0, "messages_sent": 1,
            "mean_sim_time": ct, "truncated": False, "all_tasks_complete": True, "error": "",
            **extra}


def test_summary_groups_by_the_axes_that_vary_and_claims_read_the_reference():
    runs = [_row("greedy", loss=x, world=w, ct=100 + 10 * x + w)
            for x in (0.0, 0.5) for w in (0, 1)]
    summary = summarize(runs)
    assert [(s["radio_loss"], s["runs"]) for s in summary] == [(0.0, 2), (0.5, 2)]
    assert "| allocator | radio loss | robots |" in to_markdown(summary)
    with pytest.raises(ValueError, match="several settings"):
        lookup(summary)
    assert {r["radio_loss"] for r in at_reference(runs)} == {0.0}


def test_physics_against_kinematic_is_the_mean_of_per_world_differences():
    runs = with_axes([_row("greedy", "kinematic", world=0, ct=100.0),
                      _row("greedy", "kinematic", world=1, ct=200.0),
                      _row("greedy", "physics", world=0, ct=110.0),
                      _row("greedy", "physics", world=1, ct=260.0)])
    table = [line for line in motion_section(runs) if line.startswith("| DG")]
    assert table == ["| DG | 5 | 6 | 2 | 150.0 | 185.0 | +35.0 | +20.0% |"]  # 2: no interval
    five = with_axes([_row("greedy", m, world=w, ct=100.0 + (10.0 * (w + 1) if m == "physics"
                                                             else 0.0))
                      for m in ("kinematic", "physics") for w in range(5)])
    (line,) = [x for x in motion_section(five) if x.startswith("| DG")]
    cell = line.split(" | ")[6]
    low, high = (float(v) for v in cell.split("[")[1].rstrip("]").split(", "))
    assert cell.startswith("+30.0 [") and 10.0 <= low < 30.0 < high <= 50.0


# ------------------------------------------------------------------ a tiny grid, end to end
TINY_AXES = GridSpec(policies=("greedy", "auction"), robots=(5,), tasks=(6,), worlds=1,
                     motion=("kinematic",), coordination=("ideal", "distributed"),
                     radio_loss=(0.0, 0.3))


@pytest.fixture(scope="module")
def axes_outputs(tmp_path_factory: pytest.TempPathFactory) -> Outputs:
    """The tiny kinematic grid, both coordination modes, two losses (8 runs, serial)."""
    return evaluate(TINY_AXES, tmp_path_factory.mktemp("axes"), jobs=1, backend="serial",
                    progress=False)


def test_a_tiny_distributed_grid_reports_coordination_and_draws_loss(axes_outputs):
    runs = read_csv(axes_outputs.sweep.runs_csv)
    assert len(runs) == 8 and not any(r["error"] for r in runs)
    assert {(r["coordination"], r["radio_loss"]) for r in runs} == {
        ("ideal", 0.0), ("ideal", 0.3), ("distributed", 0.0), ("distributed", 0.3)}
    lost = {r["coordination"]: r["messages_lost"] for r in runs if r["radio_loss"] == 0.3}
    assert lost["distributed"] > 0
    report = axes_outputs.report_md.read_text()
    section = report.split("## Distributed coordination")[1].split("\n## ")[0]
    lines = [line for line in section.splitlines() if line.startswith("| DG |")]
    assert len(lines) == 2 and all("(n=1)" in line for line in lines)
    assert "reference setting (kinematic, ideal, loss 0" in report
    figure = axes_outputs.report_md.parent / "figures" / "completion_vs_loss.png"
    assert figure.is_file() and figure.with_suffix(".svg").is_file()
    assert figure in axes_outputs.figures


def _refinement_lines(lines: list[str]) -> list[str]:
    if "Refinements of the CSV (`mrta optimal --refine`), in order:" not in lines:
        return []
    start = lines.index("Refinements of the CSV (`mrta optimal --refine`), in order:") + 2
    return [line for line in lines[start:] if line[:1].isdigit()]


def test_gap_table_of_a_tiny_kinematic_grid(axes_outputs):
    out = axes_outputs.report_md.parent
    runs = read_csv(axes_outputs.sweep.runs_csv)
    lines = gap_section(runs, read_config(out))
    ideal = next(r for r in runs if r["allocator"] == "greedy"
                 and r["coordination"] == "ideal" and r["radio_loss"] == 0.0)
    optimum = 60.812487  # t06_w00, 5 robots: proven optimal in optimal_thesis.csv
    gap = 100 * (ideal["completion_time"] - optimum) / optimum
    assert gap >= 0  # the kinematic model is the planning model: nothing beats the optimum
    row = next(line for line in lines if line.startswith("| DG | 5 | 6 | ideal | 0 |"))
    assert f"| {gap:+.1f} | optimum |" in row
    assert any("5 robots x 6 tasks" in line for line in lines
               if lines.index(line) > lines.index("Grid points solved to optimality on every "
                                                  "world run:"))
    assert "## Optimality gap (kinematic model)" in axes_outputs.report_md.read_text()
    # each refinement the JSON records is listed with its options
    assert _refinement_lines(lines) == []  # optimal_thesis.csv was never refined
    hold = gap_section(runs, read_config(out), OPTIMAL_HOLD_CSV)
    meta = json.loads(OPTIMAL_HOLD_CSV.with_suffix(".json").read_text())
    listed = _refinement_lines(hold)
    assert len(listed) == len(meta["refinements"])
    assert sum("cluster bounds on task subsets of size 2" in line for line in listed) == sum(
        bool(e.get("clusters")) for e in meta["refinements"])
    assert sum("(interrupted)" in line for line in listed) == sum(
        e.get("done", e["rows"]) < e["rows"] for e in meta["refinements"])
    # and each pass of the cheap bounds (mrta optimal --rebound), with its counts
    for section, path in ((lines, OPTIMAL_CSV), (hold, OPTIMAL_HOLD_CSV)):
        passes = json.loads(path.with_suffix(".json").read_text()).get("rebounds", [])
        said = [line for line in section if line.startswith("Bounds raised without a solver")]
        assert len(said) == len(passes) >= 1
        assert all(f": {e['raised']} of {e['rows']} row(s)" in line
                   for line, e in zip(said, passes))
    # another dwell is another model: no gap
    config = read_config(out)
    config["env_config"]["inspection"]["dwell_time"] = 2.0
    assert any(line.startswith("Not computed") and "dwell 2 s" in line
               for line in gap_section(runs, config))
