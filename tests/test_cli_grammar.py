"""One grammar: --data DIR, the mistyped command's usage, identify as the run, cop's forces."""

from __future__ import annotations

from pathlib import Path

import pytest

from rewardlfd.app.config import load_config
from rewardlfd.cli import build_parser, main, subcommands
from rewardlfd.cli.demos import data_folder


def test_every_command_reading_demonstrations_takes_data() -> None:
    parser = build_parser()
    for argv in (["demos", "check"], ["rtpm"], ["objective", "check"], ["imitate", "--out", "O"]):
        args = parser.parse_args([*argv, "--data", "D"])
        assert args.data is not None and Path(args.data) == Path("D")


def test_the_positional_folder_still_works_with_a_deprecation_line(capsys) -> None:
    args = build_parser().parse_args(["demos", "check", "D"])
    assert data_folder(args) == Path("D")
    err = capsys.readouterr().err
    assert "deprecated" in err and "--data D" in err and len(err.splitlines()) == 1
    args = build_parser().parse_args(["rtpm", "--data", "D"])
    assert data_folder(args) == Path("D")
    assert capsys.readouterr().err == ""


def test_no_folder_and_two_folders_are_usage_errors(capsys) -> None:
    for argv in (["demos", "check"], ["demos", "check", "A", "--data", "B"]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
        assert "usage: rewardlfd demos check" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["rtpm", "--data", "D", "--bogus"], ["cache", "info", "-x"]])
def test_a_mistyped_option_prints_the_commands_usage(argv, capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    err = capsys.readouterr().err
    assert info.value.code == 2
    assert f"usage: rewardlfd {' '.join(argv[: 2 if argv[0] == 'cache' else 1])}" in err
    assert "unrecognized arguments" in err and "COMMAND ..." not in err


def test_demos_help_lists_every_subcommand(capsys) -> None:
    names = [name.split()[1] for name, _ in subcommands(build_parser()) if name.startswith("demos")]
    assert "cop" in names
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    start = text.index("demos human demonstrations")
    for name in names:  # the top-level help names every demos subcommand
        assert name in text[start : start + 120]
    with pytest.raises(SystemExit):
        main(["demos", "--help"])
    listed = capsys.readouterr().out
    for name in names:
        assert f"    {name} " in listed


def test_identify_uses_the_runs_settings_and_seed(tmp_path: Path) -> None:
    import rewardlfd.cli.identify as identify

    config = tmp_path / "run.toml"
    config.write_text("seed = 5\n")
    args = build_parser().parse_args(["identify", "--config", str(config)])
    settings = identify._settings(args, load_config(config))
    assert settings == load_config(config).identify  # the run's: manual ratios, derived seed
    assert settings.mass_ratios == "manual"
    assert settings.seed != load_config(None).identify.seed
    args = build_parser().parse_args(["identify", "--seed", "3", "--mass-ratios", "fit"])
    given = identify._settings(args, load_config(None))
    assert (given.seed, given.mass_ratios) == (3, "fit")


def test_cop_without_forces_beside_a_trc_fails_at_once(tmp_path: Path, capsys) -> None:
    trc = tmp_path / "anna_rise.trc"
    trc.write_text("not read: the missing force file is found first")
    status = main(["demos", "cop", str(trc), "--weight", "60", "--height", "1.7"])
    err = capsys.readouterr()
    assert status == 1 and err.out == ""
    assert "anna_rise_grf.mot" in err.err and "--forces" in err.err
    assert len(err.err.strip().splitlines()) == 1
