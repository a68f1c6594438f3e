"""Scaffold a new kit: every file of ``docs/kit.md`` with example rows, and a commented ``vehicle.yaml``.

``python -m pipeline new <vehicle>`` writes a complete kit that passes
``python -m pipeline check`` as it is, so a user starts from files that show
the layout, the units and a consistent set of numbers, and replaces them file
by file (``check`` after each). Nothing in it is a measurement: every
``vehicle.yaml`` value carries the source ``"example: ..."``, and the kit's
``provenance.yaml`` marks every file ``synthetic`` with a notice the report
shows, so a report built on an unfinished kit says so on its first page.

The example car is a 2.0 L four with ``n_gears`` forward gears (ratios
geometric from 4.0 to 0.7) and a 3,500 lb test weight. Its files agree with
each other: transmission speeds follow the ratios, the coastdown is the
target road load integrated at the test weight, the spin-down's deceleration
is its torque over an inertia of 0.15 kg·m².

An existing kit is never touched, and the vehicle name is checked first
(:func:`pipeline.kit.schema.check_vehicle_name`), so a name cannot reach outside
``raw/``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.kit.schema import KIT_FILES, OPTIONAL_FILES, check_vehicle_name
from pipeline.units import LB_TO_KG, LBF_TO_N, MPH_TO_MPS

#: the source every scaffolded value carries until the user replaces it
EXAMPLE = "example: written by python -m pipeline new; replace with the kit's own figure"
NOTICE = "example rows written by python -m pipeline new, not a measurement: replace them with the lab's file"

FINAL_DRIVE = 3.5
ETW_LB = 3500.0
ROAD_LOAD_LBF = (30.0, 0.2, 0.02)  # target A [lbf], B [lbf/mph], C [lbf/mph²]
ENGINE_INERTIA_KGM2 = 0.15
ROLLING_RADIUS_M = 0.31

VEHICLE_YAML_TEMPLATE = """\
# vehicle.yaml: every scalar of the kit that is not a table (docs/kit.md).
# Written by `python -m pipeline new` with EXAMPLE values: replace each with the kit's own figure
# and its source ({{value: 650, source: "lab report 12, table 3"}}, or "assumed: why").
# Units are in the key names. Check after each edit: python -m pipeline check {vehicle}
name: {vehicle} (example values)       # e.g. 2019 Example Sedan 2.0T
description: example kit written by python -m pipeline new
engine:
  displacement_L: {{value: 2.0, source: "{src}"}}
  idle_speed_rpm: {{value: 700, source: "{src}"}}
  idle_fuel_g_per_s: {{value: 0.2, fuel: vehicle, instrument: fuel_meter, source: "{src}"}}
                                      # fuel: vehicle or map; instrument: fuel_meter, bag or engine_dyno
  full_load_throttle_pct: {{value: 99, source: "{src}"}}   # the throttle the car reaches at full pedal
  map_fuel: map                       # which entry of fuels the engine map was measured with
torque_converter: {{mass_kg: {{value: 12.0, source: "{src}"}}, diameter_m: {{value: 0.26, source: "{src}"}}, impeller_share: 0.6667}}
transmission:
  gear_ratios: {{value: [{ratios}], source: "{src}"}}   # one per gear, 1st first
  final_drive_ratio: {{value: {final_drive}, source: "{src}"}}
tire: {{size: {{value: 205/60R16, source: "{src}"}}}}      # or rolling_radius_m: 0.32
fuels:
  vehicle: {{name: example test fuel, density_kg_per_L: 0.745, lhv_MJ_per_kg: 42.9, carbon_weight_fraction: 0.866}}
  map: {{name: example map fuel, density_kg_per_L: 0.745, lhv_MJ_per_kg: 42.9, carbon_weight_fraction: 0.866}}
test_weights:                         # one entry per dyno setting; names are free
  emissions:
    etw_lb: {{value: {etw}, source: "{src}"}}
    target_A_lbf: {{value: {a}, source: "{src}"}}   # or target_A_N, target_B_N_per_mps, target_C_N_per_mps2
    target_B_lbf_per_mph: {{value: {b}, source: "{src}"}}
    target_C_lbf_per_mph2: {{value: {c}, source: "{src}"}}
    cycles: [udds, hwfet, us06, la92]
accessories: {{alternator_efficiency: {{value: 0.65, source: "{src}"}}, mechanical_W: {{value: 50, source: "{src}"}}, electrical_load_from: emissions}}
cycles:                               # phase boundaries [s]; add file: for a schedule of the kit's own
  udds: {{phases_s: [0, 505, 1369]}}
  hwfet: {{phases_s: [0, 765]}}
  us06: {{phases_s: [0, 130, 495, 600], phase_of_segment: [1, 2, 1]}}
  la92: {{phases_s: [0, 300, 1435]}}
files: {{}}                            # optional: <kind>: path inside the kit's folders, for another file name
columns: {{}}                          # optional: per file kind, our column -> {{name: theirs, unit: theirs}}
simulation: {{}}                       # optional: simulator parameters (docs/simulator.md)
"""

PROVENANCE_TEMPLATE = """\
# Which files are measured and which are not; the report shows this page.
# Written by python -m pipeline new: every file holds example rows until replaced; set each file's
# status (measured, reconstructed, synthetic, mixed, estimated) and source when you replace it.
files:
{files}
parameters: []      # for a reconstructed file: every model parameter, its origin and reason
calibration: []     # every parameter fitted to test_results.csv, with fitted_to selectors (docs/kit.md)
"""


def example_ratios(n_gears: int) -> list[float]:
    """Gear ratios geometric from 4.0 (1st) to 0.7 (top), three decimals, strictly decreasing."""
    if n_gears < 2:
        raise ValueError(f"at least 2 forward gears, found {n_gears}")
    return [round(4.0 * (0.7 / 4.0) ** (i / (n_gears - 1)), 3) for i in range(n_gears)]


def _csv(df: pd.DataFrame) -> str:
    buf = io.StringIO()
    df.to_csv(buf, index=False, lineterminator="\n", float_format="%.6g")
    return buf.getvalue()


def _bsfc_g_per_kWh(torque_Nm):
    """The example engine's BSFC [g/kWh]: 235 g/kWh at high load, rising at part load (SI-engine-like)."""
    return 235.0 + 9000.0 / np.asarray(torque_Nm, dtype=float)


def example_tables(n_gears: int) -> dict[str, pd.DataFrame]:
    """The example rows of every kit file kind (``test_results`` is optional and left out)."""
    ratios = example_ratios(n_gears)
    rows = []
    for n in (1000, 2000, 3000, 4000, 5000, 6000):
        full = 190.0 - 10.0 * abs(n - 4000) / 1000
        for t in (20.0, 60.0, 100.0, 140.0, full):
            power_kW = t * n * math.pi / 30 / 1000
            fuel = float(_bsfc_g_per_kWh(t)) * power_kW / 3600
            rows.append((n, t, round(fuel, 5), 99.0 if t == full else round(15 + 0.5 * t, 1),
                         "full_load" if t == full else "map"))
        rows.append((n, round(-(10.0 + n / 500), 2), 0.0, 0.0, "motoring"))
    tables = {"engine_map": pd.DataFrame(rows, columns=["speed_rpm", "torque_Nm", "fuel_g_per_s", "throttle_pct",
                                                        "kind"])}

    t = np.round(np.arange(0.0, 2.01, 0.2), 3)
    torque = -22.0
    rpm = 3000.0 + torque / ENGINE_INERTIA_KGM2 * 30 / math.pi * t  # dω/dt = T/J
    tables["engine_spindown"] = pd.DataFrame({"time_s": t, "speed_rpm": np.round(rpm, 2), "torque_Nm": torque})

    rows, spin = [], []
    for g, r in enumerate(ratios, start=1):
        for n in (1000, 2000, 3000):
            spin.append((g, 90, 8, n, round(1.0 + 0.1 * g + n / 2000, 3)))
            for tq in (50, 100, 150):
                rows.append((g, 90, 8, n, tq, round(n / (r * FINAL_DRIVE), 3), round(tq * r * FINAL_DRIVE * 0.93, 3)))
    tables["trans_efficiency"] = pd.DataFrame(rows, columns=[
        "gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm", "output_speed_rpm",
        "output_torque_Nm"])
    tables["trans_spin_loss"] = pd.DataFrame(spin, columns=["gear", "oil_temp_C", "line_pressure_bar",
                                                            "input_speed_rpm", "loss_torque_Nm"])

    rows = []
    for sr in (0.0, 0.2, 0.4, 0.6, 0.8, 0.9):
        k = 150.0 * (1 + 0.3 * sr + 2.0 * sr**6)  # K factor [rpm/sqrt(Nm)], rising towards coupling
        tin = (2000.0 / k) ** 2
        tr = max(2.0 - sr / 0.9, 1.0)
        rows.append((sr, 2000, round(tin, 3), round(tin * tr, 3)))
    tables["torque_converter"] = pd.DataFrame(rows, columns=["speed_ratio", "input_speed_rpm", "input_torque_Nm",
                                                             "output_torque_Nm"])

    rows = []
    for g in (1, 2):
        for n in (2000, 4000):
            mph = n / (ratios[g - 1] * FINAL_DRIVE) * 2 * math.pi / 60 * ROLLING_RADIUS_M / MPH_TO_MPS
            rows.append((round(mph, 2), g, n, 190.0 - 10.0 * abs(n - 4000) / 1000, 99.0))
    tables["wot_dyno"] = pd.DataFrame(rows, columns=["vehicle_speed_mph", "gear", "engine_speed_rpm",
                                                     "engine_torque_Nm", "throttle_pct"])

    tables["line_pressure"] = pd.DataFrame(
        {"time_s": [0.0, 0.1, 0.2, 0.3], "gear": [1, 1, 2, 2], "engine_torque_Nm": [10, 50, 40, -5],
         "line_pressure_bar": [4.0, 9.0, 7.0, 5.0], "brake": [1, 0, 0, 0]})

    # the target road load at the test weight, integrated at 1 Hz from 60 mph (explicit Euler, 10 ms steps)
    a, b, c = ROAD_LOAD_LBF
    mass_kg = ETW_LB * LB_TO_KG
    v, times, speeds = 60.0, [], []
    for step in range(0, 60001):
        if step % 100 == 0:
            times.append(step / 100)
            speeds.append(round(v, 3))
            if v < 15.0:
                break
        force_N = (a + b * v + c * v * v) * LBF_TO_N
        v -= force_N / mass_kg * 0.01 / MPH_TO_MPS
    tables["coastdown_drive"] = pd.DataFrame({"time_s": times, "vehicle_speed_mph": speeds, "gear": n_gears,
                                              "test_weight": "emissions"})

    rows = []
    for g in range(1, n_gears):
        rows += [(0, "up", g, g + 1, 8.0 * g), (100, "up", g, g + 1, 15.0 * g),
                 (0, "down", g + 1, g, 8.0 * g - 4.0), (100, "down", g + 1, g, 15.0 * g - 6.0)]
    tables["shift_points"] = pd.DataFrame(rows, columns=["pedal_pct", "direction", "from_gear", "to_gear",
                                                         "vehicle_speed_mph"])

    tables["accessory_load"] = pd.DataFrame(
        {"test_id": ["t1"] * 3 + ["t2"] * 3, "test_weight": "emissions", "cycle": ["udds"] * 3 + ["hwfet"] * 3,
         "time_s": [0, 1, 2] * 2, "voltage_V": 14.0, "current_A": [30, 31, 29, 25, 26, 24]})
    tables["fuel_meter"] = pd.DataFrame(
        {"test_id": ["t1", "t2"], "test_weight": "emissions", "cycle": ["udds", "hwfet"],
         "bag_fuel_g": [800.0, 700.0], "meter_fuel_g": [776.0, 679.0]})
    return tables


def scaffold(vehicle: str, root: str | Path = ".", n_gears: int = 6) -> list[Path]:
    """Write an example kit for ``vehicle`` under ``root/raw``; return the files written.

    Raises
    ------
    KitError
        If ``vehicle`` is not a kit name (nothing is written then).
    FileExistsError
        If any file of that kit exists already (nothing is written then).
    ValueError
        For fewer than 2 gears.
    """
    vehicle = check_vehicle_name(vehicle)
    root = Path(root)
    ratios = example_ratios(n_gears)
    tables = example_tables(n_gears)
    targets: dict[Path, str] = {}
    for kind, (lab, name) in KIT_FILES.items():
        path = root / "raw" / lab / vehicle / name
        if kind == "vehicle":
            a, b, c = ROAD_LOAD_LBF
            targets[path] = VEHICLE_YAML_TEMPLATE.format(
                vehicle=vehicle, src=EXAMPLE, ratios=", ".join(f"{r:g}" for r in ratios), final_drive=FINAL_DRIVE,
                etw=ETW_LB, a=a, b=b, c=c)
        elif kind not in OPTIONAL_FILES:
            targets[path] = _csv(tables[kind])
    epa = root / "raw" / "epa" / vehicle
    names = [name for kind, (_, name) in KIT_FILES.items() if kind not in OPTIONAL_FILES]
    targets[epa / "provenance.yaml"] = PROVENANCE_TEMPLATE.format(
        files="\n".join(f'  {name}: {{status: synthetic, generator: "python -m pipeline new", notice: "{NOTICE}"}}'
                        for name in names))
    existing = [p for p in targets if p.exists()] + [p for p in (root / "raw").glob(f"*/{vehicle}") if p.exists()]
    if existing:
        raise FileExistsError(f"{existing[0]} exists: a kit named {vehicle!r} is already there; nothing written")
    for path, text in targets.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return list(targets)
