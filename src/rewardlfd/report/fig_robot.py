"""Figures of the robot's motions (paper Figs. 12-16): ZMP, torques, rewards, snapshots, RTPMs.

Every function takes results of :mod:`rewardlfd.optimise` and returns a
:class:`matplotlib.figure.Figure` (Figure API, no pyplot state); save with
:func:`~rewardlfd.util.io.save_figure`. :func:`save_robot_figures` and
:func:`save_study_figure` do both.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from rewardlfd.report.fig_human import fig_rtpm_pair
from rewardlfd.util.io import save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from rewardlfd.optimise import MotionResult, StudyResult

__all__ = [
    "fig12_zmp_robot",
    "fig13_torque_robot",
    "fig14_reward_robot",
    "fig15_snapshots",
    "fig16_rtpm_human_robot",
    "save_robot_figures",
    "save_study_figure",
]

_JOINTS = ("ankle", "knee", "hip")
_MOTIONS = (("imitation", "tab:blue"), ("innovation", "tab:green"))


def _figure(width: float, height: float) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _liftoff(ax: Axes, result: MotionResult) -> None:
    if np.isfinite(result.liftoff_s):
        ax.axvspan(result.t[0], result.liftoff_s, color="0.9", zorder=0)
        ax.axvline(result.liftoff_s, color="0.5", lw=0.8, ls="--")


def fig12_zmp_robot(imitation: MotionResult, innovation: MotionResult) -> Figure:
    """Fig. 12: ZMP (16) of the imitation (a) and the innovation (b) with the support limits.

    Parameters
    ----------
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two motions.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels; the grey band is before lift-off (the chair carries the body there).
    """
    fig = _figure(9.0, 3.4)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, result, (name, colour), tag in zip(
        axes, (imitation, innovation), _MOTIONS, "ab", strict=True
    ):
        _liftoff(ax, result)
        ax.plot(result.t, 1000.0 * result.zmp, color=colour, label="3-link chain ZMP (16)")
        for lim in result.limits.zmp_m:
            ax.axhline(1000.0 * lim, color="tab:red", ls=":", lw=1.2)
        ax.set_title(f"({tag}) {name}: ZMP margin {1000 * result.margins.zmp_m:.1f} mm")
        ax.set_xlabel("time (s)")
        ax.set_ylim(
            1000.0 * (result.limits.zmp_m[0] - 0.04), 1000.0 * (result.limits.zmp_m[1] + 0.04)
        )
    axes[0].set_ylabel("ZMP x (mm, ankle frame)")
    axes[0].legend(loc="lower right", fontsize=8)
    return fig


def fig13_torque_robot(imitation: MotionResult, innovation: MotionResult) -> Figure:
    """Fig. 13: joint torques (21) of both motions with the torque limits.

    Parameters
    ----------
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two motions.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels, three joints each; limits dotted red.
    """
    fig = _figure(9.0, 3.4)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, result, (name, _), tag in zip(
        axes, (imitation, innovation), _MOTIONS, "ab", strict=True
    ):
        for j, joint in enumerate(_JOINTS):
            ax.plot(result.t, result.tau[:, j], label=joint)
        for lim in set(result.limits.torque_nm):
            ax.axhline(lim, color="tab:red", ls=":", lw=1.2)
            ax.axhline(-lim, color="tab:red", ls=":", lw=1.2)
        ax.set_title(f"({tag}) {name}: torque margin {result.margins.torque_nm:.2f} N·m")
        ax.set_xlabel("time (s)")
    axes[0].set_ylabel("joint torque (N·m)")
    axes[0].legend(loc="lower right", fontsize=8)
    return fig


def fig14_reward_robot(imitation: MotionResult, innovation: MotionResult) -> Figure:
    """Fig. 14: imitation reward, the human RTPM's prediction of it, and the innovation reward.

    Parameters
    ----------
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two motions.

    Returns
    -------
    matplotlib.figure.Figure
        Rewards on the RTPM's steps (lines) and at 1 kHz (faint).
    """
    fig = _figure(6.5, 3.8)
    ax = fig.subplots()
    n = imitation.resampled.size
    ts = np.linspace(imitation.t[0], imitation.t[-1], n)
    ax.plot(imitation.t, imitation.reward, color="tab:blue", alpha=0.25, lw=0.8)
    ax.plot(innovation.t, innovation.reward, color="tab:green", alpha=0.25, lw=0.8)
    ax.plot(ts, imitation.resampled, color="tab:blue",
            label=f"imitation (mean {imitation.mean_reward:.3f})")  # fmt: skip
    ax.plot(ts[1:], imitation.predicted, "o", color="tab:red", ms=3,
            label="predicted if behaving like the humans (9)")  # fmt: skip
    ax.plot(ts, innovation.resampled, color="tab:green",
            label=f"innovation (mean {innovation.mean_reward:.3f})")  # fmt: skip
    ax.set_xlabel("time (s)")
    ax.set_ylabel("reward (31)")
    ax.set_ylim(0.0, 1.02)
    ax.legend(loc="lower right", fontsize=8)
    return fig


def fig15_snapshots(
    imitation: MotionResult, innovation: MotionResult, n_snapshots: int = 8
) -> Figure:
    """Fig. 15: stick-figure snapshots of the 3-link chain standing up, both motions.

    Parameters
    ----------
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two motions.
    n_snapshots : int
        Snapshots per motion, equally spaced in time, drawn side by side.

    Returns
    -------
    matplotlib.figure.Figure
        Two rows; the support is the red bar under each figure.
    """
    fig = _figure(10.0, 4.8)
    axes = fig.subplots(2, 1)
    for ax, result, (name, colour), tag in zip(
        axes, (imitation, innovation), _MOTIONS, "ab", strict=True
    ):
        idx = np.linspace(0, result.t.size - 1, n_snapshots).astype(int)
        points = result.chain.joint_positions(result.q[idx])  # (k, 4, 2)
        spacing = 1.3 * float(sum(result.chain.lengths[:2]))
        lo, hi = result.limits.zmp_m
        for k, i in enumerate(idx):
            dx = k * spacing
            xy = points[k]
            ax.plot(xy[:, 0] + dx, xy[:, 1], "-o", color=colour, ms=3, lw=2)
            ax.plot([lo + dx, hi + dx], [0.0, 0.0], color="tab:red", lw=3)
            ax.text(dx, -0.05, f"{result.t[i]:.2f} s", ha="center", fontsize=7)
        ax.set_aspect("equal")
        ax.set_title(f"({tag}) {name}", loc="left")
        ax.axis("off")
    return fig


def fig16_rtpm_human_robot(
    T_human: ArrayLike,
    T_robot: ArrayLike,
    edges: ArrayLike,
    e: float,
    pe: float,
    p_value: float | None,
    generated: bool,
) -> Figure:
    """Fig. 16: the human RTPM (a) and the robot RTPM of the posture study (b).

    Drawn like Figs. 11 and 17 (:func:`rewardlfd.report.fig_human.fig_rtpm_pair`): reward at
    ``k`` upwards, at ``k + 1`` to the right.

    Parameters
    ----------
    T_human, T_robot : array_like, shape (S, S)
        RTPMs with common bins.
    edges : array_like, shape (S + 1,)
        Bin edges (reward).
    e, pe : float
        (35) and (36) (``pe`` as a fraction).
    p_value : float or None
        Permutation test.
    generated : bool
        The human demonstrations are generated (stated in the title).

    Returns
    -------
    matplotlib.figure.Figure
        Two heat maps.
    """
    label = "generated" if generated else "recorded"
    p = "n/a" if p_value is None else f"{p_value:.3f}"
    return fig_rtpm_pair(
        [T_human, T_robot],
        [edges, edges],
        [f"(a) human ({label} demonstrations)", "(b) robot (posture study)"],
        f"Human vs robot RTPM: e = {e:.4f}, Pe = {100 * pe:.4f} %, permutation p = {p}",
    )


def save_robot_figures(
    imitation: MotionResult,
    innovation: MotionResult,
    study: StudyResult | None,
    generated: bool,
    out_dir: str | Path,
    formats: Sequence[str] = ("png", "svg"),
) -> list[Path]:
    """Write Figs. 12-15 and, with a posture study, Fig. 16 into ``out_dir``.

    Parameters
    ----------
    imitation, innovation : rewardlfd.optimise.MotionResult
        The two motions.
    study : rewardlfd.optimise.StudyResult or None
        The posture study (Fig. 16); None to skip it.
    generated : bool
        The human demonstrations are generated (the label of Fig. 16).
    out_dir : str or Path
        Folder.
    formats : sequence of str, optional
        File formats of each figure (:func:`rewardlfd.util.io.save_figure`).

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")

    written: list[Path] = []
    for name, make in (
        ("fig12_zmp_robot", fig12_zmp_robot),
        ("fig13_torque_robot", fig13_torque_robot),
        ("fig14_reward_robot", fig14_reward_robot),
        ("fig15_snapshots", fig15_snapshots),
    ):
        written += save_figure(make(imitation, innovation), out_dir, name, formats)
    if study is not None:
        written += save_study_figure(study, out_dir, generated, formats)
    return written


def save_study_figure(
    study: StudyResult,
    out_dir: str | Path,
    generated: bool,
    formats: Sequence[str] = ("png", "svg"),
) -> list[Path]:
    """Write Fig. 16 of a :class:`rewardlfd.optimise.StudyResult` into ``out_dir``.

    Parameters
    ----------
    study : rewardlfd.optimise.StudyResult
        The posture study.
    out_dir : str or Path
        Folder.
    generated : bool
        The human demonstrations are generated.
    formats : sequence of str, optional
        File formats (:func:`rewardlfd.util.io.save_figure`).

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib

    matplotlib.use("Agg")

    fig = fig16_rtpm_human_robot(
        study.T_human, study.T_robot, study.edges, study.e, study.pe, study.p_value, generated
    )
    return save_figure(fig, out_dir, "fig16_rtpm_human_robot", formats)
