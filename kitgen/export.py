"""Export a kit as a lab would have written it ("export as lab X").

A kit in the project's own dialect (``docs/kit.md``) is rewritten the way
test cells, loggers and spreadsheets write their files: other delimiters and
decimal marks, Latin-1 or UTF-16 text, a preamble of metadata lines, a units
row or units inside the header names, the lab's own column names and units
(fuel in kg/h or L/h, speed in 1/min, temperatures in °F), coded values
(``Volllast``, ``hoch``, gear ``D3``), one file per test, workbooks, ASAM MDF
logs with channel groups at their own rates and continuous stand logs in place
of averaged points. The exported kit's ``vehicle.yaml`` says only what a user
of that lab would have to say (names, value maps, what cannot be detected), so
reading it exercises the pipeline's detection; the tests check that it reads
back to the plain kit's data (``tests/test_lab_export.py``).

Every style is a :class:`LabStyle` in :data:`STYLES`; ``python -m
kitgen.export SRC_VEHICLE DST_VEHICLE --style NAME [--root ROOT]`` writes one.
The exported files carry the plain kit's numbers: text cells are the original
cells (only the decimal mark changes), so a style without unit conversions
reads back exactly; a converted unit reads back within rounding (1e-12).
"""

from __future__ import annotations

import argparse
import dataclasses
import shutil
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import pandas as pd
import yaml

from pipeline.kit.schema import KIT_FILES

#: our column -> a lab's name, in two lab languages (test-cell exports in English and German)
NAMES_EN: dict[str, str] = {
    "speed_rpm": "Engine Speed", "torque_Nm": "Engine Torque", "fuel_g_per_s": "Fuel Flow",
    "throttle_pct": "Throttle Position", "kind": "Point Type", "time_s": "Time", "gear": "Gear",
    "oil_temp_C": "Oil Temp", "line_pressure_bar": "Line Pressure", "input_speed_rpm": "Input Speed",
    "input_torque_Nm": "Input Torque", "output_speed_rpm": "Output Speed", "output_torque_Nm": "Output Torque",
    "loss_torque_Nm": "Drag Torque", "speed_ratio": "Speed Ratio", "vehicle_speed_mph": "Vehicle Speed",
    "engine_speed_rpm": "Engine Speed", "engine_torque_Nm": "Engine Torque", "brake": "Brake Switch",
    "pedal_pct": "Pedal", "direction": "Shift Direction", "from_gear": "From Gear", "to_gear": "To Gear",
    "voltage_V": "Battery Voltage", "current_A": "Alternator Current", "bag_fuel_g": "Bag Fuel",
    "meter_fuel_g": "Meter Fuel",
}
NAMES_DE: dict[str, str] = {
    "speed_rpm": "Drehzahl", "torque_Nm": "Drehmoment", "fuel_g_per_s": "Kraftstoffverbrauch",
    "throttle_pct": "Drosselklappe", "kind": "Messart", "time_s": "Zeit", "gear": "Gang",
    "oil_temp_C": "Öltemperatur", "line_pressure_bar": "Systemdruck", "input_speed_rpm": "Antriebsdrehzahl",
    "input_torque_Nm": "Antriebsmoment", "output_speed_rpm": "Abtriebsdrehzahl",
    "output_torque_Nm": "Abtriebsmoment", "loss_torque_Nm": "Schleppmoment", "speed_ratio": "Drehzahlverhältnis",
    "vehicle_speed_mph": "Fahrgeschwindigkeit", "engine_speed_rpm": "Motordrehzahl",
    "engine_torque_Nm": "Motormoment", "brake": "Bremse", "pedal_pct": "Fahrpedal", "direction": "Richtung",
    "from_gear": "von Gang", "to_gear": "nach Gang", "voltage_V": "Spannung", "current_A": "Strom",
    "bag_fuel_g": "Beutel Kraftstoff", "meter_fuel_g": "Messgerät Kraftstoff",
}

#: coded values a German test cell writes: our value -> theirs
VALUES_DE: dict[str, dict[str, str]] = {
    "kind": {"map": "Kennfeld", "full_load": "Volllast", "motoring": "Schlepp"},
    "direction": {"up": "hoch", "down": "runter"},
}


#: channel names a data logger gives (our column -> the logger's channel)
CHANNELS: dict[str, str] = {
    "time_s": "time_s", "gear": "Gear", "engine_torque_Nm": "EngTrq", "line_pressure_bar": "LinePrs",
    "brake": "BrkSw", "speed_rpm": "EngSpd", "torque_Nm": "EngTrqCAN", "vehicle_speed_mph": "VehSpd",
}


@dataclasses.dataclass(frozen=True)
class LabUnit:
    """A unit a lab writes a column in: ``theirs = ours * scale + offset``, or a fuel volume (flow) by density."""

    unit: str
    scale: float = 1.0
    offset: float = 0.0
    fuel_volume: bool = False  # theirs = ours / (density [kg/L] * 1000) * scale (scale: litres -> their volume)


#: units labs use for our columns
KG_PER_H = LabUnit("kg/h", 3.6)
L_PER_H = LabUnit("l/h", 3600.0, fuel_volume=True)
PER_MIN = LabUnit("1/min")
DEG_F = LabUnit("degF", 1.8, 32.0)
KPA = LabUnit("kPa", 100.0)
KMH = LabUnit("km/h", 1.609344)


@dataclasses.dataclass(frozen=True)
class LabStyle:
    """How one lab writes its files.

    Attributes
    ----------
    name : str
    delimiter, decimal, encoding, line_ending : str
        The text dialect (``encoding`` a Python codec: ``utf-8``, ``utf-8-sig``, ``cp1252``, ``utf-16``).
    preamble : tuple of (str, str)
        ``key: value`` lines above the header (the test cell's metadata).
    units : {"none", "row", "brackets", "parens", "dunder"}
        Where the units go: nowhere (``columns:`` states them), a units row under the header, or inside
        the header names (``Name [unit]``, ``Name (unit)``, ``Name__unit``).
    names : mapping
        Our column -> the lab's name (absent: our name is kept).
    lab_units : mapping
        Our column -> the :class:`LabUnit` the lab writes it in.
    values : mapping
        Our column -> {our value: theirs} (coded values).
    gear_prefix : str
        Gear numbers written as ``<prefix><n>`` (``D3``), mapped back by ``values:``.
    state_dialect : bool
        Write the dialect into ``vehicle.yaml`` (a stated dialect always wins) instead of leaving it to detection.
    split : mapping
        Kind -> the column whose values each get a file of their own (one file per test); the column is
        then left out of the files and given by the file's name (``from_name``).
    split_metadata : mapping
        Kind -> {column: preamble key}: columns constant within each split file, written as a ``key: value``
        line above its header instead (``from_metadata``).
    formats : mapping
        Kind -> ``xlsx``, ``mf4`` or ``log`` (a continuous stand log in place of averaged points).
    """

    name: str
    delimiter: str = ","
    decimal: str = "."
    encoding: str = "utf-8"
    line_ending: str = "\n"
    preamble: tuple[tuple[str, str], ...] = ()
    units: str = "none"
    names: Mapping[str, str] = dataclasses.field(default_factory=dict)
    lab_units: Mapping[str, LabUnit] = dataclasses.field(default_factory=dict)
    values: Mapping[str, Mapping[str, str]] = dataclasses.field(default_factory=dict)
    gear_prefix: str = ""
    state_dialect: bool = False
    decoy_rows: bool = False  # preamble rows shaped like a header and a data row: only a stated header_line reads it
    drift: bool = True  # in a stand log, one point's first monitored channel drifts 5 % (it must be rejected)
    split: Mapping[str, str] = dataclasses.field(default_factory=dict)
    split_metadata: Mapping[str, Mapping[str, str]] = dataclasses.field(default_factory=dict)
    formats: Mapping[str, str] = dataclasses.field(default_factory=dict)

    @property
    def exact(self) -> bool:
        """Whether the kit reads back to exactly the plain kit's numbers (no unit converted)."""
        return not self.lab_units and not any(f == "log" for f in self.formats.values())


STYLES: dict[str, LabStyle] = {s.name: s for s in [
    # a DAQ's ASCII export: tab, CRLF, metadata lines, a units row under English names
    LabStyle("daq_ascii", delimiter="\t", line_ending="\r\n", units="row", names=NAMES_EN,
             preamble=(("Test cell", "ECD-3"), ("Operator", "A. Lab"), ("Date", "2013-05-02"))),
    # a German test cell: semicolons, decimal commas, Windows-1252 text, units in brackets, coded values
    LabStyle("german_csv", delimiter=";", decimal=",", encoding="cp1252", units="brackets", names=NAMES_DE,
             values=VALUES_DE, gear_prefix="G"),
    # the same lab with a fuel meter in l/h (volume flow: the map fuel's density converts it), kg/h elsewhere,
    # speeds in 1/min and oil in degF
    LabStyle("german_units", delimiter=";", decimal=",", encoding="cp1252", units="brackets", names=NAMES_DE,
             values=VALUES_DE, lab_units={"fuel_g_per_s": L_PER_H, "oil_temp_C": DEG_F,
                                          "line_pressure_bar": KPA, "input_speed_rpm": PER_MIN}),
    # an automation system's channel names with the unit after a double underscore, UTF-8 with a BOM, CR
    LabStyle("dunder_bom", encoding="utf-8-sig", line_ending="\r", units="dunder",
             names={k: v.replace(" ", "_") for k, v in NAMES_EN.items()}, preamble=(("Project", "teardown"),)),
    # UTF-16 text with units in parentheses, fuel in kg/h
    LabStyle("utf16_parens", delimiter="\t", encoding="utf-16", units="parens", names=NAMES_EN,
             lab_units={"fuel_g_per_s": KG_PER_H}),
    # everything stated in vehicle.yaml: a stated dialect wins over detection
    LabStyle("stated", delimiter="|", decimal=",", encoding="latin-1", units="row", state_dialect=True,
             preamble=(("Rig", "T1"),), decoy_rows=True),
    # workbooks: the stand files and the fuel meter rows on sheet "Data" of an .xlsx, a notes sheet beside it
    LabStyle("workbook", units="row", names=NAMES_EN, preamble=(("Test cell", "TC-4"), ("Date", "2013-05-02")),
             formats={k: "xlsx" for k in ("engine_map", "trans_efficiency", "trans_spin_loss", "torque_converter",
                                          "wot_dyno", "fuel_meter", "shift_points")}),
    # a data logger: the in-car line-pressure log and the spin-down as MDF 4 with groups at their own rates
    LabStyle("logger", formats={"line_pressure": "mf4", "engine_spindown": "mf4"},
             names={k: v for k, v in CHANNELS.items() if k != "time_s"}),
    # one file per test (electrical logs, fuel meter rows) and per coastdown weight
    LabStyle("per_test", delimiter=";", units="brackets", names=NAMES_EN,
             split={"accessory_load": "test_id", "fuel_meter": "test_id", "coastdown_drive": "test_weight"},
             split_metadata={"accessory_load": {"test_weight": "Inertia class", "cycle": "Cycle"}}),
    # continuous stand logs (10 Hz: ramps, settling, holds, one drifting point each) for the four stand files
    LabStyle("stand_logs", delimiter="\t", units="row", names=NAMES_EN, preamble=(("Rig", "ECD-3"),),
             formats={k: "log" for k in ("engine_map", "trans_efficiency", "trans_spin_loss", "torque_converter")}),
    # a lab that does all of it at once: German text, workbooks for two stands, an MDF log, one file per test
    LabStyle("mixed", delimiter=";", decimal=",", encoding="cp1252", units="brackets", names=NAMES_DE,
             values=VALUES_DE, gear_prefix="G", split={"accessory_load": "test_id", "fuel_meter": "test_id"},
             split_metadata={"accessory_load": {"test_weight": "Prüfmasse", "cycle": "Zyklus"}},
             formats={"engine_map": "xlsx", "torque_converter": "xlsx", "line_pressure": "mf4"}),
]}


# ---------------------------------------------------------------------------
# writing


def _cell_text(text: str, style: LabStyle) -> str:
    return text.replace(".", ",") if style.decimal == "," and _is_decimal(text) else text


def _is_decimal(text: str) -> bool:
    t = text.strip().lstrip("+-")
    if "." not in t:
        return False
    try:
        float(t)
    except ValueError:
        return False
    return True


def _number_text(x: float) -> str:
    return repr(float(x))


def lab_frame(frame: pd.DataFrame, style: LabStyle, fuels: Mapping[str, float], kind: str,
              map_fuel: str, fmt: str | None = None) -> tuple[pd.DataFrame, dict[str, str | None]]:
    """The plain kit's table (text cells) in the lab's names, units and coded values.

    Parameters
    ----------
    frame : pandas.DataFrame
        The plain file read as text (``dtype=str``).
    style : LabStyle
    fuels : mapping
        Fuel name -> density [kg/L], for fuel volumes.
    kind : str
        The file kind (the engine map's fuel is the map fuel).
    map_fuel : str
    fmt : str, optional
        The file's format: a logger (``mf4``) writes gears as numbers, never coded.

    Returns
    -------
    frame : pandas.DataFrame
        Text cells, columns in the lab's names.
    units : dict
        The lab's column name -> its unit (``None`` for a unit-less column).
    """
    from pipeline import units as U

    out = pd.DataFrame(index=frame.index)
    units: dict[str, str | None] = {}
    for col in frame.columns:
        cells = frame[col].astype(str)
        lab_unit = style.lab_units.get(col)
        if lab_unit is not None:
            x = pd.to_numeric(cells).astype(float)
            if lab_unit.fuel_volume:
                density = fuels[map_fuel if kind == "engine_map" else "vehicle"]
                x = x / (density * 1000.0) * lab_unit.scale
            else:
                x = x * lab_unit.scale + lab_unit.offset
            cells = x.map(_number_text)
        if col in style.values:
            cells = cells.map(lambda v, m=style.values[col]: m.get(v, v))
        if style.gear_prefix and col in ("gear", "from_gear", "to_gear") and fmt != "mf4":
            cells = cells.map(lambda v: f"{style.gear_prefix}{v}")
        cells = cells.map(lambda v: _cell_text(v, style))
        name = style.names.get(col, col)
        out[name] = cells
        our_unit = U.unit_of(col)
        spelled = {"C": "°C"}.get(U.OUR_SPELLING.get(our_unit or ""), U.OUR_SPELLING.get(our_unit or ""))
        units[name] = lab_unit.unit if lab_unit is not None else (spelled if our_unit else None)
    return out, units


def _header(name: str, unit: str | None, style: LabStyle) -> str:
    if unit is None or style.units in ("none", "row"):
        return name
    return {"brackets": f"{name} [{unit}]", "parens": f"{name} ({unit})", "dunder": f"{name}__{unit}"}[style.units]


def write_text_table(path: Path, frame: pd.DataFrame, units: Mapping[str, str | None], style: LabStyle,
                     preamble: tuple[tuple[str, str], ...] = ()) -> int:
    """Write a lab table as delimited text in the style's dialect (preamble, header, units row, data).

    Returns
    -------
    int
        The header's 1-based line.
    """
    d = style.delimiter
    lines = [f"{k}: {v}" for k, v in (*style.preamble, *preamble)]
    if style.decoy_rows:  # a setpoint table above the data, as some rigs write: as wide as the data
        lines.append(d.join(["Setpoint"] + [f"channel {i}" for i in range(1, len(frame.columns))]))
        lines.append(d.join(["Nominal"] + ["0"] * (len(frame.columns) - 1)))
    if lines:
        lines.append("")
    header_line = len(lines) + 1
    lines.append(d.join(_header(c, units.get(c), style) for c in frame.columns))
    if style.units == "row":
        lines.append(d.join(units.get(c) or "-" for c in frame.columns))
    for row in frame.itertuples(index=False):
        lines.append(d.join(row))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes((style.line_ending.join(lines) + style.line_ending).encode(style.encoding))
    return header_line


def _columns_entry(kind: str, frame: pd.DataFrame, style: LabStyle, fmt: str | None = None) -> dict:
    """The ``columns:`` block a user of this lab writes: names, units the file does not state, value maps."""
    entry: dict = {}
    for col in frame.columns:
        e: dict = {}
        if col in style.names:
            e["name"] = style.names[col]
        lab_unit = style.lab_units.get(col)
        if lab_unit is not None and style.units == "none":
            e["unit"] = lab_unit.unit
        if col in style.values:
            e["values"] = {theirs: ours for ours, theirs in style.values[col].items()}
        if style.gear_prefix and col in ("gear", "from_gear", "to_gear") and fmt != "mf4":
            gears = sorted({int(g) for g in frame[col].astype(str) if g.strip().isdigit()})
            e["values"] = {f"{style.gear_prefix}{g}": g for g in gears}
        if e:
            entry[col] = e
    return entry


def _dialect_entry(style: LabStyle, header_line: int) -> dict:
    return {"delimiter": style.delimiter, "decimal": style.decimal, "encoding": style.encoding,
            "units_row": style.units == "row", "header_line": header_line}


# ---------------------------------------------------------------------------
# the kit


def _file_name(kind: str, fmt: str | None, style: LabStyle) -> str:
    ext = {"xlsx": ".xlsx", "mf4": ".mf4"}.get(fmt or "", ".txt" if style.delimiter == "\t" else ".csv")
    return f"{kind}{ext}"


def _numbers(frame: pd.DataFrame, style: LabStyle) -> pd.DataFrame:
    """Text cells as numbers where every cell of a column is one (a workbook or a log stores numbers as numbers,
    whatever decimal mark the lab's text files use)."""
    out = frame.copy()
    for col in out.columns:
        if style.decimal == ",":
            out[col] = out[col].str.replace(",", ".", regex=False)
        num = pd.to_numeric(out[col], errors="coerce")
        if num.notna().all():
            whole = (num == num.round()).all() and not out[col].str.contains(r"[.eE]").any()
            out[col] = num.astype("int64") if whole else num.astype(float)
    return out


def write_workbook(path: Path, frame: pd.DataFrame, units: Mapping[str, str | None], style: LabStyle,
                   kind: str) -> dict:
    """A lab table as an ``.xlsx`` workbook: sheet ``Data`` (a preamble, the header, a units row, the data) and
    a notes sheet; returns the ``files:`` keys a user states."""
    from kitgen.export_binary import write_xlsx

    notes = pd.DataFrame({"Note": [f"{kind} exported by kitgen.export", "data on sheet Data"]})
    write_xlsx(path, _numbers(frame, style), sheet="Data", units={c: u or "-" for c, u in units.items()},
               preamble=[(k, v) for k, v in style.preamble], extra_sheets={"Notes": notes})
    return {"sheet": "Data"}


def _on_change(t, values) -> list[int]:
    """Samples at which a discrete signal changes, with the first and the last (a CAN-style change log)."""
    idx = [0] + [i for i in range(1, len(values)) if values[i] != values[i - 1]]
    return sorted(set(idx + [len(values) - 1]))


def write_logger(path: Path, frame: pd.DataFrame, units: Mapping[str, str | None], style: LabStyle,
                 kind: str) -> dict:
    """A time series as an ASAM MDF 4 log: the float channels in one group at the log's rate, each whole-number
    channel (gear, brake) in a group of its own sampled only when it changes (and at the first and last
    sample), and a slow extra channel at a tenth of the rate, as data loggers write them."""
    from kitgen.export_binary import write_mf4

    num = _numbers(frame, style)
    time = style.names.get("time_s", "time_s")
    num = num.rename(columns={time: "time_s"})
    t = num["time_s"].to_numpy(dtype=float)
    whole = [c for c in num.columns if c != "time_s" and pd.api.types.is_integer_dtype(num[c])]
    floats = [c for c in num.columns if c != "time_s" and c not in whole]
    groups = [(num[["time_s", *floats]], {c: units.get(c) or "" for c in floats})]
    for c in whole:
        groups.append((num.iloc[_on_change(t, num[c].to_numpy())][["time_s", c]], {}))
    groups.append((num.iloc[::10][["time_s"]].assign(OilTemp=80.0), {"OilTemp": "degC"}))
    write_mf4(path, groups)
    return {}


#: writers for the binary formats and the stand logs, by format: (path, lab frame, units, style, kind) -> the
#: keys of the ``files:`` entry a user writes for them; ``log`` comes from kitgen.export_logs
BINARY_WRITERS: dict[str, Callable] = {"xlsx": write_workbook, "mf4": write_logger}


def export_kit(root: str | Path, vehicle: str, new_vehicle: str, style: LabStyle | str,
               dst_root: str | Path | None = None) -> Path:
    """Write ``raw/<lab>/<new_vehicle>/`` from ``raw/<lab>/<vehicle>/`` as the lab of ``style`` would.

    Parameters
    ----------
    root : path
        The project folder holding the plain kit.
    vehicle : str
        The plain kit.
    new_vehicle : str
        The exported kit's name.
    style : LabStyle or str
        How the lab writes (a name of :data:`STYLES`).
    dst_root : path, optional
        Where to write (default: ``root``).

    Returns
    -------
    Path
        The exported kit's ``vehicle.yaml``.
    """
    style = STYLES[style] if isinstance(style, str) else style
    root, dst_root = Path(root), Path(dst_root or root)
    src_epa = root / "raw" / "epa" / vehicle
    config = yaml.safe_load((src_epa / "vehicle.yaml").read_text(encoding="utf-8"))
    fuels = {name: float(f["density_kg_per_L"]["value"] if isinstance(f["density_kg_per_L"], dict)
                         else f["density_kg_per_L"]) for name, f in config["fuels"].items()}
    map_fuel = config["engine"].get("map_fuel", "map")
    map_fuel = map_fuel["value"] if isinstance(map_fuel, dict) else map_fuel
    files: dict = {}
    columns: dict = {}
    renamed: dict[str, list[str]] = {}
    dst_epa = dst_root / "raw" / "epa" / new_vehicle
    logs: dict[str, pd.DataFrame] = {}
    for kind, (lab, name) in KIT_FILES.items():
        src = root / "raw" / lab / vehicle / name
        if kind == "vehicle" or not src.is_file():
            continue
        plain = pd.read_csv(src, dtype=str, keep_default_na=False)
        fmt = style.formats.get(kind)
        split = style.split.get(kind)
        out_dir = dst_root / "raw" / lab / new_vehicle
        rel = Path("..") / ".." / lab / new_vehicle if lab != "epa" else Path(".")
        entry: dict = {}
        if split is not None:
            names = []
            meta_cols = dict(style.split_metadata.get(kind, {}))
            for value, part in plain.groupby(split, sort=False):
                lines = tuple((key, str(part[col].iloc[0])) for col, key in meta_cols.items())
                frame, units = lab_frame(part.drop(columns=[split, *meta_cols]), style, fuels, kind, map_fuel)
                fname = f"{kind}_{value}{'.txt' if style.delimiter == chr(9) else '.csv'}"
                write_text_table(out_dir / kind / fname, frame, units, style, lines)
                names.append(f"{kind}/{fname}")
            entry = {"path": (rel / kind / f"{kind}_*{Path(names[0]).suffix}").as_posix(),
                     "from_name": f"{kind}_{{{split}}}{Path(names[0]).suffix}"}
            if meta_cols:
                entry["from_metadata"] = meta_cols
            renamed[name] = names
        else:
            frame, units = lab_frame(plain, style, fuels, kind, map_fuel, fmt)
            fname = _file_name(kind, fmt, style)
            header_line = None
            if fmt == "log":  # a continuous stand log in place of the averaged points
                from kitgen.export_logs import Drift, stand_log
                from pipeline.kit.readers import STEADY_ROLES

                numeric = plain.apply(lambda c: pd.to_numeric(c) if c.name not in ("kind",) else c)
                # the middle point's first monitored channel drifts (a spin loss of 1-3 Nm by 15 %: 5 % of it would
                # stay inside the drift floor of the criteria, as it should)
                frac = 0.15 if kind == "trans_spin_loss" else 0.05
                drift = Drift(len(numeric) // 2, STEADY_ROLES[kind]["monitor"][0], frac) if style.drift else None
                log = stand_log(numeric, hold=STEADY_ROLES[kind]["hold"], drift=drift, seed=len(kind))
                for c in numeric.columns:  # a settling transient does not carry a sensor below its physical 0
                    if pd.api.types.is_float_dtype(log[c]) and (numeric[c] >= 0).all():
                        log[c] = log[c].clip(lower=0.0)
                text = log.apply(lambda c: c.map(_number_text) if pd.api.types.is_float_dtype(c) else c.astype(str))
                frame, units = lab_frame(text, style, fuels, kind, map_fuel)
                header_line = write_text_table(out_dir / fname, frame, units, style)
                logs[kind] = log
            elif fmt in BINARY_WRITERS:
                out_dir.mkdir(parents=True, exist_ok=True)
                entry = BINARY_WRITERS[fmt](out_dir / fname, frame, units, style, kind) or {}
            elif fmt is not None:
                raise KeyError(f"no writer for format {fmt!r} (import kitgen.export_binary / export_logs)")
            else:
                header_line = write_text_table(out_dir / fname, frame, units, style)
            if fname != name or style.state_dialect or entry:
                entry = {"path": (rel / fname).as_posix(), **entry}
            renamed[name] = [fname]
            if style.state_dialect and header_line is not None:
                entry["dialect"] = _dialect_entry(style, header_line)
        if entry:
            files[kind] = entry if set(entry) != {"path"} else entry["path"]
        col = _columns_entry(kind, logs.get(kind, plain).astype(str), style, fmt)
        if col:
            columns[kind] = col
    if dst_epa.resolve() != src_epa.resolve():
        for extra in ("README.md",):
            if (src_epa / extra).is_file():
                shutil.copyfile(src_epa / extra, dst_epa / extra)
        for sub in ("traces", "cycles"):
            if (src_epa / sub).is_dir():
                shutil.copytree(src_epa / sub, dst_epa / sub, dirs_exist_ok=True)
    _write_provenance(src_epa / "provenance.yaml", dst_epa / "provenance.yaml", renamed, style)
    config["files"] = files
    config["columns"] = columns
    config["description"] = f"{config.get('description', '')} (exported as lab style {style.name})".strip()
    text = f"# {new_vehicle}: the kit {vehicle} exported as lab style {style.name!r} by kitgen.export\n"
    text += yaml.safe_dump(config, sort_keys=False, allow_unicode=True, width=120)
    (dst_epa / "vehicle.yaml").write_text(text, encoding="utf-8")
    return dst_epa / "vehicle.yaml"


def _write_provenance(src: Path, dst: Path, renamed: Mapping[str, list[str]], style: LabStyle) -> None:
    if not src.is_file():
        return
    prov = yaml.safe_load(src.read_text(encoding="utf-8")) or {}
    files = {}
    for name, entry in (prov.get("files") or {}).items():
        for new in renamed.get(name, [name]):
            files[Path(new).name if "/" not in new else new] = {
                **entry, "notice": f"{entry.get('notice', '')}; rewritten as lab style {style.name} by kitgen.export"}
    prov["files"] = files
    text = "# written by kitgen.export from the plain kit's provenance.yaml\n"
    dst.write_text(text + yaml.safe_dump(prov, sort_keys=False, allow_unicode=True, width=120), encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m kitgen.export", description=__doc__.splitlines()[0])
    ap.add_argument("vehicle")
    ap.add_argument("new_vehicle")
    ap.add_argument("--style", required=True, choices=sorted(STYLES))
    ap.add_argument("--root", default=".")
    a = ap.parse_args(argv)
    print(export_kit(a.root, a.vehicle, a.new_vehicle, a.style))
    return 0


if __name__ == "__main__":
    sys.exit(main())
