"""Human demonstrations: C3D ingest, processing, and the generated default dataset (SPEC §3).

Notation
--------
===============  ====================================================================
name             meaning (units)
===============  ====================================================================
``q``            relative joint angles (ankle, knee, hip), shape (n, 3), rad
``qd``, ``qdd``  their time derivatives, rad/s, rad/s²
``t``            time from movement onset, shape (n,), s
``foot_m``       ``(heel_x, toe_x)`` support in the ankle frame, m
``seat_off``     index of lift-off from the chair (the pelvis starts rising)
===============  ====================================================================

Folders of demonstrations hold ``P<id>_T<trial>.c3d`` files and ``participants.csv``
(``id,weight_kg,height_m``). :func:`generate_dataset` and :func:`default_dataset` make the
embedded default dataset, which is GENERATED, not recorded.
"""

from rewardlfd.demos._c3d import UNIT_SCALES, C3DMarkers, read_c3d, write_c3d
from rewardlfd.demos._dataset import (
    CACHE_ENV,
    DemoSet,
    Excluded,
    Trial,
    default_cache_dir,
    default_dataset,
    input_files,
    load_demonstrations,
    recording_angles,
    scan_demonstrations,
    time_normalise,
)
from rewardlfd.demos._generate import (
    GENERATED_MARKER_FILE,
    GENERATOR_VERSION,
    N_TRIALS,
    PUBLISHED_PEAK_MOMENTS_PER_LEG,
    TABLE2_PARTICIPANTS,
    GeneratedBody,
    StandUpParams,
    generate_dataset,
    markers_from_angles,
    peak_torques_per_leg_kg,
    stand_up_angles,
)
from rewardlfd.demos._labels import ANATOMY, MARKER_ROLES, REQUIRED_ROLES, default_label_map
from rewardlfd.demos._participants import (
    Participant,
    parse_trial_name,
    read_participants,
    trial_file_name,
    write_participants,
)
from rewardlfd.demos._process import (
    Kinematics,
    MotionEvents,
    angles_from_points,
    sagittal_kinematics,
    segment_motion,
)
from rewardlfd.demos._settings import DemoSettings

__all__ = [
    "ANATOMY",
    "CACHE_ENV",
    "GENERATED_MARKER_FILE",
    "GENERATOR_VERSION",
    "MARKER_ROLES",
    "N_TRIALS",
    "PUBLISHED_PEAK_MOMENTS_PER_LEG",
    "REQUIRED_ROLES",
    "TABLE2_PARTICIPANTS",
    "UNIT_SCALES",
    "C3DMarkers",
    "DemoSet",
    "DemoSettings",
    "Excluded",
    "GeneratedBody",
    "Kinematics",
    "MotionEvents",
    "Participant",
    "StandUpParams",
    "Trial",
    "angles_from_points",
    "default_cache_dir",
    "default_dataset",
    "default_label_map",
    "generate_dataset",
    "input_files",
    "load_demonstrations",
    "markers_from_angles",
    "parse_trial_name",
    "peak_torques_per_leg_kg",
    "read_c3d",
    "read_participants",
    "recording_angles",
    "sagittal_kinematics",
    "scan_demonstrations",
    "segment_motion",
    "stand_up_angles",
    "time_normalise",
    "trial_file_name",
    "write_c3d",
    "write_participants",
]
