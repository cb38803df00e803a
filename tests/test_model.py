"""The 3-link chain: hand-computed cases, invariants on seeded random states, validation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rewardlfd.model import (
    GRAVITY,
    NASA_SEGMENT_FRACTIONS,
    Chain,
    RobotLimits,
    hoap3_limits,
    hoap3_table1,
    human_chain,
    human_link_fractions,
)

# Analytic expressions evaluated in float64 agree to a few ulps of the largest term; 1e-10
# leaves room for the einsum summation order and the 3x3 solves.
TIGHT = 1e-10


def chains() -> list[Chain]:
    """The paper's point-mass robot chain, a human chain and a distributed-mass chain."""
    return [
        hoap3_table1(),
        human_chain(78.1, (0.45, 0.47, 0.33)),
        Chain(
            masses=(1.3, 2.1, 5.7),
            lengths=(0.4, 0.45, 0.5),
            com_fractions=(0.43, 0.55, 0.62),
            inertias=(0.021, 0.043, 0.31),
        ),
    ]


def random_states(rng: np.random.Generator, n: int = 64) -> tuple[np.ndarray, ...]:
    q = rng.uniform(-1.5, 1.5, size=(n, 3))
    qd = rng.normal(0, 2.0, size=(n, 3))
    qdd = rng.normal(0, 5.0, size=(n, 3))
    return q, qd, qdd


# ---------------------------------------------------------------- hand-computed cases


def test_straight_leaning_chain_gravity_moments() -> None:
    chain = hoap3_table1()
    m1, m2, m3 = chain.masses
    l1, l2, l3 = chain.lengths
    theta = 0.3
    tau = chain.inverse_dynamics([theta, 0, 0], [0, 0, 0], [0, 0, 0])
    s = np.sin(theta)
    expected = (
        -GRAVITY
        * s
        * np.array(
            [
                m1 * l1 + m2 * (l1 + l2) + m3 * (l1 + l2 + l3),
                m2 * l2 + m3 * (l2 + l3),
                m3 * l3,
            ]
        )
    )
    np.testing.assert_allclose(tau, expected, rtol=TIGHT)


def test_seated_posture_with_horizontal_thigh() -> None:
    # Shank and trunk vertical, thigh horizontal pointing backwards: only the thigh carries a
    # moment, g * l2 * (m2 + m3) at knee and ankle, none at the hip; the static ZMP is the COM.
    chain = Chain(masses=(2.0, 3.0, 5.0), lengths=(0.5, 0.4, 0.3))
    q = np.array([0.0, -np.pi / 2, np.pi / 2])
    tau = chain.inverse_dynamics(q, np.zeros(3), np.zeros(3))
    gm = GRAVITY * 0.4 * (3.0 + 5.0)
    np.testing.assert_allclose(tau, [gm, gm, 0.0], atol=1e-12)
    zmp = chain.zmp(q, np.zeros(3), np.zeros(3))
    assert zmp == pytest.approx(-0.4 * (3.0 + 5.0) / 10.0, abs=1e-12)


def test_joint_positions_of_a_known_posture() -> None:
    chain = Chain(masses=(1, 1, 1), lengths=(1.0, 2.0, 3.0))
    pos = chain.joint_positions([np.pi / 2, -np.pi / 2, -np.pi / 2])
    np.testing.assert_allclose(pos, [[0, 0], [1, 0], [1, 2], [-2, 2]], atol=1e-12)


def test_upright_posture_needs_no_torque_and_has_zmp_at_the_ankle() -> None:
    for chain in chains():
        zero = np.zeros(3)
        np.testing.assert_allclose(chain.inverse_dynamics(zero, zero, zero), 0, atol=1e-12)
        assert chain.zmp(zero, zero, zero) == pytest.approx(0, abs=1e-12)


# ---------------------------------------------------------------- invariants


@pytest.mark.parametrize("chain", chains())
def test_static_zmp_equals_com_projection(chain: Chain, rng: np.random.Generator) -> None:
    q, _, _ = random_states(rng)
    zero = np.zeros_like(q)
    np.testing.assert_allclose(chain.zmp(q, zero, zero), chain.whole_body_com(q)[:, 0], atol=TIGHT)


@pytest.mark.parametrize("chain", chains())
def test_zmp_is_minus_ankle_torque_over_vertical_force(
    chain: Chain, rng: np.random.Generator
) -> None:
    # Moment balance of a massless foot: the ground reaction at the ZMP carries the ankle torque.
    q, qd, qdd = random_states(rng)
    tau = chain.inverse_dynamics(q, qd, qdd)
    expected = -tau[:, 0] / chain.vertical_force(q, qd, qdd)
    np.testing.assert_allclose(chain.zmp(q, qd, qdd), expected, rtol=1e-9, atol=TIGHT)


@pytest.mark.parametrize("chain", chains())
def test_mass_matrix_symmetric_positive_definite(chain: Chain, rng: np.random.Generator) -> None:
    q, _, _ = random_states(rng)
    H = chain.mass_matrix(q)
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=TIGHT)
    assert np.all(np.linalg.eigvalsh(H) > 0)


@pytest.mark.parametrize("chain", chains())
def test_inverse_and_forward_dynamics_are_inverse(chain: Chain, rng: np.random.Generator) -> None:
    q, qd, qdd = random_states(rng)
    tau = chain.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(chain.forward_dynamics(q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
    tau2 = rng.normal(0, 10, size=q.shape)
    qdd2 = chain.forward_dynamics(q, qd, tau2)
    np.testing.assert_allclose(chain.inverse_dynamics(q, qd, qdd2), tau2, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("chain", chains())
def test_equation_of_motion_terms_add_up(chain: Chain, rng: np.random.Generator) -> None:
    q, qd, qdd = random_states(rng)
    H = chain.mass_matrix(q)
    C = chain.coriolis_matrix(q, qd)
    G = chain.gravity_torques(q)
    tau = np.einsum("nij,nj->ni", H, qdd) + np.einsum("nij,nj->ni", C, qd) + G
    np.testing.assert_allclose(chain.inverse_dynamics(q, qd, qdd), tau, rtol=TIGHT, atol=TIGHT)


@pytest.mark.parametrize("chain", chains())
def test_hdot_minus_two_c_is_skew(chain: Chain, rng: np.random.Generator) -> None:
    q, qd, _ = random_states(rng, 16)
    eps = 1e-6
    H_dot = (chain.mass_matrix(q + eps * qd) - chain.mass_matrix(q - eps * qd)) / (2 * eps)
    N = H_dot - 2 * chain.coriolis_matrix(q, qd)
    # central differences of smooth trig terms: error ~ eps² · |H'''| ≈ 1e-11 here
    np.testing.assert_allclose(N, -np.swapaxes(N, -1, -2), atol=1e-7)


@pytest.mark.parametrize("chain", chains())
def test_unforced_motion_conserves_energy(chain: Chain, rng: np.random.Generator) -> None:
    x0 = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.normal(0, 1, 3)])

    def rhs(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[3:], chain.forward_dynamics(x[:3], x[3:], np.zeros(3))])

    sol = solve_ivp(rhs, (0, 1.0), x0, method="DOP853", rtol=1e-11, atol=1e-11, dense_output=True)
    assert sol.success
    x = sol.sol(np.linspace(0, 1.0, 50)).T
    energy = chain.energy(x[:, :3], x[:, 3:])
    scale = chain.total_mass * chain.gravity * sum(chain.lengths)
    # the integrator's tolerance bounds the drift; 1e-7 of m·g·L is far above it and far below
    # what any error in H, C or G produces over a second of chaotic motion
    assert np.max(np.abs(energy - energy[0])) < 1e-7 * scale


@pytest.mark.parametrize("chain", chains())
def test_power_balance(chain: Chain, rng: np.random.Generator) -> None:
    # dE/dt = q̇ᵀ τ for any motion
    q, qd, qdd = random_states(rng, 16)
    eps = 1e-6
    e_plus = chain.energy(q + eps * qd + 0.5 * eps**2 * qdd, qd + eps * qdd)
    e_minus = chain.energy(q - eps * qd + 0.5 * eps**2 * qdd, qd - eps * qdd)
    dE = (e_plus - e_minus) / (2 * eps)
    power = np.einsum("ni,ni->n", qd, chain.inverse_dynamics(q, qd, qdd))
    np.testing.assert_allclose(dE, power, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("chain", chains())
def test_com_derivatives_match_finite_differences(chain: Chain, rng: np.random.Generator) -> None:
    q, qd, qdd = random_states(rng, 8)
    eps = 1e-5
    q_plus = q + eps * qd + 0.5 * eps**2 * qdd
    q_minus = q - eps * qd + 0.5 * eps**2 * qdd
    vel_fd = (chain.com_positions(q_plus) - chain.com_positions(q_minus)) / (2 * eps)
    np.testing.assert_allclose(chain.com_velocities(q, qd), vel_fd, atol=1e-7)
    acc_fd = (
        chain.com_velocities(q_plus, qd + eps * qdd) - chain.com_velocities(q_minus, qd - eps * qdd)
    ) / (2 * eps)
    np.testing.assert_allclose(chain.com_accelerations(q, qd, qdd), acc_fd, atol=1e-6)


@pytest.mark.parametrize("chain", chains())
def test_linearisation_matches_finite_differences(chain: Chain, rng: np.random.Generator) -> None:
    q, qd, _ = random_states(rng, 4)
    tau = rng.normal(0, 5, size=q.shape)
    A, B = chain.linearize(q, qd, tau)

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        qq, ww = x[..., 0::2], x[..., 1::2]
        acc = chain.forward_dynamics(qq, ww, u)
        out = np.empty_like(x)
        out[..., 0::2] = ww
        out[..., 1::2] = acc
        return out

    x0 = np.empty((q.shape[0], 6))
    x0[:, 0::2], x0[:, 1::2] = q, qd
    eps = 1e-6
    for k in range(6):
        dx = np.zeros(6)
        dx[k] = eps
        col = (f(x0 + dx, tau) - f(x0 - dx, tau)) / (2 * eps)
        np.testing.assert_allclose(A[:, :, k], col, rtol=1e-5, atol=1e-5)
    for k in range(3):
        du = np.zeros(3)
        du[k] = eps
        col = (f(x0, tau + du) - f(x0, tau - du)) / (2 * eps)
        np.testing.assert_allclose(B[:, :, k], col, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("chain", chains())
def test_upright_equilibrium_is_unstable(chain: Chain) -> None:
    zero = np.zeros(3)
    A, B = chain.linearize(zero, zero, zero)
    eig = np.linalg.eigvals(A)
    # an inverted pendulum: eigenvalues ±sqrt(λ) come in pairs, one of each pair positive
    assert eig.real.max() > 1.0
    np.testing.assert_allclose(np.sort(eig.real), -np.sort(eig.real)[::-1], atol=1e-8)
    assert B.shape == (6, 3)


def test_hanging_chain_is_a_stable_oscillator() -> None:
    # Upside down (all links pointing down) the linearisation has purely imaginary eigenvalues.
    chain = hoap3_table1()
    q = np.array([np.pi, 0.0, 0.0])
    A, _ = chain.linearize(q, np.zeros(3), chain.gravity_torques(q))
    eig = np.linalg.eigvals(A)
    assert np.max(np.abs(eig.real)) < 1e-8
    assert np.min(np.abs(eig.imag)) > 0.5


def test_broadcasting_over_leading_axes(rng: np.random.Generator) -> None:
    chain = hoap3_table1()
    q = rng.normal(size=(2, 5, 3))
    qd = rng.normal(size=(2, 5, 3))
    qdd = rng.normal(size=(2, 5, 3))
    assert chain.inverse_dynamics(q, qd, qdd).shape == (2, 5, 3)
    assert chain.forward_dynamics(q, qd, qdd).shape == (2, 5, 3)
    assert chain.zmp(q, qd, qdd).shape == (2, 5)
    assert chain.energy(q, qd).shape == (2, 5)
    assert chain.joint_positions(q).shape == (2, 5, 4, 2)
    assert chain.mass_matrix(q).shape == (2, 5, 3, 3)
    A, B = chain.linearize(q, qd, qdd)
    assert A.shape == (2, 5, 6, 6) and B.shape == (2, 5, 6, 3)
    flat = chain.inverse_dynamics(q.reshape(-1, 3), qd.reshape(-1, 3), qdd.reshape(-1, 3))
    np.testing.assert_array_equal(flat.reshape(2, 5, 3), chain.inverse_dynamics(q, qd, qdd))


# ---------------------------------------------------------------- presets and validation


def test_human_chain_masses_follow_the_nasa_fractions() -> None:
    fractions = human_link_fractions()
    assert sum(fractions) == pytest.approx(1.0, abs=1e-12)
    limbs = sum(v for k, v in NASA_SEGMENT_FRACTIONS.items() if k not in ("head", "trunk"))
    assert NASA_SEGMENT_FRACTIONS["head"] + NASA_SEGMENT_FRACTIONS["trunk"] + 2 * limbs == (
        pytest.approx(1.0, abs=1e-9)
    )
    chain = human_chain(60.9, (0.42, 0.44, 0.30))
    assert chain.total_mass == pytest.approx(60.9)
    assert chain.masses[2] > chain.masses[1] > chain.masses[0]


def test_hoap3_table1_values() -> None:
    chain = hoap3_table1()
    assert chain.total_mass == pytest.approx(4.905)
    assert chain.lengths == (0.167, 0.260, 0.264)


def test_hoap3_limits_contain_the_recorded_postures() -> None:
    limits = hoap3_limits()
    # first and last rows of the HOAP-3 log as documented in its README (degrees)
    for posture in ([27.5, -80.9, 64.8], [27.7, -45.3, 16.9]):
        q = np.deg2rad(posture)
        assert np.all(q > limits.joint_min_rad) and np.all(q < limits.joint_max_rad)
    assert limits.zmp_m == (-0.040, 0.068)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"masses": (1, -1, 1), "lengths": (1, 1, 1)}, "masses must be positive"),
        ({"masses": (1, 1), "lengths": (1, 1, 1)}, "masses must have 3 values"),
        ({"masses": (1, 1, 1), "lengths": (1, 0, 1)}, "lengths must be positive"),
        ({"masses": (1, 1, 1), "lengths": (1, 1, np.nan)}, "lengths must be finite"),
        ({"masses": (1, 1, 1), "lengths": (1, 1, 1), "com_fractions": (0, 1, 1)}, "com_fractions"),
        ({"masses": (1, 1, 1), "lengths": (1, 1, 1), "inertias": (0, -1, 0)}, "inertias"),
    ],
)
def test_chain_rejects_bad_parameters(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Chain(**kwargs)


def test_bad_shapes_are_rejected() -> None:
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 3\)"):
        hoap3_table1().mass_matrix(np.zeros((4, 2)))


def test_robot_limits_validation() -> None:
    with pytest.raises(ValueError, match="zmp_m"):
        RobotLimits((0.1, -0.1), (1, 1, 1), (-1, -1, -1), (1, 1, 1))
    with pytest.raises(ValueError, match="torque_nm"):
        RobotLimits((-0.1, 0.1), (1, 0, 1), (-1, -1, -1), (1, 1, 1))
    with pytest.raises(ValueError, match="joint ranges"):
        RobotLimits((-0.1, 0.1), (1, 1, 1), (-1, 2, -1), (1, 1, 1))


def test_chain_is_frozen_and_hashable() -> None:
    chain = hoap3_table1()
    with pytest.raises(AttributeError):
        chain.masses = (1.0, 1.0, 1.0)  # type: ignore[misc]
    assert chain == hoap3_table1()
    assert hash(chain) == hash(hoap3_table1())


def test_linearisation_at_the_peak_acceleration_of_a_trajectory() -> None:
    chain = hoap3_table1()
    t = np.linspace(0, 2, 201)
    q = np.stack([0.3 * np.sin(t), -1.2 + 0.6 * t**2 / 4, 1.0 - 0.5 * t], axis=1)
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    k, A, B = chain.linearize_at_peak_acceleration(q, qd, qdd)
    assert k == int(np.argmax(np.linalg.norm(qdd, axis=1)))
    A_k, B_k = chain.linearize(q[k], qd[k], chain.inverse_dynamics(q[k], qd[k], qdd[k]))
    np.testing.assert_array_equal(A, A_k)
    np.testing.assert_array_equal(B, B_k)
    with pytest.raises(ValueError, match="n_steps, 3"):
        chain.linearize_at_peak_acceleration(q[:, :2], qd, qdd)
