"""Constants of the project in one home: the paper's reference values and derived numbers.

A value the paper reports is compared against here, never returned as a result. A number that
is derived from others (a total mass, a bound) is computed from them, not typed in again.
"""

from __future__ import annotations

__all__: list[str] = []

# ---------------------------------------------------------------- the paper's reported values
# For comparison only: printed beside this run's numbers in summaries and the report.

__all__ += [
    "PAPER_GROUP_E",
    "PAPER_GROUP_PE_PERCENT",
    "PAPER_HUMAN_ROBOT_E",
    "PAPER_HUMAN_ROBOT_PE_PERCENT",
]

PAPER_GROUP_E = 0.0264
"""The paper reports e (35) = 0.0264 between the two groups of Appendix A."""
PAPER_GROUP_PE_PERCENT = 0.0694
"""The paper reports Pe (36) = 0.0694 % for the groups of Appendix A (not its e / 35)."""
PAPER_HUMAN_ROBOT_E = 0.0395
"""The paper reports e (35) = 0.0395 between the human and the robot RTPM (Sec. 6.4)."""
PAPER_HUMAN_ROBOT_PE_PERCENT = 0.1128
"""The paper reports Pe (36) = 0.1128 % between the human and the robot RTPM (Sec. 6.4)."""

# ---------------------------------------------------------------- the engine (simulation, penalty)
# Shared by the compiled kernel (rewardlfd.optimise._fast) and the numpy reference
# (rewardlfd.optimise._simulate), so that the two cannot drift apart.

__all__ += [
    "DIVERGED_VIOLATION",
    "GAUSSIAN_WIDTH",
    "NO_SUPPORT_VIOLATION",
    "PENALTY_OFFSET",
    "SMALL_ANGLE_RAD",
]

SMALL_ANGLE_RAD = 0.05
"""Largest turn of a link in one simulation step (rad) before the motion counts as diverged.

Below it the kernel's rotation of the links' sines and cosines by a short Taylor series is exact
to rounding; a faster link means the PD loop has gone unstable."""

DIVERGED_VIOLATION = 1.0e3
"""Violation of a diverged simulation (added to the limit violation of (11), (13), (15))."""

NO_SUPPORT_VIOLATION = 1.0e3
"""Cap of one sample's ZMP violation, and the violation of a sample after lift-off whose
vertical ground force is not positive (the ZMP (16) does not exist there)."""

PENALTY_OFFSET = 1.0
"""An infeasible candidate's fitness is ``bound + PENALTY_OFFSET + violation``, with ``bound``
an upper bound of the objective over feasible candidates, so that every feasible candidate beats
every infeasible one (:func:`rewardlfd.optimise.penalised_fitness`)."""

GAUSSIAN_WIDTH = 36.0
"""The constant of the Gaussian-like reward (30): ``exp(-36 (x - med)² / (2 (hi - lo)²))``."""
