"""Errors raised at the borders of the library (files, configuration, command line)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input: names the file, the field and what was expected.

    Parameters
    ----------
    file : str or Path or None
        The offending file (``None`` when the input is not a file).
    field : str
        The field, column, key or marker that is wrong.
    expected : str
        What was expected instead.
    found : str, optional
        What was found.
    """

    def __init__(
        self,
        file: str | Path | None,
        field: str,
        expected: str,
        found: str | None = None,
    ) -> None:
        self.file = None if file is None else str(file)
        self.field = field
        self.expected = expected
        self.found = found
        where = f"{self.file}: " if self.file else ""
        message = f"{where}{field}: expected {expected}"
        if found is not None:
            message += f", found {found}"
        super().__init__(message)

    def __reduce__(self) -> tuple[type[InputError], tuple[str | None, str, str, str | None]]:
        """Pickle as the constructor's arguments (a job's error crosses a process boundary).

        Returns
        -------
        tuple
            The class and ``(file, field, expected, found)``.
        """
        return (type(self), (self.file, self.field, self.expected, self.found))
