"""Errors that name the file, column and line a problem is in."""

from __future__ import annotations

from pathlib import Path


class KitError(ValueError):
    """A kit file (or ``vehicle.yaml``) breaks the kit contract.

    Parameters
    ----------
    file : str or Path
        The offending file, as the user would find it.
    expected : str
        What the contract expects, in words (``"fuel >= 0 g/s"``).
    column : str, optional
        Our (canonical) column or ``vehicle.yaml`` key the problem is in.
    line : int, optional
        1-based line number in the file (the header is line 1, the first
        data row line 2), so an editor jumps straight to it.
    found : object, optional
        What was there instead.
    """

    def __init__(self, file, expected, *, column=None, line=None, found=None):
        self.file = str(file)
        self.expected = expected
        self.column = column
        self.line = line
        self.found = found
        self.others: list[KitError] = []  # further problems found in the same pass
        where = [self.file]
        if line is not None:
            where.append(f"line {line}")
        if column is not None:
            where.append(f"column '{column}'")
        msg = ", ".join(where) + f": expected {expected}"
        if found is not None:
            msg += f"; found {found!r}"
        super().__init__(msg)


class PipelineError(RuntimeError):
    """A derivation cannot proceed on data that passed validation.

    Used when the data are well-formed but physically insufficient for a
    method (too few points to triangulate, a spin-down that never reaches the
    fit's end speed, ...). The message names the file and what was needed.
    """

    def __init__(self, file: str | Path, problem: str):
        self.file = str(file)
        super().__init__(f"{self.file}: {problem}")
