"""The kit's file kinds: one record each, from which everything else about a kind is built.

A :class:`FileKind` holds what the project knows of one kind of kit file:
its name and default place (lab folder and file name), what one row is, its
columns with their types, units (in the names) and physical ranges, the
checks across rows, whether the kit may lack it, whether it is a time series
or a table of points (and, for a stand file, the roles of its channels when
the lab delivers it as a continuous log), the plausibility bounds of
``docs/plausibility.md`` that apply to it, and how the uncertainty step
resamples it. :data:`KIT_FILES`, :data:`OPTIONAL_FILES`, :data:`SPECS` and
:data:`STEADY_ROLES` are built from :data:`KINDS`; a new kind is one record
here plus its derivation.

This module imports no other module of the pipeline but its errors, so the
kit model (:mod:`pipeline.kit.schema`), the readers, the plausibility bounds and
the calibration declaration can all build on it without importing each other.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pipeline.errors import KitError

if TYPE_CHECKING:  # the checks read a kit's vehicle.yaml; the kit model imports this module, which the
    from pathlib import Path  # workflow imports when it parses its rules: pandas is for annotations only

    import pandas as pd

    from pipeline.kit.schema import Kit

#: cells that mean "no value" (a spreadsheet's #N/A, German Excel's #NV, a DAQ's dashes): missing, which a
#: required column refuses and an optional one keeps as missing
NA_STRINGS = frozenset({"", "nan", "NaN", "NAN", "NA", "N/A", "n/a", "#N/A", "#NV", "null", "None", "-", "--",
                        "---"})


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
#: a stand file with this column is a continuous log, reduced to its steady points (:data:`STEADY_ROLES`)
LOG_TIME = Col("time_s", lo=0.0, required=False, meaning="the time of a continuous stand log")

SPECS: dict[str, Spec] = {s.kind: s for s in [
    Spec("engine_map", "steady-state engine dyno points in map fuel", (
        Col("speed_rpm", lo=0.0, hi=20000.0, lo_open=True), Col("torque_Nm", **TORQUE),
        Col("fuel_g_per_s", lo=0.0, hi=500.0), Col("throttle_pct", **PCT),
        Col("kind", dtype="str", choices=("map", "full_load", "motoring")), LOG_TIME),
        key=("speed_rpm", "torque_Nm", "kind"), checks=(_check_engine_map,), min_rows=3),
    Spec("engine_spindown", "one ignition-off spin-down in park", (
        Col("time_s", lo=0.0), Col("speed_rpm", **RPM), Col("torque_Nm", **TORQUE)),
        increasing="time_s", checks=(_check_spindown,), min_rows=3),
    Spec("trans_efficiency", "transmission stand points, converter clutch locked", (
        Col("gear", **GEAR), Col("oil_temp_C", **TEMP), Col("line_pressure_bar", **PRESSURE),
        Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("input_torque_Nm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_torque_Nm", lo=0.0, hi=200000.0, lo_open=True), LOG_TIME),
        key=("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm"),
        checks=(_check_trans_efficiency,)),
    Spec("trans_spin_loss", "transmission spin losses, no output load, at the input", (
        Col("gear", **GEAR), Col("oil_temp_C", **TEMP), Col("line_pressure_bar", **PRESSURE),
        Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True), Col("loss_torque_Nm", lo=0.0, hi=2000.0),
        LOG_TIME),
        key=("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm")),
    Spec("torque_converter", "converter unlocked, drive direction", (
        Col("speed_ratio", lo=0.0, hi=1.0), Col("input_speed_rpm", lo=0.0, hi=20000.0, lo_open=True),
        Col("input_torque_Nm", lo=0.0, hi=20000.0, lo_open=True),
        Col("output_torque_Nm", lo=0.0, hi=100000.0, lo_open=True), LOG_TIME),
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




@dataclasses.dataclass(frozen=True)
class FileKind:
    """Everything about one kit file kind (``docs/kit.md``, ``KIT.md``).

    Attributes
    ----------
    name : str
        The kind (``engine_map``), as ``files:`` and ``columns:`` name it.
    lab : str
        The default lab folder (``raw/<lab>/<vehicle>/``).
    file_name : str
        The default file name.
    spec : Spec or None
        Columns, units and ranges, keys and row checks (``None`` for ``vehicle.yaml``).
    optional : bool
        Whether a kit may lack the file.
    series : bool
        Whether a row is a sample of a time series (``time_s``) rather than a point.
    steady : dict or None
        For a stand file a lab may deliver as a continuous log: the roles of its channels for
        :func:`pipeline.kit.steady_state.find_steady_points` (``hold``, ``monitor``, ``setpoints``).
    resampled : str or None
        How the uncertainty step redraws the file (``pipeline.uncertainty.resampling.INPUTS``); ``None``: not resampled.
    """

    name: str
    lab: str
    file_name: str
    spec: Spec | None
    optional: bool = False
    series: bool = False
    steady: dict | None = None
    resampled: str | None = None

    @property
    def bounds(self) -> tuple[str, ...]:
        """The plausibility bounds of ``docs/plausibility.md`` on this kind's file (``pipeline.kit.plausibility``,
        which holds each bound's measure and reason, files them under the kind they read)."""
        from pipeline.kit.plausibility import BOUNDS  # it builds on this module: import at use

        where = "vehicle.yaml" if self.name == "vehicle" else self.name
        return tuple(b.name for b in BOUNDS.values() if b.where == where)


def _kind(name: str, lab: str, **kw) -> FileKind:
    return FileKind(name, lab, f"{name}.csv" if name != "vehicle" else "vehicle.yaml",
                    SPECS.get(name), **kw)


#: every kit file kind, in the order of KIT.md's layout
KINDS: dict[str, FileKind] = {k.name: k for k in [
    _kind("engine_map", "fev", steady={"hold": ("speed_rpm", "torque_Nm"),
                                       "monitor": ("fuel_g_per_s", "throttle_pct"), "setpoints": ("kind",)},
          resampled="residual bootstrap (fuel, motoring torque)"),
    _kind("engine_spindown", "fev", series=True, resampled="residual bootstrap (speed)"),
    _kind("trans_efficiency", "fev",
          steady={"hold": ("input_speed_rpm", "input_torque_Nm"),
                  "monitor": ("output_speed_rpm", "output_torque_Nm", "oil_temp_C", "line_pressure_bar"),
                  "setpoints": ("gear",)},
          resampled="residual bootstrap per gear, temperature, pressure"),
    _kind("trans_spin_loss", "fev",
          steady={"hold": ("input_speed_rpm",), "monitor": ("loss_torque_Nm", "oil_temp_C", "line_pressure_bar"),
                  "setpoints": ("gear",)},
          resampled="residual bootstrap per gear, temperature, pressure"),
    _kind("torque_converter", "fev",
          steady={"hold": ("input_speed_rpm", "speed_ratio"), "monitor": ("input_torque_Nm", "output_torque_Nm"),
                  "setpoints": ()},
          resampled="wild bootstrap (torques)"),
    _kind("vehicle", "epa"),
    _kind("test_results", "epa", optional=True),
    _kind("reference_models", "epa", optional=True),
    _kind("wot_dyno", "epa"),
    _kind("line_pressure", "epa", series=True, resampled="residual bootstrap per gear"),
    _kind("coastdown_drive", "epa", series=True, resampled="residual bootstrap per run"),
    _kind("shift_points", "epa"),
    _kind("accessory_load", "epa", series=True, resampled="case bootstrap of tests per test weight and cycle"),
    _kind("fuel_meter", "epa", resampled="case bootstrap of tests"),
]}

#: file kinds and where they live by default (lab folder, file name)
KIT_FILES: dict[str, tuple[str, str]] = {k.name: (k.lab, k.file_name) for k in KINDS.values()}
#: kinds a kit may lack
OPTIONAL_FILES = frozenset(k.name for k in KINDS.values() if k.optional)
#: stand kinds a continuous log may stand in for, with the roles of their channels
STEADY_ROLES: dict[str, dict[str, tuple[str, ...]]] = {k.name: k.steady for k in KINDS.values() if k.steady}
