"""Reward transition probability matrix (RTPM): Alg. 1, prediction (4)-(9), comparison (35)-(36).

==================  ======================================================================
symbol              meaning
==================  ======================================================================
``S``               number of states (reward bins), default 35 (the paper's ``P(s_i) = 1/35``)
``edges``           bin edges, shape (S + 1,), equally spaced over the reward range
``T``               row-stochastic RTPM, shape (S, S): ``T[i, j] = P(s(k+1) = j | s(k) = i)``
``P(k)``            distribution over the states at step k, shape (S,); ``P(k+n) = P(k) Tⁿ`` (5)
``r̂``              predicted reward = expected bin centre under ``P`` (9)
``e``               RMS difference of two RTPMs over all cells (35)
``Pe``              ``e / S`` (36), the average probability error of a cell
==================  ======================================================================

Decisions
---------
* Bins span ``[min, max]`` of all profiles unless ``bounds`` are given; values outside the bounds
  belong to the first or last bin (so a robot profile can be binned with the human edges), and
  the maximum itself belongs to the last bin.
* **Unvisited rows are a self-loop** (``T[i, i] = 1``). A state never left in the data gives no
  evidence of where it goes; "stay" keeps ``T`` stochastic, makes a prediction from such a state
  the state's own value (the least informative guess) and is the same for any two data sets, so
  rows that neither data set visits add nothing to ``e``.
* The profiles are counted exactly as given. At 240 Hz almost every transition is a self-loop, so
  :func:`resample_profiles` first brings them to a common, coarser number of steps.
* NaN or infinite rewards are refused with a :class:`ValueError` (nothing is silently dropped).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PermutationResult",
    "bin_centres",
    "bin_edges",
    "bin_index",
    "cluster_permutation_test_result",
    "expected_reward",
    "expected_rewards_ahead",
    "horizon_prediction",
    "normalise_counts",
    "one_step_prediction",
    "open_loop_prediction",
    "permutation_test",
    "permutation_test_result",
    "predict_distribution",
    "prediction_errors",
    "probability_error",
    "resample_profiles",
    "rtpm_error",
    "smoothed_transition_matrix",
    "state_occupancy",
    "stationary_distribution",
    "surprise_excess",
    "transition_counts",
    "transition_matrix",
    "typicality",
    "typicality_scale",
]

Profiles = NDArray[np.float64] | Sequence[ArrayLike]


def _as_profiles(profiles: Profiles, name: str = "profiles") -> list[NDArray[np.float64]]:
    """Validate profiles: a 2-D array or a sequence of 1-D arrays, finite, at least 2 samples."""
    if isinstance(profiles, np.ndarray):
        if profiles.ndim != 2:
            raise ValueError(f"{name} must have shape (n_trials, n_steps), got {profiles.shape}")
        items = [np.asarray(p, dtype=float) for p in profiles]
    else:
        items = [np.asarray(p, dtype=float) for p in profiles]
    if not items:
        raise ValueError(f"{name}: no profiles given")
    for i, p in enumerate(items):
        if p.ndim != 1:
            raise ValueError(f"{name}[{i}] must be 1-D, got shape {p.shape}")
        if p.size < 2:
            raise ValueError(f"{name}[{i}] has {p.size} samples; at least 2 are needed")
        if not np.all(np.isfinite(p)):
            bad = int(np.count_nonzero(~np.isfinite(p)))
            raise ValueError(f"{name}[{i}] has {bad} non-finite reward value(s) (NaN or inf)")
    return items


def resample_profiles(profiles: Profiles, n_steps: int) -> NDArray[np.float64]:
    """Resample each profile linearly to ``n_steps`` samples, uniform in time.

    Each profile is taken as uniformly sampled over its own duration; the samples of the result
    are at ``k / (n_steps - 1)`` of that duration, ``k = 0 .. n_steps - 1`` (first and last
    samples kept).

    Parameters
    ----------
    profiles : ndarray, shape (n_trials, n_i), or sequence of (n_i,) arrays
        Reward profiles (lengths may differ).
    n_steps : int
        Common number of steps, at least 2.

    Returns
    -------
    ndarray, shape (n_trials, n_steps)
        The resampled profiles.
    """
    if int(n_steps) != n_steps or n_steps < 2:
        raise ValueError(f"n_steps must be an integer of at least 2, got {n_steps}")
    items = _as_profiles(profiles)
    grid = np.linspace(0.0, 1.0, int(n_steps))
    out = np.empty((len(items), int(n_steps)))
    for i, p in enumerate(items):
        out[i] = np.interp(grid, np.linspace(0.0, 1.0, p.size), p)
    return out


def bin_edges(
    profiles: Profiles, n_states: int = 35, bounds: tuple[float, float] | None = None
) -> NDArray[np.float64]:
    """Equally spaced bin edges over ``bounds`` or over the range of the profiles (Alg. 1 line 1).

    Parameters
    ----------
    profiles : ndarray, shape (n_trials, n_steps), or sequence of (n_i,) arrays
        Reward profiles.
    n_states : int
        Number of bins ``S``, at least 2.
    bounds : (float, float), optional
        ``(lo, hi)`` of the bins; default ``(min, max)`` of the profiles.

    Returns
    -------
    ndarray, shape (S + 1,)
        Bin edges.
    """
    if int(n_states) != n_states or n_states < 2:
        raise ValueError(f"n_states must be an integer of at least 2, got {n_states}")
    if bounds is None:
        items = _as_profiles(profiles)
        lo = min(float(p.min()) for p in items)
        hi = max(float(p.max()) for p in items)
    else:
        lo, hi = float(bounds[0]), float(bounds[1])
    if not (np.isfinite(lo) and np.isfinite(hi)) or hi <= lo:
        raise ValueError(f"reward range must be finite and non-empty, got [{lo}, {hi}]")
    return np.linspace(lo, hi, int(n_states) + 1)


def bin_index(r: ArrayLike, edges: ArrayLike) -> NDArray[np.intp]:
    """State (bin) of each reward value.

    Parameters
    ----------
    r : array_like
        Rewards, any shape; must be finite.
    edges : array_like, shape (S + 1,)
        Increasing bin edges.

    Returns
    -------
    ndarray of int, shape of ``r``
        Bin numbers in ``0 .. S - 1``; values below ``edges[0]`` go to bin 0, values at or above
        ``edges[-1]`` to bin ``S - 1``.
    """
    r_a = np.asarray(r, dtype=float)
    e = np.asarray(edges, dtype=float)
    if not np.all(np.isfinite(r_a)):
        raise ValueError("bin_index: rewards must be finite (NaN or inf found)")
    idx = np.searchsorted(e, r_a, side="right") - 1
    return np.clip(idx, 0, e.size - 2).astype(np.intp)


def bin_centres(edges: ArrayLike) -> NDArray[np.float64]:
    """Centres of the bins, shape (S,)."""
    e = np.asarray(edges, dtype=float)
    return 0.5 * (e[:-1] + e[1:])


def transition_counts(profiles: Profiles, edges: ArrayLike) -> NDArray[np.float64]:
    """Transition counts between consecutive samples of every profile (Alg. 1 lines 2-11).

    Parameters
    ----------
    profiles : ndarray, shape (n_trials, n_steps), or sequence of (n_i,) arrays
        Reward profiles, counted exactly as given.
    edges : array_like, shape (S + 1,)
        Bin edges.

    Returns
    -------
    ndarray, shape (S, S)
        ``C[i, j]`` = number of steps from state i to state j.
    """
    items = _as_profiles(profiles)
    n_states = np.asarray(edges).size - 1
    source = np.concatenate([bin_index(p[:-1], edges) for p in items])
    target = np.concatenate([bin_index(p[1:], edges) for p in items])
    flat = np.bincount(source * n_states + target, minlength=n_states * n_states)
    return flat.reshape(n_states, n_states).astype(float)


def normalise_counts(counts: ArrayLike) -> NDArray[np.float64]:
    """Row-normalise transition counts (Alg. 1 line 12); unvisited rows become a self-loop.

    Parameters
    ----------
    counts : array_like, shape (..., S, S)
        Non-negative counts (a stack of matrices is normalised matrix by matrix).

    Returns
    -------
    ndarray, shape (..., S, S)
        Row-stochastic matrices.
    """
    c = np.asarray(counts, dtype=float)
    totals = c.sum(axis=-1, keepdims=True)
    empty = totals == 0.0
    eye = np.eye(c.shape[-1], dtype=bool)
    out = np.divide(c, totals, out=np.zeros_like(c), where=~empty)
    return np.where(empty & eye, 1.0, out)


def transition_matrix(
    profiles: Profiles, n_states: int = 35, bounds: tuple[float, float] | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Reward transition probability matrix of a set of profiles (Algorithm 1).

    Parameters
    ----------
    profiles : ndarray, shape (n_trials, n_steps), or sequence of (n_i,) arrays
        Reward profiles, counted exactly as given (resample first with
        :func:`resample_profiles`). Transitions are counted within each trial only.
    n_states : int
        Number of states ``S``.
    bounds : (float, float), optional
        Reward range of the bins; default the range of the profiles.

    Returns
    -------
    T : ndarray, shape (S, S)
        Row-stochastic RTPM; unvisited rows are a self-loop.
    edges : ndarray, shape (S + 1,)
        Bin edges.

    Examples
    --------
    Two trials of four steps in two states (below and above 0.5): from the low state the
    trials go up twice and stay once; from the high state they stay twice and drop once.

    >>> import numpy as np
    >>> from rewardlfd.markov import transition_matrix
    >>> profiles = np.array([[0.1, 0.2, 0.9, 0.9], [0.1, 0.9, 0.9, 0.2]])
    >>> T, edges = transition_matrix(profiles, n_states=2)
    >>> print(T.round(3))
    [[0.333 0.667]
     [0.333 0.667]]
    >>> print(edges)
    [0.1 0.5 0.9]
    """
    edges = bin_edges(profiles, n_states, bounds)
    return normalise_counts(transition_counts(profiles, edges)), edges


def state_occupancy(profiles: Profiles, edges: ArrayLike) -> NDArray[np.float64]:
    """Fraction of all samples in each state, shape (S,)."""
    items = _as_profiles(profiles)
    n_states = np.asarray(edges).size - 1
    idx = np.concatenate([bin_index(p, edges) for p in items])
    return np.bincount(idx, minlength=n_states) / idx.size


def _check_stochastic(T: ArrayLike) -> NDArray[np.float64]:
    m = np.asarray(T, dtype=float)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise ValueError(f"T must be a square matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)) or np.any(m < 0) or not np.allclose(m.sum(axis=1), 1.0):
        raise ValueError("T must be row-stochastic: finite, non-negative, rows summing to 1")
    return m


def predict_distribution(p0: ArrayLike, T: ArrayLike, n: int) -> NDArray[np.float64]:
    """Distribution ``n`` steps ahead, ``P(k + n) = P(k) Tⁿ`` (5), (6), (8).

    Parameters
    ----------
    p0 : array_like, shape (S,) or (m, S)
        Distribution(s) at step k; each sums to 1.
    T : array_like, shape (S, S)
        RTPM.
    n : int
        Number of steps, ``n >= 0``.

    Returns
    -------
    ndarray, shape of ``p0``
        Distribution(s) at step ``k + n``.
    """
    m = _check_stochastic(T)
    p = np.asarray(p0, dtype=float)
    if p.shape[-1] != m.shape[0]:
        raise ValueError(f"p0 has {p.shape[-1]} states, T has {m.shape[0]}")
    if not np.allclose(p.sum(axis=-1), 1.0) or np.any(p < 0):
        raise ValueError("p0 must be a probability distribution (non-negative, summing to 1)")
    if int(n) != n or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n}")
    result: NDArray[np.float64] = p @ np.linalg.matrix_power(m, int(n))
    return result


def expected_reward(p: ArrayLike, edges: ArrayLike) -> NDArray[np.float64]:
    """Return the expected reward over the bin centres, ``E[P]`` of (9).

    Parameters
    ----------
    p : array_like, shape (..., S)
        Distribution(s) over the states.
    edges : array_like, shape (S + 1,)
        Bin edges.

    Returns
    -------
    ndarray, shape (...)
        Expected reward.
    """
    result: NDArray[np.float64] = np.asarray(p, dtype=float) @ bin_centres(edges)
    return result


def one_step_prediction(r: ArrayLike, T: ArrayLike, edges: ArrayLike) -> NDArray[np.float64]:
    """Predicted reward at k + 1 from the actual state at k (eq. 9 with n = 1, used by eq. 10).

    Parameters
    ----------
    r : array_like, shape (n,)
        A reward profile (e.g. the robot's), sampled at the RTPM's step.
    T : array_like, shape (S, S)
        RTPM.
    edges : array_like, shape (S + 1,)
        Bin edges of ``T``.

    Returns
    -------
    ndarray, shape (n - 1,)
        ``r̂[k] = Σ_j T[s(r[k]), j] c_j`` = prediction of ``r[k + 1]``, ``k = 0 .. n - 2``.
    """
    r_a = np.asarray(r, dtype=float)
    if r_a.ndim != 1 or r_a.size < 2:
        raise ValueError(f"r must be a 1-D profile of at least 2 samples, got shape {r_a.shape}")
    m = np.asarray(T, dtype=float)
    expected_next = m @ bin_centres(edges)  # (S,)
    result: NDArray[np.float64] = expected_next[bin_index(r_a[:-1], edges)]
    return result


def open_loop_prediction(
    r0: float, T: ArrayLike, edges: ArrayLike, n_steps: int
) -> NDArray[np.float64]:
    """Predicted rewards after ``r0`` without feedback: ``E[P(0) Tᵏ]``, ``k = 1 .. n_steps``.

    ``P(0)`` is the one-hot distribution of the bin of ``r0``. With ``n_steps = len(r) - 1`` the
    result predicts ``r[1:]`` from ``r[0]``, like :func:`one_step_prediction` does step by step.

    Parameters
    ----------
    r0 : float
        Initial reward.
    T : array_like, shape (S, S)
        RTPM.
    edges : array_like, shape (S + 1,)
        Bin edges.
    n_steps : int
        Number of predicted steps, at least 1.

    Returns
    -------
    ndarray, shape (n_steps,)
        Expected reward 1, 2, ..., n_steps steps after ``r0``.
    """
    m = _check_stochastic(T)
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps must be a positive integer, got {n_steps}")
    centres = bin_centres(edges)
    p = np.zeros(m.shape[0])
    p[int(bin_index(r0, edges))] = 1.0
    out = np.empty(int(n_steps))
    for k in range(int(n_steps)):
        p = p @ m
        out[k] = p @ centres
    return out


def expected_rewards_ahead(T: ArrayLike, edges: ArrayLike, n: int) -> NDArray[np.float64]:
    """Tabulate the expected reward 1 .. n steps after each state, ``E[e_s T^(j+1)]`` (8)-(9).

    Parameters
    ----------
    T : array_like, shape (S, S)
        RTPM.
    edges : array_like, shape (S + 1,)
        Bin edges of ``T``.
    n : int
        Steps ahead, at least 1.

    Returns
    -------
    ndarray, shape (n, S)
        ``ahead[j] = T^(j+1) c`` with ``c`` the bin centres.
    """
    m = _check_stochastic(T)
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n}")
    ahead = np.empty((int(n), m.shape[0]))
    v = bin_centres(edges)
    for j in range(int(n)):
        v = m @ v
        ahead[j] = v
    return ahead


def horizon_prediction(
    r: ArrayLike, T: ArrayLike, edges: ArrayLike, horizon: int | None
) -> NDArray[np.float64]:
    """Prediction of ``r[1:]`` re-anchored at the actual state every ``horizon`` steps (4)-(9).

    The paper's prediction ``P(k + n) = P(k) Tⁿ`` (8)-(9) with a horizon ``n`` that it never
    gives a value for. Here the distribution is re-anchored at the bin of the actual reward at
    the anchors ``a = 0, n, 2n, ...``, and between anchors it is propagated open loop:
    ``r̂[k] = E[onehot(s(r[a])) T^(k + 1 - a)]`` for ``a ≤ k < a + n``, the prediction of
    ``r[k + 1]``. ``horizon = 1`` is :func:`one_step_prediction`; ``horizon = None`` (or any
    ``n ≥ len(r) - 1``) is :func:`open_loop_prediction` from ``r[0]``.

    Parameters
    ----------
    r : array_like, shape (N,)
        A reward profile, sampled at the RTPM's step.
    T : array_like, shape (S, S)
        RTPM.
    edges : array_like, shape (S + 1,)
        Bin edges of ``T``.
    horizon : int or None
        Steps between re-anchorings, at least 1; None: never re-anchor (open loop).

    Returns
    -------
    ndarray, shape (N - 1,)
        ``r̂[k]``, the prediction of ``r[k + 1]``, ``k = 0 .. N - 2``.
    """
    r_a = np.asarray(r, dtype=float)
    if r_a.ndim != 1 or r_a.size < 2:
        raise ValueError(f"r must be a 1-D profile of at least 2 samples, got shape {r_a.shape}")
    m = _check_stochastic(T)
    n_pred = r_a.size - 1
    if horizon is None:
        n = n_pred
    elif int(horizon) != horizon or horizon < 1:
        raise ValueError(f"horizon must be a positive integer or None, got {horizon}")
    else:
        n = min(int(horizon), n_pred)
    ahead = expected_rewards_ahead(m, edges, n)
    k = np.arange(n_pred)
    anchor = (k // n) * n
    states = bin_index(r_a[anchor], edges)
    result: NDArray[np.float64] = ahead[k - anchor, states]
    return result


def rtpm_error(T1: ArrayLike, T2: ArrayLike) -> float:
    """Root mean square difference of two RTPMs over all cells (35).

    Parameters
    ----------
    T1, T2 : array_like, shape (S, S)
        RTPMs with the same states.

    Returns
    -------
    float
        ``e = sqrt(mean((T1 - T2)²))``.
    """
    a = np.asarray(T1, dtype=float)
    b = np.asarray(T2, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"RTPMs of different shapes: {a.shape} and {b.shape}")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def probability_error(e: float, n_states: int) -> float:
    """Average probability error of a cell (36), ``Pe = e · P(s = s_i) = e / S`` (a fraction).

    The paper prints ``Pe`` in percent (0.1128 % for e = 0.0395, S = 35).
    """
    if n_states < 1:
        raise ValueError(f"n_states must be positive, got {n_states}")
    return float(e) / int(n_states)


@dataclass(frozen=True)
class PermutationResult:
    """Outcome of :func:`permutation_test_result`.

    Attributes
    ----------
    statistic : float
        Observed ``e`` (35) between the two groups' RTPMs.
    p_value : float
        ``(1 + #{e_perm >= e_obs}) / (1 + n_permutations)``.
    null : ndarray, shape (n_permutations,)
        ``e`` of every relabelling.
    edges : ndarray, shape (S + 1,)
        Common bin edges (from the pooled profiles unless bounds were given).
    """

    statistic: float
    p_value: float
    null: NDArray[np.float64]
    edges: NDArray[np.float64]

    @property
    def n_permutations(self) -> int:
        """Number of relabellings."""
        return int(self.null.size)


def _per_trial_counts(
    items: list[NDArray[np.float64]], edges: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Flattened transition counts of each trial, shape (n_trials, S²)."""
    n_states = edges.size - 1
    trial = np.concatenate([np.full(p.size - 1, i) for i, p in enumerate(items)])
    source = np.concatenate([bin_index(p[:-1], edges) for p in items])
    target = np.concatenate([bin_index(p[1:], edges) for p in items])
    cells = n_states * n_states
    flat = np.bincount(trial * cells + source * n_states + target, minlength=len(items) * cells)
    return flat.reshape(len(items), cells).astype(float)


def _rms_between(
    counts_a: NDArray[np.float64], counts_b: NDArray[np.float64], n_states: int
) -> NDArray[np.float64]:
    shape = (*counts_a.shape[:-1], n_states, n_states)
    ta = normalise_counts(counts_a.reshape(shape))
    tb = normalise_counts(counts_b.reshape(shape))
    result: NDArray[np.float64] = np.sqrt(np.mean((ta - tb) ** 2, axis=(-2, -1)))
    return result


def permutation_test_result(
    profiles_a: Profiles,
    profiles_b: Profiles,
    n_states: int = 35,
    bounds: tuple[float, float] | None = None,
    n_permutations: int = 1000,
    rng: np.random.Generator | None = None,
    chunk: int = 250,
) -> PermutationResult:
    """Permutation test over trials of "the two sets of profiles have the same RTPM".

    The statistic is ``e`` (35) between the RTPMs of the two groups, both binned with the same
    edges (from the pooled profiles unless ``bounds`` are given). Under the null hypothesis the
    trials are exchangeable between the groups, so the trial labels are permuted (group sizes
    kept) and ``e`` recomputed. (When trials come in clusters — participants — that differ among
    themselves, trials are not exchangeable; see :func:`cluster_permutation_test_result`.)
    Per-trial count matrices are computed once; the counts of a
    relabelled group are then a matrix product, so 1000 permutations of 160 trials cost well
    under a second.

    Parameters
    ----------
    profiles_a, profiles_b : ndarray, shape (n_a, n_steps) / (n_b, n_steps), or sequences
        The two groups' profiles (already resampled).
    n_states : int
        Number of states.
    bounds : (float, float), optional
        Reward range of the bins.
    n_permutations : int
        Number of random relabellings, at least 1.
    rng : numpy.random.Generator, optional
        Source of the relabellings; default a generator seeded with 0, so that a result is
        repeatable.
    chunk : int
        Relabellings evaluated per vectorised batch (memory ~ chunk · S² · 8 bytes · 3).

    Returns
    -------
    PermutationResult
        Observed statistic, p-value ``(1 + #{e_perm >= e_obs}) / (1 + n_permutations)``, the null
        sample and the edges.
    """
    if int(n_permutations) != n_permutations or n_permutations < 1:
        raise ValueError(f"n_permutations must be a positive integer, got {n_permutations}")
    gen = np.random.default_rng(0) if rng is None else rng
    items_a = _as_profiles(profiles_a, "profiles_a")
    items_b = _as_profiles(profiles_b, "profiles_b")
    items = items_a + items_b
    edges = bin_edges(items, n_states, bounds)
    n_states = edges.size - 1
    counts = _per_trial_counts(items, edges)
    total = counts.sum(axis=0)
    n_a = len(items_a)
    labels = np.zeros(len(items), dtype=bool)
    labels[:n_a] = True
    observed = float(
        _rms_between(counts[labels].sum(axis=0), counts[~labels].sum(axis=0), n_states)
    )
    null = np.empty(int(n_permutations))
    done = 0
    while done < n_permutations:
        m = min(int(chunk), int(n_permutations) - done)
        perm = gen.permuted(np.tile(labels, (m, 1)), axis=1)
        counts_a = perm.astype(float) @ counts
        null[done : done + m] = _rms_between(counts_a, total - counts_a, n_states)
        done += m
    # Relabellings equivalent to the observed split reproduce e_obs only up to rounding (other
    # summation order); the relative tolerance counts them as ">=".
    exceed = int(np.count_nonzero(null >= observed * (1.0 - 1e-12)))
    p_value = (1.0 + exceed) / (1.0 + int(n_permutations))
    return PermutationResult(statistic=observed, p_value=p_value, null=null, edges=edges)


def permutation_test(
    profiles_a: Profiles,
    profiles_b: Profiles,
    n_states: int = 35,
    bounds: tuple[float, float] | None = None,
    n_permutations: int = 1000,
    rng: np.random.Generator | None = None,
) -> float:
    """P-value of the permutation test of :func:`permutation_test_result`.

    Parameters
    ----------
    profiles_a, profiles_b : ndarray or sequence of arrays
        The two groups' profiles.
    n_states : int
        Number of states.
    bounds : (float, float), optional
        Reward range of the bins.
    n_permutations : int
        Number of relabellings.
    rng : numpy.random.Generator, optional
        Source of the relabellings (default seeded with 0).

    Returns
    -------
    float
        p-value in ``(0, 1]``.
    """
    return permutation_test_result(
        profiles_a, profiles_b, n_states, bounds, n_permutations, rng
    ).p_value


def cluster_permutation_test_result(
    profiles_a: Profiles,
    clusters_a: ArrayLike,
    profiles_b: Profiles,
    clusters_b: ArrayLike,
    n_states: int = 35,
    bounds: tuple[float, float] | None = None,
    max_exact: int = 20_000,
    n_random: int = 1000,
    rng: np.random.Generator | None = None,
) -> PermutationResult:
    """Permutation test of "same RTPM" that relabels whole clusters (e.g. participants).

    Trials of one participant are not exchangeable with each other's labels when participants
    differ among themselves: relabelling single trials then rejects for any split of the
    participants. This test keeps each cluster's trials together and relabels clusters (group
    sizes in clusters kept). When there are at most ``max_exact`` splits they are all enumerated
    (the observed one included) and ``p = #{e_split >= e_obs} / n_splits`` is exact — with 8
    participants split 4 / 4 there are 70 splits, so ``p >= 2/70`` (each split and its mirror
    give the same ``e``). Otherwise ``n_random`` random splits give
    ``p = (1 + #{e_perm >= e_obs}) / (1 + n_random)``.

    Parameters
    ----------
    profiles_a, profiles_b : ndarray, shape (n_a, n_steps) / (n_b, n_steps), or sequences
        The two groups' profiles.
    clusters_a, clusters_b : array_like of int, shape (n_a,) / (n_b,)
        Cluster (participant) of each profile; no cluster may appear in both groups.
    n_states : int
        Number of states.
    bounds : (float, float), optional
        Reward range of the bins; default the range of the pooled profiles.
    max_exact : int
        Largest number of splits enumerated exactly.
    n_random : int
        Random splits when there are more than ``max_exact``.
    rng : numpy.random.Generator, optional
        Source of the random splits (default seeded with 0).

    Returns
    -------
    PermutationResult
        Observed ``e``, p-value, ``e`` of every split evaluated, and the edges.
    """
    from itertools import combinations
    from math import comb

    items_a = _as_profiles(profiles_a, "profiles_a")
    items_b = _as_profiles(profiles_b, "profiles_b")
    ca = np.asarray(clusters_a)
    cb = np.asarray(clusters_b)
    if ca.shape != (len(items_a),) or cb.shape != (len(items_b),):
        raise ValueError("clusters_a/clusters_b must give one cluster per profile")
    if set(ca.tolist()) & set(cb.tolist()):
        raise ValueError("a cluster appears in both groups")
    items = items_a + items_b
    edges = bin_edges(items, n_states, bounds)
    n_states = edges.size - 1
    ids, inverse = np.unique(np.concatenate([ca, cb]), return_inverse=True)
    per_trial = _per_trial_counts(items, edges)
    per_cluster = np.zeros((ids.size, per_trial.shape[1]))
    np.add.at(per_cluster, inverse, per_trial)
    total = per_cluster.sum(axis=0)
    in_a = np.isin(ids, ca)
    k = int(in_a.sum())
    observed = float(
        _rms_between(per_cluster[in_a].sum(axis=0), total - per_cluster[in_a].sum(axis=0), n_states)
    )
    n_splits = comb(ids.size, k)
    if n_splits <= max_exact:
        splits = np.zeros((n_splits, ids.size))
        for row, chosen in enumerate(combinations(range(ids.size), k)):
            splits[row, list(chosen)] = 1.0
        counts_a = splits @ per_cluster
        null = _rms_between(counts_a, total - counts_a, n_states)
        exceed = int(np.count_nonzero(null >= observed * (1.0 - 1e-12)))
        p_value = exceed / n_splits
    else:
        gen = np.random.default_rng(0) if rng is None else rng
        splits = gen.permuted(np.tile(in_a, (int(n_random), 1)), axis=1).astype(float)
        counts_a = splits @ per_cluster
        null = _rms_between(counts_a, total - counts_a, n_states)
        exceed = int(np.count_nonzero(null >= observed * (1.0 - 1e-12)))
        p_value = (1.0 + exceed) / (1.0 + int(n_random))
    return PermutationResult(statistic=observed, p_value=p_value, null=null, edges=edges)


def stationary_distribution(
    T: ArrayLike, p0: ArrayLike | None = None, tol: float = 1e-12
) -> NDArray[np.float64]:
    """Stationary distribution ``π = π T`` of an RTPM.

    With self-loop rows the chain can have several closed classes and hence several stationary
    distributions; this returns the limit reached from ``p0`` (uniform by default), computed on
    the lazy chain ``(I + T) / 2`` (same stationary distributions, aperiodic) by repeated
    squaring. It is the unique stationary distribution when there is one.

    Parameters
    ----------
    T : array_like, shape (S, S)
        RTPM.
    p0 : array_like, shape (S,), optional
        Initial distribution; default uniform.
    tol : float
        Convergence tolerance on the matrix power (max abs change).

    Returns
    -------
    ndarray, shape (S,)
        Non-negative, sums to 1.
    """
    m = _check_stochastic(T)
    n = m.shape[0]
    p = np.full(n, 1.0 / n) if p0 is None else np.asarray(p0, dtype=float)
    power = 0.5 * (np.eye(n) + m)
    for _ in range(64):  # 2^64 steps: far beyond any mixing time of a finite chain in doubles
        squared = power @ power
        if np.max(np.abs(squared - power)) < tol:
            power = squared
            break
        power = squared
    pi = p @ power
    pi = np.clip(pi, 0.0, None)
    result: NDArray[np.float64] = pi / pi.sum()
    return result


def smoothed_transition_matrix(
    counts: ArrayLike, prior_counts: float, prior_width_bins: float
) -> NDArray[np.float64]:
    """Transition probabilities with a prior over neighbouring states, none of them zero.

    Every row of ``counts`` gets ``prior_counts`` pseudo-transitions spread over the states by
    a Gaussian of ``prior_width_bins`` states around the row's own state:
    ``T̃[s] = (C[s] + α K[s]) / (Σ C[s] + α)``, ``K[s, j] ∝ exp(-(j - s)² / (2 w²))``. A row
    counted from many transitions keeps its frequencies; a sparse or unvisited row leans on
    the prior, which says that the reward moves to a nearby state. Unlike the RTPM itself
    (:func:`normalise_counts`), no transition has probability zero, so the surprise
    ``-log T̃`` of any observed transition is finite.

    Parameters
    ----------
    counts : array_like, shape (S, S)
        Transition counts (:func:`transition_counts`).
    prior_counts : float
        ``α`` > 0, pseudo-transitions per row.
    prior_width_bins : float
        ``w`` > 0, width of the prior in states.

    Returns
    -------
    ndarray, shape (S, S)
        Row-stochastic, strictly positive.
    """
    c = np.asarray(counts, dtype=float)
    if c.ndim != 2 or c.shape[0] != c.shape[1] or np.any(c < 0):
        raise ValueError(f"counts must be a non-negative (S, S) array, got shape {c.shape}")
    if not prior_counts > 0 or not prior_width_bins > 0:
        raise ValueError(
            f"prior_counts and prior_width_bins must be positive, got {prior_counts}, "
            f"{prior_width_bins}"
        )
    i = np.arange(c.shape[0])
    kernel = np.exp(-0.5 * ((i[None, :] - i[:, None]) / prior_width_bins) ** 2)
    kernel /= kernel.sum(axis=1, keepdims=True)
    return (c + prior_counts * kernel) / (c.sum(axis=1, keepdims=True) + prior_counts)


def surprise_excess(T: ArrayLike) -> NDArray[np.float64]:
    """Surprise of each transition minus the expected surprise of its row.

    ``D[s, j] = -log T[s, j] - H(T[s])`` with ``H(T[s]) = -Σ_j T[s, j] log T[s, j]``, the
    entropy of the row (nats). Along a path drawn from ``T`` the excess has mean zero at
    every step, whatever the state: a path that is more predictable than the chain (it stays
    where the chain would move) sums to a negative excess, one that is more surprising (it
    jumps where the chain would not) to a positive one.

    Parameters
    ----------
    T : array_like, shape (S, S)
        Strictly positive row-stochastic matrix (:func:`smoothed_transition_matrix`).

    Returns
    -------
    ndarray, shape (S, S)
        ``D``.
    """
    m = _check_stochastic(T)
    if np.any(m <= 0.0):
        raise ValueError("surprise_excess needs strictly positive transition probabilities")
    log_m = np.log(m)
    return -log_m + np.sum(m * log_m, axis=1, keepdims=True)


def typicality(profiles: ArrayLike, excess: ArrayLike, edges: ArrayLike) -> NDArray[np.float64]:
    """Squared summed surprise excess of each profile, per step: 0 for a typical path.

    ``(Σ_{k=0}^{N-2} D[s(r_k), s(r_{k+1})])² / (N - 1)`` with ``D`` from
    :func:`surprise_excess`. For a path drawn from the chain the sum is a martingale with mean
    zero, so the value is about the chain's per-step variance of the surprise; a path that is
    far more predictable or far more surprising than the chain scores high.

    Parameters
    ----------
    profiles : array_like, shape (m, N) or (N,)
        Reward profiles at the chain's step.
    excess : array_like, shape (S, S)
        ``D``.
    edges : array_like, shape (S + 1,)
        Bin edges.

    Returns
    -------
    ndarray, shape (m,)
        One value per profile.
    """
    r = np.atleast_2d(np.asarray(profiles, dtype=float))
    d = np.asarray(excess, dtype=float)
    if r.shape[1] < 2:
        raise ValueError(f"profiles need at least 2 samples, got shape {r.shape}")
    s = bin_index(r, edges)
    total = d[s[:, :-1], s[:, 1:]].sum(axis=1)
    return np.asarray(total**2 / (r.shape[1] - 1), dtype=float)


def prediction_errors(
    profiles: ArrayLike, T: ArrayLike, edges: ArrayLike, horizon: int | None
) -> NDArray[np.float64]:
    """Return the paper's imitation fitness (10) of each profile, ``Σ_k (r̂(k+1) - r(k+1))²``.

    ``r̂`` is :func:`horizon_prediction` (re-anchored every ``horizon`` steps; None: open
    loop), computed for all profiles at once.

    Parameters
    ----------
    profiles : array_like, shape (m, N) or (N,)
        Reward profiles at the RTPM's step.
    T : array_like, shape (S, S)
        RTPM.
    edges : array_like, shape (S + 1,)
        Its bin edges.
    horizon : int or None
        Steps between re-anchorings; None: open loop.

    Returns
    -------
    ndarray, shape (m,)
        One fitness per profile.
    """
    r = np.atleast_2d(np.asarray(profiles, dtype=float))
    if r.ndim != 2 or r.shape[1] < 2:
        raise ValueError(f"profiles must be (m, N) with N >= 2, got shape {r.shape}")
    n_pred = r.shape[1] - 1
    if horizon is not None and (int(horizon) != horizon or horizon < 1):
        raise ValueError(f"horizon must be a positive integer or None, got {horizon}")
    n = n_pred if horizon is None else min(int(horizon), n_pred)
    ahead = expected_rewards_ahead(T, edges, n)
    k = np.arange(n_pred)
    anchor = (k // n) * n
    r_hat = ahead[(k - anchor)[None, :], bin_index(r[:, anchor], edges)]
    return np.asarray(np.sum((r_hat - r[:, 1:]) ** 2, axis=1), dtype=float)


def typicality_scale(
    profiles: ArrayLike,
    T: ArrayLike,
    edges: ArrayLike,
    horizon: int | None,
    excess: ArrayLike,
) -> float:
    """Ratio of the medians of (10) and of :func:`typicality` over the RTPM's own profiles.

    Scales the typicality term to the size of (10) at the same horizon, so that its weight is
    a plain number (the share of the typicality in the fitness of a median human trial).

    Parameters
    ----------
    profiles : array_like, shape (m, N)
        The profiles the RTPM was counted from.
    T, edges : array_like
        The RTPM and its edges.
    horizon : int or None
        Horizon of (10).
    excess : array_like, shape (S, S)
        :func:`surprise_excess` of the smoothed RTPM.

    Returns
    -------
    float
        ``median((10)) / median(typicality)``.
    """
    paper = float(np.median(prediction_errors(profiles, T, edges, horizon)))
    typ = float(np.median(typicality(profiles, excess, edges)))
    if not typ > 0.0:
        raise ValueError("the RTPM's own profiles have zero typicality: the scale is undefined")
    return paper / typ
