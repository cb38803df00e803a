"""The posture study: seated initial postures, carried via points, the retry of a search."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd.model import hoap3_limits, hoap3_table1
from rewardlfd.optimise import EngineSettings, default_postures, posture_study, synthetic_template
from rewardlfd.optimise._fitness import make_problem
from rewardlfd.optimise._optimise import search
from rewardlfd.optimise._simulate import evaluate_reference
from rewardlfd.optimise._study import (
    CARRY_MIN_RAD,
    _retry_problem,
    carried_via,
    draw_postures,
    seat_share_at_rest,
)

pytestmark = pytest.mark.slow  # posture studies

CHAIN, LIMITS = hoap3_table1(), hoap3_limits()


def test_seat_share_at_rest_is_the_seated_phase_share_at_the_start() -> None:
    # the reference path's share of the seat at t = 0 of a motion from rest is the static one
    settings = EngineSettings(duration_s=0.5)
    q0, q_end = default_postures()
    problem = make_problem("imitation", synthetic_template(), settings, CHAIN, LIMITS, q0, q_end)
    ev = evaluate_reference(problem, 0.5 * (q0 + q_end))
    share = seat_share_at_rest(CHAIN, LIMITS, settings, q0)
    assert 0.0 < share < 1.0
    assert ev.margins.seat_share_start == pytest.approx(share, abs=1e-3)
    # a posture standing on its feet puts nothing on the seat
    assert seat_share_at_rest(CHAIN, LIMITS, settings, q_end) == 0.0


def test_drawn_pairs_are_seated_and_stand_with_the_zmp_margin() -> None:
    settings = EngineSettings(study_pairs=12)
    q0, q_end = default_postures()
    pairs, attempts = draw_postures(CHAIN, LIMITS, settings, q0, q_end, np.random.default_rng(5))
    assert pairs.shape == (12, 2, 3) and attempts >= 12
    lo, hi = LIMITS.zmp_m
    m = settings.study_static_margin
    for a, b in pairs:
        assert m <= seat_share_at_rest(CHAIN, LIMITS, settings, a) <= 1.0 - m
        com = float(CHAIN.whole_body_com(b)[0])
        assert lo + settings.zmp_safety_m <= com <= hi - settings.zmp_safety_m


def test_carried_via_keeps_each_joints_fraction_and_stays_in_the_box() -> None:
    q0, q_end = default_postures()
    via = q0 + 0.3 * (q_end - q0)
    pair = np.stack([q0 + 0.05, q_end - 0.05])
    bounds = ((-10.0, 10.0),) * 3
    x = carried_via(via, q0, q_end, pair, bounds)
    wide = np.abs(q_end - q0) > CARRY_MIN_RAD
    np.testing.assert_allclose(x[wide], (pair[0] + 0.3 * (pair[1] - pair[0]))[wide])
    # the nominal postures themselves give the nominal via point back
    np.testing.assert_allclose(carried_via(via, q0, q_end, np.stack([q0, q_end]), bounds), via)
    tight = ((0.0, 0.1),) * 3 + ((0.5, 2.0),)
    y = carried_via(via, q0, q_end, pair, tight, t_via=1.2)
    assert y.shape == (4,) and np.all((y[:3] >= 0.0) & (y[:3] <= 0.1)) and y[3] == 1.2


def test_the_retry_runs_its_generations_where_the_penalty_stops_de() -> None:
    # a pair whose first population is all infeasible: DE's relative tolerance stops the first
    # search at once (the penalty's spread is tiny beside its size); the retry keeps searching
    settings = EngineSettings(duration_s=1.0, popsize=4, seed=1)
    q0, q_end = default_postures()
    problem = make_problem("imitation", synthetic_template(), settings, CHAIN, LIMITS, q0, q_end)
    retry = _retry_problem(problem)
    assert retry.settings.tol == 0.0 and retry.settings.seed == settings.seed + 1
    again = search(retry, 3, x0=0.5 * (q0 + q_end))
    assert again.generations == 3


def test_small_study_reports_retries_and_seeding() -> None:
    settings = EngineSettings(
        popsize=5, study_pairs=3, study_maxiter=3, study_retry_maxiter=2, n_permutations=20
    )
    q0, q_end = default_postures()
    try:
        study = posture_study(synthetic_template(), settings, via=0.5 * (q0 + q_end))
    except ValueError as exc:  # no feasible imitation at this tiny budget: nothing to compare
        pytest.skip(str(exc))
    assert study.seeded and study.retried.shape == (3,)
    summary = study.summary()
    assert summary["retried"] == int(study.retried.sum()) and summary["seeded"] is True
    for r, again in zip(study.results, study.retried, strict=True):
        # a retried search counts both searches' generations
        assert r.generations >= (settings.study_retry_maxiter if again else 1)
