"""The human behaviour stage on a small synthetic DemoSet built from Chain + angle curves."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rewardlfd import behaviour
from rewardlfd.behaviour import RtpmSettings
from rewardlfd.demos import DemoSet, Participant, Trial
from rewardlfd.model import human_chain
from rewardlfd.reward import RewardSpec

RATE_HZ = 60.0  # low rate keeps the test fast; the stage does not depend on it
BODIES = {
    1: (68.3, 1.79),
    2: (60.9, 1.68),
    3: (78.1, 1.82),
    4: (75.2, 1.75),
    5: (83.4, 1.84),
    6: (99.0, 1.88),
    7: (81.0, 1.85),
    8: (67.8, 1.71),
}


def _sit_to_stand(duration: float, flexion: float) -> tuple[np.ndarray, ...]:
    """Minimum-jerk seated → standing in absolute link angles plus a trunk-flexion bump."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / RATE_HZ)
    s = t / duration
    h, hd, hdd = (
        10 * s**3 - 15 * s**4 + 6 * s**5,
        (30 * s**2 - 60 * s**3 + 30 * s**4) / duration,
        (60 * s - 180 * s**2 + 120 * s**3) / duration**2,
    )
    seated = np.array([0.10, -1.57, 0.30])  # shank, thigh (backward), trunk, from vertical
    w = np.pi / duration
    bump, bumpd, bumpdd = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
    absolute = seated * (1 - h[:, None])
    absolute_d = -seated * hd[:, None]
    absolute_dd = -seated * hdd[:, None]
    absolute[:, 2] += flexion * bump
    absolute_d[:, 2] += flexion * bumpd
    absolute_dd[:, 2] += flexion * bumpdd

    def relative(a: np.ndarray) -> np.ndarray:
        return np.diff(a, axis=1, prepend=0.0)

    return t, relative(absolute), relative(absolute_d), relative(absolute_dd)


def _demo_set(n_trials: int = 4, seed: int = 0) -> DemoSet:
    rng = np.random.default_rng(seed)
    trials = []
    for pid, (weight, height) in BODIES.items():
        chain = human_chain(weight, (0.25 * height, 0.245 * height, 0.2 * height))
        for k in range(n_trials):
            duration = rng.uniform(1.5, 2.5)
            t, q, qd, qdd = _sit_to_stand(duration, rng.uniform(0.4, 0.7))
            foot = (-0.05 - rng.uniform(0, 0.01), 0.15 + rng.uniform(0, 0.02))
            trials.append(
                Trial(
                    file=f"P{pid:02d}_T{k + 1:02d}.c3d",
                    participant=pid,
                    rate_hz=RATE_HZ,
                    t=t,
                    q=q,
                    qd=qd,
                    qdd=qdd,
                    chain=chain,
                    foot_m=foot,
                    onset_s=1.0,
                    end_s=1.0 + duration,
                    seat_off=int(0.35 * t.size),
                    trial=k + 1,
                )
            )
    participants = {pid: Participant(pid, *body) for pid, body in BODIES.items()}
    return DemoSet(tuple(trials), (), participants, generated=True, source="synthetic test set")


FAST = RtpmSettings(
    n_permutations=60,
    sensitivity_permutations=20,
    sensitivity_states=(10, 35),
    sensitivity_steps=(50, 100),
)


def test_signals_limits_and_time_normalisation() -> None:
    demos = _demo_set()
    s = behaviour.human_signals(demos)
    lengths = [tr.q.shape[0] for tr in demos.trials]
    assert s.n_trials == len(demos.trials)
    assert s.zmp.shape == (s.n_trials, max(lengths)) and s.tau.shape == (*s.zmp.shape, 3)
    np.testing.assert_allclose(s.t[1] - s.t[0], 1 / RATE_HZ)
    # Final values held after each trial's end, lift-off mask from seat-off on.
    i = int(np.argmin(lengths))
    tr = demos.trials[i]
    zmp_i = tr.chain.zmp(tr.q, tr.qd, tr.qdd)
    np.testing.assert_allclose(s.zmp[i, : lengths[i]], zmp_i)
    assert np.all(s.zmp[i, lengths[i] :] == zmp_i[-1])
    assert not s.lifted[i, tr.seat_off - 1] and s.lifted[i, tr.seat_off :].all()
    # Torque limit: per participant, max |tau| per joint over all of its trials.
    mine = [t for t in demos.trials if t.participant == 3]
    peak = np.max([np.abs(t.chain.inverse_dynamics(t.q, t.qd, t.qdd)).max(axis=0) for t in mine], 0)
    np.testing.assert_allclose(s.participant_torque_limits()[3], peak)
    np.testing.assert_allclose(
        s.participant_zmp_limits()[3], np.mean([t.foot_m for t in mine], axis=0)
    )
    late = behaviour.human_signals(demos, torque_limits_from_seat_off=True)
    peak_late = np.max(
        [
            np.abs(t.chain.inverse_dynamics(t.q, t.qd, t.qdd)[t.seat_off :]).max(axis=0)
            for t in mine
        ],
        0,
    )
    np.testing.assert_allclose(late.participant_torque_limits()[3], peak_late)
    per_trial = behaviour.human_signals(demos, zmp_limits="trial")
    np.testing.assert_allclose(per_trial.zmp_limits, [t.foot_m for t in demos.trials])


def test_profiles_are_rewards_and_zmp_counts_after_seat_off_only() -> None:
    demos = _demo_set()
    s = behaviour.human_signals(demos)
    r = behaviour.reward_profiles(s, RewardSpec("polynomial", "constant"))
    assert np.all(np.isfinite(r)) and r.min() >= 0 and r.max() <= 1
    # Before seat-off the ZMP reward is 0, so r = r_tau / 2 <= 1/2.
    assert np.all(r[~s.lifted] <= 0.5)
    cubic = behaviour.reward_profiles(s, RewardSpec("polynomial", "cubic"))
    assert np.all(cubic <= r + 1e-12)  # w_zmp <= 1


def test_stage_end_to_end() -> None:
    result = behaviour.human_behaviour(_demo_set(), FAST)
    assert result.T.shape == (35, 35) and result.edges.shape == (36,)
    np.testing.assert_allclose(result.T.sum(axis=1), 1.0, atol=1e-12)
    assert result.profiles.shape == (32, 100)
    g = result.groups
    assert g is not None
    assert g.n_trials == (16, 16)
    assert g.e >= 0 and g.pe == pytest.approx(g.e / 35)
    assert 1 / 61 <= g.p_value <= 1
    assert g.n_participant_splits == 70 and 2 / 70 <= g.p_participants <= 1
    assert [(row.n_states, row.n_steps) for row in result.sensitivity] == [
        (10, 100),
        (35, 100),
        (35, 50),
    ]
    # Same seed, same result.
    again = behaviour.human_behaviour(_demo_set(), FAST)
    assert again.groups is not None and again.groups.p_value == g.p_value
    data = behaviour.summary(result)
    text = json.dumps(data, allow_nan=False)
    assert data["data"]["demonstrations"] == "generated"
    assert data["groups"]["paper_reports"]["e"] == behaviour.PAPER_GROUP_E
    assert "T" in data["rtpm"] and len(text) > 1000


def test_bad_trial_is_excluded_with_reason() -> None:
    demos = _demo_set(n_trials=2)
    bad_q = demos.trials[0].q.copy()
    bad_q[3, 1] = np.nan
    broken = replace(demos.trials[0], q=bad_q)
    late = replace(demos.trials[1], seat_off=10_000)
    demos = replace(demos, trials=(broken, late, *demos.trials[2:]))
    result = behaviour.human_behaviour(demos, FAST)
    reasons = {f: r for f, _, r in result.excluded}
    assert "non-finite" in reasons[broken.file] and "seat-off" in reasons[late.file]
    assert result.signals.n_trials == len(demos.trials) - 2


def test_missing_group_is_reported_not_fatal() -> None:
    demos = _demo_set(n_trials=2)
    only_small = replace(demos, trials=tuple(t for t in demos.trials if t.participant in (1, 2)))
    result = behaviour.human_behaviour(only_small, FAST)
    assert result.groups is None and "skipped" in result.notes[0]


def test_settings_are_frozen_and_validated() -> None:
    s = RtpmSettings()
    assert (s.n_states, s.n_steps, s.groups) == (35, 100, ((3, 5, 6, 7), (1, 2, 4, 8)))
    with pytest.raises(Exception, match="frozen"):
        s.n_states = 10  # type: ignore[misc]
    with pytest.raises(ValueError, match="disjoint"):
        RtpmSettings(groups=((1, 2), (2, 3)))
    with pytest.raises(ValueError, match="extra"):
        RtpmSettings(n_bins=3)  # type: ignore[call-arg]


def test_figures_and_cli(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from rewardlfd.cli import main

    demos = _demo_set(n_trials=2)

    def fake_from_folder(
        folder: Any, settings: RtpmSettings | None = None, demo_settings: Any = None
    ) -> Any:
        assert Path(folder) == tmp_path / "demos"
        return behaviour.human_behaviour(demos, settings)

    monkeypatch.setattr(behaviour, "human_behaviour_from_folder", fake_from_folder)
    out = tmp_path / "out"
    status = main(
        [
            "rtpm",
            str(tmp_path / "demos"),
            "--json",
            "--out",
            str(out),
            "--permutations",
            "20",
            "--n-steps",
            "60",
        ]
    )
    assert status == 0
    data = json.loads(capsys.readouterr().out)
    assert data["rtpm"]["n_steps"] == 60 and data["groups"]["n_permutations"] == 20
    for name in (
        "fig05_zmp_human",
        "fig06_torque_human",
        "fig07_reward_functions",
        "fig08_reward_human",
        "fig11_rtpm_human",
        "fig17_rtpm_groups",
    ):
        assert (out / f"{name}.png").stat().st_size > 0
        assert (out / f"{name}.svg").stat().st_size > 0
    assert json.loads((out / "rtpm_summary.json").read_text())["stage"] == "rtpm"
    assert (out / "rtpm.csv").read_text().startswith("p_to_state_01,")
    assert len(json.loads((out / "rtpm.json").read_text())["provenance"]["bin_edges_reward"]) == 36
    # Text mode prints the plain summary, saying the data is generated.
    assert main(["rtpm", str(tmp_path / "demos"), "--permutations", "20"]) == 0
    assert "GENERATED" in capsys.readouterr().out
    assert main(["rtpm", str(tmp_path / "demos"), "--n-states", "1"]) == 1
