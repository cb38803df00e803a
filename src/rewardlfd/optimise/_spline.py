"""Desired joint trajectory: a clamped cubic spline with one via point (Sec. 5.4).

The spline passes through the initial (seated) posture at ``t = 0``, the via point at ``t_via``
and the final (standing) posture at ``t = T``, with zero velocity at both ends. With three knots
and clamped ends the only unknown is the velocity at the via point, which continuity of the second
derivative gives in closed form:

``v = 3 (h1 d0 + h0 d1) / (2 (h0 + h1))``,  ``h0 = t_via``, ``h1 = T - t_via``,
``d0 = (q_via - q_0) / h0``, ``d1 = (q_T - q_via) / h1``.

Each segment is then a cubic Hermite polynomial. :func:`via_spline` and :func:`cubic_at` are
plain arithmetic on scalars or arrays, so that the compiled kernel (:mod:`rewardlfd.optimise._fast`)
inlines the very same functions; :func:`spline_reference` builds the curve independently with
:class:`scipy.interpolate.CubicSpline` (``bc_type="clamped"``); the tests keep both equal.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "cubic_at",
    "spline_coefficients",
    "spline_evaluate",
    "spline_reference",
    "via_spline",
]


def via_spline(
    y_start: Any, y_via: Any, y_end: Any, h0: Any, h1: Any
) -> tuple[Any, Any, Any, Any, Any]:
    """Compute the free coefficients of the clamped spline through three knots (closed form).

    Plain arithmetic (scalars or arrays that broadcast), shared by :func:`spline_coefficients`
    and the compiled kernel.

    Parameters
    ----------
    y_start, y_via, y_end : float or ndarray
        Posture at ``t = 0``, ``t_via`` and ``T`` (rad).
    h0, h1 : float or ndarray
        Lengths of the two segments, ``t_via`` and ``T - t_via`` (s).

    Returns
    -------
    c2_first, c3_first : float or ndarray
        Quadratic and cubic coefficient of the first segment (its constant is ``y_start``, its
        linear coefficient 0: at rest), rad/s² and rad/s³.
    v_via : float or ndarray
        Velocity at the via point, the linear coefficient of the second segment (rad/s).
    c2_second, c3_second : float or ndarray
        Quadratic and cubic coefficient of the second segment (its constant is ``y_via``).
    """
    d0 = (y_via - y_start) / h0
    d1 = (y_end - y_via) / h1
    v = 3.0 * (h1 * d0 + h0 * d1) / (2.0 * (h0 + h1))
    return (
        (3.0 * d0 - v) / h0,
        (v - 2.0 * d0) / (h0 * h0),
        v,
        (3.0 * d1 - 2.0 * v) / h1,
        (v - 2.0 * d1) / (h1 * h1),
    )


def cubic_at(c0: Any, c1: Any, c2: Any, c3: Any, s: Any) -> tuple[Any, Any, Any]:
    """Value and first two derivatives of ``c0 + c1 s + c2 s² + c3 s³`` (Horner form).

    Plain arithmetic (scalars or arrays that broadcast), shared by :func:`spline_evaluate` and the
    compiled kernel.

    Parameters
    ----------
    c0, c1, c2, c3 : float or ndarray
        Coefficients.
    s : float or ndarray
        Time since the start of the segment, s.

    Returns
    -------
    value, rate, second : float or ndarray
        ``q``, ``q̇`` and ``q̈`` (rad, rad/s, rad/s²).
    """
    value = c0 + s * (c1 + s * (c2 + s * c3))
    rate = c1 + s * (2.0 * c2 + 3.0 * s * c3)
    second = 2.0 * c2 + 6.0 * s * c3
    return value, rate, second


def spline_coefficients(
    q0: ArrayLike, q_via: ArrayLike, q_end: ArrayLike, t_via: float, duration: float
) -> NDArray[np.float64]:
    """Polynomial coefficients of both segments of the clamped spline, in closed form.

    Parameters
    ----------
    q0, q_via, q_end : array-like, shape (3,)
        Initial, via and final posture, rad.
    t_via : float
        Time of the via point, s, ``0 < t_via < duration``.
    duration : float
        Duration ``T`` of the motion, s.

    Returns
    -------
    ndarray, shape (2, 4, 3)
        ``c[seg, p, joint]``: on segment ``seg`` (0: ``[0, t_via]``, 1: ``[t_via, T]``) the
        position is ``c0 + c1 s + c2 s^2 + c3 s^3`` with ``s`` the time since the segment start.
    """
    y0 = np.asarray(q0, dtype=float)
    y1 = np.asarray(q_via, dtype=float)
    y2 = np.asarray(q_end, dtype=float)
    h0 = float(t_via)
    h1 = float(duration) - h0
    if not (h0 > 0.0 and h1 > 0.0):
        raise ValueError(f"t_via must lie inside (0, {duration}), got {t_via}")
    c2a, c3a, v, c2b, c3b = via_spline(y0, y1, y2, h0, h1)
    coef = np.empty((2, 4, 3))
    coef[0] = np.broadcast_arrays(y0, np.zeros_like(y0), c2a, c3a)
    coef[1] = np.broadcast_arrays(y1, v, c2b, c3b)
    return coef


def spline_evaluate(
    coef: NDArray[np.float64], t_via: float, t: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Position, velocity and acceleration of the spline at the times ``t``.

    Parameters
    ----------
    coef : ndarray, shape (2, 4, 3)
        From :func:`spline_coefficients`.
    t_via : float
        Time of the via point, s.
    t : array-like, shape (n,)
        Times, s.

    Returns
    -------
    q, qd, qdd : ndarray, shape (n, 3)
        rad, rad/s, rad/s².
    """
    t = np.asarray(t, dtype=float)
    second = t >= t_via
    s = np.where(second, t - t_via, t)[:, None]
    c = coef[second.astype(int)]  # (n, 4, 3)
    q, qd, qdd = cubic_at(c[:, 0], c[:, 1], c[:, 2], c[:, 3], s)
    return q, qd, qdd


def spline_reference(
    q0: ArrayLike, q_via: ArrayLike, q_end: ArrayLike, t_via: float, duration: float, t: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Evaluate the same spline built with :class:`scipy.interpolate.CubicSpline` (reference).

    Parameters
    ----------
    q0, q_via, q_end : array-like, shape (3,)
        Initial, via and final posture, rad.
    t_via : float
        Time of the via point, s.
    duration : float
        Duration ``T``, s.
    t : array-like, shape (n,)
        Times, s.

    Returns
    -------
    q, qd, qdd : ndarray, shape (n, 3)
        rad, rad/s, rad/s².
    """
    from scipy.interpolate import CubicSpline

    knots = np.array([0.0, float(t_via), float(duration)])
    values = np.stack([np.asarray(q0, float), np.asarray(q_via, float), np.asarray(q_end, float)])
    spline = CubicSpline(knots, values, axis=0, bc_type="clamped")
    t = np.asarray(t, dtype=float)
    return spline(t), spline(t, 1), spline(t, 2)
