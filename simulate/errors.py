"""Errors the simulator raises: they name the file, the key or column, and what was expected.

The simulator's own error classes (it imports nothing from ``pipeline``):

* :class:`InputError` -- a file the simulator reads (a derived input,
  ``simulation.json``, a schedule, a study file) breaks the contract of
  ``docs/architecture.md``;
* :class:`SimulationError` -- well-formed inputs on which a run cannot
  proceed (the engine stalls, the state diverges).

``pipeline.workflow.jobs.run`` stops a Snakemake job on either with the one-line
message, as it does on the pipeline's own errors.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["LocatedError", "InputError", "SimulationError"]


class LocatedError(ValueError):
    """A file breaks its contract: the message names the file, line and column, what was expected
    and what was found (``<file>, line <n>, column '<c>': expected ...; found ...``).

    The base of the simulator's :class:`InputError` and of the pipeline's ``KitError``, so both
    read alike.

    Parameters
    ----------
    file : str or Path
        The offending file, as the user would find it.
    expected : str
        What the contract expects, in words.
    column : str, optional
        The variable, column or key the problem is in.
    line : int, optional
        1-based line number in the file (header is line 1).
    found : object, optional
        What was there instead.
    line_word : str
        What ``line`` counts: ``line`` (a text file), ``row`` (a sheet), ``sample`` (a logger file).
    """

    def __init__(self, file, expected, *, column=None, line=None, found=None, line_word="line"):
        self.file = str(file)
        self.expected = expected
        self.column = column
        self.line = line
        self.found = found
        self.line_word = line_word
        where = [self.file]
        if line is not None:
            where.append(f"{line_word} {line}")
        if column is not None:
            where.append(f"column '{column}'")
        msg = ", ".join(where) + f": expected {expected}"
        if found is not None:
            msg += f"; found {found!r}"
        super().__init__(msg)


class InputError(LocatedError):
    """A file the simulator reads (a derived input, ``simulation.json``, a schedule, a study file)
    breaks its contract (parameters: :class:`LocatedError`)."""


class SimulationError(RuntimeError):
    """A run cannot proceed on inputs that passed the checks (names the file or run and why)."""

    def __init__(self, file: str | Path, problem: str):
        self.file = str(file)
        super().__init__(f"{self.file}: {problem}")
