"""The parameter table of a reconstructed kit: one row per model parameter.

A generator reads its numbers from its table and writes the same table into
the kit's ``provenance.yaml`` and README, so what the kit says it assumed and
what the generator used cannot drift apart.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Literal

__all__ = ["Param", "table", "yaml_scalar", "yaml_row", "markdown_table"]

Origin = Literal["brief", "assumed"]


@dataclasses.dataclass(frozen=True)
class Param:
    """One parameter of a reconstruction.

    Parameters
    ----------
    name : str
        Name with its unit suffix (``peak_torque_Nm``).
    value : float, int, str or list
        Its value (a list for per-gear values).
    unit : str
        Unit as a reader would write it (``"Nm"``, ``"-"``).
    origin : {"brief", "assumed"}
        ``brief``: a number the reference study publishes (via BRIEF.md);
        ``assumed``: chosen by the reconstruction, with a reason.
    source : str
        Where a ``brief`` number is stated; ``"assumed"`` otherwise.
    reason : str
        Why an assumed value was chosen (empty for ``brief``).
    """

    name: str
    value: Any
    unit: str
    origin: Origin
    source: str
    reason: str = ""

    def __post_init__(self):
        if self.origin not in ("brief", "assumed"):
            raise ValueError(f"{self.name}: origin must be brief or assumed, got {self.origin!r}")
        if self.origin == "assumed" and not self.reason:
            raise ValueError(f"{self.name}: an assumed parameter needs its reason")


def table(rows: Iterable[Param]) -> dict[str, Any]:
    """Parameter values by name; raises on a repeated name."""
    out: dict[str, Any] = {}
    for r in rows:
        if r.name in out:
            raise ValueError(f"parameter {r.name!r} listed twice")
        out[r.name] = r.value
    return out


def yaml_scalar(v: Any) -> str:
    """A value as deterministic YAML flow text (floats by ``repr``)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k}: {yaml_scalar(x)}" for k, x in v.items()) + "}"
    if isinstance(v, Sequence):
        return "[" + ", ".join(yaml_scalar(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} as YAML")


def yaml_row(p: Param) -> str:
    """One parameter as a YAML flow mapping on one line."""
    fields = [("name", p.name), ("value", p.value), ("unit", p.unit), ("origin", p.origin),
              ("source", p.source), ("reason", p.reason)]
    return "{" + ", ".join(f"{k}: {yaml_scalar(v)}" for k, v in fields) + "}"


def _md(v: Any) -> str:
    if isinstance(v, Mapping):
        return "; ".join(f"{k}: {_md(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return ", ".join(_md(x) for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v).replace("|", "\\|")


def markdown_table(rows: Iterable[Param]) -> str:
    """The table as Markdown: name, value, unit, origin, source or reason."""
    lines = ["| parameter | value | unit | origin | source / reason |", "| --- | --- | --- | --- | --- |"]
    for p in rows:
        why = p.source if p.origin == "brief" else p.reason
        lines.append(f"| `{p.name}` | {_md(p.value)} | {p.unit} | {p.origin} | {_md(why)} |")
    return "\n".join(lines) + "\n"
