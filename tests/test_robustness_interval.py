"""The robustness study's success rates carry a 95% Wilson score interval
(``success_interval_95``), checked against scipy's own, so that a row's rate is judged
against a threshold with its sampling error in view."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from leg_sim.commands.studies.robustness import rate_text, summarize_records, wilson_interval
from leg_sim.validation import InputError


@pytest.mark.parametrize(
    "k, n", [(0, 1), (1, 1), (0, 100), (94, 100), (95, 100), (100, 100), (2314, 2400)]
)
def test_the_interval_is_scipys_wilson_interval(k, n):
    want = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(want.low, abs=1e-12)
    assert hi == pytest.approx(want.high, abs=1e-12)
    assert lo <= k / n <= hi


def test_the_noise_rows_94_of_100_does_not_decide_a_95_percent_threshold():
    """94 of 100 and 2314 of 2400: the first interval straddles 95%, the second lies above."""
    lo, hi = wilson_interval(94, 100)
    assert lo < 0.95 < hi
    assert wilson_interval(2314, 2400)[0] > 0.95


def test_each_summary_row_carries_its_interval():
    records = [{"study": "noise", "level": "sx0.02_sv0.1", "status": "completed"}] * 19
    records += [{"study": "noise", "level": "sx0.02_sv0.1", "status": "hit_riser"}]
    (row,) = summarize_records(records)["table"]
    assert row["success_interval_95"] == list(wilson_interval(19, 20))
    assert rate_text(row) == " 95.0 % (76.4-99.1)"


@pytest.mark.parametrize(
    "k, n, field", [(3, 2, "successes"), (-1, 5, "successes"), (0, 0, "trials")]
)
def test_impossible_counts_are_refused_by_name(k, n, field):
    with pytest.raises(InputError, match=field):
        wilson_interval(k, n)
