"""The previous compiled kernel, the benchmark's comparator (numba; not part of the package).

``benchmarks/kernel.py`` measures this kernel side by side with :mod:`rewardlfd.optimise._fast` in
the same run, on the same candidates, and the tests check that the two give bit-identical results
when both are compiled without fastmath. Nothing in the package calls it. It is the kernel as it
was before the engine moved to branch-free blocks of lanes: 8 candidates per block, a ``continue``
and conditional stores in the lane body (so it compiles to scalar code), a one-step or open-loop
prediction only. :func:`previous_arguments` maps the records of the current
:class:`~rewardlfd.optimise.KernelInputs` onto its positional arguments.

Columns of ``out``: as :data:`rewardlfd.optimise._fast.OUT_COLUMNS`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit, prange

from rewardlfd.constants import (
    DIVERGED_VIOLATION,
    GAUSSIAN_WIDTH,
    NO_SUPPORT_VIOLATION,
    SMALL_ANGLE_RAD,
)

if TYPE_CHECKING:
    from rewardlfd.optimise import KernelInputs

__all__ = ["evaluate_population", "previous_arguments"]

# Reassociation and contraction only: keep NaN/inf semantics so that divergence is detected.
_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}

_SMALL_ANGLE = SMALL_ANGLE_RAD
_DIVERGED = DIVERGED_VIOLATION
_GAUSS_EXPONENT = -0.5 * GAUSSIAN_WIDTH
_LANES = 8
# Taylor coefficients of sin and cos
_I6, _I12, _I20, _I30, _I42, _I56 = 1 / 6, 1 / 12, 1 / 20, 1 / 30, 1 / 42, 1 / 56
# rows of the per-block state
(_Q1, _Q2, _Q3, _V1, _V2, _V3, _S1, _C1, _S2, _C2, _S3, _C3) = range(12)
(_HIP0, _LIFT, _VSUM, _VMAX, _ZMARG, _TMARG, _JMARG, _FAST, _TVIA) = range(12, 21)
_N_STATE = 21


def previous_arguments(inputs: KernelInputs) -> tuple[Any, ...]:
    """Positional arguments of the previous kernel (between ``x`` and ``out``) for the same problem.

    Parameters
    ----------
    inputs : rewardlfd.optimise.KernelInputs
        Records of the current kernel; the horizon must be 1 or open loop (the previous kernel
        knows only these two), without the typicality term.

    Returns
    -------
    tuple
        ``(q0, ..., bound)`` in the previous kernel's order.

    Raises
    ------
    ValueError
        For an intermediate horizon or a typicality term.
    """
    plant, servo, limits, reward, resampling, objective = inputs
    if objective.typicality_weight != 0.0:
        raise ValueError(
            "the previous kernel has no typicality term "
            "(imitation_fitness='paper+typicality' is the current kernel's alone)"
        )
    ahead = objective.ahead
    n_pred = resampling.left.shape[0] - 1
    if ahead.shape[0] == 1 and n_pred > 1:
        pred_kind = 0
    elif ahead.shape[0] == n_pred:
        pred_kind = 1
    else:
        raise ValueError(
            f"the previous kernel predicts one step or open loop only, not {ahead.shape[0]} steps"
        )
    open_loop = np.empty((ahead.shape[1], n_pred + 1))
    open_loop[:, 0] = 0.0  # never read: step 0 has no prediction
    open_loop[:, 1:] = ahead.T
    return (
        servo.q_start, servo.q_end, servo.duration, servo.dt, servo.n_samples,
        plant.mass_moments, plant.link_inertias, plant.gravity_levers, plant.hip_lengths,
        plant.total_mass, plant.gravity, servo.kp, servo.kd, servo.gravity_compensation,
        limits.torque, limits.zmp_lo, limits.zmp_hi, limits.joint_min, limits.joint_max,
        limits.liftoff_rise, reward.kind, reward.coef, reward.lo, reward.med, reward.hi,
        reward.zmp_weight, reward.torque_weight, resampling.slot, resampling.left,
        resampling.right, resampling.weight, pred_kind, ahead[0], open_loop, objective.edges,
        objective.mode, objective.r_ref, objective.mu, objective.rho, objective.reward_floor,
        objective.bound,
    )  # fmt: skip


@njit(cache=True, fastmath=_FASTMATH, inline="always")
def _reward(x, kind, coef, lo, med, hi):  # pragma: no cover - compiled
    # (28) as a quartic in u = (x - med) / (hi - lo), clipped to [0, 1], or (30)
    if x < lo or x > hi:
        return 0.0
    u = (x - med) / (hi - lo)
    if kind == 0:
        v = (((coef[0] * u + coef[1]) * u + coef[2]) * u + coef[3]) * u + coef[4]
        return min(1.0, max(0.0, v))
    return np.exp(_GAUSS_EXPONENT * u * u)


@njit(cache=True, fastmath=_FASTMATH, inline="always")
def _bin(r, edges):  # pragma: no cover - compiled
    # searchsorted(edges, r, side="right") - 1, clipped to [0, S - 1]
    lo = 0
    hi = edges.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if edges[mid] <= r:
            lo = mid + 1
        else:
            hi = mid
    b = lo - 1
    s = edges.shape[0] - 2
    if b < 0:
        return 0
    if b > s:
        return s
    return b


@njit(cache=True, parallel=True, fastmath=_FASTMATH)
def evaluate_population(
    x,
    q0,
    q_end,
    duration,
    dt,
    n,
    mass_m,
    inertia,
    mu_g,
    hip_len,
    total_mass,
    g,
    kp,
    kd,
    gravity_comp,
    tau_lim,
    zmp_lo,
    zmp_hi,
    q_min,
    q_max,
    liftoff_rise,
    rew_kind,
    rew_coef,
    rew_lo,
    rew_med,
    rew_hi,
    w_zmp,
    w_tau,
    slot,
    res_a,
    res_b,
    res_w,
    pred_kind,
    e1,
    ol,
    edges,
    mode,
    r_ref,
    mu,
    rho,
    floor,
    bound,
    out,
):  # pragma: no cover - compiled
    """Evaluate every candidate of a population (compiled; see the module docstring).

    Parameters
    ----------
    x : ndarray, shape (P, 4)
        Via point (rad, 3) and via time (s) of each candidate.
    q0, q_end : ndarray, shape (3,)
        Initial and final posture, rad.
    duration, dt : float
        Motion duration and step, s.
    n : int
        Number of samples, ``round(duration / dt) + 1``.
    mass_m : ndarray, shape (3, 3)
        Constant part ``M`` of the inertia matrix in absolute angles, kg·m².
    inertia : ndarray, shape (3,)
        Link inertias about their centres of mass, kg·m².
    mu_g : ndarray, shape (3,)
        ``sum_j m_j a_ji``, kg·m (gravity and vertical force).
    hip_len : ndarray, shape (2,)
        Lengths of links 1 and 2, m (hip height for lift-off).
    total_mass, g : float
        kg, m/s².
    kp, kd : ndarray, shape (3,)
        PD gains, N·m/rad and N·m·s/rad.
    gravity_comp : bool
        Add the gravity torque of the current posture to the PD command.
    tau_lim : ndarray, shape (3,)
        Torque limits (positive), N·m; the command is saturated at them.
    zmp_lo, zmp_hi : float
        ZMP limits, m.
    q_min, q_max : ndarray, shape (3,)
        Joint ranges, rad.
    liftoff_rise : float
        Rise of the hip above its initial height that defines lift-off, m.
    rew_kind : int
        0 polynomial (28), 1 Gaussian-like (30).
    rew_coef : ndarray, shape (4, 5)
        Quartic coefficients in ``u = (x - med) / (hi - lo)`` for [ZMP, tau1, tau2, tau3].
    rew_lo, rew_med, rew_hi : ndarray, shape (4,)
        Reward bounds for [ZMP, tau1, tau2, tau3].
    w_zmp : ndarray, shape (n,)
        ZMP weight (32)-(33) at each sample.
    w_tau : float
        Torque weight (34).
    res_w : ndarray, shape (N,)
        Interpolation weight of the right sample.
    slot : ndarray of int, shape (n,)
        Where the reward of each sample is stored for the resampling, -1 where it is not read
        (the reward is computed at those samples only).
    res_a, res_b : ndarray of int, shape (N,)
        Slots of the left and right sample of each resampled step.
    pred_kind : int
        0 one-step prediction (10), 1 open loop from the initial state.
    e1 : ndarray, shape (S,)
        Expected reward one step after each state, ``T @ centres``.
    ol : ndarray, shape (S, N)
        Open-loop expected reward at each step from each initial state.
    edges : ndarray, shape (S + 1,)
        Bin edges of the RTPM.
    mode : int
        0 imitation (10), 1 innovation (12), 2 combined (14).
    r_ref : ndarray, shape (N,)
        Reward profile of the imitation (innovation mode).
    mu, rho, floor : float
        Parameters of (12) and (14); ``floor`` guards ``1 / r``.
    bound : float
        Upper bound of the objective; infeasible candidates get ``bound + 1 + violation``.
    out : ndarray, shape (P, 8)
        Filled with the columns of :data:`OUT_COLUMNS`.
    """
    n_cand = x.shape[0]
    n_res = res_a.shape[0]
    n_slots = 0
    for k in range(n):
        n_slots = max(n_slots, slot[k] + 1)
    m00 = mass_m[0, 0] + inertia[0]
    m11 = mass_m[1, 1] + inertia[1]
    m22 = mass_m[2, 2] + inertia[2]
    m01 = mass_m[0, 1]
    m02 = mass_m[0, 2]
    m12 = mass_m[1, 2]
    inv_width = 1.0 / (zmp_hi - zmp_lo)
    il1 = 1.0 / tau_lim[0]
    il2 = 1.0 / tau_lim[1]
    il3 = 1.0 / tau_lim[2]
    # loop invariants as scalars: the compiler cannot prove the arrays are not written
    kp0, kp1, kp2 = kp[0], kp[1], kp[2]
    kd0, kd1, kd2 = kd[0], kd[1], kd[2]
    lim0, lim1, lim2 = tau_lim[0], tau_lim[1], tau_lim[2]
    mug0, mug1, mug2 = mu_g[0], mu_g[1], mu_g[2]
    qmn0, qmn1, qmn2 = q_min[0], q_min[1], q_min[2]
    qmx0, qmx1, qmx2 = q_max[0], q_max[1], q_max[2]
    hl0, hl1 = hip_len[0], hip_len[1]
    mg = total_mass * g
    gm0, gm1, gm2 = -g * mug0, -g * mug1, -g * mug2
    n_blocks = (n_cand + _LANES - 1) // _LANES
    for blk in prange(n_blocks):
        first = blk * _LANES
        st = np.empty((_N_STATE, _LANES))
        cf = np.empty((24, _LANES))
        rb = np.empty((n_slots, _LANES))
        for b in range(_LANES):
            p = min(first + b, n_cand - 1)  # idle lanes repeat the last candidate
            t_via = x[p, 3]
            h0 = t_via
            h1 = duration - t_via
            # spline coefficients (closed form, see _spline.py): row (seg * 4 + power) * 3 + joint
            for j in range(3):
                ya = q0[j]
                yv = x[p, j]
                yb = q_end[j]
                d0 = (yv - ya) / h0
                d1 = (yb - yv) / h1
                v = 3.0 * (h1 * d0 + h0 * d1) / (2.0 * (h0 + h1))
                cf[j, b] = ya
                cf[3 + j, b] = 0.0
                cf[6 + j, b] = (3.0 * d0 - v) / h0
                cf[9 + j, b] = (v - 2.0 * d0) / (h0 * h0)
                cf[12 + j, b] = yv
                cf[15 + j, b] = v
                cf[18 + j, b] = (3.0 * d1 - 2.0 * v) / h1
                cf[21 + j, b] = (v - 2.0 * d1) / (h1 * h1)
            a1 = q0[0]
            a2 = a1 + q0[1]
            a3 = a2 + q0[2]
            st[_Q1, b] = q0[0]
            st[_Q2, b] = q0[1]
            st[_Q3, b] = q0[2]
            st[_V1, b] = 0.0
            st[_V2, b] = 0.0
            st[_V3, b] = 0.0
            st[_S1, b] = np.sin(a1)
            st[_C1, b] = np.cos(a1)
            st[_S2, b] = np.sin(a2)
            st[_C2, b] = np.cos(a2)
            st[_S3, b] = np.sin(a3)
            st[_C3, b] = np.cos(a3)
            st[_HIP0, b] = hip_len[0] * np.cos(a1) + hip_len[1] * np.cos(a2)
            st[_LIFT, b] = -1.0
            st[_VSUM, b] = 0.0
            st[_VMAX, b] = 0.0
            st[_ZMARG, b] = np.inf
            st[_TMARG, b] = np.inf
            st[_JMARG, b] = np.inf
            st[_FAST, b] = 0.0
            st[_TVIA, b] = t_via
        for k in range(n):
            t = k * dt
            sl = slot[k]
            wz = w_zmp[k]
            for b in range(_LANES):
                q1 = st[_Q1, b]
                q2 = st[_Q2, b]
                q3 = st[_Q3, b]
                v1 = st[_V1, b]
                v2 = st[_V2, b]
                v3 = st[_V3, b]
                s1 = st[_S1, b]
                c1 = st[_C1, b]
                s2 = st[_S2, b]
                c2 = st[_C2, b]
                s3 = st[_S3, b]
                c3 = st[_C3, b]
                # desired posture and velocity of the spline
                late = t >= st[_TVIA, b]
                s = t - st[_TVIA, b] if late else t
                o = 12 if late else 0
                qd1 = cf[o, b] + s * (cf[o + 3, b] + s * (cf[o + 6, b] + s * cf[o + 9, b]))
                qd2 = cf[o + 1, b] + s * (cf[o + 4, b] + s * (cf[o + 7, b] + s * cf[o + 10, b]))
                qd3 = cf[o + 2, b] + s * (cf[o + 5, b] + s * (cf[o + 8, b] + s * cf[o + 11, b]))
                vd1 = cf[o + 3, b] + s * (2.0 * cf[o + 6, b] + 3.0 * s * cf[o + 9, b])
                vd2 = cf[o + 4, b] + s * (2.0 * cf[o + 7, b] + 3.0 * s * cf[o + 10, b])
                vd3 = cf[o + 5, b] + s * (2.0 * cf[o + 8, b] + 3.0 * s * cf[o + 11, b])
                # absolute angular velocities and differences of link angles
                w1 = v1
                w2 = v1 + v2
                w3 = w2 + v3
                c12 = c1 * c2 + s1 * s2
                c13 = c1 * c3 + s1 * s3
                c23 = c2 * c3 + s2 * s3
                s12 = s1 * c2 - c1 * s2
                s13 = s1 * c3 - c1 * s3
                s23 = s2 * c3 - c2 * s3
                # Coriolis/centrifugal and gravity terms in absolute coordinates
                cc1 = m01 * s12 * w2 * w2 + m02 * s13 * w3 * w3
                cc2 = -m01 * s12 * w1 * w1 + m12 * s23 * w3 * w3
                cc3 = -m02 * s13 * w1 * w1 - m12 * s23 * w2 * w2
                g1 = gm0 * s1
                g2 = gm1 * s2
                g3 = gm2 * s3
                # PD command (+ gravity compensation) in joint coordinates, then saturation
                u1 = kp0 * (qd1 - q1) + kd0 * (vd1 - v1)
                u2 = kp1 * (qd2 - q2) + kd1 * (vd2 - v2)
                u3 = kp2 * (qd3 - q3) + kd2 * (vd3 - v3)
                if gravity_comp:
                    u3 += g3
                    u2 += g2 + g3
                    u1 += g1 + g2 + g3
                x1 = abs(u1) - lim0
                x2 = abs(u2) - lim1
                x3 = abs(u3) - lim2
                xm = max(x1, max(x2, x3))
                st[_TMARG, b] = min(st[_TMARG, b], -xm)
                vk = 0.0
                if xm > 0.0:
                    vk = max(0.0, x1) * il1 + max(0.0, x2) * il2 + max(0.0, x3) * il3
                t1 = min(lim0, max(-lim0, u1))
                t2 = min(lim1, max(-lim1, u2))
                t3 = min(lim2, max(-lim2, u3))
                # forward dynamics: H phidd = S^-T tau - c - G, by the adjugate
                r1 = t1 - t2 - cc1 - g1
                r2 = t2 - t3 - cc2 - g2
                r3 = t3 - cc3 - g3
                hb = m01 * c12
                hc = m02 * c13
                he = m12 * c23
                k00 = m11 * m22 - he * he
                k01 = hc * he - hb * m22
                k02 = hb * he - hc * m11
                k11 = m00 * m22 - hc * hc
                k12 = hb * hc - m00 * he
                k22 = m00 * m11 - hb * hb
                inv = 1.0 / (m00 * k00 + hb * k01 + hc * k02)
                p1 = (k00 * r1 + k01 * r2 + k02 * r3) * inv
                p2 = (k01 * r1 + k11 * r2 + k12 * r3) * inv
                p3 = (k02 * r1 + k12 * r2 + k22 * r3) * inv
                # ZMP (16) = -tau_ankle / sum m (zdd + g)
                fz = mg - (
                    mug0 * (s1 * p1 + c1 * w1 * w1)
                    + mug1 * (s2 * p2 + c2 * w2 * w2)
                    + mug2 * (s3 * p3 + c3 * w3 * w3)
                )
                lifted = st[_LIFT, b] >= 0.0
                if not lifted and hl0 * c1 + hl1 * c2 - st[_HIP0, b] >= liftoff_rise:
                    st[_LIFT, b] = k
                    lifted = True
                if lifted:
                    # ZMP margin without a division per step: (zmp - lo) fz and (hi - zmp) fz
                    if fz > 0.0:
                        zf = min(-t1 - zmp_lo * fz, zmp_hi * fz + t1)
                        if zf < st[_ZMARG, b] * fz:
                            st[_ZMARG, b] = zf / fz
                        if zf < 0.0:
                            vk += min(NO_SUPPORT_VIOLATION, -zf / fz * inv_width)
                    else:
                        st[_ZMARG, b] = -np.inf
                        vk += NO_SUPPORT_VIOLATION
                # joint ranges
                y1 = max(qmn0 - q1, q1 - qmx0)
                y2 = max(qmn1 - q2, q2 - qmx1)
                y3 = max(qmn2 - q3, q3 - qmx2)
                ym = max(y1, max(y2, y3))
                st[_JMARG, b] = min(st[_JMARG, b], -ym)
                if ym > 0.0:
                    vk += max(0.0, y1) + max(0.0, y2) + max(0.0, y3)
                if vk > 0.0:
                    st[_VSUM, b] += vk
                    st[_VMAX, b] = max(st[_VMAX, b], vk)
                if sl >= 0:
                    # reward (31), only at the samples the resampling reads
                    rz = 0.0
                    if lifted and fz > 0.0:
                        rz = _reward(
                            -t1 / fz, rew_kind, rew_coef[0], rew_lo[0], rew_med[0], rew_hi[0]
                        )
                    rt = _reward(t1, rew_kind, rew_coef[1], rew_lo[1], rew_med[1], rew_hi[1])
                    rt += _reward(t2, rew_kind, rew_coef[2], rew_lo[2], rew_med[2], rew_hi[2])
                    rt += _reward(t3, rew_kind, rew_coef[3], rew_lo[3], rew_med[3], rew_hi[3])
                    rb[sl, b] = 0.5 * (wz * rz + w_tau * rt / 3.0)
                # semi-implicit Euler
                v1 += p1 * dt
                v2 += (p2 - p1) * dt
                v3 += (p3 - p2) * dt
                e1_ = v1 * dt
                e2_ = e1_ + v2 * dt
                e3_ = e2_ + v3 * dt
                big = max(abs(e1_), max(abs(e2_), abs(e3_)))
                if not big < _SMALL_ANGLE:
                    # diverged: freeze the lane (no overflow, no slow non-finite arithmetic)
                    st[_FAST, b] = max(st[_FAST, b], _SMALL_ANGLE)
                    continue
                st[_Q1, b] = q1 + v1 * dt
                st[_Q2, b] = q2 + v2 * dt
                st[_Q3, b] = q3 + v3 * dt
                st[_V1, b] = v1
                st[_V2, b] = v2
                st[_V3, b] = v3
                # rotate sin/cos of the link angles by their increments (Taylor series)
                z = e1_ * e1_
                sn = e1_ * (1.0 - z * _I6 * (1.0 - z * _I20 * (1.0 - z * _I42)))
                cs = 1.0 - z * 0.5 * (1.0 - z * _I12 * (1.0 - z * _I30 * (1.0 - z * _I56)))
                st[_S1, b] = s1 * cs + c1 * sn
                st[_C1, b] = c1 * cs - s1 * sn
                z = e2_ * e2_
                sn = e2_ * (1.0 - z * _I6 * (1.0 - z * _I20 * (1.0 - z * _I42)))
                cs = 1.0 - z * 0.5 * (1.0 - z * _I12 * (1.0 - z * _I30 * (1.0 - z * _I56)))
                st[_S2, b] = s2 * cs + c2 * sn
                st[_C2, b] = c2 * cs - s2 * sn
                z = e3_ * e3_
                sn = e3_ * (1.0 - z * _I6 * (1.0 - z * _I20 * (1.0 - z * _I42)))
                cs = 1.0 - z * 0.5 * (1.0 - z * _I12 * (1.0 - z * _I30 * (1.0 - z * _I56)))
                st[_S3, b] = s3 * cs + c3 * sn
                st[_C3, b] = c3 * cs - s3 * sn
        # resample, predict, fitness
        for b in range(min(_LANES, n_cand - first)):
            p = first + b
            violation = st[_VSUM, b] / n + st[_VMAX, b]
            if st[_LIFT, b] < 0.0:
                violation += 1.0
            fast = not (st[_FAST, b] < _SMALL_ANGLE)
            if fast:
                violation += _DIVERGED
            out[p, 2] = violation
            out[p, 4] = st[_ZMARG, b]
            out[p, 5] = st[_TMARG, b]
            out[p, 6] = st[_JMARG, b]
            out[p, 7] = st[_LIFT, b]
            if fast:
                out[p, 0] = bound + 1.0 + violation
                out[p, 1] = np.nan
                out[p, 3] = np.nan
                continue
            total = 0.0
            imit = 0.0
            inno = 0.0
            inv_r = 0.0
            b0 = 0
            prev_bin = 0
            for i in range(n_res):
                ww = res_w[i]
                ri = (1.0 - ww) * rb[res_a[i], b] + ww * rb[res_b[i], b]
                total += ri
                if i == 0:
                    b0 = _bin(ri, edges)
                else:
                    rh = e1[prev_bin] if pred_kind == 0 else ol[b0, i]
                    imit += (rh - ri) * (rh - ri)
                prev_bin = _bin(ri, edges)
                if mode == 1:
                    inno += np.exp(-mu * (ri - r_ref[i]))
                elif mode == 2:
                    inv_r += 1.0 / max(ri, floor)
            if mode == 0:
                obj = imit
            elif mode == 1:
                obj = inno
            else:
                obj = (1.0 - rho) * imit + rho * inv_r
            out[p, 1] = obj
            out[p, 3] = total / n_res
            out[p, 0] = obj if violation <= 0.0 else bound + 1.0 + violation
