"""The share of the frames sent that a viewer did not present (video.frame_loss): frames after
the viewer's newest report are not known yet, not lost; a viewer that reports nothing for the
window lost all of it; a figure only from 10 frames on."""

from __future__ import annotations

import pytest

from stereotrack.video.frame_loss import unpresented_share

FPS = 30.0
SENT = [k / FPS for k in range(300)]  # 10 s of frames
NOW = 10.0  # the window: [7.2, 9.2] s, 60 frames


def test_every_frame_presented_is_no_loss():
    assert unpresented_share(SENT, [SENT], NOW) == 0.0


def test_reports_still_on_their_way_are_not_loss():
    # the viewer's newest report ends at 8.0 s (its later ones are a one-way delay away):
    # the frames between 8.0 and 9.2 s are not counted, the ones before it all came
    reported = [t for t in SENT if t <= 8.0]
    assert unpresented_share(SENT, [reported], NOW) == 0.0


def test_frames_missing_before_the_newest_report_are_loss():
    shown = [t for i, t in enumerate(SENT) if i % 4]  # every 4th frame missing
    assert unpresented_share(SENT, [shown], NOW) == pytest.approx(0.25, abs=0.02)


def test_a_viewer_that_presents_nothing_in_the_window_lost_all_of_it():
    stalled = [t for t in SENT if t < 6.0]
    assert unpresented_share(SENT, [stalled], NOW) == 1.0
    assert unpresented_share(SENT, [[]], NOW) == 1.0


def test_the_worst_viewer_counts_and_too_few_frames_give_none():
    good, bad = SENT, [t for i, t in enumerate(SENT) if i % 2]
    assert unpresented_share(SENT, [good, bad], NOW) == pytest.approx(0.5, abs=0.02)
    assert unpresented_share(SENT, [], NOW) is None
    assert unpresented_share(SENT[:5], [SENT[:5]], 0.2 + 0.8 + 2.0) is None
