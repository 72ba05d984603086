"""design.study.figures.envelope: a time history at a figure's resolution.

Checked against numpy on a signal with a known extreme in every bin: a sine
of 50 periods sampled at 20,000 points, cut by hand into 100 bins of 200
samples, whose min and max per bin are computed here.
"""

import numpy as np
import pandas as pd

from design.study.figures import envelope


def test_envelope_keeps_each_bins_min_and_max_in_their_order():
    n, bins = 20000, 100
    t = np.arange(n) / n  # 200 samples per bin of 1/100
    y = np.sin(2 * np.pi * 50 * t) + t
    frame = pd.DataFrame({"t": t, "y": y, "label": "a"})
    env = envelope(frame, bins=bins)
    assert list(env.columns) == ["t", "y", "label"] and len(env) == 2 * bins
    blocks = y.reshape(bins, n // bins)
    pairs = env["y"].to_numpy().reshape(bins, 2)
    np.testing.assert_array_equal(pairs.min(axis=1), blocks.min(axis=1))
    np.testing.assert_array_equal(pairs.max(axis=1), blocks.max(axis=1))
    rising = blocks.argmin(axis=1) < blocks.argmax(axis=1)
    np.testing.assert_array_equal(pairs[:, 0] == blocks.min(axis=1), rising)
    np.testing.assert_array_equal(env["t"].to_numpy().reshape(bins, 2),
                                  t.reshape(bins, -1)[:, [0, -1]])
    assert (env["label"] == "a").all()


def test_envelope_by_group_and_short_frames():
    t = np.arange(5000) * 1e-3
    frame = pd.concat([pd.DataFrame({"road": r, "t": t, "y": k * t}) for k, r in
                       enumerate(("random", "step"), 1)], ignore_index=True)
    env = envelope(frame, bins=100, by="road")
    assert list(env["road"].unique()) == ["random", "step"] and len(env) == 400
    step = env[env.road == "step"]
    assert step["y"].max() == 2 * t[-1] and step["y"].min() == 0.0
    short = frame.iloc[:150]
    assert envelope(short, bins=100) is short  # no more rows than the envelope would have
