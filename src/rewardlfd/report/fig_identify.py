"""Fig. 4 of the paper: measured vs chain ZMP of the HOAP-3 stand-up used in the identification.

:func:`fig_zmp_identification` takes arrays and returns a :class:`matplotlib.figure.Figure` built
with the object API; :func:`save_identification_figure` renders it from a
:class:`rewardlfd.hoap3.Identification` with :func:`rewardlfd.util.io.save_figure`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from rewardlfd.util.io import save_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from rewardlfd.hoap3 import Identification

__all__ = ["FIGURE_NAME", "fig_zmp_identification", "save_identification_figure"]

FIGURE_NAME = "fig04_zmp_identification"


def fig_zmp_identification(
    t: ArrayLike,
    zmp_measured: ArrayLike,
    zmp_identified: ArrayLike,
    zmp_table1: ArrayLike,
    limits: Sequence[float],
    liftoff_s: float | None = None,
    rmse_m: tuple[float, float] | None = None,
) -> Figure:
    """Fig. 4: measured ZMP against the ZMP (16) of Table 1's and the identified chain.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time from the first sample (s).
    zmp_measured, zmp_identified, zmp_table1 : array_like, shape (n,)
        ZMP in the ankle frame (m): force sensors (mean of both feet), identified chain, Table 1.
    limits : (lo, hi)
        Support zone (m), drawn dotted red as in the paper.
    liftoff_s : float, optional
        Lift-off time (s), marked; the chair carries part of the weight before it.
    rmse_m : (identified, table1), optional
        ZMP RMSE of both chains on the fitted samples (m), shown in the legend.

    Returns
    -------
    matplotlib.figure.Figure
        One panel, ZMP in mm against time.
    """
    from matplotlib.figure import Figure

    t_arr = np.asarray(t, dtype=float)
    fig = Figure(figsize=(7.0, 3.8), layout="constrained")
    ax = fig.add_subplot()
    ident_label = "identified chain"
    table_label = "Table 1 chain"
    if rmse_m is not None:
        ident_label += f" (RMSE {1000 * rmse_m[0]:.1f} mm)"
        table_label += f" (RMSE {1000 * rmse_m[1]:.1f} mm)"
    ax.plot(t_arr, 1000 * np.asarray(zmp_measured), color="black", lw=1.5, label="measured")
    ax.plot(t_arr, 1000 * np.asarray(zmp_identified), color="tab:blue", lw=1.5, label=ident_label)
    ax.plot(
        t_arr, 1000 * np.asarray(zmp_table1), color="tab:green", lw=1.2, ls="--", label=table_label
    )
    for k, value in enumerate(limits):
        ax.axhline(
            1000 * value, color="red", ls=":", lw=1.2, label="support limits" if k == 0 else None
        )
    if liftoff_s is not None:
        ax.axvline(liftoff_s, color="grey", lw=0.8, ls="-.", label="lift-off (leaves the chair)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("sagittal ZMP (mm, ankle frame)")
    ax.set_title("HOAP-3 stand-up: measured vs chain ZMP (recorded data)")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def save_identification_figure(
    result: Identification, out_dir: str | Path, formats: Sequence[str] = ("png", "svg")
) -> list[Path]:
    """Render Fig. 4 of an identification into ``out_dir`` (PNG and SVG).

    Parameters
    ----------
    result : Identification
        The identification.
    out_dir : str or Path
        Destination folder.
    formats : sequence of str, optional
        File formats (:func:`rewardlfd.util.io.save_figure`).

    Returns
    -------
    list of Path
        The written files.
    """
    fig = fig_zmp_identification(
        result.t,
        result.zmp_measured,
        result.zmp_identified,
        result.zmp_table1,
        result.zmp_limits_m,
        liftoff_s=result.liftoff_s,
        rmse_m=(result.zmp_rmse_m, result.table1_zmp_rmse_m),
    )
    return save_figure(fig, out_dir, FIGURE_NAME, formats)
