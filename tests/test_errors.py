"""InputError: its message and its round trip through pickle (a job's error in another process)."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from rewardlfd.errors import InputError


@pytest.mark.parametrize(
    "args",
    [
        (Path("data/trial.c3d"), "marker LASI", "a 3D trajectory", "no such marker"),
        (None, "engine.study_scheduler", "a reachable dask scheduler"),
    ],
)
def test_an_input_error_pickles_as_itself(args: tuple[object, ...]) -> None:
    error = InputError(*args)  # type: ignore[arg-type]
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is InputError
    assert (back.file, back.field, back.expected, back.found) == (
        error.file,
        error.field,
        error.expected,
        error.found,
    )
    assert str(back) == str(error)
    assert back.args == error.args


def test_the_message_names_the_file_field_and_what_was_expected() -> None:
    error = InputError("a.csv", "column t", "seconds", "minutes")
    assert str(error) == "a.csv: column t: expected seconds, found minutes"
