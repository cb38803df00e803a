"""The README's command table is the parser's: every subcommand and every option."""

from __future__ import annotations

from pathlib import Path

from rewardlfd.cli import build_parser, command_table, subcommands

README = Path(__file__).resolve().parents[1] / "README.md"


def _section(text: str, title: str) -> str:
    start = text.index(f"\n{title}\n") + len(title) + 2
    end = text.find("\n## ", start)
    return text[start : end if end >= 0 else None]


def test_the_readme_command_table_is_generated_from_the_parser() -> None:
    section = _section(README.read_text(encoding="utf-8"), "## Commands")
    assert command_table() in section, (
        "README.md '## Commands' is stale: paste the output of "
        "python -c 'from rewardlfd.cli import command_table; print(command_table())'"
    )


def test_the_table_lists_every_command_and_option() -> None:
    table = command_table()
    for name, parser in subcommands(build_parser()):
        row = next(
            line for line in table.splitlines() if line.startswith(f"| `rewardlfd {name}` |")
        )
        for action in parser._actions:
            for flag in action.option_strings:
                if (
                    flag.startswith("--")
                    and flag != "--help"
                    and max(action.option_strings, key=len) == flag
                ):
                    assert f"`{flag}" in row, (name, flag)
