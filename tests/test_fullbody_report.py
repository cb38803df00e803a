"""The full-body table of the report and summary: physics and the 3-link model, plan by plan."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from rewardlfd.app.outputs import _fullbody_summary, fullbody_cop
from rewardlfd.fullbody import FullBodyResult
from rewardlfd.fullbody._execute import Outcome
from rewardlfd.report.fig_fullbody import TABLE_COLUMNS, fullbody_report_parts

pytestmark = pytest.mark.slow  # full-body physics in MuJoCo


def _outcome(name: str, stood: bool) -> Outcome:
    return Outcome(
        name=name, outcome="stood" if stood else "slipped", stood=stood, liftoff_s=0.5,
        cop_margin_m=0.012, peak_torque_nm=3.0, peak_torque_joint="knee", torque_limit_nm=9.0,
        zmp_cop_rmse_m=0.01, zmp_cop_max_m=0.02, final_com_z_m=0.29, final_trunk_pitch_deg=1.0,
        max_slip_m=0.001, max_sole_tilt_deg=0.1, seconds=0.2, seated_slip_m=0.0005,
        standing_slip_m=0.0005, peak_friction_demand=0.31,
    )  # fmt: skip


def _result() -> FullBodyResult:
    return FullBodyResult(
        replay=None,
        outcomes=(_outcome("imitation", True), _outcome("posture_01", False)),
        chain_feasible={"imitation": True, "posture_01": True},
        seconds=1.0,
        executions={},
    )


CHAIN = {
    "imitation": {"feasible": True, "seated_hip_travel_m": 0.0042, "friction_demand": 0.3},
    "posture_01": {"feasible": True, "seated_hip_travel_m": 0.0135, "friction_demand": 0.5},
}


def test_the_table_shows_the_chains_seated_hip_travel_beside_physics() -> None:
    _, (_, columns, rows) = fullbody_report_parts(_result(), CHAIN)
    assert columns == TABLE_COLUMNS
    hip = columns.index("3-link seated hip travel (mm)")
    by_name = {r[0]: r for r in rows}
    assert by_name["imitation"][hip] == "4.2" and by_name["posture_01"][hip] == "13.5"
    assert by_name["posture_01"][columns.index("full-body physics (nominal)")] == "slipped"
    assert by_name["imitation"][columns.index("3-link limits")] == "within"
    # without the chain's numbers the column says so rather than inventing one
    _, (_, _, bare) = fullbody_report_parts(_result())
    assert {r[hip] for r in bare} == {"–"}


def test_summary_rows_join_the_chain_to_each_plan() -> None:
    block = _fullbody_summary(_result(), CHAIN)
    rows = {r["name"]: r for r in block["plans"]}
    assert rows["posture_01"]["seated_hip_travel_m"] == 0.0135
    assert rows["posture_01"]["chain"]["friction_demand"] == 0.5
    assert rows["posture_01"]["stood"] is False and rows["imitation"]["feasible_chain"] is True


def test_fig12_cop_comes_from_the_imitation_and_innovation_executions() -> None:
    t = np.linspace(0.0, 1.0, 11)
    sim = SimpleNamespace(t=t, cop_mean=np.full(11, 0.02))
    ex = SimpleNamespace(simulation=sim, outcome=SimpleNamespace(liftoff_s=0.4))
    result = FullBodyResult(
        replay=None, outcomes=(), chain_feasible={}, seconds=0.0,
        executions={"imitation": ex, "posture_01": ex},  # type: ignore[dict-item]
    )  # fmt: skip
    cop = fullbody_cop(result)
    assert cop is not None and set(cop) == {"imitation"}
    assert cop["imitation"][2] == 0.4
    assert fullbody_cop(None) is None
