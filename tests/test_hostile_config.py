"""Configuration values that must be refused at the check, and sections given in part."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rewardlfd.app.config import RunConfig, load_config
from rewardlfd.errors import InputError


def _toml(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "run.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_section_given_in_part_keeps_the_runs_defaults_for_the_rest(tmp_path: Path) -> None:
    config = load_config(_toml(tmp_path, "[identify]\npopsize = 20\n"))
    assert config.identify.popsize == 20
    assert config.identify.mass_ratios == "manual"
    assert (
        load_config(_toml(tmp_path, '[identify]\nmass_ratios = "fit"\n')).identify.mass_ratios
        == "fit"
    )
    default = RunConfig()
    for name in RunConfig.model_fields:
        section = getattr(default, name)
        if not hasattr(section, "model_dump"):
            continue
        given = RunConfig.model_validate({name: {}})
        assert getattr(given, name) == section, name


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[engine]\ntypicality_prior_counts = 1e-300\n", "engine.typicality_prior_counts"),
        ("[engine]\ntypicality_prior_width_bins = 1e-300\n", "engine.typicality_prior_width_bins"),
        (
            "[engine]\nvia_bounds_rad = [[-inf, 1.0], [0.0, 1.0], [0.0, 1.0]]\n",
            "engine.via_bounds_rad",
        ),
        (
            "[engine]\nvia_bounds_rad = [[-1e308, 1e308], [0.0, 1.0], [0.0, 1.0]]\n",
            "engine.via_bounds_rad",
        ),
        ("[engine]\nliftoff_rise_m = 0.5\n", "engine.liftoff_rise_m"),
        ("[engine]\nn_steps = 50\n", "engine.n_steps"),
        ('[engine]\nstudy_scheduler = "not a url"\n', "engine.study_scheduler"),
        ("[engine]\nstudy_workers = 1024\n", "engine.study_workers"),
        ("[engine]\nstudy_pairs = 10000\n", "engine.study_pairs"),
        (
            "[identify]\nlength_bounds_m = [[0.05, inf], [0.05, 0.4], [0.05, 0.4]]\n",
            "identify.length_bounds_m",
        ),
        ("[identify]\nsavgol_window = 100001\n", "identify.savgol_window"),
        ("[identify]\nzmp_limits_m = [-1e-9, 1e-9]\n", "identify.zmp_limits_m"),
        ('[demos.labels]\nR_ANK = "R_KNE"\n', "demos.labels"),
    ],
)
def test_settings_that_cannot_work_are_refused_at_the_check(
    tmp_path: Path, text: str, key: str
) -> None:
    with pytest.raises(InputError, match=r"run\.toml: " + re.escape(key)):
        load_config(_toml(tmp_path, text))


def test_a_scheduler_address_with_a_scheme_host_and_port_is_accepted(tmp_path: Path) -> None:
    config = load_config(_toml(tmp_path, '[engine]\nstudy_scheduler = "tcp://127.0.0.1:8786"\n'))
    assert config.engine.study_scheduler == "tcp://127.0.0.1:8786"
