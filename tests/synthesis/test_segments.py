"""``step_segments``: the split of the merge steps into tasks (docs/theory.md sec. 18.1)."""

from __future__ import annotations

import pytest

from hetform.synthesis import settings, step_segments


@pytest.mark.parametrize("n", [0, 1, 49, 50, 99, 100, 101, 799, 800, 801, 999, 5000])
def test_segments_cover_the_steps_in_order_within_the_limits(n):
    segs = step_segments(n)
    assert [i for a, b in segs for i in range(a, b)] == list(range(n))  # each step once
    assert len(segs) <= settings.STEP_SEGMENTS
    assert all(b - a >= settings.STEP_SEGMENT_MIN for a, b in segs[:-1])
    # up to STEP_SEGMENT_MIN steps: one segment; 51 to 100: two (the second the rest)
    if 0 < n <= settings.STEP_SEGMENT_MIN:
        assert segs == [(0, n)]
    elif settings.STEP_SEGMENT_MIN < n <= 2 * settings.STEP_SEGMENT_MIN:
        assert segs == [(0, settings.STEP_SEGMENT_MIN), (settings.STEP_SEGMENT_MIN, n)]
    # equal lengths but the last: the length is ceil(n / 16), at least 50
    lengths = {b - a for a, b in segs[:-1]}
    assert len(lengths) <= 1
    if lengths:
        assert lengths == {max(settings.STEP_SEGMENT_MIN, -(-n // settings.STEP_SEGMENTS))}


def test_999_steps_are_16_segments_of_63():
    # 999 / 16 = 62.4 -> 63 steps each; 15 x 63 = 945, the last has 54
    segs = step_segments(999)
    assert len(segs) == 16 and segs[0] == (0, 63) and segs[-1] == (945, 999)
