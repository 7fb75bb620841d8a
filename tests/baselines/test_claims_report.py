"""Summary statistics, the claim checks and the report."""

from __future__ import annotations

import math

import pytest

from baselines.claims import DIRECTION, FAILS, HOLDS, MISSING, check_claims
from baselines.report import build_report
from baselines.summary import competitive_ratios, summarize, to_markdown

from .synthetic import rows

# every quantitative claim of 4.4 that the issue lists, by a phrase and the thesis's number
CLAIMS = [("nearly triples", "about 3x"), ("slightly over 1.5x", "about 1.5x"),
          ("12 tasks, 5 robots", "23%"), ("18 tasks, 5 robots", "31%"),
          ("18 tasks, 10 robots", "14%"), ("24 tasks, 5 robots", "37%"),
          ("24 tasks, 10 robots", "38%"), ("24 tasks, 15 robots", "26%"),
          ("5 to 10 robots cuts the completion time of 6 tasks", "35%"),
          ("distance per robot of RA", "50 m"), ("distance per robot of TM", "53 m"),
          ("distance per robot of H", "53 m"), ("distance per robot of DG", "65 m"),
          ("DG travels clearly farther", "65 m vs 50-53 m (+23%)"),
          ("ratio of DG", "1.47"), ("ratio of RA", "1.25"), ("ratio of TM", "1.27")]


def test_summary_means_and_sample_std_over_worlds():
    summary = summarize(rows(robots=(5,), tasks=(6,), methods=("greedy",), spread=2.0))
    (s,) = summary
    assert (s["label"], s["runs"], s["errors"], s["truncated"]) == ("DG", 2, 0, 0)
    assert s["completion_time_mean"] == pytest.approx(100.0)
    assert s["completion_time_std"] == pytest.approx(2.0 * math.sqrt(2))  # ddof = 1
    assert "| DG | 5 | 6 | 2 | 100.0 ± 2.8 |" in to_markdown(summary)


def test_error_rows_are_left_out_and_counted():
    data = rows(robots=(5,), tasks=(6,), methods=("greedy",))
    data[0].update(error="boom", completion_time=math.nan)
    (s,) = summarize(data)
    assert (s["runs"], s["errors"]) == (2, 1) and not math.isnan(s["completion_time_mean"])


def test_competitive_ratio_divides_sim_time_by_hungarians():
    cr = competitive_ratios(summarize(rows()))
    assert cr[("greedy", 5, 6)] == pytest.approx(1.47)
    assert cr[("hungarian", 20, 24)] == pytest.approx(1.0)


def test_every_claim_holds_on_thesis_like_data():
    main, further = check_claims(summarize(rows()))
    assert len(main) == len(CLAIMS)
    assert [c.verdict for c in main] == [HOLDS] * len(main), [
        (c.text, c.ours) for c in main if c.verdict != HOLDS]


def test_claims_fail_when_all_methods_are_alike():
    main, _ = check_claims(summarize(rows(ct=lambda a, m, n: 100.0 + n)))
    verdict = {c.text: c.verdict for c in main}
    assert verdict["With 5 robots DG's completion time nearly triples from 6 to 24 tasks"] \
        == FAILS
    assert all(v == FAILS for t, v in verdict.items() if "sooner than DG" in t)
    # distances are unchanged: DG still travels the most
    assert verdict["DG travels clearly farther than RA, TM and H, which are comparable"] \
        == HOLDS


def test_direction_only_when_the_sign_is_right_but_not_the_size():
    def ct(a, m, n):
        return 100.0 if a == "greedy" else 97.0  # 3% better than DG everywhere

    main, _ = check_claims(summarize(rows(ct=ct)))
    assert {c.verdict for c in main if "sooner than DG" in c.text} == {DIRECTION}


def test_an_ordering_claim_fails_when_the_order_is_wrong_even_if_the_number_fits():
    def ct(a, m, n):  # DG gains 35% with more robots, as claimed, but TM gains more
        if m == 5:
            return 100.0
        return 55.0 if a == "spatial_queue" else 65.0

    _, further = check_claims(summarize(rows(ct=ct)))
    (dg,) = [c for c in further if c.text.startswith("DG gains the most")]
    assert (dg.ours, dg.verdict) == ("35%", FAILS)


def test_claims_outside_the_grid_are_not_measured():
    main, _ = check_claims(summarize(rows(robots=(5,), tasks=(6,))))
    verdict = {c.text: c.verdict for c in main}
    assert verdict["TM and RA finish 23% sooner than DG at 12 tasks, 5 robots"] == MISSING
    assert verdict["Overall competitive ratio of DG's simulation time against H"] == HOLDS


def test_report_names_every_claim_with_a_verdict():
    data = rows()
    text = build_report(data, summarize(data))
    table = [line for line in text.splitlines() if line.startswith("| 4.4")]
    for phrase, number in CLAIMS:
        hits = [line for line in table if phrase in line and f"| {number} |" in line]
        assert len(hits) == 1, phrase
        assert "| holds |" in hits[0]
    assert "Verdicts: 17 holds" in text


def test_report_of_a_real_tiny_grid(tiny_outputs):
    text = tiny_outputs.report_md.read_text()
    for phrase, number in CLAIMS:
        assert phrase in text and number in text
    assert "not measured" in text and "All 4 runs completed every task" in text
    assert "| DG | 5 | 6 | 2 |" in text  # the summary table is in the report


def test_why_section_states_counts_from_the_rows():
    data = rows()
    text = build_report(data, summarize(data))
    # synthetic RA equals DG except at the six points where TM and RA beat DG (2 worlds each)
    assert "RA ended exactly like DG (same completion time and team distance) in 20 of 32 " \
           "episodes (2 of 8 with 5 robots)" in text
    assert "Our distance per robot is 1.00-1.00 times the thesis's" in text
    assert "about the same for every method" in text
    assert "TM's mean completion time is above DG's at 0 of 16 grid points" in text
    assert "held in the queue" not in text  # no explanation for a difference not seen
