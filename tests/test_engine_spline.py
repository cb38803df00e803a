"""The closed-form clamped spline equals scipy's CubicSpline (the reference path)."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd.optimise import spline_coefficients, spline_evaluate, spline_reference


@pytest.mark.parametrize("t_via", [0.4, 1.486, 2.5])
def test_closed_form_equals_scipy(rng: np.random.Generator, t_via: float) -> None:
    q0, qv, q1 = rng.uniform(-1.5, 1.5, (3, 3))
    t = np.linspace(0.0, 2.972, 777)
    fast = spline_evaluate(spline_coefficients(q0, qv, q1, t_via, 2.972), t_via, t)
    ref = spline_reference(q0, qv, q1, t_via, 2.972, t)
    # same cubic polynomials evaluated in different forms: agreement to rounding of O(1) values
    for a, b in zip(fast, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10)


def test_knots_and_rest_at_both_ends() -> None:
    q0 = np.array([0.48, -1.41, 1.13])
    qv = np.array([0.55, -1.28, 1.10])
    q1 = np.array([0.48, -0.79, 0.29])
    coef = spline_coefficients(q0, qv, q1, 1.2, 3.0)
    q, qd, _ = spline_evaluate(coef, 1.2, np.array([0.0, 1.2, 3.0]))
    np.testing.assert_allclose(q, [q0, qv, q1], atol=1e-12)
    np.testing.assert_allclose(qd[[0, 2]], 0.0, atol=1e-12)


def test_via_time_outside_is_refused() -> None:
    with pytest.raises(ValueError, match="t_via"):
        spline_coefficients(np.zeros(3), np.zeros(3), np.zeros(3), 3.0, 3.0)
