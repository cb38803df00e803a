"""``mass_properties.json`` for the full-body model: the one reader, :mod:`rewardlfd.hoap3`'s.

The identification and the full-body model read the file through the same function, so one file
gets one verdict everywhere.
"""

from __future__ import annotations

from rewardlfd.hoap3._mass import (
    LIMB_LINKS,
    REQUIRED_LENGTHS,
    LinkInertial,
    MassProperties,
    read_mass_properties,
)

__all__ = [
    "LIMB_LINKS",
    "REQUIRED_LENGTHS",
    "LinkInertial",
    "MassProperties",
    "read_mass_properties",
]
