"""The video's rate control: the bitrate down on a queue or heavy loss, up when clean, never
over a REMB; the size down as the bitrate falls (the frame rate last); a lossy link's random
loss is no congestion but turns on redundancy; a silence changes nothing and asks for a key
frame when the reports come back."""

from __future__ import annotations

from stereotrack.video.rate_control import VideoFeedback, VideoRateControl

SIZE = (2560, 720)


def _run(ctl, t0, t1, **fb):
    d = None
    t = t0
    while t < t1:
        d = ctl.update(VideoFeedback(t, t_report_s=t, **fb))
        t += 0.5
    return d, t


def test_a_queue_lowers_the_bitrate_then_the_size_and_a_clean_link_raises_them():
    ctl = VideoRateControl(SIZE, 30.0, start_bps=4e6, max_bps=6e6, loss_redundant=None)
    _run(ctl, 0.0, 3.0, loss=0.0, rtt_s=0.30)  # the round trip's minimum
    assert ctl.rung == 0
    d, t = _run(ctl, 3.0, 12.0, loss=0.0, rtt_s=0.60)  # 300 ms of queue
    assert d.bitrate_bps < 1.5e6 and d.scale < 1.0 and d.fps_divisor == 1
    low = d.bitrate_bps
    d, t = _run(ctl, t, t + 40.0, loss=0.0, rtt_s=0.30)
    assert d.bitrate_bps > 2 * low and d.bitrate_bps <= 6e6


def test_one_stall_is_no_congestion_and_random_loss_turns_on_redundancy():
    ctl = VideoRateControl(SIZE, 30.0, start_bps=4e6)
    _run(ctl, 0.0, 3.0, loss=0.0, latency_s=0.2)
    ctl.update(VideoFeedback(3.0, loss=0.0, latency_s=0.6, t_report_s=3.0))  # a stall
    d, _ = _run(ctl, 3.5, 6.0, loss=0.0, latency_s=0.2)
    assert d.bitrate_bps == 4e6
    d, _ = _run(ctl, 6.0, 12.0, loss=0.015, latency_s=0.2)  # 1.5 % random loss: two copies
    assert d.redundancy == 2 and d.bitrate_bps == ctl.bitrate_bps / 2 >= 2e6
    d, _ = _run(ctl, 12.0, 18.0, loss=0.03, latency_s=0.2)  # 3 %: three
    assert d.redundancy == 3 and d.bitrate_bps == ctl.bitrate_bps / 3
    d, _ = _run(ctl, 18.0, 24.0, loss=0.012, latency_s=0.2)  # the loss it hides is there still
    assert d.redundancy == 3


def test_a_remb_says_how_far_not_whether_and_the_frame_rate_goes_last():
    ctl = VideoRateControl(SIZE, 30.0, start_bps=4e6, loss_redundant=None)
    d, t = _run(ctl, 0.0, 5.0, loss=0.0, remb_bps=1e6)  # clean: a low REMB alone does nothing
    assert d.bitrate_bps >= 4e6
    before = ctl.bitrate_bps
    d, t = _run(ctl, t, t + 0.5, loss=0.2, remb_bps=1.5e6)  # congested: towards the REMB
    assert d.bitrate_bps == max(1.5e6, before / 2) < 0.7 * before
    d, t = _run(ctl, t, t + 60.0, loss=0.4)
    assert d.bitrate_bps == ctl.min_bps and d.scale == ctl.scales[-1] and d.fps_divisor >= 2


def test_a_silence_changes_nothing_and_asks_for_a_key_frame_after():
    ctl = VideoRateControl(SIZE, 30.0, start_bps=4e6)
    _run(ctl, 0.0, 3.0, loss=0.0, rtt_s=0.3)
    before = ctl.bitrate_bps
    for t in (3.0, 3.5, 4.0, 4.5, 5.0):  # no report since 1.5 s
        d = ctl.update(VideoFeedback(t, loss=0.5, rtt_s=2.0, t_report_s=1.5))
        assert not d.key_frame and ctl.bitrate_bps == before
    assert ctl.update(VideoFeedback(5.5, loss=0.0, rtt_s=0.3, t_report_s=5.5)).key_frame
    # the first reports after it count the cut's losses: no decrease for them
    ctl.update(VideoFeedback(6.0, loss=0.6, rtt_s=0.3, t_report_s=6.0))
    assert ctl.bitrate_bps == before


def test_a_busy_machine_takes_the_size_down_and_keeps_it_there_on_a_clean_link():
    ctl = VideoRateControl((1280, 480), 25.0, start_bps=4e6, max_bps=8e6, loss_redundant=None)
    # the set-up's CPU (the first warmup_s) is no reason
    d, t = _run(ctl, 0.0, 3.0, loss=0.0, rtt_s=0.3, cpu_share=1.2, encode_share=0.2)
    top = ctl.rung
    d, t = _run(ctl, t, 5.0, loss=0.0, rtt_s=0.3, cpu_share=0.3, encode_share=0.2)
    assert ctl.rung == top
    d, t = _run(ctl, t, t + 1.0, loss=0.0, rtt_s=0.3, cpu_share=0.9, encode_share=0.6)
    assert ctl.rung == top + 1 and ctl.history[-1][3] == "cpu 90%"  # two updates over
    _run(ctl, t, t + 1.0, loss=0.0, rtt_s=0.3, cpu_share=0.2, encode_share=0.01)
    assert not ctl.cpu_affords(top)  # not up again for ceiling_s, however cheap it looks now
    # a clean link would take it up again; the encoder's share, scaled back up, forbids it
    enc = 0.6 * 0.75 ** 2
    d, t = _run(ctl, t, t + 60.0, loss=0.0, rtt_s=0.3, cpu_share=0.2 + enc, encode_share=enc)
    assert ctl.rung == top + 1 and not ctl.cpu_affords(top)
    assert d.bitrate_bps == 8e6  # the bitrate climbed: only the size is held
    # the rest of the process (per packet) does not scale with the pixels: a small encoder's
    # share lets the size up again
    d, t = _run(ctl, t, t + 30.0, loss=0.0, rtt_s=0.3, cpu_share=0.5, encode_share=0.05)
    assert ctl.rung == top and ctl.cpu_affords(top)
    # one stalled update is no reason
    ctl2 = VideoRateControl((1280, 480), 25.0, start_bps=4e6, loss_redundant=None)
    _run(ctl2, 0.0, 6.0, loss=0.0, rtt_s=0.3, cpu_share=0.3, encode_share=0.2)
    r = ctl2.rung
    ctl2.update(VideoFeedback(6.0, loss=0.0, rtt_s=0.3, t_report_s=6.0, cpu_share=1.5,
                              encode_share=1.0))
    _run(ctl2, 6.5, 8.0, loss=0.0, rtt_s=0.3, cpu_share=0.3, encode_share=0.2)
    assert ctl2.rung == r


def test_below_the_capacity_a_queue_came_at_the_bitrate_stays_a_while():
    """A queue at 2 Mbit/s: back up to 85 % of it, no further for ceiling_s (a climb past the
    capacity is a latency peak each time), then up again; a loss burst is no capacity."""
    ctl = VideoRateControl((1280, 480), 25.0, start_bps=2e6, max_bps=6e6, loss_redundant=None)
    _run(ctl, 0.0, 3.0, loss=0.0, rtt_s=0.3)
    d, t = _run(ctl, 3.0, 4.5, loss=0.0, rtt_s=0.6)  # a queue at 2 Mbit/s
    assert ctl.ceiling_bps == 2e6 and d.bitrate_bps < 2e6
    d, t = _run(ctl, t, 30.0, loss=0.0, rtt_s=0.3)
    assert 0.85 * 2e6 / 1.15 <= d.bitrate_bps <= 0.85 * 2e6  # the last step, if under 8 %, not
    d, t = _run(ctl, t, 60.0, loss=0.0, rtt_s=0.3)
    assert ctl.ceiling_bps is None and d.bitrate_bps > 2e6
    ctl2 = VideoRateControl((1280, 480), 25.0, start_bps=2e6, loss_redundant=None)
    _run(ctl2, 0.0, 3.0, loss=0.0, rtt_s=0.3)
    _run(ctl2, 3.0, 4.5, loss=0.3, rtt_s=0.3)  # a loss burst
    assert ctl2.ceiling_bps is None


def test_frames_not_presented_are_a_congestion_the_copies_hide_never_a_reason_for_more():
    """Three copies of each packet into a full link: the receiver's report sees no loss, but a
    quarter of the frames never shows: the bitrate goes down, the copies stay as they are."""
    ctl = VideoRateControl((1280, 480), 25.0, start_bps=4e6, max_bps=6e6)
    _run(ctl, 0.0, 4.0, loss=0.015, rtt_s=0.3)
    assert ctl.redundancy == 2
    before = ctl.bitrate_bps
    d, _ = _run(ctl, 4.0, 6.0, loss=0.0, rtt_s=0.3, frame_loss=0.25)
    assert d.bitrate_bps < before and ctl.redundancy == 2


def test_at_the_floor_the_copies_the_loss_needs_stay_and_the_frame_rate_goes():
    """Congested by frames unshown at the lowest bitrate on the smallest rung, the receiver's
    report at 3 % loss: the three copies stay (one less broke more frames, and the next report
    put it back: a key frame each time), the frame rate is halved instead."""
    ctl = VideoRateControl(SIZE, 25.0, start_bps=2e6, max_bps=2e6)
    _run(ctl, 0.0, 4.0, loss=0.03, rtt_s=0.3)
    assert ctl.redundancy == 3
    copies = set()
    t = 4.0
    while t < 60.0:
        ctl.update(VideoFeedback(t, t_report_s=t, loss=0.03, rtt_s=0.3, frame_loss=1.0))
        copies.add(ctl.redundancy)
        t += 0.5
    assert ctl.bitrate_bps == ctl.min_bps and ctl.rung == len(ctl.scales) - 1
    assert copies == {3} and ctl.fps_divisor >= 2
