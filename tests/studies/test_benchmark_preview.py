"""The preview-limit benchmark (``--quick``): its table, and the checks it makes
(zero preview equal to the no-preview limit, each curve non-increasing)."""

import pandas as pd

from studies import benchmark_preview


def test_quick_benchmark_table(tmp_path):
    assert benchmark_preview.main(["--quick", "--quiet", "--out", str(tmp_path)]) == 0
    table = pd.read_csv(tmp_path / "benchmark_preview.csv")
    cost = table["note"].str.extract(r"J ([0-9.]+)")[0].astype(float)
    rows = dict(zip(table["case"], cost))
    peer = rows["quarter car (front corner), no-preview limit"]
    assert rows["quarter car (front corner), limit, look-ahead 0 s"] == peer
    assert rows["quarter car (front corner), limit, look-ahead 0.1 s"] < peer
    assert rows["half car, limit, look-ahead 0.1 s"] < rows["half car, limit, wheelbase preview"]
    assert (table["seconds"] > 0).all() and table["ratio"].iloc[0] == 1


def test_bad_preview_times(tmp_path):
    assert benchmark_preview.main(["--preview", "0.2", "0.1", "--out", str(tmp_path)]) == 2
