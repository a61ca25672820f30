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
