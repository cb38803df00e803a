"""Reward functions of the common reward space (Sec. 5.6, eqs. 28-34).

A ZMP value or a joint torque is mapped to a reward in ``[0, 1]`` that is largest at a preferred
value ``med`` and zero outside the admissible interval ``[lo, hi]``:

==================  ======================================================================
symbol              meaning
==================  ======================================================================
``lo, med, hi``     ``θmin, θmed, θmax`` of (29)-(30): the limits and the preferred value
ZMP                 ``lo, hi`` = the foot support (m); ``med = (lo + hi) / 2``
torque, joint j     ``lo, hi = -τmax_j, +τmax_j`` (N·m); ``med = 0``
``r_zmp``           reward of the ZMP, (28) or (30)
``r_tau``           mean of the three joints' torque rewards
``w_zmp, w_tau``    weights (32)-(34): cubic 0 → 1 over the motion and 1, or both constant 1
``r``               total reward (31) ``(w_zmp r_zmp + w_tau r_tau) / 2``, in ``[0, 1]``
==================  ======================================================================

The quartic (28) and its conditions
------------------------------------
Eq. (29) as printed fixes the quartic by ``f(θmin) = 0, f(θmax) = 0, f(θmed) = 1,
f(θmed/2) = 0.8, f(3θmed/4) = 0.8``. For the torque reward ``θmed = 0``, so ``θmed/2``,
``3θmed/4`` and ``θmed`` coincide and the 5x5 system is singular (two conditions contradict
``f(0) = 1``); for the ZMP the points ``θmed/2`` and ``3θmed/4`` are scaled towards the ankle
(the frame's origin) rather than towards either limit, so the curve depends on where the origin
happens to be. Following SPEC §4 we use the intended, origin-free conditions

``f(lo) = 0, f(hi) = 0, f(med) = 1, f((lo + med)/2) = 0.8, f((med + hi)/2) = 0.8``

and solve the 5x5 Vandermonde system with :func:`numpy.linalg.solve`. For a centred ``med``
the solution in ``u = (x - med) / ((hi - lo) / 2)`` is ``1 - (11/15) u² - (4/15) u⁴``, which
decreases monotonically from 1 to 0; for an off-centre ``med`` the quartic may leave ``[0, 1]``
inside ``[lo, hi]``, so the reward is clipped to ``[0, 1]``.

Non-finite inputs give NaN rewards (never a silent 0), so callers can detect a diverged
simulation; :mod:`rewardlfd.markov` refuses NaN profiles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rewardlfd.constants import GAUSSIAN_WIDTH

__all__ = [
    "QUARTIC_HALFWAY_REWARD",
    "RewardSpec",
    "gaussian_reward",
    "polynomial_coefficients",
    "polynomial_reward",
    "scaled_polynomial_coefficients",
    "torque_reward",
    "total_reward",
    "zmp_reward",
    "zmp_weight",
]

QUARTIC_HALFWAY_REWARD = 0.8
"""Value of the quartic halfway between ``med`` and each limit (the 0.8 of eq. 29)."""


def _check_limits(
    lo: NDArray[np.float64], med: NDArray[np.float64], hi: NDArray[np.float64]
) -> None:
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(med)) and np.all(np.isfinite(hi))):
        raise ValueError("reward limits lo, med, hi must be finite")
    if not np.all((lo < med) & (med < hi)):
        raise ValueError(
            f"reward limits must satisfy lo < med < hi, got lo={lo}, med={med}, hi={hi}"
        )


def _conditions(lo: ArrayLike, med: ArrayLike, hi: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    lo_a, med_a, hi_a = np.broadcast_arrays(
        np.asarray(lo, dtype=float), np.asarray(med, dtype=float), np.asarray(hi, dtype=float)
    )
    _check_limits(lo_a, med_a, hi_a)
    return lo_a, med_a, hi_a


def _condition_points(
    lo: NDArray[np.float64], med: NDArray[np.float64], hi: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the five abscissae (..., 5) and the five target values (5,) of the quartic."""
    points = np.stack([lo, hi, med, 0.5 * (lo + med), 0.5 * (med + hi)], axis=-1)
    values = np.array([0.0, 0.0, 1.0, QUARTIC_HALFWAY_REWARD, QUARTIC_HALFWAY_REWARD])
    return points, values


def polynomial_coefficients(lo: float, med: float, hi: float) -> NDArray[np.float64]:
    """Coefficients of the quartic reward (28) from its five conditions (SPEC §4).

    Parameters
    ----------
    lo, med, hi : float
        ``θmin < θmed < θmax`` in the unit of the rewarded quantity (m or N·m).

    Returns
    -------
    ndarray, shape (5,)
        ``[a, b, c, d, e]`` with ``f(x) = a x⁴ + b x³ + c x² + d x + e`` such that
        ``f(lo) = f(hi) = 0``, ``f(med) = 1`` and ``f = 0.8`` at ``(lo + med)/2`` and
        ``(med + hi)/2``. (Eq. 29 as printed is singular for ``θmed = 0``; see the module
        docstring.)

    Raises
    ------
    ValueError
        If the limits are not finite or not ordered ``lo < med < hi``.
    """
    lo_a, med_a, hi_a = _conditions(lo, med, hi)
    if lo_a.ndim:
        raise ValueError("polynomial_coefficients takes scalar limits; use polynomial_reward")
    points, values = _condition_points(lo_a, med_a, hi_a)
    vander = np.vander(points, 5)  # columns x⁴, x³, x², x, 1
    return np.asarray(np.linalg.solve(vander, values), dtype=float)


def scaled_polynomial_coefficients(
    lo: ArrayLike, med: ArrayLike, hi: ArrayLike
) -> NDArray[np.float64]:
    """Coefficients of the quartic (28) in the scaled coordinate ``u = (x - med) / (hi - lo)``.

    The same polynomial as :func:`polynomial_coefficients`, but well conditioned for any
    magnitude of the limits (e.g. torques of hundreds of N·m).

    Parameters
    ----------
    lo, med, hi : array_like
        ``θmin < θmed < θmax``, broadcast together.

    Returns
    -------
    ndarray, shape (..., 5)
        Coefficients of ``u⁴, u³, u², u, 1``.

    Raises
    ------
    ValueError
        If the limits are not finite or not ordered ``lo < med < hi``.
    """
    lo_a, med_a, hi_a = _conditions(lo, med, hi)
    points, values = _condition_points(lo_a, med_a, hi_a)
    u_points = (points - med_a[..., None]) / (hi_a - lo_a)[..., None]
    vander = u_points[..., :, None] ** np.arange(4, -1, -1)
    rhs = np.broadcast_to(values, vander.shape[:-1])[..., None]
    return np.asarray(np.linalg.solve(vander, rhs)[..., 0], dtype=float)


def polynomial_reward(
    x: ArrayLike, lo: ArrayLike, med: ArrayLike, hi: ArrayLike
) -> NDArray[np.float64]:
    """Quartic reward (28), clipped to ``[0, 1]`` and zero outside ``[lo, hi]``.

    The quartic is the one of :func:`polynomial_coefficients`; it is solved and evaluated in the
    scaled coordinate ``u = (x - med) / (hi - lo)``, which is the same polynomial but keeps the
    system well conditioned for torques of hundreds of N·m.

    Parameters
    ----------
    x : array_like
        ZMP (m) or joint torque (N·m); any shape.
    lo, med, hi : array_like
        Limits and preferred value, broadcast against ``x`` (e.g. shape (3,) for the joints of
        ``tau`` of shape (n, 3)).

    Returns
    -------
    ndarray
        Reward of the broadcast shape, in ``[0, 1]``; NaN where ``x`` is NaN.

    Raises
    ------
    ValueError
        If the limits are not finite or not ordered ``lo < med < hi``.
    """
    lo_a, med_a, hi_a = _conditions(lo, med, hi)
    width = hi_a - lo_a
    coeffs = scaled_polynomial_coefficients(lo_a, med_a, hi_a)
    x_a = np.asarray(x, dtype=float)
    u = (x_a - med_a) / width
    # Horner in u; coefficient axis last.
    f = np.zeros(np.broadcast_shapes(u.shape, coeffs.shape[:-1]))
    for j in range(5):
        f = f * u + coeffs[..., j]
    inside = (x_a >= lo_a) & (x_a <= hi_a)
    out = np.where(inside, np.clip(f, 0.0, 1.0), 0.0)
    return np.where(np.isnan(x_a), np.nan, out)


def gaussian_reward(
    x: ArrayLike, lo: ArrayLike, med: ArrayLike, hi: ArrayLike
) -> NDArray[np.float64]:
    """Gaussian-like reward (30), zero outside ``[lo, hi]``.

    ``f(x) = exp(-36 (x - med)² / (2 (hi - lo)²))`` inside ``[lo, hi]``.

    Parameters
    ----------
    x : array_like
        ZMP (m) or joint torque (N·m); any shape.
    lo, med, hi : array_like
        Limits and preferred value, broadcast against ``x``.

    Returns
    -------
    ndarray
        Reward of the broadcast shape, in ``[0, 1]``; NaN where ``x`` is NaN.

    Raises
    ------
    ValueError
        If the limits are not finite or not ordered ``lo < med < hi``.
    """
    lo_a, med_a, hi_a = _conditions(lo, med, hi)
    x_a = np.asarray(x, dtype=float)
    f = np.exp(-GAUSSIAN_WIDTH * (x_a - med_a) ** 2 / (2.0 * (hi_a - lo_a) ** 2))
    inside = (x_a >= lo_a) & (x_a <= hi_a)
    out = np.where(inside, f, 0.0)
    return np.where(np.isnan(x_a), np.nan, out)


def zmp_weight(t: ArrayLike, t_max: float) -> NDArray[np.float64]:
    """Cubic ZMP weight (32)-(33) with ``φ0 = 0``, ``φ1 = 1``, ``T = t_max``.

    ``w(t) = -2 t³ / T³ + 3 t² / T²``: 0 with zero slope at ``t = 0``, 1 with zero slope at
    ``t = T``. Times outside ``[0, T]`` are clipped, so the weight stays in ``[0, 1]``. The torque
    weight (34) is the constant 1.

    Parameters
    ----------
    t : array_like
        Time from movement onset, s.
    t_max : float
        ``T`` of (33), s; positive.

    Returns
    -------
    ndarray
        Weight of the shape of ``t``, in ``[0, 1]``.
    """
    if not (np.isfinite(t_max) and t_max > 0):
        raise ValueError(f"t_max must be a positive number of seconds, got {t_max}")
    s = np.clip(np.asarray(t, dtype=float) / t_max, 0.0, 1.0)
    phi0, phi1 = 0.0, 1.0
    a = -2.0 * (phi1 - phi0)
    b = 3.0 * (phi1 - phi0)
    return a * s**3 + b * s**2 + phi0


@dataclass(frozen=True)
class RewardSpec:
    """Which reward function and which weights make the total reward (31).

    Parameters
    ----------
    kind : {"polynomial", "gaussian"}
        Quartic (28) or Gaussian-like (30), used for the ZMP and for every joint torque.
    weights : {"cubic", "constant"}
        ``w_zmp`` of (32)-(33) and ``w_tau = 1`` (34) — Fig. 11(a) — or both 1 (Fig. 11(b)).
    """

    kind: Literal["polynomial", "gaussian"] = "polynomial"
    weights: Literal["cubic", "constant"] = "cubic"

    def __post_init__(self) -> None:
        if self.kind not in ("polynomial", "gaussian"):
            raise ValueError(
                f"RewardSpec.kind must be 'polynomial' or 'gaussian', not {self.kind!r}"
            )
        if self.weights not in ("cubic", "constant"):
            raise ValueError(
                f"RewardSpec.weights must be 'cubic' or 'constant', not {self.weights!r}"
            )

    @property
    def label(self) -> str:
        """Short human-readable name, e.g. ``"polynomial (28), weights (32)/(34)"``."""
        function = "polynomial (28)" if self.kind == "polynomial" else "Gaussian-like (30)"
        weights = "weights (32)/(34)" if self.weights == "cubic" else "constant weights"
        return f"{function}, {weights}"


def _function(spec: RewardSpec) -> Callable[..., NDArray[np.float64]]:
    return polynomial_reward if spec.kind == "polynomial" else gaussian_reward


def zmp_reward(
    zmp: ArrayLike, zmp_limits: tuple[float, float] | ArrayLike, spec: RewardSpec = RewardSpec()
) -> NDArray[np.float64]:
    """Stability reward of the ZMP, ``med`` in the middle of the support.

    Parameters
    ----------
    zmp : array_like, shape (n,)
        x of the ZMP in the ankle frame, m.
    zmp_limits : array_like, shape (2,) or (n, 2)
        ``(lo, hi)`` of the support, m.
    spec : RewardSpec
        The reward function.

    Returns
    -------
    ndarray, shape (n,)
        ``r_zmp`` in ``[0, 1]``.
    """
    limits = np.asarray(zmp_limits, dtype=float)
    if limits.shape[-1:] != (2,):
        raise ValueError(f"zmp_limits must have a last axis of length 2, got shape {limits.shape}")
    lo, hi = limits[..., 0], limits[..., 1]
    return _function(spec)(zmp, lo, 0.5 * (lo + hi), hi)


def torque_reward(
    tau: ArrayLike, torque_limits: ArrayLike, spec: RewardSpec = RewardSpec()
) -> NDArray[np.float64]:
    """Effort reward: the mean over the three joints of the reward of each torque, ``med = 0``.

    Parameters
    ----------
    tau : array_like, shape (n, 3)
        Joint torques, N·m.
    torque_limits : array_like, shape (3,)
        Positive limits ``τmax_j``, N·m; joint j is rewarded on ``[-τmax_j, τmax_j]``.
    spec : RewardSpec
        The reward function.

    Returns
    -------
    ndarray, shape (n,)
        ``r_tau`` in ``[0, 1]``.
    """
    limits = np.asarray(torque_limits, dtype=float)
    if not np.all(limits > 0):
        raise ValueError(f"torque_limits must be positive, got {limits}")
    per_joint = _function(spec)(tau, -limits, np.zeros_like(limits), limits)
    result: NDArray[np.float64] = per_joint.mean(axis=-1)
    return result


def total_reward(
    zmp: ArrayLike,
    tau: ArrayLike,
    t: ArrayLike,
    zmp_limits: tuple[float, float] | ArrayLike,
    torque_limits: ArrayLike,
    spec: RewardSpec = RewardSpec(),
    zmp_mask: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Total reward (31) ``r = (w_zmp r_zmp + w_tau r_tau) / 2``.

    Parameters
    ----------
    zmp : array_like, shape (n,)
        ZMP, m (ankle frame).
    tau : array_like, shape (n, 3)
        Joint torques, N·m.
    t : array_like, shape (n,)
        Time from movement onset, s; ``t[-1]`` is ``T = t_max`` of (33).
    zmp_limits : array_like, shape (2,)
        ``(lo, hi)`` of the support, m.
    torque_limits : array_like, shape (3,)
        Positive torque limits per joint, N·m.
    spec : RewardSpec
        Reward function and weights.
    zmp_mask : array_like of bool, shape (n,), optional
        Where False (before lift-off, while the seat carries the body) the ZMP reward counts as 0.

    Returns
    -------
    ndarray, shape (n,)
        Reward in ``[0, 1]`` (NaN where an input is NaN).
    """
    t_a = np.asarray(t, dtype=float)
    zmp_a = np.asarray(zmp, dtype=float)
    tau_a = np.asarray(tau, dtype=float)
    if zmp_a.shape != t_a.shape or tau_a.shape != (*t_a.shape, 3):
        raise ValueError(
            f"total_reward: expected zmp (n,), tau (n, 3), t (n,), got {zmp_a.shape}, "
            f"{tau_a.shape}, {t_a.shape}"
        )
    r_zmp = zmp_reward(zmp_a, zmp_limits, spec)
    if zmp_mask is not None:
        mask = np.asarray(zmp_mask, dtype=bool)
        if mask.shape != zmp_a.shape:
            raise ValueError(f"zmp_mask must have shape {zmp_a.shape}, got {mask.shape}")
        r_zmp = np.where(mask, r_zmp, 0.0)
    r_tau = torque_reward(tau_a, torque_limits, spec)
    if spec.weights == "cubic":
        t_max = float(t_a[-1]) if t_a.size else 0.0
        w_zmp = zmp_weight(t_a, t_max)
    else:
        w_zmp = np.ones_like(t_a)
    w_tau = 1.0  # (34)
    return 0.5 * (w_zmp * r_zmp + w_tau * r_tau)
