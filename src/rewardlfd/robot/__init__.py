"""The full-body HOAP-3 in MuJoCo: model, replay of the recording, execution of plans.

Notation
--------
==============  =========================================================================
name            meaning (units)
==============  =========================================================================
``counts``      rows of a HOAP-3 joint log, shape (n, 25), encoder counts
``values``      the model's 20 hinge values, shape (n, 20), rad
``cop``         sagittal centre of pressure of a foot's sensors, ankle frame, shape (n,), m
``com``         whole-body centre of mass, world frame (x forward, z up), shape (n, 3), m
==============  =========================================================================
"""

from rewardlfd.robot._mass import LinkInertial, MassProperties, read_mass_properties
from rewardlfd.robot._model import RobotModel, RobotSettings, build_model
from rewardlfd.robot._tree import JointSpec, hoap3_tree

__all__ = [
    "JointSpec",
    "LinkInertial",
    "MassProperties",
    "RobotModel",
    "RobotSettings",
    "build_model",
    "hoap3_tree",
    "read_mass_properties",
]
