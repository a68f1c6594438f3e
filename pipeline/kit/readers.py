"""One reader per kit file kind: columns, types, units, physical ranges.

:func:`read` returns ``(data, metadata)``: a DataFrame with our column names
and units (the kit contract, ``docs/kit.md``), indexed by the 1-based line
number of each row in the file (the header is line 1), and a metadata dict
with the file's path, SHA-256 and the lab's column names and units.

A lab whose files use other names or units declares them under ``columns:``
in ``vehicle.yaml`` (our name -> ``{name: theirs, unit: theirs}``); this
module renames and converts (:mod:`pipeline.units`). Extra columns are kept.

Every problem raises :class:`pipeline.errors.KitError` naming the file, the
column, the line and what was expected.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pipeline import units
from pipeline.errors import KitError
from pipeline.kit import labtext, plausibility
from pipeline.kit.calibration import check_declaration
from pipeline.kit.kinds import (  # noqa: F401  (the contract of each file kind, re-exported for its readers)
    KINDS, LOG_TIME, NA_STRINGS, SPECS, STEADY_ROLES, Col, Spec, _check_cycle, _first)
from pipeline.kit.schema import OPTIONAL_FILES, FileSource, Kit, parse_provenance_yaml
from pipeline.provenance import note_kit_columns, sha256_file


# ---------------------------------------------------------------------------
# reading


def _bound_text(c: Col, unit: str, side: str) -> str:
    """The violated bound in words: ``"fuel_g_per_s >= 0 g/s"``."""
    if side == "lo":
        text = f"{c.name} {'>' if c.lo_open else '>='} {c.lo:g}"
    else:
        text = f"{c.name} {'<' if c.hi_open else '<='} {c.hi:g}"
    return text + (f" {unit}" if unit else "") + (" (a physical range: check the unit)" if side == "hi" else "")


def _format_of(path: Path, stated: str | None) -> str:
    """``text``, ``xlsx`` or ``mdf``: the stated format, else the file's extension (and content)."""
    if stated is not None:
        return stated
    try:
        from pipeline.kit import labfiles
    except ImportError:  # pragma: no cover - until the binary readers land
        return "text"
    return labfiles.format_of(path)


def raw_table(path: Path, source: FileSource | None = None, channels: Sequence[str] = (),
              integer: Sequence[str] = ()) -> labtext.RawTable:
    """The table of one lab file before our columns are mapped: delimited text, a sheet or a log.

    Parameters
    ----------
    path : Path
        The file.
    source : FileSource, optional
        Its ``files:`` entry (format, dialect, sheet); detection fills what it does not state.
    channels : sequence of str
        For a logger file: the channels to load (the mapped ones; nothing else is read).
    integer : sequence of str
        For a logger file: channels that hold whole numbers or flags (held, never interpolated).
    """
    source = source or FileSource(path=path.name)
    fmt = _format_of(path, source.format)
    if fmt == "text":
        return labtext.read_delimited(path, source.dialect.model_dump())
    from pipeline.kit import labfiles

    if fmt == "xlsx":
        rows, info = labfiles.workbook_rows(path, source.sheet)
        d = source.dialect
        try:
            return labtext.table_from_rows(path, rows, header_line=d.header_line, units_row=d.units_row,
                                           description_rows=d.description_rows,
                                           decimal=d.decimal or ".", thousands=d.thousands, word="row",
                                           where={"format": "xlsx workbook", "sheet": info.get("sheet"),
                                                  **({"percent_cells_as_shown": info["percent_cells"]}
                                                     if "percent_cells" in info else {})},
                                           written_numbers=False)
        except KitError as e:  # the table's layout: named by the sheet, counted in rows
            raise KitError(f"{path.as_posix()} (sheet '{info.get('sheet')}')", e.expected, column=e.column,
                           line=e.line, found=e.found, line_word="row") from None
    frame, chan_units, info = labfiles.mdf_channels(path, list(channels), integer=tuple(integer))
    units_ = {c: labtext.clean_unit(chan_units.get(c)) for c in frame.columns}
    units_["time_s"] = "s"
    return labtext.RawTable(cells=frame, units=units_, bare={c: c for c in frame.columns}, metadata={},
                            where={**info, "format": "ASAM MDF"}, line_word="sample")


def _header_for(path: Path, table: labtext.RawTable, name: str, ours: str) -> str:
    """The file's column a ``columns:`` name means: the whole header or its name without the unit."""
    exact = [h for h in table.cells.columns if h == name]
    if exact:
        return exact[0]
    bare = [h for h in table.cells.columns if table.bare.get(h) == name]
    if len(bare) == 1:
        return bare[0]
    if len(bare) > 1:
        raise KitError(path, f"one column named '{name}' (vehicle.yaml maps it to our '{ours}')", column=name,
                       found=bare)
    names = list(table.cells.columns) + [table.bare[h] for h in table.cells.columns if table.bare[h] != h]
    close = difflib.get_close_matches(name, names, n=3, cutoff=0.5)
    hint = f" (nearest: {', '.join(close)})" if close else ""
    line = table.where.get("header_line")
    if isinstance(line, int) and line > 1 and not table.where.get("description_lines") and table.line_word != "sample":
        # a row of descriptions under the header (and units) reads as the header itself: say how to state it
        hint += (f"; the header was found on {table.line_word} {line}: if the names are on a {table.line_word} above "
                 "it, over a units row and rows of descriptions, state files: <kind>: {dialect: {header_line: ..., "
                 "description_rows: ...}}")
    what = "channel" if table.line_word == "sample" else "column"
    raise KitError(path, f"{what} '{name}' (vehicle.yaml maps it to our '{ours}'){hint}", column=name,
                   found=list(table.cells.columns))


def _same_unit(our_unit: str, a: str, b: str) -> bool:
    if a.strip() == b.strip():
        return True
    ca, cb = units.conversion(our_unit, a), units.conversion(our_unit, b)
    return ca is not None and cb is not None and all(math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12)
                                                     for x, y in zip(ca, cb))


def _map_columns(path: Path, spec: Spec, table: labtext.RawTable, column_map: dict, label: str):
    """Rename a lab's columns to ours (``vehicle.yaml`` ``columns:``, names with their unit or without) and
    settle each column's unit: stated in ``columns:``, stated by the file, or both in agreement.

    Returns the renamed frame, theirs -> ours, ours -> their unit, and ours -> the unit the file states."""
    raw = table.cells
    renamed: dict[str, str] = {}
    their_units: dict[str, str] = {}
    file_units: dict[str, str] = {}
    known = {c.name for c in spec.columns}
    for ours, cm in column_map.items():
        if ours not in known:
            raise KitError(path, f"columns: mapping to one of our columns ({', '.join(sorted(known))})",
                           column=ours, found=ours)
        if cm.name is None and ours not in raw.columns and ours not in table.bare.values():
            continue  # a unit or value map for a column the file may not have (an optional one)
        header = _header_for(label, table, cm.name or ours, ours)
        renamed[header] = ours
    for c in spec.columns:  # our own names, with a unit in the header or a units row
        if c.name in renamed.values():
            continue
        hits = [h for h in raw.columns if h != c.name and table.bare.get(h) == c.name and h not in renamed]
        if c.name not in raw.columns and len(hits) == 1:
            renamed[hits[0]] = c.name
    for theirs, ours in renamed.items():
        if ours in raw.columns and ours not in renamed:
            raise KitError(label, f"one column for our '{ours}' (vehicle.yaml maps '{theirs}' to it, and the file "
                                  f"has a column '{ours}' too)", column=ours, line=1, found=[theirs, ours])
    for header in raw.columns:
        ours = renamed.get(header, header)
        if ours not in known:
            continue
        our_unit = units.unit_of(ours)
        stated = column_map[ours].unit if ours in column_map else None
        given = table.units.get(header) if our_unit is not None else None  # a gear's "[-]" says nothing
        if given is not None and our_unit is not None:
            if not units.known_unit(given):
                where = ("the units row" if table.where.get("units_line") else
                         "the channel's metadata" if table.line_word == "sample" else "the header")
                if stated is None:
                    raise KitError(label, f"a unit pint can read for column '{header}' in {where} (or state it as "
                                          f"columns: {spec.kind}: {ours}: {{unit: ...}} in vehicle.yaml)",
                                   column=ours, line=table.where.get("units_line"), found=given)
                given = None  # the header's brackets were part of its name: the stated unit applies
            elif stated is not None and not _same_unit(our_unit, stated, given):
                raise KitError(label, f"one unit for column '{header}': vehicle.yaml says '{stated}' and the file "
                                      f"'{given}'", column=ours, line=table.where.get("units_line"),
                               found=[stated, given])
        if given is not None and our_unit is not None:
            file_units[ours] = given
        unit = stated if stated is not None else given
        if unit is not None:
            their_units[ours] = unit
    raw = raw.rename(columns=renamed)
    return raw, renamed, their_units, file_units


def _apply_value_map(label: str, c, values: pd.Series, value_map: Mapping | None) -> pd.Series:
    """The lab's coded values replaced by ours (``columns: <kind>: <col>: values:``); others kept as they are,
    for the column's own check to accept or name."""
    if not value_map:
        return values
    if values.dtype == object or pd.api.types.is_string_dtype(values):
        text = values.astype(str).str.strip()
        return text.map(lambda v: str(value_map[v]) if v in value_map else v)
    numeric_map = {}
    for k, v in value_map.items():
        try:
            numeric_map[float(k)] = v
        except ValueError:
            continue
    return values.map(lambda v: numeric_map.get(float(v), v) if pd.notna(v) else v)


_COMMA_NUMBER = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")
_PADDED = re.compile(r"(?:^|\n)[ \t]|[ \t](?:\n|$)")


@dataclasses.dataclass
class _FileContext:
    """What the column parser needs of one file: where it is, its kind, the kit, the column mapping."""

    label: str  # the file as messages name it (with its sheet)
    spec: Spec
    kit: Kit | None
    renamed: dict[str, str]  # theirs -> ours
    their_units: dict[str, str]  # ours -> their unit
    value_maps: dict[str, dict]  # ours -> {theirs: ours}
    fuels: dict[str, str]  # ours -> the fuel whose density converts a volume
    line_word: str = "line"
    log: bool = False  # a continuous stand log: ranges are checked on its steady points
    note: str = ""  # how the file was read, where it explains a message (an encoding detected)
    conversions: list = dataclasses.field(default_factory=list)  # volumetric fuel, for the audit trail
    mixed_marks: dict = dataclasses.field(default_factory=dict)  # ours -> (line, cell) with the other mark
    marks: str = ""  # the decimal mark and how it was known, for messages ("',' (stated)")
    units_line: int | None = None  # the units row's line, where the file states units in one
    stated_units: frozenset = frozenset()  # ours whose unit vehicle.yaml states (else the file's)
    clock: dict | None = None  # a time column read from clock times, for the audit trail

    def error(self, expected: str, **kw) -> KitError:
        return KitError(self.label, expected, line_word=self.line_word, **kw)


def _fuel_density(ctx: _FileContext, column: str) -> tuple[str, float]:
    kit = ctx.kit
    if kit is None:
        raise ctx.error(f"a mass unit for '{column}' (a volume needs the kit's fuel density)", column=column)
    default = kit.config.engine.map_fuel.value if ctx.spec.kind == "engine_map" else "vehicle"
    fuel = ctx.fuels.get(column) or default
    if fuel not in kit.config.fuels:
        raise KitError(kit.yaml_path, f"columns.{ctx.spec.kind}.{column}.fuel naming an entry of fuels "
                                      f"({', '.join(sorted(kit.config.fuels))})", column=column, found=fuel)
    return fuel, kit.config.fuels[fuel].density_kg_per_L.value


def _parse_column(ctx: _FileContext, c, raw: pd.DataFrame):
    """One column of the contract in our units, checked (type, choices, range, gear); ``None`` when an
    optional column is absent."""
    path, spec, kit, renamed, their_units = Path(ctx.label), ctx.spec, ctx.kit, ctx.renamed, ctx.their_units
    if c.name not in raw.columns:
        if not c.required:
            return None
        close = difflib.get_close_matches(c.name, [x for x in raw.columns if x not in renamed.values()], n=1,
                                          cutoff=0.5)
        hint = ""
        if close:
            hint = (f" ('{close[0]}' looks like it in another name or unit: map it under columns: in "
                    f"vehicle.yaml, e.g. {c.name}: {{name: {close[0]}, unit: ...}})")
        meaning = f" [{units.OUR_SPELLING.get(units.unit_of(c.name) or '', '')}]".replace(" []", "")
        raise ctx.error(f"column '{c.name}'{meaning}{hint}{ctx.note}", column=c.name,
                        found=f"columns {list(raw.columns)}")
    cells = _apply_value_map(ctx.label, c, raw[c.name], ctx.value_maps.get(c.name))
    if pd.api.types.is_numeric_dtype(cells) and c.dtype != "str":  # a logger's channel: numbers already
        text = cells
        missing = cells.isna()
    else:
        text = cells.astype(str)
        joined = "\n".join(text.tolist())
        if (" " in joined or "\t" in joined) and _PADDED.search(joined):  # strip only a column that has padded cells (a log's
            text = text.str.strip()                      # 10^6 cells cost seconds a Python call each)
        missing = text.isin(NA_STRINGS)
    if missing.any() and not c.nullable:
        ln = _first(missing)
        raise ctx.error("a value (not empty or NaN)", column=c.name, line=ln, found=cells.loc[ln])
    if c.dtype == "str":
        values = text.where(~missing, None)
        if c.choices is not None:
            bad = ~missing & ~values.isin(c.choices)
            if bad.any():
                ln = _first(bad)
                mapped = " (or a value mapped to one under columns: ... values: in vehicle.yaml)"
                raise ctx.error(f"one of {', '.join(map(str, c.choices))}{mapped}", column=c.name, line=ln,
                                found=raw.loc[ln, c.name])
        return values
    if c.name == "time_s" and not pd.api.types.is_numeric_dtype(text):
        text = _clock_to_seconds(ctx, text, missing)
    if c.name in ctx.mixed_marks:  # 1.500 in a decimal-comma file: 1.5 to a parser, 1500 to the lab
        ln, cell = ctx.mixed_marks[c.name]
        other = "." if ctx.marks.startswith("','") else ","
        raise ctx.error(f"a number with the file's decimal mark {ctx.marks} and no other mark; if '{other}' "
                        f"separates thousands, state it as files: {spec.kind}: {{dialect: {{thousands: '{other}'}}}} "
                        "in vehicle.yaml", column=c.name, line=ln, found=cell)
    num = pd.to_numeric(text.where(~missing, None), errors="coerce") if text.dtype == object or \
        pd.api.types.is_string_dtype(text) else text.astype(float)
    bad = ~missing & num.isna()
    if bad.any():
        ln = _first(bad)
        hint = ""
        if not ctx.marks.startswith("','") and _COMMA_NUMBER.match(str(cells.loc[ln]).strip()):  # a sheet's text
            hint = f" (a decimal comma: state it as files: {spec.kind}: {{dialect: {{decimal: ','}}}} in vehicle.yaml)"
        raise ctx.error("a number" + hint, column=c.name, line=ln, found=cells.loc[ln])
    bad = ~missing & ~np.isfinite(num.astype(float))
    if bad.any():
        ln = _first(bad)
        raise ctx.error("a finite number", column=c.name, line=ln, found=cells.loc[ln])
    our_unit = units.unit_of(c.name)
    if c.name in their_units:
        if our_unit is None:
            raise ctx.error(f"no unit for '{c.name}' (it is unitless)", column=c.name,
                           found=their_units[c.name])
        try:
            if units.is_volume_for(our_unit, their_units[c.name]):
                fuel, density = _fuel_density(ctx, c.name)
                converted, scale = units.volume_to_mass(num, our_unit, their_units[c.name], density)
                num = pd.Series(converted, index=num.index)
                ctx.conversions.append({"column": c.name, "unit": their_units[c.name], "fuel": fuel,
                                        "density_kg_per_L": density, f"{units.OUR_SPELLING[our_unit]} per unit": scale})
            else:
                num = pd.Series(units.to_ours(num, our_unit, their_units[c.name]), index=num.index)
        except units.UnitError as e:
            if c.name not in ctx.stated_units:  # the file's own unit (header or units row): the file is wrong
                header = next((h for h, o in renamed.items() if o == c.name), c.name)
                raise ctx.error(f"{e} (the unit the file gives column '{header}')", column=c.name,
                                line=ctx.units_line, found=their_units[c.name]) from None
            raise KitError(vehicle_yaml_hint(kit, path), f"{e} (for column '{c.name}' of {path.as_posix()})",
                           column=f"columns.{spec.kind}.{c.name}.unit", found=their_units[c.name]) from None
    if c.dtype == "int":
        frac = ~missing & (num != np.round(num))
        if frac.any():
            ln = _first(frac)
            raise ctx.error("a whole number", column=c.name, line=ln, found=cells.loc[ln])
        # beyond 2**53 a float holds no exact whole number (and 2**63 is no int64): a cast would raise
        huge = ~missing & (num.abs() >= 2.0**53)
        if huge.any():
            ln = _first(huge)
            raise ctx.error("a whole number below 2**53 in magnitude", column=c.name, line=ln,
                           found=cells.loc[ln])
        num = num.astype("Int64")
    if not ctx.log:  # a stand log's samples are noisy signals: its averaged points are checked instead
        _check_values(ctx, c, num, missing, cells)
    return num if c.dtype == "int" else num.astype(float)


_CLOCK = re.compile(r"^\d{1,2}:\d{2}:\d{2}(?:[.,]\d+)?$")
_ISO_STAMP = re.compile(r"^\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}:\d{2}(?:[.,]\d+)?$")


def _clock_to_seconds(ctx: _FileContext, text: pd.Series, missing: pd.Series) -> pd.Series:
    """A time column written as clock times (``09:00:00.100``) or ISO 8601 stamps (``2024-03-12T09:00:00.100``):
    seconds after the file's first sample (floats, NaN where missing); any other column as it is.

    A clock time that falls back by more than 12 h from the sample before passed midnight (a day is added).
    What was read is kept for the audit trail (``time_from_clock``)."""
    cells = text[~missing].str.strip()
    if cells.empty:
        return text
    first = cells.iloc[0]
    if _CLOCK.match(first) and cells.str.match(_CLOCK).all():
        stamps = pd.to_timedelta(cells.str.replace(",", ".", regex=False))
        seconds = stamps.dt.total_seconds().to_numpy()
        back = np.diff(seconds, prepend=seconds[0]) < -43200.0
        seconds = seconds + 86400.0 * np.cumsum(back)
        form = "clock time hh:mm:ss"
    elif _ISO_STAMP.match(first) and cells.str.match(_ISO_STAMP).all():
        stamps = pd.to_datetime(cells.str.replace(",", ".", regex=False), format="ISO8601")
        seconds = (stamps - stamps.iloc[0]).dt.total_seconds().to_numpy()
        form = "ISO 8601 date and time"
    else:
        return text
    seconds = seconds - seconds[0]
    ctx.clock = {"column": "time_s", "read_as": form, "zero_at": first}
    out = pd.Series(np.nan, index=text.index)
    out[~missing] = seconds
    return out


def _check_values(ctx: _FileContext, c, num: pd.Series, missing: pd.Series, cells: pd.Series) -> None:
    """A numeric column's physical range, choices and gears (the contract's bounds)."""
    spec, kit, renamed, their_units = ctx.spec, ctx.kit, ctx.renamed, ctx.their_units
    our_unit = units.unit_of(c.name)
    shown = units.OUR_SPELLING.get(our_unit or "", "")
    below = None if c.lo is None else (num <= c.lo) if c.lo_open else (num < c.lo)
    above = None if c.hi is None else (num >= c.hi) if c.hi_open else (num > c.hi)
    for side, out_of_range in (("lo", below), ("hi", above)):
        if out_of_range is None:
            continue
        bad = ~missing & out_of_range
        if bad.any():
            ln = _first(bad)
            hint = plausibility.range_hint(spec.kind, c.name, num[~missing], c.lo, c.hi, their_units.get(c.name),
                                           next((k for k, v in renamed.items() if v == c.name), None))
            raise ctx.error(_bound_text(c, shown, side) + hint, column=c.name, line=ln,
                           found=float(num[ln]))
    if c.choices is not None:
        bad = ~missing & ~num.isin(c.choices)
        if bad.any():
            ln = _first(bad)
            raise ctx.error(f"one of {', '.join(map(str, c.choices))}", column=c.name, line=ln,
                           found=cells.loc[ln])
    if c.gear and kit is not None:
        n = kit.config.transmission.n_gears
        bad = ~missing & ((num < 1) | (num > n))
        if bad.any():
            ln = _first(bad)
            raise ctx.error(f"a gear 1..{n} (transmission.gear_ratios in vehicle.yaml has {n})",
                           column=c.name, line=ln, found=cells.loc[ln])



def _check_rows(path: Path, spec: Spec, out: pd.DataFrame, kit: Kit | None,
                origin: Sequence[tuple[str, int, str]] | None = None) -> None:
    """The contract's checks across rows: unique keys, increasing time, the file kind's own checks.

    ``origin`` (the file and line of each row of files joined into one table) lets a kind without grouping
    columns restart its time in each file: two line-pressure logs each from 0 s are two logs, not one
    scrambled. Where a grouped kind's time restarts at a file's first row, the message says how to tell the
    files' runs apart."""
    def row(ix) -> str:  # a row as messages name it: its own file's line when files were joined
        if origin:
            file, line, word = origin[int(ix) - 1]
            return f"{word} {line} of {file}"
        return f"line {ix}"

    if spec.key:
        dup = out.duplicated(subset=list(spec.key), keep=False)
        if dup.any():
            first_ln = _first(dup)
            twin = out[dup & (out[list(spec.key)] == out.loc[first_ln, list(spec.key)]).all(axis=1)].index
            raise KitError(path, f"one row per ({', '.join(spec.key)}); {row(twin[1])} repeats {row(twin[0])}",
                           column=spec.key[0], line=int(twin[1]),
                           found=tuple(out.loc[twin[1], list(spec.key)].tolist()))
    if spec.increasing:
        by = [c for c in spec.group if c in out]  # optional grouping columns may be absent
        files = pd.Series([o[0] for o in origin], index=out.index) if origin else None
        if by:
            groups = [g for _, g in out.groupby(by, sort=False)]
        elif files is not None and not spec.group:  # one log per file
            groups = [g for _, g in out.groupby(files, sort=False)]
        else:
            groups = [out]
        for g in groups:
            t = g[spec.increasing].to_numpy(dtype=float)
            steps = np.diff(t)
            if (steps <= 0).any():
                i = int(np.argmax(steps <= 0)) + 1
                ln = int(g.index[i])
                hint = ""
                if files is not None and files[g.index[i]] != files[g.index[i - 1]]:
                    free = [c for c in spec.group if c not in ("test_weight",)] or list(spec.group)
                    hint = (f"; the time restarts where {files[g.index[i]]} begins: give each file its own "
                            f"{' and '.join(free)}, e.g. files: {spec.kind}: {{from_name: \"day{{{free[0]}}}.csv\"}}")
                raise KitError(path, f"{spec.increasing} strictly increasing ({row(g.index[i - 1])} has "
                               f"{t[i - 1]:g}){hint}", column=spec.increasing, line=ln, found=float(t[i]))
    if kit is not None:
        for check in spec.checks:
            check(out, kit, path)
    elif spec.kind == "cycle":
        _check_cycle(out, None, path)  # type: ignore[arg-type]



def _label(path: Path, table: labtext.RawTable | None) -> str:
    """The file as messages name it: its path, and its sheet for a workbook."""
    sheet = table.where.get("sheet") if table is not None else None
    return f"{path.as_posix()} (sheet '{sheet}')" if sheet else path.as_posix()


def _from_name(path: Path, pattern: str, yaml_path: Path | None, kind: str,
               known: Mapping[str, Sequence[str]] | None = None) -> dict[str, str]:
    """Columns a file's name gives (``files: <kind>: {from_name: "{test_id}_{cycle}.csv"}``).

    A field whose values are known (``known``: the kit's test weights and cycles, a column's choices) matches
    one of them first, so ``{test_weight}_{cycle}.csv`` splits ``fuel_economy_udds.csv`` at the right ``_``;
    a name none of them fits is split as the pattern alone reads it (the shortest fields first)."""
    parts = re.split(r"(\{[A-Za-z_][A-Za-z0-9_]*\})", pattern)

    def regex(with_known: bool) -> str:
        def field(name: str) -> str:
            values = (known or {}).get(name) if with_known else None
            if values:
                return f"(?P<{name}>{'|'.join(re.escape(v) for v in sorted(values, key=len, reverse=True))})"
            return f"(?P<{name}>.+?)"
        return "".join(field(p[1:-1]) if p.startswith("{") else re.escape(p) for p in parts)

    m = re.fullmatch(regex(True), path.name) if known else None
    m = m or re.fullmatch(regex(False), path.name)
    if m is None:
        raise KitError(yaml_path or path, f"files.{kind}.from_name: a pattern the file's name matches",
                       column=f"files.{kind}.from_name", found=f"{path.name} against {pattern!r}")
    return m.groupdict()


def _file_columns(path: Path, table: labtext.RawTable, source: FileSource, kit: Kit | None, kind: str) -> dict:
    """The columns a file's identity gives (its name, its preamble, the entry's constants), as text."""
    yaml_path = kit.yaml_path if kit is not None else None
    given: dict[str, str] = {}
    if source.from_name:
        known = {c.name: [str(v) for v in c.choices] for c in SPECS[kind].columns if c.choices}
        if kit is not None:
            known.update({"test_weight": list(kit.config.test_weights), "cycle": list(kit.config.cycles)})
        given.update(_from_name(path, source.from_name, yaml_path, kind, known))
    for ours, key in source.from_metadata.items():
        if key not in table.metadata:
            close = difflib.get_close_matches(key, list(table.metadata), n=3, cutoff=0.5)
            raise KitError(path, f"a metadata line '{key}: ...' above the header (files.{kind}.from_metadata."
                                 f"{ours}){f'; nearest: {close}' if close else ''}", column=ours,
                           found=sorted(table.metadata))
        given[ours] = table.metadata[key]
    given.update({k: str(v) for k, v in source.constants.items()})
    for ours in given:
        if ours in table.cells.columns:
            raise KitError(path, f"one column for our '{ours}' (files.{kind} gives it, and the file has a column "
                                 "of that name too)", column=ours, line=table.where.get("header_line"), found=ours)
    return given


def _mdf_request(spec: Spec, column_map: Mapping) -> tuple[list[str], list[str]]:
    """The channels a logger file must give (mapped or in our names) and which of them are whole numbers."""
    names, integer = [], []
    for c in spec.columns:
        cm = column_map.get(c.name)
        if c.name == "time_s" or (cm is None and not c.required):
            continue
        name = (cm.name if cm is not None and cm.name else c.name)
        names.append(name)
        if c.dtype != "float":
            integer.append(name)
    return names, integer


def _read_one(path: Path, spec: Spec, kit: Kit | None, column_map: Mapping, source: FileSource,
              min_rows: int | None = None):
    """One lab file of a kind: its table found, its columns mapped, parsed and checked one by one.

    Returns the frame (our columns, extras, indexed by the file's line, row or sample) and what the audit
    trail keeps of how the file was read."""
    if not path.is_file():
        raise KitError(path, f"this kit file ({spec.meaning})", found="no such file")
    if _format_of(path, source.format) == "mdf":  # a log's time is its master channel, never a mapped one
        column_map = {k: v for k, v in column_map.items() if k != "time_s"}
    channels, integer = _mdf_request(spec, column_map)
    table = raw_table(path, source, channels, integer)
    label = _label(path, table)
    given = _file_columns(path, table, source, kit, spec.kind)
    for ours, value in given.items():
        table.cells[ours] = value
        table.bare[ours] = ours
        table.units[ours] = None
    raw, renamed, their_units, file_units = _map_columns(path, spec, table, dict(column_map), label)
    ctx = _FileContext(label=label, spec=spec, kit=kit, renamed=renamed, their_units=their_units,
                       value_maps={o: dict(cm.values) for o, cm in column_map.items() if cm.values},
                       fuels={o: cm.fuel for o, cm in column_map.items() if cm.fuel}, line_word=table.line_word,
                       note=_reading_note(table),
                       mixed_marks={renamed.get(h, h): v for h, v in table.mixed_marks.items()},
                       marks=_marks_text(table), units_line=table.where.get("units_line"),
                       stated_units=frozenset(o for o, cm in column_map.items() if cm.unit is not None))
    steady = spec.kind in STEADY_ROLES and "time_s" in raw.columns
    ctx.log = steady
    if source.steady is not None and not steady:
        raise KitError(label, f"a time_s column: files.{spec.kind}.steady makes it a continuous stand log "
                              "(map the log's time channel under columns:)", column="time_s",
                       found=list(raw.columns))
    min_rows = spec.min_rows if min_rows is None else min_rows
    if len(raw) < (1 if steady else min_rows):
        raise KitError(label, f"at least {spec.min_rows} data rows", found=f"{len(raw)} rows")
    out = pd.DataFrame(index=raw.index)
    for c in spec.columns:
        values = _parse_column(ctx, c, raw)
        if values is not None:
            out[c.name] = values
    known = {c.name for c in spec.columns}
    for extra in raw.columns:
        if extra in known:
            continue
        num = pd.to_numeric(raw[extra], errors="coerce")
        out[extra] = num if num.notna().all() else raw[extra]
    info: dict[str, Any] = {"file": path.as_posix(), "read_as": table.where}
    if table.metadata:
        info["metadata"] = table.metadata
    if file_units:
        info["units_in_file"] = file_units
    if ctx.value_maps:
        info["value_maps"] = ctx.value_maps
    if ctx.conversions:
        info["fuel_volume_to_mass"] = ctx.conversions
    if ctx.clock:
        info["time_from_clock"] = ctx.clock
    if given:
        info["columns_from_file"] = given
    if steady:
        out, info["steady"] = _steady_points(ctx, out, source)
    return out, renamed, their_units, info


def _steady_points(ctx: _FileContext, log: pd.DataFrame, source: FileSource):
    """A continuous stand log's steady windows, each averaged into one point (:mod:`pipeline.kit.steady_state`)."""
    from pipeline.kit import steady_state

    criteria = source.steady or steady_state.SteadyCriteria()
    roles = STEADY_ROLES[ctx.spec.kind]
    present = {k: tuple(c for c in v if c in log.columns) for k, v in roles.items()}
    result = steady_state.find_steady_points(log, criteria=criteria, file=ctx.label, **present)
    points = result.points
    for c in ctx.spec.columns:  # averaging made floats of whole-number set points
        if c.name in points.columns and c.dtype == "int":
            points[c.name] = points[c.name].round().astype("Int64")
    if any(c.gear for c in ctx.spec.columns if c.name in points.columns):
        # a stand holds neutral between gears (its drag, a warm-up): no gear of the contract, so the window is
        # set aside and listed, where a gear the transmission does not have stays an error (the range check)
        neutral = points["gear"].eq(0).fillna(False).to_numpy(dtype=bool)
        lines = {int(i) for i in points.index[neutral]}
        for w in result.windows:
            if w["status"] == "accepted" and w["first_line"] in lines:
                w["status"], w["reason"] = "set aside", "gear 0 (neutral): no gear of the contract"
        points = points[~neutral]
    record = {"criteria": result.criteria, "windows": result.windows,
              "accepted": int(sum(w["status"] == "accepted" for w in result.windows)),
              "rejected": int(sum(w["status"] != "accepted" for w in result.windows))}
    if result.min_window_raised:
        record["min_window_raised"] = result.min_window_raised
    if ctx.spec.kind == "engine_map" and {"kind", "fuel_g_per_s"} <= set(points.columns):
        # a motoring hold's fuel meter reads its zero noise: within the drift floor that is the kit's 0 g/s
        # (injectors off); beyond it the motoring row's own check names the point
        mot = (points["kind"] == "motoring") & (points["fuel_g_per_s"].abs() <= criteria.drift_floor_g_per_s)
        record["motoring_fuel_zeroed"] = [{"line": int(i), "mean_g_per_s": float(points.loc[i, "fuel_g_per_s"])}
                                          for i in points.index[mot] if points.loc[i, "fuel_g_per_s"] != 0]
        points.loc[mot, "fuel_g_per_s"] = 0.0
    ctx.log = False
    for c in ctx.spec.columns:  # the contract's ranges, on the points the log was reduced to
        if c.name in points.columns and c.dtype != "str" and c.name != "time_s":
            _check_values(ctx, c, points[c.name], points[c.name].isna(), points[c.name])
    return points, record


def _marks_text(table: labtext.RawTable) -> str:
    """The decimal mark (and thousands separator) of a table and how each was known, for messages."""
    dec = table.where.get("decimal") or {}
    text = f"'{dec.get('value', '.')}' ({dec.get('how', 'default')})"
    if "thousands" in table.where:
        text += f" with '{table.where['thousands']['value']}' between thousands"
    return text


def _reading_note(table: labtext.RawTable) -> str:
    enc = table.where.get("encoding")
    if enc and enc["value"] == "cp1252" and enc["how"] != "stated":
        return (" (the file is not UTF-8 and was read as Windows-1252/Latin-1; state files: <kind>: "
                "{dialect: {encoding: ...}} in vehicle.yaml if it is another encoding)")
    return ""


def _is_kit_dialect(info: Mapping) -> bool:
    """Whether a file was written in the kit's own dialect (nothing for the audit trail to add)."""
    w = info["read_as"]
    return (w.get("format") == "delimited text" and w["encoding"]["value"] in ("utf-8", "utf-8-sig")
            and w["delimiter"]["value"] == "comma" and w["decimal"]["value"] == "." and w["header_line"] == 1
            and w["units_line"] is None and set(info) == {"file", "read_as"})


def _relocate(e: KitError, origin: list[tuple[str, int, str]]) -> KitError:
    """An error on a row of files joined into one table, moved to the row's own file and line."""
    if e.line is None or not 1 <= int(e.line) <= len(origin):
        return e
    file, line, word = origin[int(e.line) - 1]
    moved = KitError(file, e.expected, column=e.column, line=line, found=e.found, line_word=word)
    moved.others = e.others
    return moved


def read_files(paths: Sequence[str | Path], spec: Spec | str, kit: Kit | None = None,
               column_map: Mapping | None = None, source: FileSource | None = None):
    """Read the file(s) of one kit kind against its contract, as the lab wrote them.

    Parameters
    ----------
    paths : sequence of path
        The files, in the order they are joined (one file in most kits).
    spec : Spec or str
        The file kind's contract (or its name in :data:`SPECS`).
    kit : Kit, optional
        Needed for checks against ``vehicle.yaml`` (gears, test weights, cycles, fuels).
    column_map : mapping, optional
        Our column -> ``ColumnMap`` (a lab's name, unit, coded values).
    source : FileSource, optional
        The ``files:`` entry: format, dialect, sheet, columns from the file's identity, steady criteria.

    Returns
    -------
    data : pandas.DataFrame
        Our columns in our units, extra columns kept; indexed by the file's line (one file) or by the row's
        number across the joined files, in order (several files).
    meta : dict
        ``file`` (the path, or a label naming the joined files), ``files``, ``sha256``, ``kind``,
        ``columns`` (ours -> theirs), ``units`` (ours -> theirs), ``extra_columns``, ``n_rows``, and
        ``sources``: per file, how it was read (format, dialect, sheet or channels, units, value maps,
        steady windows).
    """
    spec = SPECS[spec] if isinstance(spec, str) else spec
    paths = [Path(p) for p in paths]
    source = source or FileSource(path=[p.name for p in paths] if len(paths) > 1 else paths[0].name)
    column_map = dict(column_map or {})
    frames, infos, origin, per_file = [], [], [], []
    renamed, their_units = {}, {}
    for path in paths:
        out, ren, units_, info = _read_one(path, spec, kit, column_map, source, None if len(paths) == 1 else 1)
        label = _label(path, None) if not info["read_as"].get("sheet") else \
            f"{path.as_posix()} (sheet '{info['read_as']['sheet']}')"
        word = {"xlsx workbook": "row", "ASAM MDF": "sample"}.get(info["read_as"].get("format"), "line")
        frames.append(out)
        infos.append(info)
        origin += [(label, int(i), word) for i in out.index]
        renamed.update(ren)
        per_file.append(units_)
    # one unit per column, or, where the files state it differently (rpm in one, rad/s in another), each file's
    for ours in dict.fromkeys(o for u in per_file for o in u):
        each = [u.get(ours) for u in per_file]
        their_units[ours] = each[0] if len(set(each)) == 1 else each
    if len(frames) == 1:
        out = frames[0]
        label = origin[0][0] if origin else paths[0].as_posix()
        label = paths[0].as_posix() if infos[0]["read_as"].get("format") != "xlsx workbook" else label
    else:
        out = pd.concat(frames, ignore_index=True)
        out.index = pd.RangeIndex(1, len(out) + 1, name="row")
        for c in spec.columns:
            if c.dtype == "int" and c.name in out.columns:
                out[c.name] = out[c.name].astype("Int64")
        label = f"{', '.join(p.as_posix() for p in paths)} (joined)"
    if len(out) < spec.min_rows:
        raise KitError(label, f"at least {spec.min_rows} data rows", found=f"{len(out)} rows")
    try:
        _check_rows(Path(label), spec, out, kit, origin if len(frames) > 1 else None)
    except KitError as e:
        raise (_relocate(e, origin) if len(frames) > 1 else e) from None
    known = {c.name for c in spec.columns}
    meta = {
        "file": label if len(frames) > 1 else paths[0].as_posix(),
        "files": [p.as_posix() for p in paths],
        "sha256": sha256_file(paths[0]) if len(paths) == 1 else [sha256_file(p) for p in paths],
        "kind": spec.kind,
        "columns": {c: next((k for k, v in renamed.items() if v == c), c) for c in out.columns},
        "units": their_units,
        "extra_columns": [c for c in out.columns if c not in known],
        "n_rows": int(len(out)),
        "origin": origin if len(frames) > 1 else None,
    }
    if not all(_is_kit_dialect(i) for i in infos):
        meta["sources"] = infos
    for path, info in zip(paths, infos):
        note = lab_columns(meta)
        if not _is_kit_dialect(info):
            note["read_as"] = {k: v for k, v in info.items() if k != "file"}
        note_kit_columns(path, note)
    return out, meta


def read_csv(path: str | Path, spec: Spec | str, kit: Kit | None = None, column_map: dict | None = None,
             source: FileSource | None = None):
    """Read one kit file against its contract (any format :func:`read_files` reads); see there."""
    return read_files([path], spec, kit, column_map, source)


def lab_columns(meta: dict) -> dict:
    """What the audit trail keeps of a file's columns: the lab's name and unit of each mapped column
    (``{ours: {"name": theirs, "unit": theirs}}``) and the extra columns; empty for a file in our names."""
    mapped = {ours: {"name": theirs, "unit": meta["units"].get(ours)}
              for ours, theirs in meta["columns"].items() if theirs != ours or ours in meta["units"]}
    out = {}
    if mapped:
        out["mapped"] = mapped
    if meta["extra_columns"]:
        out["extra"] = list(meta["extra_columns"])
    return out


def vehicle_yaml_hint(kit: Kit | None, fallback: Path) -> Path:
    return kit.yaml_path if kit is not None else fallback


def read(kit: Kit, kind: str):
    """Read one kit file by kind (``"engine_map"``, ...); see :func:`read_csv`.

    The file's plausibility bounds apply too (:func:`pipeline.kit.plausibility.check_file`); the bounds
    ``vehicle.yaml`` accepts are listed in ``meta["plausibility_accepted"]``.
    """
    if kind not in SPECS or kind in ("cycle", "trace"):
        raise KeyError(kind)
    paths = [kit.confine(p) for p in kit.paths(kind)]
    df, meta = read_files(paths, SPECS[kind], kit, kit.column_map(kind), kit.source(kind))
    try:
        meta["plausibility_accepted"] = plausibility.check_file(kit, kind, df, meta)
    except KitError as e:
        raise (_relocate(e, meta["origin"]) if meta["origin"] else e) from None
    return df, meta


def read_cycle(kit: Kit, cycle: str):
    """Read a kit's own schedule ``cycles/<name>.csv``."""
    return read_csv(kit.confine(kit.cycle_file(cycle)), SPECS["cycle"], kit, kit.column_map("cycles"))


def read_trace(kit: Kit, test_id: str):
    """Read a measured run ``traces/<test_id>.csv``."""
    return read_csv(kit.confine(kit.trace_files()[test_id]), SPECS["trace"], kit, kit.column_map("traces"))


def read_provenance(kit: Kit):
    """Validate the kit's optional ``provenance.yaml``; ``None`` when the kit has none."""
    if not kit.provenance_path.exists():
        return None
    return parse_provenance_yaml(kit.confine(kit.provenance_path), kit.file_names())


def validate(kit: Kit) -> list[KitError]:
    """Read every file of a kit; return every problem found (one per file at most, then the
    plausibility problems of ``vehicle.yaml`` and across files, :func:`pipeline.kit.plausibility.check_kit`).

    Optional files (``test_results.csv``, ``reference_models.csv``, ``traces/``,
    kit schedules that are not used) are checked only when present; so is the
    calibration declaration of ``provenance.yaml`` (:mod:`pipeline.kit.calibration`).
    """
    problems: list[KitError] = []
    frames, metas = {}, {}
    for kind in SPECS:
        if kind in ("cycle", "trace"):
            continue
        if kind in OPTIONAL_FILES and not kit.has(kind):
            continue
        try:
            frames[kind], metas[kind] = read(kit, kind)
        except KitError as e:
            problems.append(e)
    problems += plausibility.check_kit(kit, frames, metas)  # vehicle.yaml and bounds across files
    for name, c in kit.config.cycles.items():
        if c.file is not None:
            try:
                read_cycle(kit, name)
            except KitError as e:
                problems.append(e)
    for test_id in kit.trace_files():
        try:
            read_trace(kit, test_id)
        except KitError as e:
            problems.append(e)
    try:
        provenance_ok = True
        read_provenance(kit)
    except KitError as e:
        provenance_ok = False
        problems.append(e)
    # a test_results.csv or provenance.yaml that did not read is reported above already; the
    # calibration declaration they hold cannot be checked
    if provenance_ok and ("test_results" in frames or not kit.has("test_results")):
        problems += check_declaration(kit, frames.get("test_results"))
    return problems
