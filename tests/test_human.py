"""The whole-body segment model (de Leva 1996), its ZMP and the comparison with a measured COP."""

from __future__ import annotations

import numpy as np
import pytest

from rewardlfd.human import (
    DE_LEVA_FEMALE,
    DE_LEVA_MALE,
    SEGMENT_ROLES,
    HumanSettings,
    com_kinematics,
    cop_errors,
    segment_centres,
    segment_zmp,
    whole_body_com,
    zmp_from_com,
)
from rewardlfd.model import GRAVITY

# A standing posture in the ankle frame (x forward, z up), m.
STANDING = {
    "ANK": (0.0, 0.0),
    "MT1": (0.15, -0.03),
    "MT5": (0.13, -0.03),
    "KNE": (0.03, 0.45),
    "TRO": (0.0, 0.90),
    "ASI": (0.10, 1.00),
    "PSI": (-0.08, 1.00),
    "ACR": (0.0, 1.42),
    "ELB": (0.0, 1.12),
    "WRI": (0.02, 0.86),
    "C7": (-0.05, 1.47),
}


def _bilateral(points: dict[str, tuple[float, float]], n: int) -> dict[str, np.ndarray]:
    out = {}
    for name, xz in points.items():
        path = np.tile(np.asarray(xz, dtype=float), (n, 1))
        if name == "C7":
            out["C7"] = path
        else:
            offset = np.array([0.0, 0.001])  # the two sides 2 mm apart vertically
            out[f"R_{name}"] = path + offset
            out[f"L_{name}"] = path - offset
    return out


@pytest.mark.parametrize("table", [DE_LEVA_MALE, DE_LEVA_FEMALE])
def test_table_masses_sum_to_one(table) -> None:
    # de Leva's percentages are rounded to 0.01 %: the sum is 1 within 2e-4.
    assert table.total() == pytest.approx(1.0, abs=2e-4)
    centres = segment_centres(_bilateral(STANDING, 3), table)
    assert sum(m for m, _ in centres.values()) == pytest.approx(table.total(), rel=1e-12)


@pytest.mark.parametrize(
    ("table", "whole_trunk_com"), [(DE_LEVA_MALE, 0.5138), (DE_LEVA_FEMALE, 0.4964)]
)
def test_split_trunk_agrees_with_the_tables_whole_trunk(table, whole_trunk_com) -> None:
    """The two trunk parts of a straight trunk put its centre where the table's trunk row does.

    de Leva's whole trunk (CERV-MIDH) is a separate row of Table 4; on a straight trunk of the
    reference lengths, the model's lower trunk (OMPH-MIDH) and upper + middle trunk (CERV-OMPH)
    must combine to it. The table's rows were fitted separately and rounded: 1 % of the trunk
    length (6 mm) is their agreement.
    """
    length = table.len_upper_trunk + table.len_middle_trunk + table.len_lower_trunk
    markers = _bilateral(STANDING, 3)
    markers["C7"] = np.tile([0.0, length], (3, 1))
    for side in ("R", "L"):
        markers[f"{side}_TRO"] = np.tile([0.0, 0.0], (3, 1))
        markers[f"{side}_ASI"] = np.tile([0.05, table.len_lower_trunk], (3, 1))
        markers[f"{side}_PSI"] = np.tile([-0.05, table.len_lower_trunk], (3, 1))
    parts = segment_centres(markers, table)
    (m_low, c_low), (m_up, c_up) = parts["lower trunk"], parts["upper trunk"]
    trunk_z = (m_low * c_low[0, 1] + m_up * c_up[0, 1]) / (m_low + m_up)
    assert m_low + m_up == pytest.approx(table.trunk, rel=1e-12)
    assert (length - trunk_z) / length == pytest.approx(whole_trunk_com, abs=0.01)


def test_static_posture_zmp_is_the_com_projection(rng: np.random.Generator) -> None:
    n = 50
    markers = {k: v + rng.normal(0.0, 0.02, 2) for k, v in _bilateral(STANDING, n).items()}
    t = np.arange(n) / 100.0
    zmp = segment_zmp(markers, t, height_m=1.75)
    com = whole_body_com(markers)
    # At rest every derivative is exactly zero: the ZMP is x_com to rounding.
    np.testing.assert_allclose(zmp, com[:, 0], atol=1e-12)
    # The standing COM lies over the foot, above the knee, below the shoulders.
    assert -0.1 < com[0, 0] < 0.15
    assert 0.5 < com[0, 1] < 1.3


def test_com_follows_a_rigid_translation_and_one_side_is_enough(rng: np.random.Generator) -> None:
    markers = _bilateral(STANDING, 4)
    shift = rng.normal(0.0, 0.5, 2)
    moved = {k: v + shift for k, v in markers.items()}
    np.testing.assert_allclose(whole_body_com(moved), whole_body_com(markers) + shift, atol=1e-12)
    right_only = {k: v for k, v in markers.items() if not k.startswith("L_")}
    offset = np.array([0.0, 0.001])
    right_only = {k: v - offset if k != "C7" else v for k, v in right_only.items()}
    # Both sides are 1 mm apart around the same point: one side gives the mean of both.
    np.testing.assert_allclose(whole_body_com(right_only), whole_body_com(markers), atol=1e-12)


def test_uniform_acceleration_gives_the_inverted_pendulum_zmp() -> None:
    """Markers moving rigidly with constant horizontal acceleration a: x_zmp = x_com - h·a/g."""
    n, a = 101, 0.8
    t = np.linspace(0.0, 1.0, n)
    base = _bilateral(STANDING, n)
    markers = {k: v + np.column_stack([0.5 * a * t**2, np.zeros(n)]) for k, v in base.items()}
    height = 1.75
    settings = HumanSettings()
    zmp = segment_zmp(markers, t, height, settings)
    com = whole_body_com(markers)
    h = com[:, 1] + settings.ankle_height_fraction * height
    expected = com[:, 0] - h * a / GRAVITY
    # Central differences are exact for a quadratic inside; the two ends are one-sided.
    np.testing.assert_allclose(zmp[2:-2], expected[2:-2], atol=1e-9)


def test_com_kinematics_of_a_rigid_motion() -> None:
    n, a = 101, np.array([0.8, -0.3])
    t = np.linspace(0.0, 1.0, n)
    base = _bilateral(STANDING, n)
    moved = {k: v + 0.5 * a * t[:, None] ** 2 for k, v in base.items()}
    com, com_d, com_dd = com_kinematics(moved, t)
    np.testing.assert_allclose(com - whole_body_com(base), 0.5 * a * t[:, None] ** 2, atol=1e-12)
    # Central differences: exact for a quadratic inside (velocity everywhere but the ends).
    np.testing.assert_allclose(com_d[1:-1], a * t[1:-1, None], atol=1e-9)
    np.testing.assert_allclose(com_dd[2:-2], np.tile(a, (n - 4, 1)), atol=1e-9)
    with pytest.raises(ValueError, match="t of shape"):
        com_kinematics(moved, t[:-1])


def test_zmp_from_com_vertical_acceleration_and_floor() -> None:
    t = np.linspace(0.0, 1.0, 201)
    az = 2.0
    com = np.column_stack([0.1 + 0.5 * 1.0 * t**2, 1.0 + 0.5 * az * t**2])
    zmp = zmp_from_com(com, t, floor_z=-0.1)
    expected = com[:, 0] - (com[:, 1] + 0.1) * 1.0 / (az + GRAVITY)
    np.testing.assert_allclose(zmp[2:-2], expected[2:-2], atol=1e-9)  # exact for quadratics


def test_missing_role_and_bad_shapes_are_named() -> None:
    markers = _bilateral(STANDING, 3)
    del markers["R_ELB"], markers["L_ELB"]
    with pytest.raises(KeyError, match="ELB"):
        whole_body_com(markers)
    markers = _bilateral(STANDING, 3)
    markers["R_WRI"] = np.zeros((3, 3))
    with pytest.raises(ValueError, match="WRI"):
        whole_body_com(markers)
    with pytest.raises(ValueError, match="height_m"):
        segment_zmp(_bilateral(STANDING, 3), np.arange(3.0), height_m=0.0)
    assert set(SEGMENT_ROLES) == set(STANDING)


def test_cop_errors_hand_computed() -> None:
    zmp = np.array([0.0, 0.1, 0.3, 0.5, 0.0])
    cop = np.array([0.0, 0.0, 0.1, np.nan, 0.3])
    mask = np.array([True, True, True, True, False])
    e = cop_errors(zmp, cop, (-0.05, 0.2), mask)
    # Compared: samples 0-2 (3 has no COP, 4 is masked); errors 0, 0.1, 0.2.
    assert e.n_samples == 3
    assert e.rmse_m == pytest.approx(np.sqrt((0.1**2 + 0.2**2) / 3), rel=1e-12)
    assert e.max_m == pytest.approx(0.2, rel=1e-12)
    # Sample 2: ZMP 0.3 beyond the toe while the COP (0.1) is inside.
    assert e.outside_share == pytest.approx(1 / 3, rel=1e-12)
    assert e.squared_sum() == pytest.approx(0.1**2 + 0.2**2, rel=1e-12)
    with pytest.raises(ValueError, match="no sample"):
        cop_errors(zmp, np.full(5, np.nan), (-0.05, 0.2))
    with pytest.raises(ValueError, match="agree"):
        cop_errors(zmp, cop[:3], (-0.05, 0.2))


def test_settings_validate() -> None:
    assert HumanSettings().zmp_model == "segments"
    with pytest.raises(ValueError):
        HumanSettings(zmp_model="points")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        HumanSettings(ankle_height_fraction=-0.1)


def test_human_section_of_the_configuration(tmp_path) -> None:
    from rewardlfd.app.config import default_config_toml, load_config
    from rewardlfd.errors import InputError

    assert load_config().human == HumanSettings()
    assert (
        "[human]\n" in default_config_toml() and 'zmp_model = "segments"' in default_config_toml()
    )
    good = tmp_path / "chain.toml"
    good.write_text('[human]\nzmp_model = "chain"\nsegment_table = "de_leva_female"\n')
    config = load_config(good)
    assert config.human.zmp_model == "chain" and config.human.segment_table == "de_leva_female"
    bad = tmp_path / "bad.toml"
    bad.write_text('[human]\nzmp_model = "points"\n')
    with pytest.raises(InputError, match="zmp_model"):
        load_config(bad)
