"""What a kit says was fitted to its measured results, and the role of each result.

A kit declares, under ``calibration:`` in its ``provenance.yaml``, every model
parameter that was fitted against its own measured fuel economy, and which
results it was fitted to::

    calibration:
      - parameter: efficiency_scale          # the parameter fitted
        value: 0.9889                        # its fitted value
        method: "least squares on log(model/measured mpg), equal weights"
        fitted_to:                           # the measured results it was fitted to
          - {test_weight: emissions}         # any of test_weight, cycle, phase
        applies_to: "..."                    # optional, like any other key: kept and shown

A selector matches a row of ``test_results.csv`` when every key it gives
equals the row's; a selector with only ``test_weight`` takes every cycle and
phase at that weight. Every measured result that any selector matches is a
*calibration* target; every other result is *validation*: no parameter was
fitted to it. A kit with no declaration (or ``calibration: []``) has only
validation results.

A declaration that cannot be right is an error naming the file, the entry and
what was expected: a missing key, a selector key other than the three, a test
weight, cycle or phase the kit does not have, or a selector that matches no
measured result.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from pipeline.errors import KitError

__all__ = ["ROLES", "Selector", "FittedParameter", "provenance_path", "read_calibration", "assign_roles",
           "check_declaration"]

#: the role of a measured result: a fitting target, or never fitted
ROLES = ("calibration", "validation")
REQUIRED_KEYS = ("parameter", "value", "method", "fitted_to")
SELECTOR_KEYS = ("test_weight", "cycle", "phase")


@dataclasses.dataclass(frozen=True)
class Selector:
    """Measured results picked by test weight, cycle and phase (``None``: any)."""

    test_weight: str | None = None
    cycle: str | None = None
    phase: int | None = None

    def matches(self, test_weight: str, cycle: str, phase: int) -> bool:
        return ((self.test_weight is None or self.test_weight == test_weight)
                and (self.cycle is None or self.cycle == cycle)
                and (self.phase is None or self.phase == int(phase)))

    def describe(self) -> str:
        """In words: ``"emissions: every cycle and phase"``, ``"emissions udds phase 1"``."""
        if self.cycle is None and self.phase is None:
            return f"{self.test_weight or 'every test weight'}: every cycle and phase"
        parts = [self.test_weight or "every test weight", self.cycle or "every cycle"]
        parts.append(f"phase {self.phase}" if self.phase is not None else "every phase")
        return " ".join(parts)


@dataclasses.dataclass(frozen=True)
class FittedParameter:
    """One parameter fitted to measured results.

    Attributes
    ----------
    parameter : str
        Its name.
    value : float or str
        The fitted value.
    method : str
        How it was fitted.
    fitted_to : tuple of Selector
        The results it was fitted to.
    extra : dict
        Every other key of the declaration (``from``, ``applies_to``, ...), as written.
    """

    parameter: str
    value: Any
    method: str
    fitted_to: tuple[Selector, ...]
    extra: dict = dataclasses.field(default_factory=dict)

    def targets_text(self) -> str:
        return "; ".join(s.describe() for s in self.fitted_to)


def provenance_path(kit) -> Path:
    """The kit's ``provenance.yaml`` (beside ``vehicle.yaml``; it may be absent)."""
    return kit.kit_dir / "provenance.yaml"


def _entry_lines(path: Path, text: str) -> list[int | None]:
    """File line of each ``calibration:`` entry (1-based), for the error messages."""
    try:
        node = yaml.compose(text)
    except yaml.YAMLError:
        return []
    if not isinstance(node, yaml.MappingNode):
        return []
    for key, value in node.value:
        if key.value == "calibration" and isinstance(value, yaml.SequenceNode):
            return [item.start_mark.line + 1 for item in value.value]
    return []


def read_calibration(path: str | Path | None, kit=None) -> list[FittedParameter]:
    """The calibration declaration of a kit's ``provenance.yaml``.

    Parameters
    ----------
    path : path or None
        The kit's ``provenance.yaml``; ``None`` or an absent file declares nothing.
    kit : pipeline.kit.schema.Kit, optional
        When given, each selector's test weight, cycle and phase must be the kit's.

    Returns
    -------
    list of FittedParameter
        One per entry, in file order; empty when nothing is declared.

    Raises
    ------
    KitError
        On a malformed declaration, naming the entry (``calibration[i]``) and its line.
    """
    if path is None or not Path(path).is_file():
        return []
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise KitError(path, "valid YAML", found=str(e).splitlines()[0]) from None
    if data is None:
        return []
    if not isinstance(data, dict):
        raise KitError(path, "a mapping (files:, parameters:, calibration:)", found=type(data).__name__)
    entries = data.get("calibration") or []
    if not isinstance(entries, list):
        raise KitError(path, "calibration: a list of fitted parameters", column="calibration",
                       found=type(entries).__name__)
    lines = _entry_lines(path, text)
    out = []
    for i, entry in enumerate(entries):
        where = f"calibration[{i}]"
        line = lines[i] if i < len(lines) else None
        if not isinstance(entry, dict):
            raise KitError(path, f"a mapping with keys {', '.join(REQUIRED_KEYS)}", column=where, line=line,
                           found=entry)
        missing = [k for k in REQUIRED_KEYS if k not in entry or entry[k] in (None, "", [])]
        if missing:
            raise KitError(path, f"keys {', '.join(REQUIRED_KEYS)} (the fitted parameter, its value, the "
                           "method and the results it was fitted to)", column=f"{where}.{missing[0]}", line=line,
                           found="missing or empty")
        targets = entry["fitted_to"]
        if isinstance(targets, dict):
            targets = [targets]
        if not isinstance(targets, list):
            raise KitError(path, "fitted_to: a list of selectors such as {test_weight: emissions}",
                           column=f"{where}.fitted_to", line=line, found=targets)
        selectors = [_selector(path, f"{where}.fitted_to[{j}]", line, t, kit) for j, t in enumerate(targets)]
        extra = {k: v for k, v in entry.items() if k not in REQUIRED_KEYS}
        out.append(FittedParameter(parameter=str(entry["parameter"]), value=entry["value"],
                                   method=str(entry["method"]), fitted_to=tuple(selectors), extra=extra))
    return out


def _selector(path: Path, where: str, line: int | None, raw: Any, kit) -> Selector:
    if not isinstance(raw, dict) or not raw:
        raise KitError(path, f"a selector: a mapping with any of {', '.join(SELECTOR_KEYS)}", column=where,
                       line=line, found=raw)
    unknown = sorted(set(raw) - set(SELECTOR_KEYS))
    if unknown:
        raise KitError(path, f"selector keys among {', '.join(SELECTOR_KEYS)}", column=f"{where}.{unknown[0]}",
                       line=line, found=unknown[0])
    tw, cycle, phase = raw.get("test_weight"), raw.get("cycle"), raw.get("phase")
    if phase is not None and (isinstance(phase, bool) or not isinstance(phase, int) or phase < 1):
        raise KitError(path, "a phase number 1, 2, ...", column=f"{where}.phase", line=line, found=phase)
    if kit is not None:
        weights = kit.config.test_weights
        if tw is not None and tw not in weights:
            raise KitError(path, f"a test weight of vehicle.yaml ({', '.join(weights)})",
                           column=f"{where}.test_weight", line=line, found=tw)
        if cycle is not None and cycle not in kit.config.cycles:
            raise KitError(path, f"a cycle of vehicle.yaml ({', '.join(kit.config.cycles)})",
                           column=f"{where}.cycle", line=line, found=cycle)
        if phase is not None:
            cycles = [cycle] if cycle is not None else list(kit.config.cycles)
            most = max(kit.config.cycles[c].n_phases for c in cycles)
            if phase > most:
                raise KitError(path, f"a phase 1..{most} of {cycle or 'any cycle'}", column=f"{where}.phase",
                               line=line, found=phase)
    return Selector(test_weight=None if tw is None else str(tw), cycle=None if cycle is None else str(cycle),
                    phase=phase)


def assign_roles(measured: pd.DataFrame, fitted: Sequence[FittedParameter],
                 declaration: str | Path | None = None) -> pd.DataFrame:
    """The measured results with their role and the parameters fitted to each.

    Parameters
    ----------
    measured : DataFrame
        ``test_weight, cycle, phase`` and any other columns (``test_results.csv``).
    fitted : sequence of FittedParameter
        The kit's declaration (:func:`read_calibration`).
    declaration : path, optional
        The file the declaration came from, for the error message.

    Returns
    -------
    DataFrame
        A copy of ``measured`` with ``role`` (``calibration`` when any selector
        matches the row, else ``validation``) and ``fitted_parameters`` (the
        names, ``;``-separated in declaration order, empty for validation).

    Raises
    ------
    KitError
        When a selector matches no measured result (a parameter declared as fitted
        to results the kit does not have).
    """
    out = measured.copy()
    keys = list(zip(out["test_weight"], out["cycle"], out["phase"]))
    names: list[list[str]] = [[] for _ in keys]
    for i, fp in enumerate(fitted):
        for j, sel in enumerate(fp.fitted_to):
            hits = [k for k, key in enumerate(keys) if sel.matches(*key)]
            if not hits:
                raise KitError(declaration or "provenance.yaml",
                               "a selector matching at least one measured result of test_results.csv",
                               column=f"calibration[{i}].fitted_to[{j}]", found=sel.describe())
            for k in hits:
                if fp.parameter not in names[k]:
                    names[k].append(fp.parameter)
    out["role"] = ["calibration" if n else "validation" for n in names]
    out["fitted_parameters"] = [";".join(n) for n in names]
    return out


def check_declaration(kit, measured: pd.DataFrame | None = None) -> list[KitError]:
    """Problems of a kit's calibration declaration, against its vehicle.yaml and test results (the kit check).

    Parameters
    ----------
    kit : pipeline.kit.schema.Kit
    measured : pandas.DataFrame, optional
        The kit's ``test_results.csv`` as read (``None``: the kit has none).

    Returns an empty list when the declaration is sound or absent.
    """
    path = provenance_path(kit)
    try:
        fitted = read_calibration(path, kit)
        if fitted:
            if measured is None:
                measured = pd.DataFrame(columns=["test_weight", "cycle", "phase"])
            assign_roles(measured, fitted, path)
    except KitError as e:
        return [e]
    return []
