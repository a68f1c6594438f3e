"""A tiny, valid kit written from code: the base every corruption test edits.

It is deliberately not the Malibu: 4 gears, other ratios, SI road load, so a
test passing here shows the contract is not Malibu-shaped. Values are small
but physically consistent (the transmission points' speeds follow the ratios,
efficiencies are below 1, motoring rows carry no fuel, the map's brake
efficiency peaks near 0.30, the coastdown follows its road load), so they pass
the plausibility bounds of ``pipeline/kit/plausibility.py``.
"""

from __future__ import annotations

from pathlib import Path
from textwrap import dedent

import numpy as np
import pandas as pd

VEHICLE = "tinycar"
RATIOS = [3.5, 2.0, 1.3, 0.9]
FINAL_DRIVE = 3.9

VEHICLE_YAML = dedent("""\
    name: Tiny test car
    description: synthetic 4-speed kit for the validator's tests
    engine:
      displacement_L: 1.6
      idle_speed_rpm: {value: 750, source: "assumed: test fixture"}
      idle_fuel_g_per_s: {value: 0.15, fuel: map, instrument: engine_dyno, source: "assumed: test fixture"}
      full_load_throttle_pct: 98
      map_fuel: map
    torque_converter: {mass_kg: 10.0, diameter_m: 0.25}
    transmission:
      gear_ratios: [3.5, 2.0, 1.3, 0.9]
      final_drive_ratio: 3.9
    tire: {size: 195/65R15}
    fuels:
      vehicle: {name: test fuel, density_kg_per_L: 0.745, lhv_MJ_per_kg: 42.9, carbon_weight_fraction: 0.866}
      map: {name: map fuel, density_kg_per_L: 0.75, lhv_MJ_per_kg: 41.5, carbon_weight_fraction: 0.83}
    test_weights:
      light:
        etw_lb: 3000
        target_A_N: 110.0
        target_B_N_per_mps: 1.5
        target_C_N_per_mps2: 0.38
        cycles: [udds, hwfet]
    accessories: {alternator_efficiency: 0.65, mechanical_W: 40, electrical_load_from: light}
    cycles:
      udds: {phases_s: [0, 505, 1369]}
      hwfet: {phases_s: [0, 765]}
    """)


def _csv(path: Path, df: pd.DataFrame) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_csv(path, index=False, lineterminator="\n")


def write_kit(root: Path, vehicle: str = VEHICLE) -> Path:
    """Write the tiny kit under ``root/raw/``; return ``root``."""
    fev = root / "raw" / "fev" / vehicle
    epa = root / "raw" / "epa" / vehicle
    epa.mkdir(parents=True, exist_ok=True)
    (epa / "vehicle.yaml").write_text(VEHICLE_YAML, encoding="utf-8")

    rows = []
    for n in (1000, 2000, 3000, 4000):
        for t in (20, 60, 100):
            rows.append((n, t, round(0.08 + n * t / 9.549 / (0.30 * 41.5e3), 4), 30 + t / 3, "map"))
        rows.append((n, 140, round(0.1 + n * 140 / 9.549 / (0.28 * 41.5e3), 4), 99, "full_load"))
        rows.append((n, -10 - n / 400, 0.0, 0, "motoring"))
    _csv(fev / "engine_map.csv", pd.DataFrame(rows, columns=["speed_rpm", "torque_Nm", "fuel_g_per_s",
                                                            "throttle_pct", "kind"]))
    t = np.arange(0, 3.0, 0.5)
    _csv(fev / "engine_spindown.csv", pd.DataFrame({"time_s": t, "speed_rpm": 5000 - 1500 * t,
                                                    "torque_Nm": -20 - 2 * t}))
    rows = []
    for g, r in enumerate(RATIOS, start=1):
        for n in (1000, 2000):
            for tq in (50, 100):
                rows.append((g, 90, 8, n, tq, round(n / (r * FINAL_DRIVE), 3), round(tq * r * FINAL_DRIVE * 0.93, 3)))
    _csv(fev / "trans_efficiency.csv", pd.DataFrame(rows, columns=[
        "gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm", "input_torque_Nm", "output_speed_rpm",
        "output_torque_Nm"]))
    rows = [(g, 90, 8, n, round(1.0 + 0.1 * g + n / 2000, 3)) for g in (1, 2, 3, 4) for n in (1000, 2000)]
    _csv(fev / "trans_spin_loss.csv", pd.DataFrame(rows, columns=["gear", "oil_temp_C", "line_pressure_bar",
                                                                  "input_speed_rpm", "loss_torque_Nm"]))
    rows = [(sr, 2000, round(100 * (1 - sr**2) + 5, 3), round((100 * (1 - sr**2) + 5) * (2 - sr), 3))
            for sr in (0.4, 0.6, 0.8, 0.95)]
    _csv(fev / "torque_converter.csv", pd.DataFrame(rows, columns=["speed_ratio", "input_speed_rpm",
                                                                   "input_torque_Nm", "output_torque_Nm"]))
    _csv(epa / "test_results.csv", pd.DataFrame(
        [("light", "udds", 1, "lab1", 2, 30.1, 30.5, 30.9), ("light", "udds", 2, "lab1", 2, 29.0, 29.4, 29.8),
         ("light", "hwfet", 1, "lab1", "", 44.0, 44.0, 44.0)],
        columns=["test_weight", "cycle", "phase", "lab", "n_tests", "mpg_min", "mpg_avg", "mpg_max"]))
    _csv(epa / "wot_dyno.csv", pd.DataFrame(
        [(30, 2, 2500, 150, 98), (50, 3, 3200, 152, 98)],
        columns=["vehicle_speed_mph", "gear", "engine_speed_rpm", "engine_torque_Nm", "throttle_pct"]))
    _csv(epa / "line_pressure.csv", pd.DataFrame(
        {"time_s": [0.0, 0.1, 0.2, 0.3], "gear": [1, 1, 2, 2], "engine_torque_Nm": [10, 50, 40, -5],
         "line_pressure_bar": [4.0, 9.0, 7.0, 5.0], "brake": [1, 0, 0, 0]}))
    tt = np.arange(0, 20.0, 1.0)
    _csv(epa / "coastdown_drive.csv", pd.DataFrame(
        {"time_s": tt, "vehicle_speed_mph": 60 - 0.7 * tt, "gear": 4, "test_weight": "light"}))
    _csv(epa / "shift_points.csv", pd.DataFrame(
        [(0, "up", 1, 2, 10), (100, "up", 1, 2, 30), (0, "down", 2, 1, 5), (100, "down", 2, 1, 20)],
        columns=["pedal_pct", "direction", "from_gear", "to_gear", "vehicle_speed_mph"]))
    _csv(epa / "accessory_load.csv", pd.DataFrame(
        {"test_id": ["t1"] * 3 + ["t2"] * 3, "test_weight": "light", "cycle": ["udds"] * 3 + ["hwfet"] * 3,
         "time_s": [0, 1, 2] * 2, "voltage_V": 14.0, "current_A": [30, 31, 29, 25, 26, 24]}))
    _csv(epa / "fuel_meter.csv", pd.DataFrame(
        {"test_id": ["t1", "t2"], "test_weight": "light", "cycle": ["udds", "hwfet"],
         "bag_fuel_g": [800.0, 700.0], "meter_fuel_g": [772.0, 676.0]}))
    return root
