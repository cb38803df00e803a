"""A diagnostic of the force sensors: their affine calibration against the simulated COP.

The replay's physical number is the raw difference between the simulated sole COP and the
sensors' ZMP (:attr:`rewardlfd.fullbody.Replay.cop_rmse_m`). This module asks how much of it a
scale and an offset of the sensors would explain: ``measured ≈ a + b · simulated`` fitted by
least squares on one contiguous half (in time) of the samples after lift-off and evaluated on
the other half, then the other way round (two folds). The calibrated numbers never replace
the raw one; they are reported beside it, on the same held-out samples.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MIN_HALF_SAMPLES", "sensor_calibration", "static_calibration"]

FloatArray = NDArray[np.float64]

MIN_HALF_SAMPLES = 10
"""Fewest samples in each half for the two folds (a line through fewer is not a calibration)."""


def _stats(diff: FloatArray) -> dict[str, float]:
    return {
        "rmse_m": float(np.sqrt(np.mean(diff**2))),
        "max_m": float(np.max(np.abs(diff))),
        "mean_m": float(np.mean(diff)),
    }


def _rmse(diff: FloatArray) -> float:
    d = diff[np.isfinite(diff)]
    return float(np.sqrt(np.mean(d**2))) if d.size else float("nan")


def _span(part: NDArray[np.intp], first_sample: int) -> list[int]:
    """``[first, last + 1)`` of a half in log samples."""
    return [first_sample + int(part[0]), first_sample + int(part[-1]) + 1]


def sensor_calibration(
    simulated: ArrayLike,
    measured: ArrayLike,
    chains: Mapping[str, ArrayLike] | None = None,
    *,
    first_sample: int = 0,
    min_half_samples: int = MIN_HALF_SAMPLES,
) -> dict[str, Any]:
    """Fit ``measured ≈ a + b · simulated`` on one half of the samples, test on the other.

    The finite samples (both series finite) are split in two contiguous halves in time. Fold 1
    fits on the first half and is evaluated on the second, fold 2 the other way round. On each
    held-out half the calibrated simulated COP ``a + b · simulated`` minus the measured ZMP is
    compared with the raw ``simulated − measured`` and with each chain's ``zmp − measured``.

    Parameters
    ----------
    simulated : array-like, shape (n,)
        The simulated COP (m), NaN where it is undefined (an unloaded foot).
    measured : array-like, shape (n,)
        The sensors' ZMP at the same samples (m).
    chains : mapping of str to array-like, shape (n,), optional
        Other models' ZMP at the same samples (m), compared raw on the held-out samples.
    first_sample : int, optional
        Index of ``simulated[0]`` in the log, for the halves' sample ranges.
    min_half_samples : int, optional
        Fewest finite samples in each half; fewer give a skipped diagnostic.

    Returns
    -------
    dict
        ``samples`` (finite samples), and either ``skipped`` (the reason) or: ``folds`` (two
        dicts: ``fit_samples`` and ``test_samples`` as ``[first, last + 1)`` log indices,
        ``a_m``, ``b``, ``fit_rmse_m`` (in-sample), ``calibrated`` and ``raw`` (``rmse_m``,
        ``max_m``, ``mean_m`` on the held-out half), ``chain_rmse_m``); ``held_out`` (every
        sample predicted by the fold that did not fit it: ``calibrated``, ``raw``,
        ``chain_rmse_m``); ``in_sample`` (``a_m``, ``b``, ``rmse_m`` of one fit on all samples,
        for comparison only).

    Examples
    --------
    >>> import numpy as np
    >>> sim = np.linspace(-0.02, 0.04, 200)
    >>> out = sensor_calibration(sim, -0.02 + 1.5 * sim)
    >>> [round(f["b"], 6) for f in out["folds"]], round(out["held_out"]["calibrated"]["rmse_m"], 9)
    ([1.5, 1.5], 0.0)
    >>> sensor_calibration(sim[:5], sim[:5])["skipped"]
    'too few samples after lift-off for two folds: 5 (at least 2 × 10)'
    """
    x = np.asarray(simulated, dtype=float)
    y = np.asarray(measured, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(
            f"simulated and measured: two series of one shape, got {x.shape} and {y.shape}"
        )
    others = {name: np.asarray(z, dtype=float) for name, z in (chains or {}).items()}
    for name, z in others.items():
        if z.shape != x.shape:
            raise ValueError(f"chain {name!r}: shape {x.shape} as the COP, got {z.shape}")
    idx = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    out: dict[str, Any] = {"samples": int(idx.size)}
    half = idx.size // 2
    if half < min_half_samples:
        out["skipped"] = (
            f"too few samples after lift-off for two folds: {idx.size} "
            f"(at least 2 × {min_half_samples})"
        )
        return out
    halves = (idx[:half], idx[half:])
    for k, part in enumerate(halves):
        if np.ptp(x[part]) == 0.0:
            out["skipped"] = f"the simulated COP is constant on half {k + 1}: no scale to fit"
            return out
    predicted = np.full(x.shape, np.nan)
    folds = []
    for fit, test in (halves, halves[::-1]):
        b, a = np.polyfit(x[fit], y[fit], 1)
        calibrated = a + b * x
        predicted[test] = calibrated[test]
        folds.append(
            {
                "fit_samples": _span(fit, first_sample),
                "test_samples": _span(test, first_sample),
                "a_m": float(a),
                "b": float(b),
                "fit_rmse_m": _rmse(calibrated[fit] - y[fit]),
                "calibrated": _stats(calibrated[test] - y[test]),
                "raw": _stats(x[test] - y[test]),
                "chain_rmse_m": {name: _rmse(z[test] - y[test]) for name, z in others.items()},
            }
        )
    out["folds"] = folds
    out["held_out"] = {
        "calibrated": _stats(predicted[idx] - y[idx]),
        "raw": _stats(x[idx] - y[idx]),
        "chain_rmse_m": {name: _rmse(z[idx] - y[idx]) for name, z in others.items()},
    }
    b_all, a_all = np.polyfit(x[idx], y[idx], 1)
    out["in_sample"] = {
        "a_m": float(a_all),
        "b": float(b_all),
        "rmse_m": _rmse(a_all + b_all * x[idx] - y[idx]),
    }
    return out


def static_calibration(
    simulated: ArrayLike,
    measured: ArrayLike,
    static: ArrayLike,
    *,
    first_sample: int = 0,
    min_half_samples: int = MIN_HALF_SAMPLES,
) -> dict[str, Any]:
    """Fit each foot's sensors ``measured ≈ a + b · simulated`` on quasi-static samples.

    The samples (both series finite) are split in two contiguous halves in time; fold 1 fits
    ``a, b`` of each foot on the quasi-static samples of the first half (where the ZMP equals
    the COM's projection: the sensors see the weight alone, not the accelerations) and
    predicts every sample of the second half, fold 2 the other way round. Both feet's
    calibrated COPs are averaged as the recordings' ZMP is (the mean of the feet).

    Parameters
    ----------
    simulated, measured : array-like, shape (n, 2)
        Simulated COP and the sensors' ZMP of the right and left foot (m), NaN where undefined.
    static : array-like of bool, shape (n,)
        The quasi-static samples.
    first_sample : int, optional
        Index of the first sample in the log, for the halves' sample ranges.
    min_half_samples : int, optional
        Fewest quasi-static samples to fit in each half.

    Returns
    -------
    dict
        ``samples``; ``skipped`` (the reason) or ``folds`` (per fold and foot ``a_m``, ``b``,
        ``fit_samples`` count, ``test_samples`` range) and ``held_out`` (``right``, ``left``,
        ``both``: ``calibrated`` and ``raw`` statistics over every sample predicted by the
        fold that did not fit it).

    Examples
    --------
    >>> import numpy as np
    >>> sim = np.column_stack([np.linspace(-0.02, 0.04, 200)] * 2)
    >>> meas = np.column_stack([0.01 + 1.2 * sim[:, 0], -0.03 + 1.7 * sim[:, 1]])
    >>> out = static_calibration(sim, meas, np.ones(200, bool))
    >>> round(out["held_out"]["both"]["calibrated"]["rmse_m"], 9)
    0.0
    """
    x = np.asarray(simulated, dtype=float)
    y = np.asarray(measured, dtype=float)
    still = np.asarray(static, dtype=bool)
    if x.shape != y.shape or x.ndim != 2 or x.shape[1] != 2 or still.shape != x.shape[:1]:
        raise ValueError(
            f"simulated, measured (n, 2) and static (n,): got {x.shape}, {y.shape}, {still.shape}"
        )
    ok = np.all(np.isfinite(x) & np.isfinite(y), axis=1)
    idx = np.flatnonzero(ok)
    out: dict[str, Any] = {"samples": int(idx.size), "static_samples": int(np.sum(ok & still))}
    half = idx.size // 2
    halves = (idx[:half], idx[half:])
    for k, part in enumerate(halves):
        fit = part[still[part]]
        if fit.size < min_half_samples:
            out["skipped"] = (
                f"too few quasi-static samples in half {k + 1}: {fit.size} "
                f"(at least {min_half_samples})"
            )
            return out
    predicted = np.full(x.shape, np.nan)
    folds = []
    for fit_part, test in (halves, halves[::-1]):
        fit = fit_part[still[fit_part]]
        fold: dict[str, Any] = {
            "fit_samples": int(fit.size),
            "test_samples": _span(test, first_sample),
        }
        for f, foot in enumerate(("right", "left")):
            b, a = np.polyfit(x[fit, f], y[fit, f], 1)
            predicted[test, f] = a + b * x[test, f]
            fold[foot] = {"a_m": float(a), "b": float(b)}
        folds.append(fold)
    out["folds"] = folds
    held: dict[str, Any] = {}
    for f, foot in enumerate(("right", "left")):
        held[foot] = {
            "calibrated": _stats(predicted[idx, f] - y[idx, f]),
            "raw": _stats(x[idx, f] - y[idx, f]),
        }
    held["both"] = {
        "calibrated": _stats(predicted[idx].mean(axis=1) - y[idx].mean(axis=1)),
        "raw": _stats(x[idx].mean(axis=1) - y[idx].mean(axis=1)),
    }
    out["held_out"] = held
    return out
