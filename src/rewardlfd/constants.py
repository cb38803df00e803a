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
