"""Summary statistics, the claim checks (verdicts from tests across worlds) and the
report."""

from __future__ import annotations

import math

import pytest

from baselines.claims import DIRECTION, FAILS, HOLDS, MISSING, TOO_FEW, check_claims
from baselines.report import build_report
from baselines.summary import competitive_ratios, summarize, to_markdown

from .synthetic import rows

WORLDS = 5  # per grid point: the fewest that get a verdict


def _check(data):
    return check_claims(summarize(data), data)


def _world_rows(**kw):
    return rows(worlds=WORLDS, **kw)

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
    # two worlds: the mean alone, no interval (and no ± s.d. over n = 2)
    assert math.isnan(s["completion_time_ci_low"]) and math.isnan(s["completion_time_ci_high"])
    assert "| DG | 5 | 6 | 2 | 100.0 | " in to_markdown(summary)
    assert "±" not in to_markdown(summary)


def test_summary_gives_the_95_percent_interval_from_five_worlds():
    data = rows(robots=(5,), tasks=(6,), methods=("greedy",), worlds=6)
    for r, ct in zip(data, [90.0, 95.0, 100.0, 100.0, 105.0, 110.0]):
        r["completion_time"] = ct
    (s,) = summarize(data)
    low, high = s["completion_time_ci_low"], s["completion_time_ci_high"]
    assert s["completion_time_mean"] == pytest.approx(100.0)
    assert 94.0 < low < 100.0 < high < 106.0
    assert f"| DG | 5 | 6 | 6 | 100.0 [{low:.1f}, {high:.1f}] |" in to_markdown([s])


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
    main, further = _check(_world_rows())
    assert len(main) == len(CLAIMS)
    assert [c.verdict for c in main] == [HOLDS] * len(main), [
        (c.text, c.ours) for c in main if c.verdict != HOLDS]


def test_claims_fail_when_all_methods_are_alike():
    main, _ = _check(_world_rows(ct=lambda a, m, n: 100.0 + n))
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

    main, _ = _check(_world_rows(ct=ct))
    assert {c.verdict for c in main if "sooner than DG" in c.text} == {DIRECTION}


def test_an_ordering_claim_fails_when_the_order_is_wrong_even_if_the_number_fits():
    def ct(a, m, n):  # DG gains 35% with more robots, as claimed, but TM gains more
        if m == 5:
            return 100.0
        return 55.0 if a == "spatial_queue" else 65.0

    _, further = _check(_world_rows(ct=ct))
    (dg,) = [c for c in further if c.text.startswith("DG gains the most")]
    assert (dg.ours, dg.verdict) == ("35%", FAILS)


def test_claims_outside_the_grid_are_not_measured():
    main, _ = _check(_world_rows(robots=(5,), tasks=(6,)))
    verdict = {c.text: c.verdict for c in main}
    assert verdict["TM and RA finish 23% sooner than DG at 12 tasks, 5 robots"] == MISSING
    assert verdict["Overall competitive ratio of DG's simulation time against H"] == HOLDS


def test_report_names_every_claim_with_a_verdict():
    data = _world_rows()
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


def _improvement_claim(claims, n=24, m=5):
    (c,) = [c for c in claims if c.text.startswith("TM and RA finish") and
            f"at {n} tasks, {m} robots" in c.text]
    return c


def _set_ct(data, key, values):
    """Completion times by world at grid point ``key`` (allocator, robots, tasks)."""
    rows_at = sorted((r for r in data if (r["allocator"], r["robots"], r["tasks"]) == key),
                     key=lambda r: r["world"])
    assert len(rows_at) == len(values)
    for r, v in zip(rows_at, values):
        r["completion_time"] = float(v)


def test_a_verdict_comes_from_the_signed_rank_test_of_the_paired_worlds():
    # at 24 tasks, 5 robots: TM and RA finish at 170 s in every world; DG's margin over
    # them is 1..5 s in five worlds (p = 1/32, direction shown) or 1, 2, 3, -4, 5, 6 s in
    # six (signed-rank statistic 17 of 21: exact one-sided p = 14/128)
    def ct(a, m, n):
        return 170.0 if (m, n) == (5, 24) else 100.0

    shown = _world_rows(ct=ct, spread=0.0)
    _set_ct(shown, ("greedy", 5, 24), [171, 172, 173, 174, 175])
    c = _improvement_claim(_check(shown)[0])
    assert (c.p, c.worlds, c.ours) == (pytest.approx(1 / 32), 5, "2%")
    assert c.verdict == DIRECTION  # shown, but 2% is far from the thesis's 37%
    unclear = rows(worlds=6, ct=ct, spread=0.0)
    _set_ct(unclear, ("greedy", 5, 24), [171, 172, 173, 166, 175, 176])
    c = _improvement_claim(_check(unclear)[0])
    assert c.p == pytest.approx(14 / 128) and c.verdict == FAILS
    assert "Wilcoxon signed-rank, one-sided, paired over worlds" in c.detail


def test_below_five_worlds_there_is_no_verdict():
    main, further = _check(rows(worlds=4))
    assert {c.verdict for c in [*main, *further]} == {TOO_FEW}
    assert {c.worlds for c in main} == {4}
    text = build_report(rows(worlds=4), summarize(rows(worlds=4)))
    assert "17 too few worlds" in text and "| **does not hold** |" not in text
    missing, _ = _check(rows(worlds=4, robots=(5,), tasks=(6,)))
    assert MISSING in {c.verdict for c in missing}  # missing points stay "not measured"


def test_a_level_holds_only_when_shown_inside_its_band():
    # RA's distance per robot: 50 m in the thesis, tolerance ±15% (42.5-57.5 m)
    def ra_distance(data, values):
        for r in data:
            if r["allocator"] == "auction":
                r["mean_distance"] = values[r["world"]]

    one_point = {"robots": (5,), "tasks": (6,)}  # five worlds in all
    inside = _world_rows(**one_point)
    ra_distance(inside, [48.0, 49.0, 50.0, 51.0, 52.0])
    outside = _world_rows(**one_point)
    ra_distance(outside, [48.0, 49.0, 50.0, 51.0, 60.0])  # one world above the band
    verdicts = []
    for data in (inside, outside):
        (c,) = [c for c in _check(data)[0] if c.text.endswith("distance per robot of RA")]
        verdicts.append((c.verdict, c.p))
    assert verdicts[0] == (HOLDS, pytest.approx(1 / 32))
    assert verdicts[1][0] == FAILS and verdicts[1][1] > 0.05


def test_report_shows_worlds_and_p_of_each_claim():
    data = _world_rows()
    text = build_report(data, summarize(data))
    assert "| where | claim | thesis | ours | worlds | p | verdict | detail |" in text
    (line,) = [x for x in text.splitlines() if "ratio of DG" in x and x.startswith("| 4.4")]
    assert "| 5 | p < 0.001 | holds |" in line  # 5 worlds per point, 80 in the test
    assert "| method | 5 robots, 6 tasks | 5 robots, 12 tasks |" in text  # not "5-6"
