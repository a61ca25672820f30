# SPDX-License-Identifier: GPL-3.0-or-later
"""Stage timers: exclusive nesting and the summary."""

from __future__ import annotations

import time

from gipsy_cosim.timing import StageTimers


def test_nested_stages_are_exclusive():
    t = StageTimers()
    with t("coupling"):
        time.sleep(0.02)
        with t("dem"):
            time.sleep(0.05)
    assert 0.045 < t.seconds["dem"] < 0.2
    # the outer stage does not count the inner one again (sleep granularity: a few ms)
    assert 0.015 < t.seconds["coupling"] < 0.045
    assert t.calls == {**t.calls, "coupling": 1, "dem": 1}
    s = t.summary(wall=0.1)
    assert "dem" in s and "wall" in s and "coupling overhead" in s


def test_move_charges_a_share_of_one_stage_to_another_and_keeps_the_total():
    # a bound structure call: timed as structure, the share it reports for its state output
    # goes to exchange (gipsy_cosim.bound_structure); the stages still add up to the same total
    t = StageTimers()
    with t("structure"):
        time.sleep(0.02)
    before = t.total
    t.move("structure", "exchange", 0.005)
    assert abs(t.total - before) < 1e-15  # the same sum, to its rounding
    assert t.seconds["exchange"] == 0.005 and t.calls["exchange"] == 1
    assert abs(t.seconds["structure"] - (before - 0.005)) < 1e-15
