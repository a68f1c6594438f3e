"""Physical plausibility bounds: unit mistakes in committed kits are caught, named and fixed by the hint.

Every corruption below starts from a copy of a committed kit (``raw/*/malibu``, ``raw/*/synth8``) in a
temporary folder and rewrites one column as a lab would have logged it in another unit. The expected
line, found value and fix are computed in the test from the clean file (the row holding the largest or
smallest value) and the exact unit factor (NIST SP 811), never copied from the code under test. A
kit that cannot be found fails (the committed kits are part of the project).
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.kit import plausibility
from pipeline.errors import KitError
from pipeline.kit.schema import load_kit
from pipeline.kit.readers import read, validate

ROOT = Path(__file__).resolve().parent.parent
LBF_FT_NM = 4.4482216152605 * 0.3048  # N·m per lbf·ft (NIST SP 811)
RPM_PER_RAD_S = 60 / (2 * math.pi)
PSI_BAR = 4.4482216152605 / 0.0254**2 * 1e-5  # bar per psi
MILE_KM = 1.609344


def kit_copy(tmp_path: Path, vehicle: str) -> Path:
    """Copy a committed kit into ``tmp_path/raw``; return the new project root."""
    for lab in ("fev", "epa"):
        src = ROOT / "raw" / lab / vehicle
        assert src.is_dir(), f"committed kit missing: {src}"
        shutil.copytree(src, tmp_path / "raw" / lab / vehicle)
    return tmp_path


def kit_file(root: Path, vehicle: str, name: str) -> Path:
    lab = "fev" if name in ("engine_map.csv", "engine_spindown.csv", "trans_efficiency.csv", "trans_spin_loss.csv",
                            "torque_converter.csv") else "epa"
    return root / "raw" / lab / vehicle / name


def rewrite(path: Path, column: str, fn) -> pd.DataFrame:
    """Rewrite one column through ``fn``; return the clean table (index = file line)."""
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    clean = pd.read_csv(path)
    clean.index = clean.index + 2
    df[column] = [f"{fn(float(x)):.8g}" for x in df[column]]
    df.to_csv(path, index=False, lineterminator="\n")
    return clean


def declare_columns(root: Path, vehicle: str, entry: str) -> None:
    p = root / "raw" / "epa" / vehicle / "vehicle.yaml"
    text = p.read_text(encoding="utf-8")
    assert "\ncolumns: {}\n" in text
    p.write_text(text.replace("\ncolumns: {}\n", f"\n{entry}\n"), encoding="utf-8")


def add_yaml(root: Path, vehicle: str, block: str) -> None:
    p = root / "raw" / "epa" / vehicle / "vehicle.yaml"
    p.write_text(p.read_text(encoding="utf-8") + block, encoding="utf-8")


def only_problem(root: Path, vehicle: str) -> KitError:
    found = validate(load_kit(vehicle, root))
    assert len(found) == 1, [str(e) for e in found]
    return found[0]


@pytest.mark.parametrize("vehicle", ["malibu", "synth8"])
def test_committed_kits_pass_every_bound(vehicle):
    kit = load_kit(vehicle, ROOT)
    assert validate(kit) == []
    assert plausibility.audit_kit(kit) == []  # nothing accepted, nothing read


def test_every_bound_has_its_reason_source_and_a_measure():
    for b in plausibility.BOUNDS.values():
        assert b.reason and b.source and b.checks and b.unit, b.name
        assert b.low is None or b.high is None or b.low < b.high, b.name
        if b.where not in ("vehicle.yaml", "derived"):
            assert b.name in plausibility.MEASURES, b.name
    assert set(plausibility.MEASURES) <= set(plausibility.BOUNDS)


# ---------------------------------------------------------------------------
# the two reported failures


def test_spindown_in_rad_s_is_caught_with_the_fix(tmp_path):
    """Issue 11 (a): synth8's spin-down speeds written in rad/s under the rpm header.

    Found: highest spin-down speed / highest map speed = (max rpm x 2 pi / 60) / max map rpm, computed
    here from the clean files (5795.9 rpm -> 606.9 rad/s against 6607.5 rpm: 0.0919).
    """
    root = kit_copy(tmp_path, "synth8")
    clean = rewrite(kit_file(root, "synth8", "engine_spindown.csv"), "speed_rpm", lambda x: x / RPM_PER_RAD_S)
    map_max = pd.read_csv(kit_file(root, "synth8", "engine_map.csv"))["speed_rpm"].max()
    e = only_problem(root, "synth8")
    assert e.file.endswith("raw/fev/synth8/engine_spindown.csv")
    assert e.column == "speed_rpm"
    assert e.line == int(clean["speed_rpm"].idxmax())
    assert e.found == f"{clean['speed_rpm'].max() / RPM_PER_RAD_S / map_max:.4g}"
    assert "spin-down start (highest) speed / highest speed of the engine map in [0.3, 1.5]" in e.expected
    assert ("the values fit rad/s written under the rpm header of 'speed_rpm'" in e.expected
            and "columns: {engine_spindown: {speed_rpm: {name: speed_rpm, unit: rad/s}}}" in e.expected)
    declare_columns(root, "synth8", "columns: {engine_spindown: {speed_rpm: {name: speed_rpm, unit: rad/s}}}")
    assert validate(load_kit("synth8", root)) == []


def test_inertia_fitted_on_rad_s_speeds_is_caught_where_it_is_made(tmp_path):
    """The derived check stops the inertia rule too: the issue measured 1.58 kg m2 (true 0.165) for 1.8 L."""
    from pipeline.derive.inertia import fit_spindown_inertia

    root = kit_copy(tmp_path, "synth8")
    rewrite(kit_file(root, "synth8", "engine_spindown.csv"), "speed_rpm", lambda x: x / RPM_PER_RAD_S)
    add_yaml(root, "synth8", "plausibility: {accept: {engine_spindown.start_speed: {reason: \"test: let it through\"}}}\n")
    kit = load_kit("synth8", root)
    df, meta = read(kit, "engine_spindown")
    fit = fit_spindown_inertia(df["time_s"], df["speed_rpm"], df["torque_Nm"], 50.0, meta["file"])
    assert fit.inertia_kgm2 > 1.0  # the wrong answer the issue reports (1.58 kg m2)
    with pytest.raises(KitError) as info:
        plausibility.check_inertia(kit, fit.inertia_kgm2, meta["file"])
    e = info.value
    assert e.file.endswith("engine_spindown.csv")
    assert "fitted engine + converter impeller inertia per litre of displacement in [0.015, 0.4] kg m2/L" in e.expected
    assert "speeds in rad/s under the rpm header" in e.expected
    assert "columns: {engine_spindown: {speed_rpm: {name: speed_rpm, unit: rad/s}}}" in e.expected
    assert e.found == f"{fit.inertia_kgm2 / 1.8:.4g} kg m2/L"


def test_map_fuel_in_kg_h_is_caught_with_the_fix(tmp_path):
    """Issue 11 (b): engine-map fuel in kg/h under the g/s header (the issue's min BSFC 860 g/kWh).

    Found: the largest brake efficiency T omega / (fuel LHV) of the firing rows, with fuel x 3.6, at
    the row where the clean file's efficiency peaks; LHV 43.2 MJ/kg is synth8's map fuel.
    """
    root = kit_copy(tmp_path, "synth8")
    clean = rewrite(kit_file(root, "synth8", "engine_map.csv"), "fuel_g_per_s", lambda x: x * 3.6)
    firing = clean[(clean["kind"] != "motoring") & (clean["torque_Nm"] > 0)]
    eff = firing["torque_Nm"] * firing["speed_rpm"] * 2 * math.pi / 60 / (firing["fuel_g_per_s"] * 3.6 * 43.2e3)
    e = only_problem(root, "synth8")
    assert e.file.endswith("raw/fev/synth8/engine_map.csv")
    assert (e.column, e.line, e.found) == ("fuel_g_per_s", int(eff.idxmax()), f"{eff.max():.4g}")
    assert "peak brake efficiency of the firing points" in e.expected and "in [0.2, 0.45]" in e.expected
    assert "columns: {engine_map: {fuel_g_per_s: {name: fuel_g_per_s, unit: kg/h}}}" in e.expected
    declare_columns(root, "synth8", "columns: {engine_map: {fuel_g_per_s: {name: fuel_g_per_s, unit: kg/h}}}")
    assert validate(load_kit("synth8", root)) == []


def test_gridded_map_in_kg_h_is_caught_where_it_is_made():
    """The engine rule's own check: min BSFC 860 g/kWh, peak efficiency 0.10 (issue 11's figures)."""
    kit = load_kit("synth8", ROOT)
    with pytest.raises(KitError) as info:
        plausibility.check_engine(kit, {"peak_efficiency": 0.10, "min_bsfc_map_fuel_g_per_kWh": 860.0},
                                  "raw/fev/synth8/engine_map.csv")
    assert "peak brake efficiency of the gridded map in [0.2, 0.45]" in info.value.expected
    assert "fuel in kg/h under the g/s header" in info.value.expected
    with pytest.raises(KitError, match=r"minimum BSFC .* in \[180, 450\] g/kWh.*kg/h"):
        plausibility.check_engine(kit, {"peak_efficiency": 0.36, "min_bsfc_map_fuel_g_per_kWh": 860.0}, "x.csv")
    assert plausibility.check_engine(kit, {"peak_efficiency": 0.36, "min_bsfc_map_fuel_g_per_kWh": 232.0},
                                     "x.csv") == []


# ---------------------------------------------------------------------------
# unit mistakes on other file kinds: (kit, file, column, factor on the clean numbers, unit, which row)

F_FROM_C = lambda x: x * 9 / 5 + 32  # noqa: E731


def _first_max(clean, col):
    return int(clean[col].idxmax())


UNIT_CASES = [
    ("trans oil in degF", "malibu", "trans_efficiency.csv", "oil_temp_C", F_FROM_C, "degF",
     lambda c: (_first_max(c, "oil_temp_C"), f"{F_FROM_C(c['oil_temp_C'].max()):.4g} C"),
     "stand oil temperature in [-40, 150] C"),
    ("spin-loss oil in degF", "synth8", "trans_spin_loss.csv", "oil_temp_C", F_FROM_C, "degF",
     lambda c: (_first_max(c, "oil_temp_C"), f"{F_FROM_C(c['oil_temp_C'].max()):.4g} C"),
     "stand oil temperature in [-40, 150] C"),
    ("coastdown in km/h", "synth8", "coastdown_drive.csv", "vehicle_speed_mph", lambda x: x * MILE_KM, "km/h",
     lambda c: (_first_max(c, "vehicle_speed_mph"), f"{c['vehicle_speed_mph'].max() * MILE_KM:.4g} mph"),
     "highest speed of a coastdown in [40, 100] mph"),
    ("converter speed in rad/s", "malibu", "torque_converter.csv", "input_speed_rpm", lambda x: x / RPM_PER_RAD_S,
     "rad/s", lambda c: (int(c["speed_ratio"].idxmin()),
                         f"{(c['input_speed_rpm'] / RPM_PER_RAD_S / np.sqrt(c['input_torque_Nm']))[c['speed_ratio'].idxmin()]:.4g} rpm/sqrt(Nm)"),
     "smallest capacity factor K"),
    ("converter input torque in lbf.ft", "synth8", "torque_converter.csv", "input_torque_Nm",
     lambda x: x / LBF_FT_NM, "lbf.ft",
     lambda c: (int(c.index[c["speed_ratio"] >= 0.85][0]),
                f"{c.loc[c['speed_ratio'] >= 0.85, 'output_torque_Nm'].sum() / (c.loc[c['speed_ratio'] >= 0.85, 'input_torque_Nm'].sum() / LBF_FT_NM):.4g}"),
     "torque ratio of the points at speed ratio 0.85 or more"),
    ("fuel meter in kg", "malibu", "fuel_meter.csv", "meter_fuel_g", lambda x: x / 1000, "kg",
     lambda c: (int((c["meter_fuel_g"] / c["bag_fuel_g"]).idxmin()),
                f"{(c['meter_fuel_g'] / 1000 / c['bag_fuel_g']).min():.4g}"),
     "meter fuel / bag fuel of a test in [0.85, 1.15]"),
    ("map speed in rad/s", "synth8", "engine_map.csv", "speed_rpm", lambda x: x / RPM_PER_RAD_S, "rad/s",
     lambda c: (_first_max(c, "speed_rpm"), f"{c['speed_rpm'].max() / RPM_PER_RAD_S:.4g} rpm"),
     "highest speed of the map in [3000, 12000] rpm"),
]


@pytest.mark.parametrize("case", UNIT_CASES, ids=[c[0] for c in UNIT_CASES])
def test_unit_mistake_is_named_and_its_hint_fixes_it(tmp_path, case):
    _, vehicle, name, column, fn, unit, where, expected = case
    root = kit_copy(tmp_path, vehicle)
    clean = rewrite(kit_file(root, vehicle, name), column, fn)
    e = only_problem(root, vehicle)
    line, found = where(clean)
    assert e.file.endswith(f"{vehicle}/{name}")
    assert e.line == line
    assert e.found == found
    assert expected in e.expected
    entry = f"columns: {{{name.removesuffix('.csv')}: {{{column}: {{name: {column}, unit: {unit}}}}}}}"
    assert f"the values fit {unit} written under the" in e.expected and entry in e.expected, e.expected
    declare_columns(root, vehicle, entry)  # the hint, applied as written, makes the kit valid
    assert validate(load_kit(vehicle, root)) == []


def test_wot_torque_in_lbf_ft_against_the_map(tmp_path):
    """wot_dyno torque in lbf.ft: its ratio to the map's full-load torque (interpolated) falls to ~0.74."""
    root = kit_copy(tmp_path, "malibu")
    clean = rewrite(kit_file(root, "malibu", "wot_dyno.csv"), "engine_torque_Nm", lambda x: x / LBF_FT_NM)
    m = pd.read_csv(kit_file(root, "malibu", "engine_map.csv"))
    fl = m[m["kind"] == "full_load"].sort_values("speed_rpm")
    ratio = clean["engine_torque_Nm"] / LBF_FT_NM / np.interp(clean["engine_speed_rpm"], fl["speed_rpm"], fl["torque_Nm"])
    e = only_problem(root, "malibu")
    assert e.file.endswith("malibu/wot_dyno.csv") and e.column == "engine_torque_Nm"
    assert (e.line, e.found) == (int(ratio.idxmin()), f"{ratio.min():.4g}")
    assert "columns: {wot_dyno: {engine_torque_Nm: {name: engine_torque_Nm, unit: lbf.ft}}}" in e.expected


def test_map_torque_in_lbf_ft_is_pointed_at_the_map(tmp_path):
    """Map torque in lbf.ft leaves the map's own efficiency plausible (0.36 x 0.74); the chassis dyno
    disagrees by 1.36 and the hint names the map's column, not the dyno's."""
    root = kit_copy(tmp_path, "synth8")
    rewrite(kit_file(root, "synth8", "engine_map.csv"), "torque_Nm", lambda x: x / LBF_FT_NM)
    e = only_problem(root, "synth8")
    assert e.file.endswith("synth8/wot_dyno.csv")
    assert float(e.found) > 1.3
    assert "columns: {engine_map: {torque_Nm: {name: torque_Nm, unit: lbf.ft}}}" in e.expected


def test_line_pressure_in_psi_gets_the_hint_from_the_wide_range(tmp_path):
    """155.9 psi (10.75 bar) breaks the reader's 100 bar range first; the hint offers psi only (kPa would
    put the pressures below the 0.5 bar line-pressure bound)."""
    root = kit_copy(tmp_path, "malibu")
    clean = rewrite(kit_file(root, "malibu", "line_pressure.csv"), "line_pressure_bar", lambda x: x / PSI_BAR)
    e = only_problem(root, "malibu")
    first_over = int((clean["line_pressure_bar"] / PSI_BAR > 100).idxmax())
    assert (e.column, e.line) == ("line_pressure_bar", first_over)
    assert "columns: {line_pressure: {line_pressure_bar: {name: line_pressure_bar, unit: psi}}}" in e.expected
    assert "kPa" not in e.expected


def test_mechanical_accessory_in_kW_and_road_load_in_lbf(tmp_path):
    """vehicle.yaml values: 0.04 (kW) under mechanical_W, and synth8's A of 118.6 N written as 26.66 lbf
    under target_A_N (A / (m g) = 26.66 / (1531 kg x 9.80665) = 0.00178 < 0.004)."""
    root = kit_copy(tmp_path, "synth8")
    p = root / "raw" / "epa" / "synth8" / "vehicle.yaml"
    text = p.read_text(encoding="utf-8")
    text = text.replace("mechanical_W: {value: 40.0,", "mechanical_W: {value: 0.04,")
    text = text.replace("target_A_N: {value: 118.6,", "target_A_N: {value: 26.66,")
    p.write_text(text, encoding="utf-8")
    lines = text.splitlines()
    problems = {e.column: e for e in validate(load_kit("synth8", root))}
    e = problems["accessories.mechanical_W"]
    assert e.line == next(i for i, s in enumerate(lines, 1) if "mechanical_W" in s)
    assert e.found == "0.04 W" and "kW written under _W" in e.expected
    e = problems["test_weights.etw.target_A_N"]
    assert e.line == next(i for i, s in enumerate(lines, 1) if "target_A_N" in s)
    assert e.found == f"{26.66 / (3375 * 0.45359237 * 9.80665):.4g}"
    assert "lbf written under target_A_N: use target_A_lbf" in e.expected


# ---------------------------------------------------------------------------
# accepting a bound on purpose


def _race_engine(root: Path) -> None:
    """Fuel x 0.75: the map's peak brake efficiency rises from 0.36 to 0.48 (beyond any production SI engine)."""
    rewrite(kit_file(root, "synth8", "engine_map.csv"), "fuel_g_per_s", lambda x: x * 0.75)


def test_an_accepted_bound_lets_the_kit_through_and_is_recorded(tmp_path):
    root = kit_copy(tmp_path, "synth8")
    _race_engine(root)
    assert "engine_map.peak_brake_efficiency" in only_problem(root, "synth8").expected
    reason = "prototype lean-burn engine, efficiency confirmed by the lab's own energy balance"
    add_yaml(root, "synth8", f"plausibility:\n  accept:\n    engine_map.peak_brake_efficiency: {{reason: \"{reason}\"}}\n"
                             f"    engine.peak_efficiency: {{reason: \"{reason}\"}}\n")
    kit = load_kit("synth8", root)
    assert validate(kit) == []
    records = {r["bound"]: r for r in plausibility.audit_kit(kit)}
    r = records["engine_map.peak_brake_efficiency"]
    assert r["reason"] == reason and r["file"].endswith("synth8/engine_map.csv") and float(r["found"]) > 0.45
    assert records["engine.peak_efficiency"]["found"].startswith("checked where the derived file is made")
    # the derived check: the accepted bound becomes a provenance event with the reason (min BSFC given
    # inside its bound here, to see the one event alone)
    events = plausibility.check_engine(kit, {"peak_efficiency": 0.48, "min_bsfc_map_fuel_g_per_kWh": 200.0}, "x")
    assert [e.action for e in events] == ["accepted"] and events[0].reason == reason
    assert events[0].data["found"] == 0.48
    # the accept covers its own bound only: 0.48 in a 43.2 MJ/kg fuel is 3600 / (0.48 x 43.2) = 174 g/kWh < 180
    with pytest.raises(KitError, match="engine.min_bsfc"):
        plausibility.check_engine(kit, {"peak_efficiency": 0.48, "min_bsfc_map_fuel_g_per_kWh": 174.0}, "x")


def test_accepting_another_bound_does_not_silence_this_one(tmp_path):
    root = kit_copy(tmp_path, "synth8")
    _race_engine(root)
    add_yaml(root, "synth8", "plausibility: {accept: {engine_map.fuel_per_rev_per_litre: {reason: \"not this one\"}}}\n")
    assert "engine_map.peak_brake_efficiency" in only_problem(root, "synth8").expected


@pytest.mark.parametrize("block, expected", [
    ("plausibility: {accept: {engine_map.peak_brake_eficiency: {reason: \"typo\"}}}\n",
     r"did you mean 'engine_map.peak_brake_efficiency'"),
    ("plausibility: {accept: {engine_map.peak_brake_efficiency: {reason: \"  \"}}}\n", r"pattern|at least 1"),
    ("plausibility: {accept: {engine_map.peak_brake_efficiency: {}}}\n", r"required"),
    ("plausibility: {ignore: [engine_map.peak_brake_efficiency]}\n", r"known key"),
])
def test_an_accept_needs_a_known_bound_and_a_reason(tmp_path, block, expected):
    root = kit_copy(tmp_path, "synth8")
    add_yaml(root, "synth8", block)
    with pytest.raises(KitError, match=expected) as info:
        load_kit("synth8", root)
    assert info.value.file.endswith("synth8/vehicle.yaml")
    assert info.value.line == len((root / "raw/epa/synth8/vehicle.yaml").read_text().splitlines())


# ---------------------------------------------------------------------------
# unusual but real cars


def _scale_engine(root: Path, displacement_L: float, torque_factor: float) -> None:
    """Give synth8 another engine: displacement, firing map/wot torque and fuel x ``torque_factor`` (same
    efficiency, same speeds); motoring torque and spin-down drag scaled with displacement (same friction
    MEP, same inertia per litre)."""
    p = root / "raw" / "epa" / "synth8" / "vehicle.yaml"
    p.write_text(p.read_text().replace("displacement_L: {value: 1.8,", f"displacement_L: {{value: {displacement_L},"))
    em = kit_file(root, "synth8", "engine_map.csv")
    df = pd.read_csv(em, dtype=str, keep_default_na=False)
    firing = df["kind"] != "motoring"
    for col in ("torque_Nm", "fuel_g_per_s"):
        x = df[col].astype(float)
        df[col] = [f"{v:.8g}" for v in np.where(firing, x * torque_factor, x * displacement_L / 1.8)]
    df.to_csv(em, index=False, lineterminator="\n")
    rewrite(kit_file(root, "synth8", "wot_dyno.csv"), "engine_torque_Nm", lambda x: x * torque_factor)
    rewrite(kit_file(root, "synth8", "engine_spindown.csv"), "torque_Nm", lambda x: x * displacement_L / 1.8)


@pytest.mark.parametrize("car, displacement_L, peak_torque_Nm", [
    ("Ford 1.0 EcoBoost (3-cyl turbo, 170 Nm)", 1.0, 170.0),
    ("Mercedes-AMG M139 (2.0 L turbo, 500 Nm: BMEP 31.5 bar)", 1.991, 500.0),
    ("GM LS3 (6.2 L V8, 575 Nm)", 6.2, 575.0),
    ("Honda S07A (0.66 L kei turbo, 104 Nm)", 0.658, 104.0),
])
def test_real_engines_pass_when_built_by_scaling(tmp_path, car, displacement_L, peak_torque_Nm):
    """Maker figures (published ratings); synth8's engine peaks at 176.97 Nm (derived/synth8/engine.nc)."""
    root = kit_copy(tmp_path, "synth8")
    map_peak = pd.read_csv(kit_file(root, "synth8", "engine_map.csv"))["torque_Nm"].max()
    _scale_engine(root, displacement_L, peak_torque_Nm / map_peak)
    assert [str(e) for e in validate(load_kit("synth8", root))] == []


REAL_FIGURES = [
    ("engine.peak_efficiency", 0.40, "Toyota A25A Dynamic Force 2.5 L (press release 2016-12: 40 %)"),
    ("engine.peak_efficiency", 0.27, "a 1980s carburetted SI engine, BSFC ~ 310 g/kWh (Heywood ch. 15)"),
    ("engine.min_bsfc", 240.6, "Malibu 2.5 L on E10 (BRIEF: 234-239 g/kWh scaled)"),
    ("inertia.per_litre", 0.2 / 2.5, "Malibu, 0.2 kg m2 for 2.5 L (BRIEF)"),
    ("vehicle.gear_count", 10, "Ford/GM 10R80 10-speed"),
    ("vehicle.gear_count", 4, "GM 4T65E 4-speed"),
    ("vehicle.first_gear_ratio", 4.696, "Ford 10R80 first gear"),
    ("vehicle.first_gear_ratio", 2.92, "GM 4T65E first gear"),
    ("vehicle.top_gear_ratio", 0.636, "Ford 10R80 tenth gear"),
    ("vehicle.top_gear_ratio", 0.71, "GM 4T65E fourth gear"),
    ("vehicle.final_drive_ratio", 2.89, "Malibu (BRIEF)"),
    ("vehicle.final_drive_ratio", 4.10, "a V8 pickup's optional axle"),
    ("vehicle.displacement", 0.658, "Honda S07A kei engine"),
    ("vehicle.displacement", 8.4, "Dodge Viper V10"),
    ("vehicle.road_load_A_per_weight", 169.4 / (1814 * 9.80665), "Malibu emissions ETW (BRIEF)"),
    ("vehicle.road_load_drag_area", 2 * 0.4327 / 1.2, "Malibu emissions C (BRIEF)"),
    ("vehicle.fuel_lhv", 29.0, "E85"),
    ("vehicle.fuel_lhv", 43.012, "Tier II Indolene (BRIEF)"),
    ("fuel_meter.mean_ratio", 0.9656, "Malibu fuel meter (BRIEF)"),
    ("accessories.electrical_W", 491.0, "Malibu 4,000 lb tests (BRIEF)"),
    ("vehicle.idle_speed", 650.0, "Malibu (BRIEF)"),
]


@pytest.mark.parametrize("bound, value, car", REAL_FIGURES, ids=[f"{b}-{v:g}" for b, v, _ in REAL_FIGURES])
def test_bounds_admit_real_car_figures(bound, value, car):
    assert plausibility.BOUNDS[bound].inside(value), car


# ---------------------------------------------------------------------------
# units read by pint


@pytest.mark.parametrize("ours, theirs, scale, offset", [
    ("Nm", "lbf.ft", LBF_FT_NM, 0.0), ("Nm", "lbf·ft", LBF_FT_NM, 0.0), ("Nm", "lb-ft", LBF_FT_NM, 0.0),
    ("Nm", "Nm", 1.0, 0.0), ("Nm", "kNm", 1000.0, 0.0), ("rpm", "rad/s", RPM_PER_RAD_S, 0.0),
    ("rpm", "Hz", 60.0, 0.0), ("rpm", "1/min", 1.0, 0.0), ("rpm", "rev/s", 60.0, 0.0),
    ("g_per_s", "kg/h", 1 / 3.6, 0.0), ("g_per_s", "lb/h", 453.59237 / 3600, 0.0),
    ("C", "F", 5 / 9, -32 * 5 / 9), ("C", "°F", 5 / 9, -32 * 5 / 9), ("C", "K", 1.0, -273.15), ("C", "C", 1.0, 0.0),
    ("mph", "km/h", 1 / MILE_KM, 0.0), ("mph", "m/s", 3600 / 1609.344, 0.0), ("bar", "psi", PSI_BAR, 0.0),
    ("bar", "kPa", 0.01, 0.0), ("W", "kW", 1000.0, 0.0), ("W", "hp", 745.69987158227022, 0.0),
    ("pct", "fraction", 100.0, 0.0), ("pct", "%", 1.0, 0.0), ("g", "lb", 453.59237, 0.0),
    ("s", "ms", 1e-3, 0.0), ("m", "in", 0.0254, 0.0), ("N", "lbf", 4.4482216152605, 0.0),
])
def test_pint_reads_lab_units(ours, theirs, scale, offset):
    """Factors are exact definitions (NIST SP 811); 1 Hz of shaft speed is one revolution a second."""
    from pipeline.units import conversion

    got = conversion(ours, theirs)
    assert got is not None
    assert got[0] == pytest.approx(scale, rel=1e-12) and got[1] == pytest.approx(offset, abs=1e-9)


@pytest.mark.parametrize("column, unit, message", [
    ("torque_Nm", "kg/h", r"a unit convertible to Nm \(torque.*'kg/h' is \[mass\] / \[time\], another dimension"),
    ("speed_rpm", "N.m", r"a unit convertible to rpm \(rotational speed"),
    ("fuel_g_per_s", "blorps", r"a unit convertible to g/s that pint knows"),
])
def test_a_unit_of_the_wrong_dimension_names_the_file_and_column(tmp_path, column, unit, message):
    root = kit_copy(tmp_path, "synth8")
    declare_columns(root, "synth8", f"columns: {{engine_map: {{{column}: {{name: {column}, unit: \"{unit}\"}}}}}}")
    e = only_problem(root, "synth8")
    assert e.file.endswith("synth8/vehicle.yaml")
    assert e.column == f"columns.engine_map.{column}.unit" and e.found == unit
    assert f"for column '{column}' of " in e.expected and "engine_map.csv" in e.expected
    assert re.search(message, e.expected), e.expected


def test_a_column_in_lab_units_reads_back_in_ours(tmp_path):
    """synth8's map written in lbf.ft, kg/h and rad/s, declared so, reads as the clean file (rtol 1e-7:
    the rewrite keeps 8 significant digits)."""
    root = kit_copy(tmp_path, "synth8")
    path = kit_file(root, "synth8", "engine_map.csv")
    clean = rewrite(path, "torque_Nm", lambda x: x / LBF_FT_NM)
    rewrite(path, "fuel_g_per_s", lambda x: x * 3.6)
    rewrite(path, "speed_rpm", lambda x: x / RPM_PER_RAD_S)
    declare_columns(root, "synth8", "columns:\n  engine_map:\n    torque_Nm: {name: torque_Nm, unit: lbf·ft}\n"
                                    "    fuel_g_per_s: {name: fuel_g_per_s, unit: kg/h}\n"
                                    "    speed_rpm: {name: speed_rpm, unit: rad/s}")
    kit = load_kit("synth8", root)
    assert validate(kit) == []
    df, _ = read(kit, "engine_map")
    for col in ("torque_Nm", "fuel_g_per_s", "speed_rpm"):
        np.testing.assert_allclose(df[col], clean[col], rtol=1e-7)


def test_the_docs_table_lists_every_bound_with_its_limits():
    """docs/plausibility.md is the bounds table users read: every bound, its limits and its reason."""
    text = (ROOT / "docs" / "plausibility.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip().strip("`"): line for line in text.splitlines() if line.startswith("| `")}
    for b in plausibility.BOUNDS.values():
        assert b.name in rows, b.name
        cells = [c.strip() for c in rows[b.name].split("|")]
        assert cells[3:6] == ["" if b.low is None else f"{b.low:g}", "" if b.high is None else f"{b.high:g}", b.unit]
        assert cells[6] == b.reason


# ---------------------------------------------------------------------------
# bounds that are not unit mistakes: each fires on a corruption that breaks its physics


def _problems_of(root, vehicle):
    return [p for e in validate(load_kit(vehicle, root)) for p in (e, *e.others)]


def test_coastdown_faster_than_its_road_load(tmp_path):
    """Time squeezed to 0.4x: the car decelerates 2.5 times faster than its target A + B v + C v² allows
    (synth8's in-drive coastdown decelerates 0.98 times the target), ratio 0.98 / 0.4 = 2.45 > 2."""
    root = kit_copy(tmp_path, "synth8")
    rewrite(kit_file(root, "synth8", "coastdown_drive.csv"), "time_s", lambda x: x * 0.4)
    (e,) = [p for p in _problems_of(root, "synth8") if "deceleration_vs_road_load" in p.expected]
    assert e.line == 2 and e.column == "vehicle_speed_mph" and float(e.found) == pytest.approx(0.9815 / 0.4, rel=0.01)


def test_motoring_torque_beyond_friction_physics(tmp_path):
    """Motoring rows x 3: synth8's largest 25.9 Nm/L becomes 77.6 Nm/L (> 50 Nm/L, FMEP + PMEP ~6 bar)."""
    root = kit_copy(tmp_path, "synth8")
    path = kit_file(root, "synth8", "engine_map.csv")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    mot = df["kind"] == "motoring"
    df.loc[mot, "torque_Nm"] = [f"{float(x) * 3:.6g}" for x in df.loc[mot, "torque_Nm"]]
    df.to_csv(path, index=False, lineterminator="\n")
    clean = pd.read_csv(ROOT / "raw/fev/synth8/engine_map.csv")
    clean.index += 2
    worst = clean.loc[clean["kind"] == "motoring", "torque_Nm"].abs().idxmax()
    (e,) = [p for p in _problems_of(root, "synth8") if "motoring_torque_per_litre" in p.expected]
    assert e.line == worst and e.found == f"{abs(clean.loc[worst, 'torque_Nm']) * 3 / 1.8:.4g} Nm/L"


def test_spin_loss_against_the_stand_torque(tmp_path):
    """Spin losses x 10: malibu's 9.126 Nm becomes 91.26 Nm against 250.44 Nm of stand torque (0.364 > 0.25)."""
    root = kit_copy(tmp_path, "malibu")
    rewrite(kit_file(root, "malibu", "trans_spin_loss.csv"), "loss_torque_Nm", lambda x: x * 10)
    (e,) = [p for p in _problems_of(root, "malibu") if "loss_vs_stand_torque" in p.expected]
    assert e.file.endswith("trans_spin_loss.csv") and e.found == f"{91.26 / 250.44:.4g}"


def test_electrical_load_beyond_an_alternator(tmp_path):
    """Current x 10: mean V x I of each test goes from ~400-500 W to 4-5 kW (> 3 kW); the line is the
    test's first sample."""
    root = kit_copy(tmp_path, "synth8")
    clean = rewrite(kit_file(root, "synth8", "accessory_load.csv"), "current_A", lambda x: x * 10)
    (e,) = [p for p in _problems_of(root, "synth8") if "accessory_load.mean_power" in p.expected]
    power = (clean["voltage_V"] * clean["current_A"] * 10).groupby(clean["test_id"], sort=False).mean()
    first_line = clean.reset_index().groupby("test_id", sort=False)["index"].first()
    assert e.line == int(first_line[power.idxmax()]) and e.found == f"{power.max():.4g} W"


def test_converter_torque_ratio_past_coupling(tmp_path):
    """Output torque x 1.2 at every point past SR 0.85 (a stator that keeps converting where it must
    freewheel): synth8's pooled ratio 1.0053 becomes 1.206 (> 1.08), named at the first such line."""
    root = kit_copy(tmp_path, "synth8")
    path = kit_file(root, "synth8", "torque_converter.csv")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    past = df["speed_ratio"].astype(float) >= 0.85
    df.loc[past, "output_torque_Nm"] = [f"{float(x) * 1.2:.6g}" for x in df.loc[past, "output_torque_Nm"]]
    df.to_csv(path, index=False, lineterminator="\n")
    (e,) = [p for p in _problems_of(root, "synth8") if "coupling_torque_ratio" in p.expected]
    clean = pd.read_csv(ROOT / "raw/fev/synth8/torque_converter.csv")
    clean.index += 2
    pooled = clean.loc[clean["speed_ratio"] >= 0.85]
    assert pooled["output_torque_Nm"].sum() / pooled["input_torque_Nm"].sum() == pytest.approx(1.0053, abs=1e-4)
    assert e.line == int(pooled.index[0]) and float(e.found) == pytest.approx(1.2 * 1.0053, abs=2e-3)


def test_converter_noise_at_the_top_speed_ratio_is_not_a_refusal(tmp_path):
    """synth8 with noise seed 14 (kitgen.synthetic, the same car): its SR 0.99 point reads a torque ratio
    of 0.8627 (impeller torque 3.4 Nm, the stand's ±0.1 Nm noise on each flange); pooled past SR 0.85
    the ratio is within [0.92, 1.08] and the kit is valid."""
    from kitgen import synthetic as syn

    syn.generate(tmp_path, {**syn.P, "seed": 14})
    df = pd.read_csv(tmp_path / "raw/fev/synth8/torque_converter.csv")
    top = df.loc[df["speed_ratio"] == df["speed_ratio"].max()]
    assert float((top["output_torque_Nm"] / top["input_torque_Nm"]).iloc[0]) == pytest.approx(0.8627, abs=1e-4)
    assert validate(load_kit("synth8", tmp_path)) == []


def test_fuel_economy_out_of_any_cars_range(tmp_path):
    root = kit_copy(tmp_path, "malibu")
    path = kit_file(root, "malibu", "test_results.csv")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    df.loc[3, ["mpg_min", "mpg_avg", "mpg_max"]] = ["290", "300", "310"]  # file line 5
    df.to_csv(path, index=False, lineterminator="\n")
    e = only_problem(root, "malibu")
    assert (e.line, e.found) == (5, "300 mpg") and "bound test_results.mpg" in e.expected


def test_fuel_five_times_too_high_breaks_two_engine_bounds(tmp_path):
    """Fuel x 5: peak efficiency 0.36 / 5 = 0.072, and synth8's largest fuel per rev per litre
    0.0430 g/(rev L) becomes 0.215 (> 0.2): both are reported for the file."""
    root = kit_copy(tmp_path, "synth8")
    rewrite(kit_file(root, "synth8", "engine_map.csv"), "fuel_g_per_s", lambda x: x * 5)
    names = {p.expected.split("(bound ")[1].split(":")[0] for p in _problems_of(root, "synth8")}
    assert {"engine_map.peak_brake_efficiency", "engine_map.fuel_per_rev_per_litre"} <= names


# ---------------------------------------------------------------------------
# derived checks on tables a method produced


def test_converter_table_checks():
    import xarray as xr

    kit = load_kit("malibu", ROOT)
    sr = np.linspace(0, 1, 11)
    ds = xr.Dataset({"torque_ratio": ("speed_ratio", 2.0 - sr)}, coords={"speed_ratio": sr},
                    attrs={"stall_k_factor": 142.4})
    assert plausibility.check_converter(kit, ds, "tc.csv") == []
    ds.attrs["stall_k_factor"] = 142.4 / RPM_PER_RAD_S  # the stand's speed in rad/s
    with pytest.raises(KitError, match=r"stall_k_factor.*K factor at stall in \[50, 600\].*input speed in rad/s"):
        plausibility.check_converter(kit, ds, "tc.csv")
    ds.attrs["stall_k_factor"] = 142.4
    ds["torque_ratio"] = ("speed_ratio", 4.0 - 3 * sr)  # 4.0 at stall
    with pytest.raises(KitError, match=r"torque ratio at stall in \[1.3, 3.5\]"):
        plausibility.check_converter(kit, ds, "tc.csv")


def test_gear_efficiency_check_reads_the_measured_region_only():
    import xarray as xr

    kit = load_kit("malibu", ROOT)
    eff = np.array([[0.95, 0.97], [0.96, 0.50]])
    extrapolated = np.array([[0, 0], [0, 1]])  # the 0.50 is an extrapolation, not a stand point
    ds = xr.Dataset({"gear_efficiency": (("gear", "input_torque_Nm"), eff),
                     "gear_efficiency_extrapolated": (("gear", "input_torque_Nm"), extrapolated)},
                    coords={"gear": [1, 2], "input_torque_Nm": [50.0, 100.0]})
    assert plausibility.check_transmission(kit, ds, "te.csv") == []
    ds["gear_efficiency_extrapolated"] = (("gear", "input_torque_Nm"), np.zeros((2, 2), int))
    with pytest.raises(KitError, match=r"gear efficiency where the stand measured it in \[0.8, 1\].*found '0.5'"):
        plausibility.check_transmission(kit, ds, "te.csv")


def test_road_load_fuel_meter_and_accessory_checks():
    """Malibu's derivation gives dA 2.39 N, dB 0.751 N/(m/s) against A 169.4, B 2.248, C 0.4327: at
    22.35 m/s that is 19.2 N of 435 N (0.044). An offset of 200 N is 0.46 of it."""
    kit = load_kit("malibu", ROOT)
    target = [169.388, 2.2478, 0.43270]
    ok = {"emissions": {"target_N": target, "offset_N": [2.3875, 0.7505, 0.0]}}
    assert plausibility.check_road_load(kit, ok, "c.csv") == []
    with pytest.raises(KitError, match=r"road_load.emissions.offset_N.*in \[-0.3, 0.3\]"):
        plausibility.check_road_load(kit, {"emissions": {"target_N": target, "offset_N": [200.0, 0.0, 0.0]}}, "c.csv")
    assert plausibility.check_fuel_meter(kit, 0.9656, "fm.csv") == []
    with pytest.raises(KitError, match=r"meter fuel in kg"):
        plausibility.check_fuel_meter(kit, 0.0009656, "fm.csv")
    assert plausibility.check_accessories(kit, 491.0, "acc.csv") == []
    with pytest.raises(KitError, match=r"mean electrical load in \[20, 3000\] W"):
        plausibility.check_accessories(kit, 0.491, "acc.csv")


def test_accessory_current_in_mA_gets_the_hint_from_the_wide_range(tmp_path):
    """40.66 A logged as 40660 mA breaks the reader's 5000 A range at the first row; mA fits, and the
    hint applied as written makes the kit valid."""
    root = kit_copy(tmp_path, "synth8")
    clean = rewrite(kit_file(root, "synth8", "accessory_load.csv"), "current_A", lambda x: x * 1000)
    e = only_problem(root, "synth8")
    assert (e.column, e.line, e.found) == ("current_A", 2, clean.loc[2, "current_A"] * 1000)
    entry = "columns: {accessory_load: {current_A: {name: current_A, unit: mA}}}"
    assert entry in e.expected
    declare_columns(root, "synth8", entry)
    assert validate(load_kit("synth8", root)) == []


def test_a_declared_unit_that_is_itself_wrong_gets_the_right_one(tmp_path):
    """The lab's FuelFlow column is kg/h but vehicle.yaml says g/h: fuel reads 1000 x too low, peak
    efficiency 0.36 x 1000 (the hint reads the lab's numbers as kg/h, not ours)."""
    root = kit_copy(tmp_path, "synth8")
    path = kit_file(root, "synth8", "engine_map.csv")
    rewrite(path, "fuel_g_per_s", lambda x: x * 3.6)
    text = path.read_text().replace("fuel_g_per_s", "FuelFlow", 1)
    path.write_text(text)
    declare_columns(root, "synth8", "columns: {engine_map: {fuel_g_per_s: {name: FuelFlow, unit: g/h}}}")
    e = only_problem(root, "synth8")
    assert float(e.found) > 100
    assert "the values fit kg/h declared as g/h in vehicle.yaml of 'FuelFlow'" in e.expected
    assert "columns: {engine_map: {fuel_g_per_s: {name: FuelFlow, unit: kg/h}}}" in e.expected
