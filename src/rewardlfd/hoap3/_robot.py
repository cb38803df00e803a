"""The robot chain the trajectory optimisation uses: identified from the recordings, or Table 1."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rewardlfd.hoap3._identify import (
    Identification,
    IdentifySettings,
    identify_hoap3,
    lumped_torque_limits,
    robot_mass_kg,
)
from rewardlfd.model import Chain, RobotLimits, hoap3_limits, hoap3_table1
from rewardlfd.util.paths import HOAP3_ENV, hoap3_dir

__all__ = ["Recordings", "RobotChain", "find_recordings", "robot_chain"]


@dataclass(frozen=True)
class Recordings:
    """The HOAP-3 recordings of one folder.

    Parameters
    ----------
    folder : Path
        Where they are.
    log, zmp_left, zmp_right : Path
        ``levantate.csv``, ``ZMP_left_leg``, ``ZMP_right_leg``.
    mass_properties : Path or None
        ``mass_properties.json``, when present.
    """

    folder: Path
    log: Path
    zmp_left: Path
    zmp_right: Path
    mass_properties: Path | None

    def files(self) -> list[Path]:
        """Return every file the identification reads (for the input fingerprint)."""
        found = [self.log, self.zmp_left, self.zmp_right]
        return found + ([self.mass_properties] if self.mass_properties is not None else [])

    def identify(self, settings: IdentifySettings | None = None) -> Identification:
        """Identify the 3-link chain from these recordings (:func:`identify_hoap3`).

        Parameters
        ----------
        settings : IdentifySettings, optional
            The identification's settings.

        Returns
        -------
        Identification
            The fitted chain, its limits and the comparison with Table 1.
        """
        return identify_hoap3(
            self.log, self.zmp_left, self.zmp_right, settings, self.mass_properties
        )


def find_recordings(folder: str | Path | None = None) -> tuple[Path | None, Recordings | None]:
    """Locate the HOAP-3 recordings.

    Parameters
    ----------
    folder : str or Path, optional
        The configured folder; empty or ``None`` searches :mod:`rewardlfd.util.paths`.

    Returns
    -------
    folder : Path or None
        The folder looked in (``None`` when none was found).
    recordings : Recordings or None
        The recordings, when the folder holds the joint log ``levantate.csv``.
    """
    root = Path(folder) if folder else hoap3_dir()
    if root is None or not (root / "levantate.csv").is_file():
        return root, None
    props = root / "mass_properties.json"
    return root, Recordings(
        folder=root,
        log=root / "levantate.csv",
        zmp_left=root / "ZMP_left_leg",
        zmp_right=root / "ZMP_right_leg",
        mass_properties=props if props.is_file() else None,
    )


@dataclass(frozen=True)
class RobotChain:
    """The chain and limits of the robot, and where they come from.

    Parameters
    ----------
    chain : Chain
        The 3-link chain.
    limits : RobotLimits
        Its ZMP, torque and joint limits.
    name : str
        Where the chain comes from, in words.
    note : str or None
        Why the identified chain could not be used, when it could not.
    """

    chain: Chain
    limits: RobotLimits
    name: str
    note: str | None = None


def robot_chain(
    choice: Literal["identified", "table1"],
    settings: IdentifySettings,
    identification: Identification | None,
    folder: Path | None = None,
) -> RobotChain:
    """Choose the robot chain of the run (Sec. 5.1.2, Table 1).

    Parameters
    ----------
    choice : {"identified", "table1"}
        The identified chain (Table 1 when there is no identification, said in ``note``) or
        the paper's Table 1.
    settings : IdentifySettings
        The motors' torque limits (``per_motor_torque_nm``, ``motors_per_joint``) that the
        Table 1 chain's lumped limits derive from.
    identification : Identification or None
        The identification of this run, if the recordings were found.
    folder : Path, optional
        The HOAP-3 folder, whose ``mass_properties.json`` gives the robot's mass.

    Returns
    -------
    RobotChain
        The chain, its limits (:func:`rewardlfd.model.hoap3_limits`) and its origin.
    """
    note = None
    if identification is None:
        note = (
            f"HOAP-3 recordings not found (set {HOAP3_ENV} or place them in "
            "../shared/data/hoap3): the robot chain is the paper's Table 1 and no "
            "identification was run"
        )
    if identification is not None and choice == "identified":
        return RobotChain(
            identification.chain,
            hoap3_limits(identification.torque_limit_nm),
            "identified from the HOAP-3 recordings",
        )
    chain = hoap3_table1()
    props = folder / "mass_properties.json" if folder is not None else None
    torque = lumped_torque_limits(
        chain.total_mass,
        robot_mass_kg(props),
        settings.per_motor_torque_nm,
        settings.motors_per_joint,
    )
    return RobotChain(chain, hoap3_limits(torque), "Table 1 of the paper", note)
