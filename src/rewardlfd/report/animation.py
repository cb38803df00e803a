"""An animated GIF of a human demonstration and of the robot standing up, side by side.

Every panel is drawn at one scale, so the human and the robot appear at their true relative size;
each has the ground, its foot support, a chair whose seat is at the hip height of the initial
(seated) posture, a scale bar and its own clock.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rewardlfd.model import Chain
from rewardlfd.util.io import atomic_replace

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["Motion", "scale_bar_length", "write_animation"]


@dataclass(frozen=True)
class Motion:
    """One chain motion to animate.

    Parameters
    ----------
    title : str
        Panel title.
    chain : Chain
        The body that moves.
    t : ndarray, shape (n,)
        Time (s).
    q : ndarray, shape (n, 3)
        Joint angles (rad).
    support : tuple of float
        ZMP support interval (heel, toe) in the ankle frame (m), drawn as the foot.
    """

    title: str
    chain: Chain
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    support: tuple[float, float]


def scale_bar_length(span_m: float) -> float:
    """Choose a round scale-bar length near a quarter of ``span_m``: 1, 2 or 5 × 10^k m.

    Parameters
    ----------
    span_m : float
        Width of the drawing, m.

    Returns
    -------
    float
        The bar's length, m.

    Examples
    --------
    >>> scale_bar_length(2.0), scale_bar_length(0.9), scale_bar_length(0.3)
    (0.5, 0.2, 0.05)
    """
    if not (np.isfinite(span_m) and span_m > 0):
        raise ValueError(f"span_m must be positive, got {span_m}")
    target = span_m / 4.0
    decade = 10.0 ** np.floor(np.log10(target))
    best = max(m for m in (1.0, 2.0, 5.0) if m * decade <= target)
    return float(best * decade)


def _draw_scene(ax: Axes, motion: Motion, start: NDArray[np.float64], bar_m: float) -> None:
    """Ground, foot support, chair (seat at the seated hip height) and a scale bar."""
    lengths = motion.chain.lengths
    x0, x1 = ax.get_xlim()
    ax.axhline(0.0, color="0.35", lw=1.2, zorder=1)
    ax.fill_between([x0, x1], [0.0, 0.0], [-1.0, -1.0], color="0.92", zorder=0)
    ax.plot(motion.support, [0.0, 0.0], color="k", lw=5, solid_capstyle="butt", zorder=3)
    hip_x, hip_z = start[2]
    rear = hip_x - 0.45 * lengths[1]
    front = hip_x + 0.4 * lengths[1]
    back = hip_z + 0.6 * lengths[2]
    # seat, back rest with rear leg, front leg
    for xs, zs in (([rear, front], [hip_z, hip_z]), ([rear, rear], [0.0, back]),
                   ([front, front], [0.0, hip_z])):  # fmt: skip
        ax.plot(xs, zs, color="tab:brown", lw=2.5, solid_capstyle="round", zorder=2)
    y0, y1 = ax.get_ylim()
    bx, by = x0 + 0.06 * (x1 - x0), y1 - 0.08 * (y1 - y0)
    ax.plot([bx, bx + bar_m], [by, by], color="k", lw=3, solid_capstyle="butt")
    label = f"{bar_m:g} m" if bar_m >= 0.1 else f"{100 * bar_m:g} cm"
    ax.text(bx + bar_m / 2, by - 0.02 * (y1 - y0), label, ha="center", va="top", fontsize=10)


def write_animation(
    path: str | Path, motions: Sequence[Motion], n_frames: int = 60, fps: int = 20
) -> Path:
    """Write an animated GIF of several motions played together, each in its own panel.

    Each motion is sampled at ``n_frames`` instants spread over its own duration, so motions of
    different lengths start and end together; every panel shows its own time. All panels share
    one scale (true relative size) and carry ground, foot support, chair and a scale bar. The
    file is written atomically.

    Parameters
    ----------
    path : str or Path
        Destination ``.gif``.
    motions : sequence of Motion
        The motions, one panel each.
    n_frames : int, optional
        Number of frames.
    fps : int, optional
        Frames per second of the GIF.

    Returns
    -------
    Path
        The written file.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not motions:
        raise ValueError("write_animation needs at least one motion")
    path = Path(path)
    reach = max(float(sum(m.chain.lengths)) for m in motions)
    bar_m = scale_bar_length(1.5 * reach)
    fig = Figure(figsize=(3.6 * len(motions), 3.5), dpi=90, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(motions), squeeze=False, sharex=True, sharey=True)[0]
    lines = []
    clocks = []
    frames = []
    for ax, motion in zip(axes, motions, strict=True):
        idx = np.linspace(0, len(motion.t) - 1, n_frames).round().astype(int)
        pos = motion.chain.joint_positions(motion.q[idx])
        frames.append((pos, motion.t[idx] - motion.t[0]))
        ax.set_xlim(-0.75 * reach, 0.75 * reach)
        ax.set_ylim(-0.06 * reach, 1.1 * reach)
        ax.set_aspect("equal")
        ax.set_title(motion.title, fontsize=11)
        ax.set_xticks([])
        ax.set_yticks([])
        _draw_scene(ax, motion, pos[0], bar_m)
        (line,) = ax.plot([], [], "-o", color="tab:blue", lw=3, ms=5, zorder=4, animated=True)
        lines.append(line)
        clocks.append(ax.text(0.97, 0.96, "", transform=ax.transAxes, ha="right", va="top",
                              fontsize=10, animated=True))  # fmt: skip
    fig.suptitle("one scale for every panel (true relative size)", fontsize=10)
    # The scene is drawn (and laid out) once; every frame redraws only the figures and clocks
    # over it, which is what a full redraw would give, at a fraction of the cost.
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    rgb = []
    for k in range(n_frames):
        canvas.restore_region(background)
        for line, clock, (pos, t) in zip(lines, clocks, frames, strict=True):
            line.set_data(pos[k, :, 0], pos[k, :, 1])
            clock.set_text(f"t = {t[k]:.2f} s")
            fig.draw_artist(line)
            fig.draw_artist(clock)
        rgb.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".gif", dir=path.parent)
    os.close(fd)
    try:
        _write_gif(tmp, rgb, fps)
        atomic_replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _write_gif(path: str | Path, frames: Sequence[NDArray[np.uint8]], fps: int) -> None:
    """Write RGB frames as a looping GIF in one palette: the 256 most frequent colours.

    The frames share the scene and the figures' few colours: the most frequent 256 of them hold
    nearly every pixel exactly, and each remaining colour is drawn as its nearest palette entry.
    One palette and a table lookup per frame cost a fraction of quantising every frame anew.
    """
    from PIL import Image

    packed = [
        (f[..., 0].astype(np.uint32) << 16) | (f[..., 1].astype(np.uint32) << 8) | f[..., 2]
        for f in frames
    ]
    colours = Image.fromarray(np.concatenate(frames, axis=0)).getcolors(1 << 24)
    if colours is None:  # pragma: no cover - getcolors returns None only above maxcolors
        raise RuntimeError("more colours than an RGB image can hold")
    colours.sort(key=lambda item: -item[0])
    present = np.array([c for _, c in colours], dtype=np.int64)  # most frequent first
    palette = present[:256]
    nearest = np.argmin(((present[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2), axis=1)
    lookup = np.zeros(1 << 24, dtype=np.uint8)
    lookup[(present[:, 0] << 16) | (present[:, 1] << 8) | present[:, 2]] = nearest
    flat = np.zeros((256, 3), dtype=np.uint8)
    flat[: len(palette)] = palette
    images = []
    for key in packed:
        image = Image.frombytes("P", (key.shape[1], key.shape[0]), lookup[key].tobytes())
        image.putpalette(flat.ravel().tolist())
        images.append(image)
    images[0].save(
        path, format="GIF", save_all=True, append_images=images[1:],
        duration=int(1000 / fps), loop=0,
    )  # fmt: skip
