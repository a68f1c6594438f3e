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

import csv
import dataclasses
import difflib
import io
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline import plausibility, units
from pipeline.errors import KitError
from pipeline.kit import OPTIONAL_FILES, Kit, decode_utf8, parse_provenance_yaml
from pipeline.provenance import note_kit_columns, sha256_file

NA_STRINGS = frozenset({"", "nan", "NaN", "NAN", "NA", "N/A", "null", "None", "-"})


@dataclasses.dataclass(frozen=True)
class Col:
    """One column of a kit file.

    ``lo``/``hi`` are inclusive physical bounds unless ``lo_open``/``hi_open``.
    """

    name: str
    dtype: str = "float"  # float | int | str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple | None = None
    required: bool = True
    nullable: bool = False
    gear: bool = False  # must be a gear of the kit's transmission
    meaning: str = ""


@dataclasses.dataclass(frozen=True)
class Spec:
    """The contract of one file kind."""

    kind: str
    meaning: str
    columns: tuple[Col, ...]
    key: tuple[str, ...] = ()  # no two rows may share these
    increasing: str | None = None  # strictly increasing column ...
    group: tuple[str, ...] = ()  # ... within each group
    checks: tuple[Callable[[pd.DataFrame, Kit, Path], None], ...] = ()
    min_rows: int = 1


# ---------------------------------------------------------------------------
# file-specific checks


def _first(mask: pd.Series) -> int:
    return int(mask[mask].index[0])


def _check_engine_map(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    mot = df["kind"] == "motoring"
    bad = mot & (df["fuel_g_per_s"] != 0)
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "fuel 0 g/s on a motoring (non-firing) row", column="fuel_g_per_s", line=ln,
                       found=float(df.loc[ln, "fuel_g_per_s"]))
    bad = mot & (df["torque_Nm"] >= 0)
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "negative torque on a motoring row (the engine absorbs torque)", column="torque_Nm",
                       line=ln, found=float(df.loc[ln, "torque_Nm"]))
    bad = ~mot & (df["fuel_g_per_s"] <= 0)
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "fuel > 0 g/s on a firing (map or full_load) row", column="fuel_g_per_s", line=ln,
                       found=float(df.loc[ln, "fuel_g_per_s"]))


def _check_spindown(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    # CAN torque during an ignition-off spin-down is friction: it must oppose motion
    tol_Nm = 0.02 * float(np.abs(df["torque_Nm"]).max())
    bad = df["torque_Nm"] > tol_Nm
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "CAN torque <= 0 Nm (friction opposing the spin-down)", column="torque_Nm", line=ln,
                       found=float(df.loc[ln, "torque_Nm"]))


def _overall_ratio(kit: Kit, gear: pd.Series) -> pd.Series:
    ratios = kit.config.transmission.gear_ratios.value
    fd = kit.config.transmission.final_drive_ratio.value
    return gear.map(lambda g: ratios[int(g) - 1] * fd)


def _check_trans_efficiency(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    overall = _overall_ratio(kit, df["gear"])
    measured = df["input_speed_rpm"] / df["output_speed_rpm"]
    bad = (measured / overall - 1.0).abs() > 0.03
    if bad.any():
        ln = _first(bad)
        raise KitError(
            path,
            f"input/output speed within 3 % of gear {int(df.loc[ln, 'gear'])}'s ratio x final drive "
            f"({overall[ln]:.3f}) with the converter clutch locked",
            column="output_speed_rpm", line=ln, found=float(df.loc[ln, "output_speed_rpm"]))
    eff = (df["output_torque_Nm"] * df["output_speed_rpm"]) / (df["input_torque_Nm"] * df["input_speed_rpm"])
    bad = (eff <= 0) | (eff > 1.0)
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "total efficiency (output power / input power) in (0, 1]", column="output_torque_Nm",
                       line=ln, found=round(float(eff[ln]), 4))


def _check_converter(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    tr = df["output_torque_Nm"] / df["input_torque_Nm"]
    bad = (tr <= 0) | (tr > 5)
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "torque ratio (output/input) in (0, 5]", column="output_torque_Nm", line=ln,
                       found=round(float(tr[ln]), 4))


def _check_cycle_phase(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    """Each row's cycle is run at its test weight and its phase is one of the cycle's."""
    for ln, row in df.iterrows():
        tw = kit.config.test_weights[row["test_weight"]]
        if row["cycle"] not in tw.cycles.value:
            raise KitError(path, f"a cycle test weight {row['test_weight']!r} runs ({', '.join(tw.cycles.value)})",
                           column="cycle", line=ln, found=row["cycle"])
        n_phases = kit.config.cycles[row["cycle"]].n_phases
        if not 1 <= row["phase"] <= n_phases:
            raise KitError(path, f"a phase 1..{n_phases} of {row['cycle']} (cycles: in vehicle.yaml)",
                           column="phase", line=ln, found=int(row["phase"]))


def _check_test_results(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    _check_cycle_phase(df, kit, path)
    for ln, row in df.iterrows():
        if not row["mpg_min"] <= row["mpg_avg"] <= row["mpg_max"]:
            raise KitError(path, "mpg_min <= mpg_avg <= mpg_max", column="mpg_avg", line=ln,
                           found=(row["mpg_min"], row["mpg_avg"], row["mpg_max"]))


#: a coastdown's speed may rise this much above the lowest speed logged so far (speed-signal noise) [mph]
COASTDOWN_RISE_TOLERANCE_MPH = 0.5


def _check_coastdown(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    # a coastdown only loses speed; a rise beyond signal noise is a time-reversed or spliced log
    by = [c for c in ("test_weight", "run") if c in df]
    for _, g in df.groupby(by, sort=False):
        v = g["vehicle_speed_mph"].to_numpy(dtype=float)
        lowest = np.minimum.accumulate(v)
        rise = v - lowest
        bad = rise > COASTDOWN_RISE_TOLERANCE_MPH
        if bad.any():
            i = int(np.argmax(bad))
            at = int(g.index[int(np.argmax(v[:i] == lowest[i]))])
            raise KitError(path, f"vehicle speed falling through a coastdown (at most {COASTDOWN_RISE_TOLERANCE_MPH:g} "
                                 f"mph above the lowest speed so far, {lowest[i]:g} mph on line {at}; a rising "
                                 "speed is a time-reversed or spliced log)",
                           column="vehicle_speed_mph", line=int(g.index[i]), found=float(v[i]))


def _check_shift_points(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    up = df["direction"] == "up"
    bad = (up & (df["to_gear"] <= df["from_gear"])) | (~up & (df["to_gear"] >= df["from_gear"]))
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "to_gear above from_gear for an upshift, below it for a downshift", column="to_gear",
                       line=ln, found=int(df.loc[ln, "to_gear"]))


def _check_cycle(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    t = df["time_s"].to_numpy()
    if t[0] != 0:
        raise KitError(path, "a schedule starting at time 0 s", column="time_s", line=int(df.index[0]), found=t[0])
    steps = np.diff(t)
    bad = np.abs(steps - 1.0) > 1e-9
    if bad.any():
        i = int(np.argmax(bad)) + 1
        raise KitError(path, "1 Hz samples (1 s apart)", column="time_s", line=int(df.index[i]), found=t[i])


def _cycle_col(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    bad = ~df["cycle"].isin(list(kit.config.cycles))
    if bad.any():
        ln = _first(bad)
        raise KitError(path, f"a cycle declared in vehicle.yaml ({', '.join(kit.config.cycles)})", column="cycle",
                       line=ln, found=df.loc[ln, "cycle"])


def _test_weight_col(df: pd.DataFrame, kit: Kit, path: Path) -> None:
    bad = ~df["test_weight"].isin(list(kit.config.test_weights))
    if bad.any():
        ln = _first(bad)
        raise KitError(path, f"a test weight of vehicle.yaml ({', '.join(kit.config.test_weights)})",
                       column="test_weight", line=ln, found=df.loc[ln, "test_weight"])


# ---------------------------------------------------------------------------
# the contract

RPM = dict(lo=0.0, hi=20000.0)
TORQUE = dict(lo=-2000.0, hi=20000.0)
TEMP = dict(lo=-50.0, hi=200.0)
PRESSURE = dict(lo=0.0, hi=100.0, lo_open=True)
MPH = dict(lo=0.0, hi=250.0)
PCT = dict(lo=0.0, hi=100.0)
GEAR = dict(dtype="int", gear=True)

SPECS: dict[str, Spec] = {s.kind: s for s in [
    Spec("engine_map", "steady-state engine dyno points in map fuel", (
        Col("speed_rpm", lo=0.0, hi=20000.0, lo_open=True), Col("torque_Nm", **TORQUE),
        Col("fuel_g_per_s", lo=0.0, hi=500.0), Col("throttle_pct", **PCT),
        Col("kind", dtype="str", choices=("map", "full_load", "motoring"))),
        key=("speed_rpm", "torque_Nm", "kind"), checks=(_check_engine_map,), min_rows=3),
    Spec("engine_spindown", "one ignition-off spin-down in park", (
        Col("time_s", lo=0.0), Col("speed_rpm", **RPM), Col("torque_Nm", **TORQUE)),
        increasing="time_s", checks=(_check_spindown,), min_rows=3),
    Spec("trans_efficiency", "transmission stand points, converter clutch locked", (
        Col("gear", **GEAR), Col("oil_temp_C", **TEMP), Col("line_pressure_bar", **PRESSURE),
        Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("input_torque_Nm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_torque_Nm", lo=0.0, hi=200000.0, lo_open=True)),
        key=("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm"),
        checks=(_check_trans_efficiency,)),
    Spec("trans_spin_loss", "transmission spin losses, no output load, at the input", (
        Col("gear", **GEAR), Col("oil_temp_C", **TEMP), Col("line_pressure_bar", **PRESSURE),
        Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True), Col("loss_torque_Nm", lo=0.0, hi=2000.0)),
        key=("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm")),
    Spec("torque_converter", "converter unlocked, drive direction", (
        Col("speed_ratio", lo=0.0, hi=1.0), Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("input_torque_Nm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_torque_Nm", lo=0.0, hi=100000.0, lo_open=True)),
        key=("speed_ratio", "input_speed_rpm"), checks=(_check_converter,)),
    Spec("test_results", "measured fuel economy", (
        Col("test_weight", dtype="str"), Col("cycle", dtype="str"), Col("phase", dtype="int", lo=1),
        Col("lab", dtype="str"), Col("n_tests", dtype="int", lo=1, nullable=True),
        Col("mpg_min", lo=0.0, hi=1000.0, lo_open=True), Col("mpg_avg", lo=0.0, hi=1000.0, lo_open=True),
        Col("mpg_max", lo=0.0, hi=1000.0, lo_open=True)),
        key=("test_weight", "cycle", "phase", "lab"), checks=(_test_weight_col, _cycle_col, _check_test_results)),
    Spec("reference_models", "other models' results on the same car", (
        Col("model", dtype="str"), Col("test_weight", dtype="str"), Col("cycle", dtype="str"),
        Col("phase", dtype="int", lo=1), Col("mpg", lo=0.0, hi=1000.0, lo_open=True), Col("source", dtype="str")),
        key=("model", "test_weight", "cycle", "phase"),
        checks=(_test_weight_col, _cycle_col, _check_cycle_phase)),
    Spec("wot_dyno", "chassis dyno, speed held, full pedal", (
        Col("vehicle_speed_mph", lo=0.0, hi=250.0, lo_open=True), Col("gear", **GEAR),
        Col("engine_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("engine_torque_Nm", lo=0.0, hi=20000.0, lo_open=True), Col("throttle_pct", **PCT)),
        key=("gear", "engine_speed_rpm")),
    Spec("line_pressure", "in-car line pressure log", (
        Col("time_s", lo=0.0), Col("gear", **GEAR), Col("engine_torque_Nm", **TORQUE),
        Col("line_pressure_bar", **PRESSURE), Col("brake", dtype="int", choices=(0, 1))),
        increasing="time_s", min_rows=2),
    Spec("coastdown_drive", "chassis-dyno coastdown in drive", (
        Col("time_s", lo=0.0), Col("vehicle_speed_mph", **MPH), Col("gear", **GEAR),
        Col("test_weight", dtype="str"),
        Col("run", dtype="int", lo=1, required=False, meaning="run number, for several coastdowns at one weight")),
        increasing="time_s", group=("test_weight", "run"), checks=(_test_weight_col, _check_coastdown), min_rows=10),
    Spec("shift_points", "upshifts on the road, downshifts on the dyno", (
        Col("pedal_pct", **PCT), Col("direction", dtype="str", choices=("up", "down")),
        Col("from_gear", **GEAR), Col("to_gear", **GEAR), Col("vehicle_speed_mph", lo=0.0, hi=250.0, lo_open=True)),
        key=("direction", "from_gear", "to_gear", "pedal_pct"), checks=(_check_shift_points,)),
    Spec("accessory_load", "electrical logs", (
        Col("test_id", dtype="str"), Col("test_weight", dtype="str"), Col("cycle", dtype="str"),
        Col("time_s", lo=0.0), Col("voltage_V", lo=0.0, hi=1000.0, lo_open=True), Col("current_A", lo=-5000.0, hi=5000.0)),
        increasing="time_s", group=("test_id",), checks=(_test_weight_col, _cycle_col)),
    Spec("fuel_meter", "fuel meter against bag fuel, one row per test", (
        Col("test_id", dtype="str"), Col("test_weight", dtype="str"), Col("cycle", dtype="str"),
        Col("bag_fuel_g", lo=0.0, hi=1e6, lo_open=True), Col("meter_fuel_g", lo=0.0, hi=1e6, lo_open=True)),
        key=("test_id",), checks=(_test_weight_col, _cycle_col), min_rows=2),
    Spec("cycle", "a drive schedule, 1 Hz", (
        Col("time_s", lo=0.0), Col("speed_mph", lo=0.0, hi=200.0)),
        increasing="time_s", checks=(_check_cycle,), min_rows=2),
    Spec("trace", "a measured second-by-second run", (
        Col("time_s", lo=0.0), Col("vehicle_speed_mph", **MPH),
        Col("engine_speed_rpm", required=False, nullable=True, **RPM),
        Col("gear", required=False, nullable=True, **GEAR),
        Col("fuel_g_per_s", lo=0.0, hi=500.0, required=False, nullable=True),
        Col("trans_output_torque_Nm", required=False, nullable=True, lo=-200000.0, hi=200000.0),
        Col("tc_slip_rpm", required=False, nullable=True, lo=-20000.0, hi=20000.0)),
        increasing="time_s", min_rows=2),
]}


# ---------------------------------------------------------------------------
# reading


def _bound_text(c: Col, unit: str, side: str) -> str:
    """The violated bound in words: ``"fuel_g_per_s >= 0 g/s"``."""
    if side == "lo":
        text = f"{c.name} {'>' if c.lo_open else '>='} {c.lo:g}"
    else:
        text = f"{c.name} {'<' if c.hi_open else '<='} {c.hi:g}"
    return text + (f" {unit}" if unit else "") + (" (a physical range: check the unit)" if side == "hi" else "")


def _parse_text(path: Path) -> pd.DataFrame:
    """The file's cells as text, indexed by file line (header: line 1); header names unique."""
    text = decode_utf8(path, path.read_bytes(), csv=True)
    header = next(csv.reader([text.split("\n", 1)[0].rstrip("\r")]), [])
    names = [h.strip() for h in header]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise KitError(path, f"unique column names in the header (fields {names.index(name) + 1} and {i + 1} "
                                 "are both named so)", column=name, line=1, found=name)
    try:
        raw = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False, skip_blank_lines=False, comment=None)
    except pd.errors.EmptyDataError:
        raise KitError(path, "a header row and data rows", found="an empty file") from None
    except pd.errors.ParserError as e:
        m = re.search(r"line (\d+)", str(e))
        raise KitError(path, "the same number of fields on every line as in the header",
                       line=int(m.group(1)) if m else None, found=str(e).strip().splitlines()[-1]) from None
    raw.columns = [str(c).strip() for c in raw.columns]
    raw.index = pd.RangeIndex(2, len(raw) + 2, name="line")
    return raw


def _map_columns(path: Path, spec: Spec, raw: pd.DataFrame, column_map: dict):
    """Rename a lab's columns to ours (``vehicle.yaml`` ``columns:``); returns the renamed frame,
    theirs -> ours and ours -> their unit."""
    # lab names -> ours
    renamed: dict[str, str] = {}
    their_units: dict[str, str] = {}
    for ours, cm in column_map.items():
        known = {c.name for c in spec.columns}
        if ours not in known:
            raise KitError(path, f"columns: mapping to one of our columns ({', '.join(sorted(known))})",
                           column=ours, found=ours)
        if cm.name not in raw.columns:
            raise KitError(path, f"column '{cm.name}' (vehicle.yaml maps it to our '{ours}')", column=cm.name,
                           found=list(raw.columns))
        renamed[cm.name] = ours
        if cm.unit is not None:
            their_units[ours] = cm.unit
    for theirs, ours in renamed.items():
        if ours in raw.columns and ours not in renamed:
            raise KitError(path, f"one column for our '{ours}' (vehicle.yaml maps '{theirs}' to it, and the file "
                                 f"has a column '{ours}' too)", column=ours, line=1, found=[theirs, ours])
    raw = raw.rename(columns=renamed)

    return raw, renamed, their_units


def _parse_column(path: Path, spec: Spec, c, raw: pd.DataFrame, renamed: dict, their_units: dict,
                  kit: Kit | None):
    """One column of the contract in our units, checked (type, choices, range, gear); ``None`` when an
    optional column is absent."""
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
        raise KitError(path, f"column '{c.name}'{meaning}{hint}", column=c.name,
                       found=f"columns {list(raw.columns)}")
    text = raw[c.name].str.strip()
    missing = text.isin(NA_STRINGS)
    if missing.any() and not c.nullable:
        ln = _first(missing)
        raise KitError(path, "a value (not empty or NaN)", column=c.name, line=ln, found=raw.loc[ln, c.name])
    if c.dtype == "str":
        values = text.where(~missing, None)
        if c.choices is not None:
            bad = ~missing & ~values.isin(c.choices)
            if bad.any():
                ln = _first(bad)
                raise KitError(path, f"one of {', '.join(map(str, c.choices))}", column=c.name, line=ln,
                               found=raw.loc[ln, c.name])
        return values
    num = pd.to_numeric(text.where(~missing, None), errors="coerce")
    bad = ~missing & num.isna()
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "a number", column=c.name, line=ln, found=raw.loc[ln, c.name])
    bad = ~missing & ~np.isfinite(num.astype(float))
    if bad.any():
        ln = _first(bad)
        raise KitError(path, "a finite number", column=c.name, line=ln, found=raw.loc[ln, c.name])
    our_unit = units.unit_of(c.name)
    if c.name in their_units:
        if our_unit is None:
            raise KitError(path, f"no unit for '{c.name}' (it is unitless)", column=c.name,
                           found=their_units[c.name])
        try:
            num = pd.Series(units.to_ours(num, our_unit, their_units[c.name]), index=num.index)
        except units.UnitError as e:
            raise KitError(vehicle_yaml_hint(kit, path), f"{e} (for column '{c.name}' of {path.as_posix()})",
                           column=f"columns.{spec.kind}.{c.name}.unit", found=their_units[c.name]) from None
    if c.dtype == "int":
        frac = ~missing & (num != np.round(num))
        if frac.any():
            ln = _first(frac)
            raise KitError(path, "a whole number", column=c.name, line=ln, found=raw.loc[ln, c.name])
        # beyond 2**53 a float holds no exact whole number (and 2**63 is no int64): a cast would raise
        huge = ~missing & (num.abs() >= 2.0**53)
        if huge.any():
            ln = _first(huge)
            raise KitError(path, "a whole number below 2**53 in magnitude", column=c.name, line=ln,
                           found=raw.loc[ln, c.name])
        num = num.astype("Int64")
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
            raise KitError(path, _bound_text(c, shown, side) + hint, column=c.name, line=ln,
                           found=float(num[ln]))
    if c.choices is not None:
        bad = ~missing & ~num.isin(c.choices)
        if bad.any():
            ln = _first(bad)
            raise KitError(path, f"one of {', '.join(map(str, c.choices))}", column=c.name, line=ln,
                           found=raw.loc[ln, c.name])
    if c.gear and kit is not None:
        n = kit.config.transmission.n_gears
        bad = ~missing & ((num < 1) | (num > n))
        if bad.any():
            ln = _first(bad)
            raise KitError(path, f"a gear 1..{n} (transmission.gear_ratios in vehicle.yaml has {n})",
                           column=c.name, line=ln, found=raw.loc[ln, c.name])
    return num if c.dtype == "int" else num.astype(float)



def _check_rows(path: Path, spec: Spec, out: pd.DataFrame, kit: Kit | None) -> None:
    """The contract's checks across rows: unique keys, increasing time, the file kind's own checks."""
    if spec.key:
        dup = out.duplicated(subset=list(spec.key), keep=False)
        if dup.any():
            first_ln = _first(dup)
            twin = out[dup & (out[list(spec.key)] == out.loc[first_ln, list(spec.key)]).all(axis=1)].index
            raise KitError(path, f"one row per ({', '.join(spec.key)}); line {twin[1]} repeats line {twin[0]}",
                           column=spec.key[0], line=int(twin[1]),
                           found=tuple(out.loc[twin[1], list(spec.key)].tolist()))
    if spec.increasing:
        by = [c for c in spec.group if c in out]  # optional grouping columns may be absent
        groups = [out] if not by else [g for _, g in out.groupby(by, sort=False)]
        for g in groups:
            t = g[spec.increasing].to_numpy(dtype=float)
            steps = np.diff(t)
            if (steps <= 0).any():
                i = int(np.argmax(steps <= 0)) + 1
                ln = int(g.index[i])
                raise KitError(path, f"{spec.increasing} strictly increasing (line {int(g.index[i - 1])} has "
                               f"{t[i - 1]:g})", column=spec.increasing, line=ln, found=float(t[i]))
    if kit is not None:
        for check in spec.checks:
            check(out, kit, path)
    elif spec.kind == "cycle":
        _check_cycle(out, None, path)  # type: ignore[arg-type]



def read_csv(path: str | Path, spec: Spec | str, kit: Kit | None = None, column_map: dict | None = None):
    """Read one kit CSV against its contract.

    Parameters
    ----------
    path : path
        The file.
    spec : Spec or str
        The file kind's contract (or its name in :data:`SPECS`).
    kit : Kit, optional
        Needed for checks against ``vehicle.yaml`` (gears, test weights, cycles).
    column_map : dict, optional
        Our column -> ``ColumnMap`` (a lab's name and unit).

    Returns
    -------
    data : pandas.DataFrame
        Our columns in our units, extra columns kept, indexed by file line.
    meta : dict
        ``file``, ``sha256``, ``columns`` (ours -> theirs), ``units`` (ours -> theirs).
    """
    spec = SPECS[spec] if isinstance(spec, str) else spec
    path = Path(path)
    if not path.is_file():
        raise KitError(path, f"this kit file ({spec.meaning})", found="no such file")
    raw = _parse_text(path)
    raw, renamed, their_units = _map_columns(path, spec, raw, column_map or {})

    if len(raw) < spec.min_rows:
        raise KitError(path, f"at least {spec.min_rows} data rows", found=f"{len(raw)} rows")

    out = pd.DataFrame(index=raw.index)
    for c in spec.columns:
        values = _parse_column(path, spec, c, raw, renamed, their_units, kit)
        if values is not None:
            out[c.name] = values

    known = {c.name for c in spec.columns}
    for extra in raw.columns:
        if extra in known:
            continue
        num = pd.to_numeric(raw[extra], errors="coerce")
        out[extra] = num if num.notna().all() else raw[extra]

    _check_rows(path, spec, out, kit)

    meta = {
        "file": path.as_posix(),
        "sha256": sha256_file(path),
        "kind": spec.kind,
        "columns": {c: next((k for k, v in renamed.items() if v == c), c) for c in out.columns},
        "units": their_units,
        "extra_columns": [c for c in out.columns if c not in known],
        "n_rows": int(len(out)),
    }
    note_kit_columns(path, lab_columns(meta))
    return out, meta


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

    The file's plausibility bounds apply too (:func:`pipeline.plausibility.check_file`); the bounds
    ``vehicle.yaml`` accepts are listed in ``meta["plausibility_accepted"]``.
    """
    if kind not in SPECS or kind in ("cycle", "trace"):
        raise KeyError(kind)
    df, meta = read_csv(kit.confine(kit.path(kind)), SPECS[kind], kit, kit.column_map(kind))
    meta["plausibility_accepted"] = plausibility.check_file(kit, kind, df, meta)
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
    plausibility problems of ``vehicle.yaml`` and across files, :func:`pipeline.plausibility.check_kit`).

    Optional files (``test_results.csv``, ``reference_models.csv``, ``traces/``,
    kit schedules that are not used) are checked only when present; so is the
    calibration declaration of ``provenance.yaml`` (:mod:`pipeline.calibration`).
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
    from pipeline.calibration import check_declaration  # it reads test_results through this module

    # a test_results.csv or provenance.yaml that did not read is reported above already; the
    # calibration declaration they hold cannot be checked
    if provenance_ok and ("test_results" in frames or not kit.has("test_results")):
        problems += check_declaration(kit)
    return problems
