"""Fig. 5: the measured COP, the seat-off marks and the chair phase are drawn."""

from __future__ import annotations

import numpy as np

from rewardlfd.report.fig_human import fig_zmp_human


def test_fig5_overlays_cop_marks_seat_off_and_shades_the_chair_phase() -> None:
    t = np.linspace(0.0, 1.5, 151)
    zmp = np.vstack([np.tanh(4 * (t - 0.6)) * 0.1, np.tanh(4 * (t - 0.7)) * 0.1])
    cop = np.where(t >= 0.3, 0.05, np.nan)[None, :].repeat(2, axis=0)
    fig = fig_zmp_human(
        t, zmp, (-0.07, 0.13), "test", False, seat_off_s=[0.6, 0.7], cop=cop, model="segments"
    )
    (ax,) = fig.axes
    labels = [line.get_label() for line in ax.get_lines()]
    assert "measured COP (force plates)" in labels
    assert labels.count("seat-off") == 1  # one legend entry for the marks of both trials
    seat_marks = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert sorted(float(line.get_xdata()[0]) for line in seat_marks) == [0.6, 0.7]
    # Chair phase: shaded from the onset to the first seat-off, then to the last one.
    spans = sorted(p.get_x() for p in ax.patches)
    assert spans == [0.0, 0.6]
    assert "segment model" in ax.get_title() and "recorded" in ax.get_title()
    # Without forces nothing is drawn for the COP.
    plain = fig_zmp_human(t, zmp, (-0.07, 0.13), "test", True, seat_off_s=[0.6, 0.7])
    assert "measured COP (force plates)" not in [ln.get_label() for ln in plain.axes[0].get_lines()]
    assert "generated" in plain.axes[0].get_title()
