"""The full-body check the optimiser is given: ``[engine] verify = "fullbody"``.

The optimiser (:func:`rewardlfd.optimise.verified_result`) hands the members of its final
population, best first, to a :data:`~rewardlfd.optimise.Verifier`; this module builds the one
that executes them on the full-body HOAP-3 in MuJoCo. Mode ``first`` keeps the first member
that stands (:func:`rewardlfd.fullbody.first_standing`); mode ``robust`` executes every member
nominally and in seeded variants of the robot and keeps the one with the best worst-case COP
margin over them (:func:`rewardlfd.fullbody.most_robust`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rewardlfd.errors import InputError
from rewardlfd.fullbody import (
    FullBodySettings,
    Outcome,
    Robustness,
    VariantSpread,
    first_standing,
    most_robust,
    plan_from_motion,
)
from rewardlfd.hoap3 import find_recordings
from rewardlfd.optimise import EngineSettings, MotionResult, Verifier

__all__ = ["VERIFY_MODES", "FullBodyVerifier", "fullbody_verifier"]

VERIFY_MODES = ("first", "robust")
"""How :class:`FullBodyVerifier` picks among the members."""


@dataclass(frozen=True)
class FullBodyVerifier:
    """Execute named plans on the full-body HOAP-3 and keep one (picklable).

    Parameters
    ----------
    mass_properties : Path
        The robot's links: its ``mass_properties.json``.
    mode : {"first", "robust"}, optional
        ``first``: the first plan (best fitness first) that stands nominally. ``robust``: the
        plan with the best worst-case COP margin over the nominal run and ``variants``
        variants among those standing in all of them (else the one standing in most).
    variants : int, optional
        Variants of the robust mode.
    seed : int, optional
        Seed of the variants.
    spread : VariantSpread, optional
        Their ranges (default those of :class:`~rewardlfd.fullbody.FullBodySettings`).
    """

    mass_properties: Path
    mode: str = "first"
    variants: int = 20
    seed: int = 0
    spread: VariantSpread | None = None

    def __post_init__(self) -> None:
        if self.mode not in VERIFY_MODES:
            raise InputError(
                None, "verify mode", f"one of {', '.join(VERIFY_MODES)}", repr(self.mode)
            )
        if self.variants < 0:
            raise InputError(None, "verify variants", "a count >= 0", str(self.variants))

    def __call__(
        self, plans: Sequence[tuple[str, MotionResult]]
    ) -> tuple[int | None, list[Outcome] | list[Robustness]]:
        """Return the index of the kept plan (None if none) and the verdicts of those tried.

        In the robust mode every plan is tried; the kept one's verdict comes last.
        """
        if self.mode == "first":
            return first_standing(
                (plan_from_motion(name, motion) for name, motion in plans), self.mass_properties
            )
        index, tried = most_robust(
            [plan_from_motion(name, motion) for name, motion in plans],
            self.mass_properties,
            variants=self.variants,
            seed=self.seed,
            spread=self.spread,
        )
        if index is None:
            return None, tried
        return index, [r for i, r in enumerate(tried) if i != index] + [tried[index]]


def fullbody_verifier(
    settings: EngineSettings, fullbody: FullBodySettings | None = None
) -> Verifier | None:
    """Return the full-body check that ``settings.verify`` asks for, or None for ``"chain"``.

    Parameters
    ----------
    settings : EngineSettings
        Its ``verify`` and ``verify_hoap3_dir`` (a run's ``[robot] hoap3_dir``).
    fullbody : FullBodySettings, optional
        A run's ``[fullbody]``: with ``variants > 0`` the verifier keeps, among the members
        that stand nominally, the one with the best worst-case margin over that many variants
        (``mode = "robust"``); with none (or 0 variants) the first member that stands.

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
    fb = FullBodySettings() if fullbody is None else fullbody
    mode = "robust" if fb.variants > 0 else "first"
    return FullBodyVerifier(rec.mass_properties, mode, fb.variants, fb.seed, fb.spread())
