"""The result types the run's stage cache may rebuild (its allow-list, :data:`ALLOWED`).

The cache (:mod:`rewardlfd.util.cache`) rebuilds only classes of this mapping, through their
constructors: a cache file naming anything else is refused, so it can never run code.
"""

from __future__ import annotations

from types import MappingProxyType

from rewardlfd import hoap3, human, markov, mocap, model, optimise, reward
from rewardlfd.util.cache import Allowed, class_key

__all__ = ["ALLOWED", "RESULT_CLASSES"]

RESULT_CLASSES: tuple[type, ...] = (
    mocap.DemoSet,
    mocap.Trial,
    mocap.Excluded,
    mocap.Participant,
    mocap.Kinematics,
    mocap.MotionEvents,
    mocap.DemoSettings,
    mocap.GroundReaction,
    human.BehaviourResult,
    human.HumanSignals,
    human.RtpmModel,
    human.GroupComparison,
    human.SensitivityRow,
    human.RtpmSettings,
    human.CopRow,
    human.CopErrors,
    human.HumanSettings,
    markov.PermutationResult,
    reward.RewardSpec,
    hoap3.Identification,
    hoap3.ParameterDeterminacy,
    hoap3.IdentifySettings,
    model.Chain,
    model.RobotLimits,
    optimise.MotionResult,
    optimise.ChainSimulation,
    optimise.Margins,
    optimise.Evaluation,
    optimise.StudyResult,
    optimise.HumanTemplate,
    optimise.EngineSettings,
)
"""The result dataclasses and settings models of the cached stages (ingest, RTPM,
identification, imitation, innovation, study) and of what they contain."""

ALLOWED: Allowed = MappingProxyType({class_key(cls): cls for cls in RESULT_CLASSES})
"""``"module:qualname"`` → class, for :func:`rewardlfd.util.cache.cached`."""
