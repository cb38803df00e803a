"""The uncertainty a real HOAP-3 has, as seeded variants of the model.

A :class:`Variant` changes what the recordings and the manual do not pin down: every link's
mass (and inertia) by its own factor, the friction coefficient, the servo gains, the chair's
height, the leg pitch joints' offsets from their encoders, the trunk's COM between its two
readings (:attr:`~rewardlfd.fullbody.RobotSettings.trunk_com_back_m`) and the force sensors'
offsets. :func:`draw_variants` draws them uniformly within a :class:`VariantSpread` from a
seeded generator: the same ``(n, seed)`` gives the same variants on every machine. The
sensor offsets move no physics: they enter the replay's comparison with the recorded sensors.

The ``[fullbody]`` settings of a run are :class:`FullBodySettings`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from rewardlfd.fullbody._mass import LinkInertial, MassProperties
from rewardlfd.fullbody._model import RobotSettings

__all__ = ["FullBodySettings", "Variant", "VariantSpread", "apply_variant", "draw_variants"]


@dataclass(frozen=True)
class VariantSpread:
    """Half ranges (or ranges) of the uniform draws of :func:`draw_variants`.

    Parameters
    ----------
    mass_rel : float
        Each link's mass and inertia scaled by a factor in ``1 ± mass_rel``.
    friction : (float, float)
        Range of the friction coefficient.
    servo_rel : float
        Position and velocity gains each scaled by a factor in ``1 ± servo_rel``.
    chair_m : float
        Chair height offset in ``± chair_m`` (m).
    pitch_offset_deg : float
        Each leg pitch joint's offset in ``± pitch_offset_deg`` (degrees).
    trunk_com_back_m : (float, float)
        Range of the chest frame's shift behind the waist joint (m): 0 is this model's
        reading, 0.035 the author's static model's.
    sensor_offset_m : float
        Each foot's sensor offset in ``± sensor_offset_m`` (m).
    """

    mass_rel: float = 0.05
    friction: tuple[float, float] = (0.6, 1.0)
    servo_rel: float = 0.2
    chair_m: float = 0.005
    pitch_offset_deg: float = 0.5
    trunk_com_back_m: tuple[float, float] = (0.0, 0.035)
    sensor_offset_m: float = 0.005


@dataclass(frozen=True)
class Variant:
    """One draw of the robot's uncertainty.

    Parameters
    ----------
    index : int
        Its position in the draw (0-based).
    mass_scales : tuple of float
        Factor of each link's mass and inertia, limbs in the file's order, links in order.
    friction : float
        Friction coefficient of soles, seat and floor.
    kp_scale, kv_scale : float
        Factors of the servo gains.
    chair_offset_m : float
        Chair height offset (m).
    leg_pitch_offsets_rad : tuple of 6 float
        Leg pitch joint offsets (rad), right hip, knee, ankle, then left.
    trunk_com_back_m : float
        Chest frame behind the waist joint (m).
    sensor_offsets_m : (float, float)
        Offset of the right and left foot's sensor COP (m).
    """

    index: int
    mass_scales: tuple[float, ...]
    friction: float
    kp_scale: float
    kv_scale: float
    chair_offset_m: float
    leg_pitch_offsets_rad: tuple[float, ...]
    trunk_com_back_m: float
    sensor_offsets_m: tuple[float, float]

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready dict.

        Returns
        -------
        dict
            Every field.
        """
        return dataclasses.asdict(self)


def draw_variants(
    n: int, seed: int = 0, spread: VariantSpread | None = None, n_links: int = 24
) -> tuple[Variant, ...]:
    """Draw ``n`` variants uniformly within ``spread`` from a seeded generator.

    Parameters
    ----------
    n : int
        How many (0 gives none).
    seed : int, optional
        Seed of :func:`numpy.random.default_rng`.
    spread : VariantSpread, optional
        The ranges; defaults when omitted.
    n_links : int, optional
        Links of the mass properties (24 for the HOAP-3 file).

    Returns
    -------
    tuple of Variant
        In draw order.

    Examples
    --------
    >>> a, b = draw_variants(2, seed=3)
    >>> draw_variants(2, seed=3) == (a, b), a == b
    (True, False)
    >>> 0.6 <= a.friction <= 1.0 and abs(a.chair_offset_m) <= 0.005
    True
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    sp = spread or VariantSpread()
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        pitch = math.radians(sp.pitch_offset_deg)
        out.append(
            Variant(
                index=i,
                mass_scales=tuple(
                    float(v) for v in rng.uniform(1 - sp.mass_rel, 1 + sp.mass_rel, n_links)
                ),
                friction=float(rng.uniform(*sp.friction)),
                kp_scale=float(rng.uniform(1 - sp.servo_rel, 1 + sp.servo_rel)),
                kv_scale=float(rng.uniform(1 - sp.servo_rel, 1 + sp.servo_rel)),
                chair_offset_m=float(rng.uniform(-sp.chair_m, sp.chair_m)),
                leg_pitch_offsets_rad=tuple(float(v) for v in rng.uniform(-pitch, pitch, 6)),
                trunk_com_back_m=float(rng.uniform(*sp.trunk_com_back_m)),
                sensor_offsets_m=(
                    float(rng.uniform(-sp.sensor_offset_m, sp.sensor_offset_m)),
                    float(rng.uniform(-sp.sensor_offset_m, sp.sensor_offset_m)),
                ),
            )
        )
    return tuple(out)


def apply_variant(
    variant: Variant, props: MassProperties, settings: RobotSettings
) -> tuple[MassProperties, RobotSettings]:
    """Return the mass properties and settings of a variant of the model.

    Parameters
    ----------
    variant : Variant
        The draw.
    props : MassProperties
        Nominal mass properties.
    settings : RobotSettings
        Nominal settings.

    Returns
    -------
    MassProperties, RobotSettings
        Scaled links (total mass summed again) and the varied settings.
    """
    scales = iter(variant.mass_scales)
    links: dict[str, tuple[LinkInertial, ...]] = {}
    for limb, items in props.links.items():
        scaled = []
        for link in items:
            k = next(scales, 1.0)
            scaled.append(LinkInertial(mass=link.mass * k, com=link.com, inertia=link.inertia * k))
        links[limb] = tuple(scaled)
    total = sum(link.mass for items in links.values() for link in items)
    varied_props = dataclasses.replace(props, links=links, total_mass=float(total))
    varied = dataclasses.replace(
        settings,
        friction=variant.friction,
        kp_nm_per_rad=settings.kp_nm_per_rad * variant.kp_scale,
        kv_nms_per_rad=settings.kv_nms_per_rad * variant.kv_scale,
        chair_offset_m=settings.chair_offset_m + variant.chair_offset_m,
        leg_pitch_offsets_rad=tuple(
            a + b
            for a, b in zip(
                settings.leg_pitch_offsets_rad, variant.leg_pitch_offsets_rad, strict=True
            )
        ),
        trunk_com_back_m=max(0.0, settings.trunk_com_back_m + variant.trunk_com_back_m),
    )
    return varied_props, varied


class FullBodySettings(BaseModel):
    """``[fullbody]`` settings: the verification of every plan under uncertainty.

    Attributes
    ----------
    variants : int
        Variants each plan is executed in beside the nominal model (0: nominal only).
    seed : int
        Seed of :func:`draw_variants`.
    mass_rel, servo_rel : float
        Relative half ranges of link masses and servo gains.
    friction_min, friction_max : float
        Range of the friction coefficient.
    chair_m : float
        Half range of the chair's height (m).
    pitch_offset_deg : float
        Half range of the leg pitch joints' offsets (degrees).
    trunk_com_back_max_m : float
        Largest shift of the chest frame behind the waist joint (m).
    sensor_offset_m : float
        Half range of each foot sensor's offset (m).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    variants: int = Field(default=3, ge=0, le=1000)
    seed: int = 0
    mass_rel: float = Field(default=0.05, ge=0.0, lt=1.0)
    servo_rel: float = Field(default=0.2, ge=0.0, lt=1.0)
    friction_min: float = Field(default=0.6, gt=0.0)
    friction_max: float = Field(default=1.0, gt=0.0)
    chair_m: float = Field(default=0.005, ge=0.0, le=0.05)
    pitch_offset_deg: float = Field(default=0.5, ge=0.0, le=10.0)
    trunk_com_back_max_m: float = Field(default=0.035, ge=0.0, le=0.1)
    sensor_offset_m: float = Field(default=0.005, ge=0.0, le=0.05)

    @model_validator(mode="after")
    def _ordered(self) -> FullBodySettings:
        if self.friction_min > self.friction_max:
            raise ValueError(
                f"friction_min {self.friction_min} exceeds friction_max {self.friction_max}"
            )
        return self

    def spread(self) -> VariantSpread:
        """Return the ranges as a :class:`VariantSpread`.

        Returns
        -------
        VariantSpread
            For :func:`draw_variants`.
        """
        return VariantSpread(
            mass_rel=self.mass_rel,
            friction=(self.friction_min, self.friction_max),
            servo_rel=self.servo_rel,
            chair_m=self.chair_m,
            pitch_offset_deg=self.pitch_offset_deg,
            trunk_com_back_m=(0.0, self.trunk_com_back_max_m),
            sensor_offset_m=self.sensor_offset_m,
        )
