"""The full-body check the optimiser is given: ``[engine] verify = "fullbody"``.

The optimiser (:func:`rewardlfd.optimise.verified_result`) hands the members of its final
population, best first, to a :data:`~rewardlfd.optimise.Verifier`; this module builds the one
that executes them on the full-body HOAP-3 in MuJoCo (:func:`rewardlfd.fullbody.first_standing`)
until one stands.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rewardlfd.errors import InputError
from rewardlfd.fullbody import Outcome, first_standing, plan_from_motion
from rewardlfd.hoap3 import find_recordings
from rewardlfd.optimise import EngineSettings, MotionResult, Verifier

__all__ = ["FullBodyVerifier", "fullbody_verifier"]


@dataclass(frozen=True)
class FullBodyVerifier:
    """Execute named plans on the full-body HOAP-3 until one stands (picklable).

    Parameters
    ----------
    mass_properties : Path
        The robot's links: its ``mass_properties.json``.
    """

    mass_properties: Path

    def __call__(
        self, plans: Sequence[tuple[str, MotionResult]]
    ) -> tuple[int | None, list[Outcome]]:
        """Return the index of the first plan that stood (None if none did) and those tried."""
        return first_standing(
            (plan_from_motion(name, motion) for name, motion in plans), self.mass_properties
        )


def fullbody_verifier(settings: EngineSettings) -> Verifier | None:
    """Return the full-body check that ``settings.verify`` asks for, or None for ``"chain"``.

    Parameters
    ----------
    settings : EngineSettings
        Its ``verify`` and ``verify_hoap3_dir`` (a run's ``[robot] hoap3_dir``).

    Returns
    -------
    Verifier or None
        A :class:`FullBodyVerifier`, or None when the chain's own check is enough.

    Raises
    ------
    InputError
        When the HOAP-3 mass properties (``mass_properties.json``) are not found.
    """
    if settings.verify != "fullbody":
        return None
    folder, rec = find_recordings(settings.verify_hoap3_dir or None)
    if rec is None or rec.mass_properties is None:
        raise InputError(
            folder,
            "engine.verify",
            "the HOAP-3 recordings with mass_properties.json for the full-body check "
            "([robot] hoap3_dir, REWARDLFD_HOAP3_DIR or ../shared/data/hoap3)",
        )
    return FullBodyVerifier(rec.mass_properties)
