"""The report's measurements per allocator and grid point, and every reading against the
claims, on hand-made rows."""

from __future__ import annotations

import math

from baselines.explain import measurement_tables, overall_means, point_means
from baselines.readings import readings, readings_section
from baselines.report import build_report
from baselines.styles import allocator_order, label
from baselines.summary import summarize

from .synthetic import rows


def run(allocator, m, n, w, **cols):
    base = {"key": f"{allocator}-{m}-{n}-{w}", "allocator": allocator, "robots": m,
            "tasks": n, "world": w, "completion_time": 100.0, "error": ""}
    return {**base, **cols}


def test_point_and_overall_means_skip_missing_values_and_errors():
    data = [run("greedy", 5, 6, 0, skip_share=0.0), run("spatial_queue", 5, 6, 0,
                                                          skip_share=0.25),
            run("spatial_queue", 5, 6, 1, skip_share=0.75),
            run("spatial_queue", 5, 6, 2, skip_share=math.nan),
            run("spatial_queue", 5, 6, 3, skip_share=1.0, error="boom"),
            run("spatial_queue", 10, 6, 0, skip_share=0.1)]
    means = point_means(data, "skip_share")
    assert means[("spatial_queue", 5, 6)] == 0.5 and means[("greedy", 5, 6)] == 0.0
    assert overall_means(data, "skip_share")["spatial_queue"] == (0.25 + 0.75 + 0.1) / 3


def test_measurement_tables_by_grid_point():
    data = [run("greedy", 5, 6, 0, skip_share=0.0, endgame_time=30.0, completion_time=120.0),
            run("spatial_queue[matrix=own]", 5, 6, 0, skip_share=0.2, endgame_time=60.0),
            run("spatial_queue", 5, 6, 0, skip_share=0.1, endgame_time=50.0)]
    text = "\n".join(measurement_tables(data))
    assert "| method | 5-6 | all |" in text
    assert "| DG | 0% | 0% |" in text and "| TM | 10% | 10% |" in text
    assert "| TM(own) | 20% | 20% |" in text
    assert "| DG | 25% | 25% |" in text  # endgame share: 30 s of 120 s
    assert "| TM(own) | 60 | 60 |" in text  # endgame seconds
    assert measurement_tables([run("greedy", 5, 6, 0)]) == []  # old rows: no columns


def test_variant_labels_and_order():
    names = ["spatial_queue[matrix=own]", "hungarian", "greedy", "greedy[retire=when_useless]",
             "spatial_queue"]
    assert [label(a) for a in allocator_order(names)] == [
        "DG", "DG(when_useless)", "TM", "TM(own)", "H"]
    assert readings(names, "spatial_queue") == ["spatial_queue", "spatial_queue[matrix=own]"]


def with_readings(ct_dg=None, ct_other=None):
    """Thesis-like rows plus a second reading of DG, TM and RA."""
    data = rows()
    extra = []
    for r in data:
        if r["allocator"] in ("greedy", "spatial_queue", "auction"):
            suffix = ("[retire=when_useless]" if r["allocator"] != "spatial_queue"
                      else "[matrix=own]")
            ct = ct_dg if r["allocator"] == "greedy" else ct_other
            extra.append({**r, "allocator": r["allocator"] + suffix,
                          "key": r["key"] + suffix,
                          "completion_time": ct(r) if ct else r["completion_time"]})
    return data + extra


def test_a_claim_some_reading_reproduces():
    data = with_readings()
    text = "\n".join(readings_section(summarize(data)))
    assert "Readings in this grid: DG, DG(when_useless), RA, RA(when_useless), TM, TM(own)" \
        in text
    assert "nearly triples" in text and "reproduced by DG, DG(when_useless)" in text
    assert "0 of 10 claims are reproduced by no reading" in text


def test_claims_no_reading_reproduces_are_labelled_with_the_numbers():
    data = [dict(r, completion_time=100.0 + r["tasks"]) for r in with_readings()]
    text = "\n".join(readings_section(summarize(data)))
    growth = [line for line in text.splitlines() if "nearly triples" in line][0]
    assert "DG 1.17x, DG(when_useless) 1.17x" in growth
    assert "**no reading reproduces it**" in growth
    gain = [line for line in text.splitlines() if "at 24 tasks, 5 robots" in line][0]
    assert "+0% to +0% over 8 pairings" in gain and "no reading reproduces" in gain
    # the simulation times are unchanged, so the competitive ratios still hold
    assert "overall competitive ratio of DG against H | 1.47 (±0.10) | DG 1.47" in text
    assert "7 of 10 claims are reproduced by no reading" in text


def test_no_readings_section_with_one_reading_each():
    assert readings_section(summarize(rows())) == []


def test_report_states_the_hungarian_schedule_is_not_an_optimum():
    data = with_readings()
    text = build_report(data, summarize(data))
    assert "The thesis's Hungarian schedule is not an optimum" in text
    assert "only 7 of 30 tiny worlds" in text
    assert "A label with values in brackets is a variant" in text


def test_evidence_table_at_the_claims_points():
    data = [run("greedy", 5, 24, 0, completion_time=200.0, skip_share=0.0,
                rounds_as_greedy=1.0, tour_excess=0.2, endgame_time=20.0),
            run("spatial_queue[matrix=own]", 5, 24, 0, completion_time=230.0, skip_share=0.2,
                rounds_as_greedy=0.75, tour_excess=0.3, endgame_time=50.0),
            run("hungarian", 5, 24, 0, completion_time=220.0)]
    from baselines.explain import evidence_table

    text = "\n".join(evidence_table(data))
    assert "| 5x24 | DG | 200.0 | +0.0% | 0% | 100% | 20% | 20 |" in text
    assert "| 5x24 | TM(own) | 230.0 | +15.0% | 20% | 75% | 30% | 50 |" in text
    assert "H |" not in text  # only readings of the thesis's DG, RA and TM
