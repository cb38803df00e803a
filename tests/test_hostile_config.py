"""Configuration values that must be refused at the check, and sections given in part."""

from __future__ import annotations

from pathlib import Path

from rewardlfd.app.config import RunConfig, load_config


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
