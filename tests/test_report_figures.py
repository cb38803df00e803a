"""Figures of the report: one RTPM orientation, PNG-only output, the animation's frames."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from rewardlfd.model import hoap3_table1, human_chain
from rewardlfd.report.animation import Motion, write_animation
from rewardlfd.report.fig_human import fig_rtpm_pair
from rewardlfd.report.fig_robot import fig12_zmp_robot, fig16_rtpm_human_robot
from rewardlfd.util.io import save_figure


def _rtpm(n: int, rng: np.random.Generator) -> np.ndarray:
    counts = rng.random((n, n)) + 5 * np.eye(n)
    return counts / counts.sum(axis=1, keepdims=True)


def test_fig16_is_drawn_the_way_up_of_figs_11_and_17(rng: np.random.Generator) -> None:
    T_h, T_r, edges = _rtpm(6, rng), _rtpm(6, rng), np.linspace(0.2, 1.0, 7)
    fig16 = fig16_rtpm_human_robot(T_h, T_r, edges, 0.05, 0.05 / 6, 0.01, generated=True)
    fig11 = fig_rtpm_pair([T_h, T_r], [edges, edges], ["a", "b"], "Fig. 11")
    for ours, reference in zip(fig16.axes[:2], fig11.axes[:2], strict=True):
        assert ours.images[0].origin == reference.images[0].origin == "lower"
        assert ours.get_ylim() == reference.get_ylim() and ours.get_ylim()[0] < ours.get_ylim()[1]
        assert ours.get_ylabel() == reference.get_ylabel()
    assert "generated" in fig16.axes[0].get_title()


def test_save_figure_writes_only_the_formats_asked_for(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure()
    fig.subplots().plot([0, 1])
    assert save_figure(fig, tmp_path, "png_only", ("png",)) == [tmp_path / "png_only.png"]
    assert not (tmp_path / "png_only.svg").exists()
    with pytest.raises(ValueError, match="pdf"):
        save_figure(fig, tmp_path, "bad", ("png", "pdf"))


def test_animation_has_every_frame_at_a_readable_size(tmp_path: Path) -> None:
    t = np.linspace(0.0, 2.0, 201)
    s = (0.5 - 0.5 * np.cos(np.pi * t / 2.0))[:, None]
    seated, standing = np.array([0.3, -1.6, 1.3]), np.zeros(3)
    q = seated + s * (standing - seated)
    motions = [
        Motion("human", human_chain(70.0, (0.45, 0.45, 0.35)), t, q, (-0.05, 0.15)),
        Motion("robot", hoap3_table1(), t, q, (-0.04, 0.08)),
    ]
    path = write_animation(tmp_path / "a.gif", motions, n_frames=12, fps=10)
    with Image.open(path) as gif:
        assert gif.n_frames == 12
        # 90 dpi, 3.6 in per panel: labels of 10-11 pt are ~13 px high
        assert gif.size[0] >= 300 * len(motions)
    with pytest.raises(ValueError, match="at least one motion"):
        write_animation(tmp_path / "none.gif", [])


def test_animation_palette_keeps_frequent_colours_exactly(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    from rewardlfd.report.animation import _write_gif

    # a background of a few colours that every frame shares, and a moving block of 300 more
    frames = []
    base = rng.integers(0, 4, (40, 50))[..., None] * np.array([60, 50, 40], dtype=np.uint8)
    rare = rng.integers(0, 256, (300, 3), dtype=np.uint8)
    for k in range(5):
        frame = base.astype(np.uint8).copy()
        frame[k : k + 15, 10:30] = rare[:300].reshape(15, 20, 3)
        frames.append(frame)
    _write_gif(tmp_path / "p.gif", frames, fps=10)
    with Image.open(tmp_path / "p.gif") as gif:
        assert gif.n_frames == len(frames)
        decoded = []
        for k in range(gif.n_frames):
            gif.seek(k)
            decoded.append(np.asarray(gif.convert("RGB")).astype(int))
    for frame, got in zip(frames, decoded, strict=True):
        outside = np.ones(frame.shape[:2], dtype=bool)
        outside[:20, 10:30] = False
        assert np.array_equal(got[outside], frame[outside])  # the shared scene exactly
        # every other colour is drawn as a palette colour close to it
        assert np.abs(got - frame).max() < 128


def _motion(name: str) -> SimpleNamespace:
    t = np.linspace(0.0, 3.0, 301)
    return SimpleNamespace(
        kind=name,
        t=t,
        zmp=0.02 * np.sin(t),
        liftoff_s=0.45,
        limits=SimpleNamespace(zmp_m=(-0.03, 0.07)),
        margins=SimpleNamespace(zmp_m=0.011, zmp_required_m=0.01),
    )


def test_fig12_draws_the_fullbody_cop_beside_the_chain_zmp() -> None:
    imitation, innovation = _motion("imitation"), _motion("innovation")
    t = np.linspace(0.0, 3.0, 151)
    cop = {"imitation": (t, np.full(t.size, 0.01), 0.6)}
    fig = fig12_zmp_robot(imitation, innovation, cop)  # type: ignore[arg-type]
    labels = [line.get_label() for line in fig.axes[0].get_legend().get_lines()]
    assert labels == [
        "3-link seat-off 0.45 s",
        "3-link chain ZMP (16)",
        "full-body sole COP (MuJoCo)",
        "full-body seat-off 0.60 s",
        "sole edges",
        "edges less the 10 mm margin",
    ]
    cop_line = next(li for li in fig.axes[0].lines if li.get_label().startswith("full-body sole"))
    np.testing.assert_allclose(cop_line.get_ydata(), 10.0)  # mm
    # the innovation has no execution: its panel shows the chain alone
    other = [line.get_label() for line in fig.axes[1].get_legend().get_lines()]
    assert not any(label.startswith("full-body") for label in other)
    margins = sorted(
        li.get_ydata()[0] for li in fig.axes[0].lines if li.get_color() == "tab:orange"
    )
    np.testing.assert_allclose(margins, [-20.0, 60.0])
