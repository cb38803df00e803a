"""RTPM (Algorithm 1), prediction (4)-(9), comparison (35)-(36) and the permutation test."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd import markov


def test_hand_computed_rtpm_two_states() -> None:
    # edges [0, 0.5, 1]; 0.5 and 1.0 fall in bin 1 (the maximum belongs to the last bin).
    T, edges = markov.transition_matrix(np.array([[0.0, 0.5, 1.0, 1.0]]), n_states=2)
    np.testing.assert_allclose(edges, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(T, [[0.0, 1.0], [0.0, 1.0]])


def test_hand_computed_rtpm_with_unvisited_rows() -> None:
    # bins 0, 0, 2: transitions 0→0 and 0→2; state 1 never visited and state 2 never left.
    T, _ = markov.transition_matrix([np.array([0.0, 0.1, 1.0])], n_states=3)
    np.testing.assert_allclose(T, [[0.5, 0.0, 0.5], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def test_transitions_are_counted_within_trials_only() -> None:
    # Trial 1 ends in state 1 and trial 2 starts in state 0: no 1→0 transition exists.
    profiles = [np.array([0.0, 1.0]), np.array([0.0, 0.0, 1.0])]
    counts = markov.transition_counts(profiles, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_array_equal(counts, [[1.0, 2.0], [0.0, 0.0]])
    T, _ = markov.transition_matrix(profiles, n_states=2)
    np.testing.assert_allclose(T, [[1 / 3, 2 / 3], [0.0, 1.0]])


def test_rows_sum_to_one_on_random_profiles(rng: np.random.Generator) -> None:
    profiles = rng.random((30, 57)).cumsum(axis=1)
    for n_states in (2, 7, 35, 60):
        T, edges = markov.transition_matrix(profiles, n_states)
        assert T.shape == (n_states, n_states) and edges.shape == (n_states + 1,)
        assert np.all(T >= 0)
        np.testing.assert_allclose(T.sum(axis=1), 1.0, rtol=0, atol=1e-12)


def test_bounds_clip_outside_values_to_the_end_bins() -> None:
    edges = np.linspace(0.0, 1.0, 5)
    np.testing.assert_array_equal(
        markov.bin_index([-3.0, 0.0, 0.25, 0.99, 1.0, 7.0], edges), [0, 0, 1, 3, 3, 3]
    )
    T, e = markov.transition_matrix([np.array([-1.0, 2.0])], n_states=4, bounds=(0.0, 1.0))
    np.testing.assert_allclose(e, edges)
    assert T[0, 3] == 1.0


def test_invalid_profiles_raise() -> None:
    with pytest.raises(ValueError, match="non-finite"):
        markov.transition_matrix([np.array([0.0, np.nan, 1.0])])
    with pytest.raises(ValueError, match="range"):
        markov.transition_matrix(np.ones((2, 5)))
    with pytest.raises(ValueError, match="at least 2"):
        markov.transition_matrix([np.array([0.5])])
    with pytest.raises(ValueError, match="n_states"):
        markov.transition_matrix(np.random.default_rng(0).random((2, 5)), n_states=1)


def test_resample_profiles() -> None:
    ramp_a = np.linspace(0.0, 1.0, 241)
    ramp_b = np.linspace(0.0, 2.0, 17)
    out = markov.resample_profiles([ramp_a, ramp_b], 11)
    assert out.shape == (2, 11)
    np.testing.assert_allclose(out[0], np.linspace(0, 1, 11), atol=1e-12)
    np.testing.assert_allclose(out[1], np.linspace(0, 2, 11), atol=1e-12)
    with pytest.raises(ValueError, match="n_steps"):
        markov.resample_profiles([ramp_a], 1)


def _random_stochastic(rng: np.random.Generator, n: int) -> np.ndarray:
    m = rng.random((n, n)) + 0.01
    return m / m.sum(axis=1, keepdims=True)


def test_n_step_prediction_equals_repeated_one_step(rng: np.random.Generator) -> None:
    T = _random_stochastic(rng, 6)
    edges = np.linspace(0.0, 1.0, 7)
    p = np.zeros(6)
    p[2] = 1.0
    stepwise = [p]
    for _ in range(5):
        stepwise.append(markov.predict_distribution(stepwise[-1], T, 1))
    np.testing.assert_allclose(markov.predict_distribution(p, T, 5), stepwise[-1], atol=1e-14)
    np.testing.assert_allclose(markov.predict_distribution(p, T, 0), p)
    # Open-loop prediction from r0 = the expected rewards of those distributions.
    r0 = 0.45  # in bin 2
    expected = markov.expected_reward(np.array(stepwise[1:]), edges)
    np.testing.assert_allclose(markov.open_loop_prediction(r0, T, edges, 5), expected, atol=1e-14)


def test_one_step_prediction_hand_computed() -> None:
    T = np.array([[0.5, 0.5], [0.0, 1.0]])
    edges = np.array([0.0, 0.5, 1.0])  # centres 0.25, 0.75
    r = np.array([0.1, 0.9, 0.2])
    np.testing.assert_allclose(markov.one_step_prediction(r, T, edges), [0.5, 0.75])


def test_stationary_distribution() -> None:
    T = np.array([[0.9, 0.1], [0.5, 0.5]])
    np.testing.assert_allclose(markov.stationary_distribution(T), [5 / 6, 1 / 6], atol=1e-10)
    # Periodic chain: the lazy chain still converges, to the unique stationary distribution.
    flip = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.testing.assert_allclose(markov.stationary_distribution(flip), [0.5, 0.5], atol=1e-10)
    # Two absorbing states (self-loop rows): the limit from uniform splits the mass.
    absorbing = np.array([[1.0, 0.0, 0.0], [0.5, 0.0, 0.5], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(
        markov.stationary_distribution(absorbing), [0.5, 0.0, 0.5], atol=1e-12
    )


def test_rtpm_error_and_probability_error() -> None:
    a = np.eye(2)
    b = np.array([[0.5, 0.5], [0.0, 1.0]])
    e = markov.rtpm_error(a, b)
    assert e == pytest.approx(np.sqrt((0.25 + 0.25) / 4))
    assert markov.probability_error(0.0395, 35) == pytest.approx(0.001128, abs=1e-6)


def _simulate_chain(
    rng: np.random.Generator, T: np.ndarray, n_trials: int, n_steps: int
) -> np.ndarray:
    """Profiles whose values are the bin centres of a chain on [0, 1] with transition matrix T."""
    n = T.shape[0]
    centres = (np.arange(n) + 0.5) / n
    states = np.zeros((n_trials, n_steps), dtype=int)
    cdf = T.cumsum(axis=1)
    for k in range(1, n_steps):
        u = rng.random(n_trials)
        states[:, k] = np.minimum((u[:, None] > cdf[states[:, k - 1]]).sum(axis=1), n - 1)
    return centres[states]


def _chains() -> tuple[np.ndarray, np.ndarray]:
    n = 6
    up = np.zeros((n, n))
    lazy = np.zeros((n, n))
    for i in range(n):
        up[i, i] = 0.4
        up[i, min(i + 1, n - 1)] += 0.6
        lazy[i, i] = 0.8
        lazy[i, min(i + 1, n - 1)] += 0.1
        lazy[i, max(i - 1, 0)] += 0.1
    return up, lazy


def test_permutation_test_rejects_different_processes() -> None:
    rng = np.random.default_rng(7)
    up, lazy = _chains()
    a = _simulate_chain(rng, up, 40, 30)
    b = _simulate_chain(rng, lazy, 40, 30)
    result = markov.permutation_test_result(a, b, 6, (0.0, 1.0), 999, np.random.default_rng(1))
    assert result.p_value < 0.01
    assert result.statistic > result.null.max()


def test_permutation_test_accepts_two_samples_of_one_process() -> None:
    rng = np.random.default_rng(11)
    up, _ = _chains()
    a = _simulate_chain(rng, up, 40, 30)
    b = _simulate_chain(rng, up, 40, 30)
    p = markov.permutation_test(a, b, 6, (0.0, 1.0), 999, np.random.default_rng(2))
    assert p > 0.05


def test_permutation_test_is_repeatable_and_matches_direct_computation(
    rng: np.random.Generator,
) -> None:
    a = rng.random((12, 20)).cumsum(axis=1)
    b = rng.random((9, 20)).cumsum(axis=1)
    r1 = markov.permutation_test_result(a, b, 8, None, 50, np.random.default_rng(3))
    r2 = markov.permutation_test_result(a, b, 8, None, 50, np.random.default_rng(3), chunk=7)
    np.testing.assert_array_equal(r1.null, r2.null)
    assert r1.p_value == r2.p_value
    # The vectorised statistic equals (35) on the matrices of Algorithm 1 with pooled edges.
    edges = r1.edges
    ta = markov.normalise_counts(markov.transition_counts(a, edges))
    tb = markov.normalise_counts(markov.transition_counts(b, edges))
    assert r1.statistic == pytest.approx(markov.rtpm_error(ta, tb), rel=1e-12)
    assert 1 / 51 <= r1.p_value <= 1.0


def test_cluster_permutation_test_is_exact_over_participant_splits() -> None:
    rng = np.random.default_rng(5)
    up, lazy = _chains()
    # 8 "participants" of 10 trials: 4 of each process, split by process (the most extreme split).
    a = _simulate_chain(rng, up, 40, 30)
    b = _simulate_chain(rng, lazy, 40, 30)
    ids = np.repeat(np.arange(4), 10)
    result = markov.cluster_permutation_test_result(a, ids, b, ids + 4, 6, (0.0, 1.0))
    assert result.n_permutations == 70  # C(8, 4), all enumerated
    # Only the observed split and its mirror reach e_obs: p = 2/70, the smallest possible.
    assert result.p_value == pytest.approx(2 / 70)
    same = _simulate_chain(rng, up, 40, 30)
    p_same = markov.cluster_permutation_test_result(a, ids, same, ids + 4, 6, (0.0, 1.0)).p_value
    assert p_same > 0.05
    with pytest.raises(ValueError, match="both groups"):
        markov.cluster_permutation_test_result(a, ids, b, ids, 6, (0.0, 1.0))


def test_cluster_test_with_random_splits_when_too_many(rng: np.random.Generator) -> None:
    a = rng.random((12, 15)).cumsum(axis=1)
    b = rng.random((12, 15)).cumsum(axis=1)
    ids = np.arange(12)
    result = markov.cluster_permutation_test_result(
        a, ids, b, ids + 12, 5, None, max_exact=100, n_random=64, rng=np.random.default_rng(0)
    )
    assert result.n_permutations == 64 and 1 / 65 <= result.p_value <= 1


def test_horizon_prediction_ends_are_one_step_and_open_loop(rng: np.random.Generator) -> None:
    T = markov.normalise_counts(rng.random((6, 6)))
    edges = np.linspace(0.0, 1.0, 7)
    r = rng.random(20)
    one = markov.horizon_prediction(r, T, edges, 1)
    np.testing.assert_allclose(one, markov.one_step_prediction(r, T, edges), rtol=0, atol=1e-15)
    ol = markov.open_loop_prediction(float(r[0]), T, edges, r.size - 1)
    np.testing.assert_allclose(markov.horizon_prediction(r, T, edges, None), ol, atol=1e-15)
    np.testing.assert_allclose(markov.horizon_prediction(r, T, edges, 50), ol, atol=1e-15)


def test_horizon_prediction_reanchors_every_n_steps(rng: np.random.Generator) -> None:
    T = markov.normalise_counts(rng.random((5, 5)))
    edges = np.linspace(0.0, 1.0, 6)
    r = rng.random(11)
    got = markov.horizon_prediction(r, T, edges, 4)
    # anchors at 0, 4, 8: each block is an open-loop prediction from its anchor's actual reward
    for a in (0, 4, 8):
        block = markov.open_loop_prediction(float(r[a]), T, edges, min(4, 10 - a))
        np.testing.assert_allclose(got[a : a + block.size], block, atol=1e-15)
    with pytest.raises(ValueError, match="horizon"):
        markov.horizon_prediction(r, T, edges, 0)


def test_smoothed_matrix_keeps_counted_rows_and_fills_empty_ones() -> None:
    counts = np.zeros((6, 6))
    counts[1, 1], counts[1, 2] = 900.0, 100.0
    T = markov.smoothed_transition_matrix(counts, prior_counts=4.0, prior_width_bins=1.0)
    np.testing.assert_allclose(T.sum(axis=1), 1.0)
    assert np.all(T > 0)
    # a row counted 1000 times keeps its frequencies to within the prior's 4 pseudo-counts
    np.testing.assert_allclose(T[1, [1, 2]], [0.9, 0.1], atol=4.0 / 1000)
    # an unvisited row is the prior itself: centred on its own state, symmetric inside
    assert np.argmax(T[3]) == 3 and T[3, 2] == pytest.approx(T[3, 4])
    with pytest.raises(ValueError, match="positive"):
        markov.smoothed_transition_matrix(counts, 0.0, 1.0)


def test_surprise_excess_has_zero_mean_along_the_chain(rng: np.random.Generator) -> None:
    T = markov.smoothed_transition_matrix(rng.integers(0, 20, (5, 5)).astype(float), 2.0, 1.5)
    D = markov.surprise_excess(T)
    np.testing.assert_allclose(np.sum(T * D, axis=1), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="strictly positive"):
        markov.surprise_excess(np.eye(3))


def test_typicality_penalises_paths_more_predictable_than_the_chain(
    rng: np.random.Generator,
) -> None:
    """Paths drawn from the chain are typical; a path that never moves is not."""
    S, N = 8, 200
    edges = np.linspace(0.0, 1.0, S + 1)
    centres = markov.bin_centres(edges)
    counts = np.full((S, S), 1.0) + 30.0 * np.eye(S)
    T = markov.smoothed_transition_matrix(counts, 1.0, 1.0)
    D = markov.surprise_excess(T)
    paths = np.empty((40, N), dtype=int)
    paths[:, 0] = rng.integers(0, S, 40)
    for k in range(1, N):
        u = rng.random(40)[:, None]
        paths[:, k] = np.minimum((u > np.cumsum(T[paths[:, k - 1]], axis=1)).sum(axis=1), S - 1)
    drawn = markov.typicality(centres[paths], D, edges)
    still = markov.typicality(np.full(N, centres[3]), D, edges)[0]
    by_hand = (np.sum(D[paths[0, :-1], paths[0, 1:]]) ** 2) / (N - 1)
    assert drawn[0] == pytest.approx(by_hand)
    assert still > 10.0 * np.median(drawn)


def test_prediction_errors_equal_the_per_profile_prediction(rng: np.random.Generator) -> None:
    profiles = rng.uniform(0.1, 0.9, size=(5, 40))
    T, edges = markov.transition_matrix(profiles, 7)
    for h in (1, 3, 39, None):
        expected = [
            np.sum((markov.horizon_prediction(p, T, edges, h) - p[1:]) ** 2) for p in profiles
        ]
        np.testing.assert_allclose(markov.prediction_errors(profiles, T, edges, h), expected)
    assert markov.prediction_errors(profiles[:0], T, edges, None).shape == (0,)
