"""metrics.png: reward and loss smoothed, ε drawn raw (a schedule is not noise)."""

from __future__ import annotations

import csv

import numpy as np

from palace.runlog import FIELDS, plot_metrics


def test_epsilon_is_plotted_raw_and_the_others_with_their_moving_average(tmp_path, monkeypatch):
    # Imported here, not at the top: matplotlib costs ~1.4 CPU-s to import, which every pytest
    # worker would pay while collecting, not only the one that runs this test.
    from matplotlib.figure import Figure

    n = 60
    epsilon = [max(0.1, 0.995 * 0.9 ** k) for k in range(n)]
    path = tmp_path / "metrics.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=FIELDS)
        writer.writeheader()
        for k in range(n):
            writer.writerow({"episode": k + 1, "step": 100 * k, "frames": 400 * k,
                             "total_reward": (-1) ** k * k, "mean_loss": 1 / (k + 1),
                             "epsilon": f"{epsilon[k]:.6g}", "length": 100, "wall_time": k})
    figures: list[Figure] = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    png = plot_metrics(path, tmp_path / "metrics.png", window=10)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    axes = {ax.get_title(): ax for ax in figures[0].axes}
    eps_lines = axes["ε after the episode"].get_lines()
    assert len(eps_lines) == 1, "ε gets one line, its raw values"
    np.testing.assert_allclose(eps_lines[0].get_ydata(), epsilon, rtol=1e-5)
    assert len(eps_lines[0].get_xdata()) == n
    reward_lines = axes["total reward per episode"].get_lines()
    assert len(reward_lines) == 2 and len(reward_lines[1].get_xdata()) == n - 10 + 1
