"""The HOAP-3 humanoid: its joint-log format and the identification of its 3-link chain.

Notation
--------
===========  ======================================================================
name         meaning (units)
===========  ======================================================================
``q``        chain angles (ankle, knee, hip) from the right leg, shape (n, 3), rad
``raw``      integer fields of the joint log, shape (n, 25), encoder counts
``zmp``      mean sagittal ZMP of both feet in the ankle frame, shape (n,), m
===========  ======================================================================

Reading and writing the log: :func:`read_log`, :func:`write_log` (:func:`log_from_angles` in
memory), :func:`read_zmp`.
Derivatives: :func:`savgol_derivatives`. Identification (Sec. 5.1.2, Table 1):
:func:`identify_hoap3` on files, :func:`identify` on arrays. The robot chain of a run
(identified, or Table 1): :func:`find_recordings`, :func:`robot_chain`.
"""

from rewardlfd.hoap3._derivatives import DEFAULT_POLYORDER, DEFAULT_WINDOW, savgol_derivatives
from rewardlfd.hoap3._determinacy import ParameterDeterminacy
from rewardlfd.hoap3._dynamics import (
    PARAMETER_NAMES,
    SEARCH_NAMES,
    effective_lengths,
    mass_scale_deviation,
    population_dynamics,
)
from rewardlfd.hoap3._identify import (
    HOAP3_ZMP_LIMITS_M,
    MANUAL_MASS_RATIOS,
    PAPER_LUMPED_TORQUE_NM,
    ROBOT_MASS_KG,
    TABLE1_TOTAL_MASS_KG,
    Identification,
    IdentifySettings,
    check_support,
    identify,
    identify_hoap3,
    liftoff_index,
    lumped_torque_limits,
    manual_mass_ratios,
    robot_mass_kg,
)
from rewardlfd.hoap3._log import (
    COUNTS_PER_DEGREE,
    LOG_PERIOD_S,
    MOTION_S,
    SEATED_Q,
    STANDING_Q,
    HoapLog,
    angles_from_counts,
    counts_from_angles,
    log_from_angles,
    read_log,
    read_zmp,
    write_log,
)
from rewardlfd.hoap3._robot import Recordings, RobotChain, find_recordings, robot_chain

__all__ = [
    "COUNTS_PER_DEGREE",
    "DEFAULT_POLYORDER",
    "DEFAULT_WINDOW",
    "HOAP3_ZMP_LIMITS_M",
    "LOG_PERIOD_S",
    "MANUAL_MASS_RATIOS",
    "MOTION_S",
    "PAPER_LUMPED_TORQUE_NM",
    "PARAMETER_NAMES",
    "ROBOT_MASS_KG",
    "SEARCH_NAMES",
    "SEATED_Q",
    "STANDING_Q",
    "TABLE1_TOTAL_MASS_KG",
    "HoapLog",
    "Identification",
    "IdentifySettings",
    "ParameterDeterminacy",
    "Recordings",
    "RobotChain",
    "angles_from_counts",
    "check_support",
    "counts_from_angles",
    "effective_lengths",
    "find_recordings",
    "identify",
    "identify_hoap3",
    "liftoff_index",
    "log_from_angles",
    "lumped_torque_limits",
    "manual_mass_ratios",
    "mass_scale_deviation",
    "population_dynamics",
    "read_log",
    "read_zmp",
    "robot_chain",
    "robot_mass_kg",
    "savgol_derivatives",
    "write_log",
]
