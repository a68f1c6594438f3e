"""A synthetic derived-input set for the simulator tests, built in code.

Every table is an analytic function the tests can evaluate by hand, chosen so
that the simulator's bilinear lookups are exact on it:

* engine fuel ``k · (n/1000) · (T − T_mot)`` above a constant motoring torque
  ``T_mot`` (bilinear in speed and torque, zero at/below motoring);
* a five-speed transmission (not the Malibu's six) with gear efficiency
  linear in oil temperature and constant in speed and torque, spin and pump
  loss linear in pressure and speed;
* a converter whose K rises steeply towards SR 1 and whose torque ratio
  falls from 2 to 1;
* one test weight with an adjusted road load, a linear line-pressure fit and
  a shift table.

``write_derived(folder)`` writes ``engine.nc``, ``transmission.nc``,
``torque_converter.nc`` and ``vehicle.json`` as the pipeline would;
``SETUP`` is the matching kit description.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import xarray as xr

from simulate.inputs import VehicleSetup

#: engine fuel coefficient [g/s per (krpm · Nm)]: 250 g/kWh near 2000 rpm, 100 Nm
FUEL_K = 0.0056
MOTORING_NM = -30.0
IDLE_RPM = 700.0
DISPLACEMENT_L = 2.0
GEAR_RATIOS = (3.5, 2.1, 1.4, 1.0, 0.75)
FINAL_DRIVE = 3.2
RADIUS_M = 0.31
ETW_LB = 3500.0
ROAD_LOAD = (140.0, 2.0, 0.42)  # adjusted A [N], B [N/(m/s)], C [N/(m/s)²]
ENGINE_LOAD_W = 50.0 + 450.0 / 0.7
J_ENGINE, J_IMPELLER, J_TURBINE = 0.15, 0.04, 0.02
STALL_K = 150.0
LHV_MJ_PER_KG = 43.0
#: gear efficiency at the two tested oil temperatures
EFF_COLD, EFF_WARM = 0.92, 0.96
TEMPS_C = (40.0, 90.0)


def fuel_g_per_s(speed_rpm, torque_Nm):
    """The fixture's fuel map, in closed form [g/s]."""
    return np.maximum(FUEL_K * np.asarray(speed_rpm) / 1000.0 * (np.asarray(torque_Nm) - MOTORING_NM), 0.0)


def max_torque_Nm(speed_rpm):
    """Full-load curve: 150 Nm rising to 230 Nm at 4000 rpm [Nm]."""
    n = np.asarray(speed_rpm, dtype=float)
    return 150.0 + 80.0 * np.clip(1.0 - ((n - 4000.0) / 3500.0) ** 2, 0.0, 1.0)


def spin_loss_Nm(temp_C, pressure_bar, speed_rpm):
    """Spin loss including pump [Nm]: linear in pressure and speed, more when cold."""
    cold = 1.0 + 0.5 * (90.0 - np.asarray(temp_C)) / 50.0
    return cold * (2.0 + 0.2 * np.asarray(pressure_bar) + 0.001 * np.asarray(speed_rpm))


def pump_loss_Nm(temp_C, pressure_bar, speed_rpm):
    """Pump share of the spin loss [Nm]."""
    cold = 1.0 + 0.5 * (90.0 - np.asarray(temp_C)) / 50.0
    return cold * (1.0 + 0.1 * np.asarray(pressure_bar) + 0.0005 * np.asarray(speed_rpm))


def line_pressure_bar(engine_torque_Nm):
    """Line pressure in every gear: 5 bar at 0 Nm to 12 bar at 200 Nm, constant beyond."""
    return 5.0 + 7.0 * np.clip(np.asarray(engine_torque_Nm) / 200.0, 0.0, 1.0)


SR = np.round(np.arange(0.0, 2.0001, 0.05), 10)


def k_factor_norm(sr):
    """Normalised K: 1 at stall, rising to 8 at SR 1, mirrored (×1.7) beyond."""
    sr = np.asarray(sr, dtype=float)
    drive = 1.0 + 0.25 * sr + 6.75 * sr**12
    back = 1.7 * (1.0 + 0.25 * (2.0 - sr) + 6.75 * (2.0 - sr) ** 12)
    return np.where(sr <= 1.0, drive, np.maximum(back, drive.max()))


def torque_ratio(sr):
    """Torque ratio: 2.0 at stall falling to 1.0 at SR 0.85; 0.98 in back-drive."""
    sr = np.asarray(sr, dtype=float)
    drive = np.where(sr < 0.85, 2.0 - sr / 0.85, 1.0)
    return np.where(sr <= 1.0, drive, 0.98)


def engine_dataset() -> xr.Dataset:
    speed = np.arange(500.0, 6501.0, 250.0)
    torque = np.arange(-60.0, 261.0, 10.0)
    n, t = np.meshgrid(speed, torque, indexing="ij")
    fuel = fuel_g_per_s(n, t)
    with np.errstate(divide="ignore", invalid="ignore"):
        bsfc = np.where(t > 0, fuel * 3.6e6 / (t * n * np.pi / 30.0), np.nan)
    ds = xr.Dataset(
        {
            "fuel_g_per_s": (("speed_rpm", "torque_Nm"), fuel, {"units": "g/s", "long_name": "fuel"}),
            "bsfc_g_per_kWh": (("speed_rpm", "torque_Nm"), bsfc, {"units": "g/kWh", "long_name": "bsfc"}),
            "max_torque_Nm": (("speed_rpm",), max_torque_Nm(speed), {"units": "Nm", "long_name": "max"}),
            "motoring_torque_Nm": (("speed_rpm",), np.full(speed.size, MOTORING_NM),
                                   {"units": "Nm", "long_name": "mot"}),
        },
        coords={"speed_rpm": speed, "torque_Nm": torque},
        attrs={"idle_speed_rpm": IDLE_RPM, "inertia_kgm2": J_ENGINE, "displacement_L": DISPLACEMENT_L,
               "inertia_total_kgm2": J_ENGINE + J_IMPELLER + J_TURBINE,
               "fuel_name": "synthetic", "fuel_lhv_MJ_per_kg": LHV_MJ_PER_KG},
    )
    return ds


def transmission_dataset() -> xr.Dataset:
    gears = np.arange(1, len(GEAR_RATIOS) + 1)
    temps = np.array(TEMPS_C)
    speed = np.arange(0.0, 6001.0, 500.0)
    torque = np.arange(0.0, 301.0, 50.0)
    pressure = np.array([4.0, 8.0, 14.0])
    eff_t = np.array([EFF_COLD, EFF_WARM])
    eff = np.broadcast_to(eff_t[None, :, None, None], (gears.size, 2, speed.size, torque.size)).copy()
    _, tt, pp, nn = np.meshgrid(gears, temps, pressure, speed, indexing="ij")
    spin = spin_loss_Nm(tt, pp, nn)
    tt2, pp2, nn2 = np.meshgrid(temps, pressure, speed, indexing="ij")
    pump = pump_loss_Nm(tt2, pp2, nn2)
    return xr.Dataset(
        {
            "gear_efficiency": (("gear", "oil_temp_C", "input_speed_rpm", "input_torque_Nm"), eff,
                                {"units": "1", "long_name": "gear efficiency"}),
            "spin_loss_Nm": (("gear", "oil_temp_C", "line_pressure_bar", "input_speed_rpm"), spin,
                             {"units": "Nm", "long_name": "spin loss"}),
            "pump_loss_Nm": (("oil_temp_C", "line_pressure_bar", "input_speed_rpm"), pump,
                             {"units": "Nm", "long_name": "pump loss"}),
        },
        coords={"gear": gears, "oil_temp_C": temps, "input_speed_rpm": speed,
                "input_torque_Nm": torque, "line_pressure_bar": pressure},
    )


def converter_dataset() -> xr.Dataset:
    return xr.Dataset(
        {
            "k_factor_norm": (("speed_ratio",), k_factor_norm(SR), {"units": "1", "long_name": "K/K_stall"}),
            "torque_ratio": (("speed_ratio",), torque_ratio(SR), {"units": "1", "long_name": "TR"}),
        },
        coords={"speed_ratio": SR},
        attrs={"stall_k_factor": STALL_K},
    )


def shift_table() -> dict:
    """Upshift from gear g at 10·g mph (0 % pedal), 14·g (30 %), 28·g (100 %); downshift 6-10 mph below."""
    up, down = {}, {}
    for g in range(1, len(GEAR_RATIOS)):
        up[str(g)] = {"pedal_pct": [0.0, 30.0, 100.0], "vehicle_speed_mph": [10.0 * g, 14.0 * g, 28.0 * g]}
        down[str(g + 1)] = {"pedal_pct": [0.0, 30.0, 100.0],
                            "vehicle_speed_mph": [10.0 * g - 6.0, 14.0 * g - 6.0, 28.0 * g - 10.0]}
    return {"up": up, "down": down}


def vehicle_json() -> dict:
    lp = {str(g): {"engine_torque_Nm": [0.0, 200.0], "line_pressure_bar": [5.0, 12.0]}
          for g in range(1, len(GEAR_RATIOS) + 1)}
    lp["brake_at_stop_bar"] = 4.0
    a, b, c = ROAD_LOAD
    return {
        "rolling_radius_m": RADIUS_M,
        "inertia": {"total_kgm2": J_ENGINE + J_IMPELLER + J_TURBINE, "engine_kgm2": J_ENGINE,
                    "tc_total_kgm2": J_IMPELLER + J_TURBINE, "tc_impeller_kgm2": J_IMPELLER,
                    "tc_turbine_kgm2": J_TURBINE},
        "road_load": {"heavy": {"etw_lb": ETW_LB, "target_N": [a + 2.0, b + 0.5, c],
                                "offset_N": [2.0, 0.5, 0.0], "adjusted_N": [a, b, c]}},
        "line_pressure": lp,
        "shift_table": shift_table(),
        "accessories": {"electrical_W": 450.0, "alternator_efficiency": 0.7, "mechanical_W": 50.0,
                        "engine_load_W": ENGINE_LOAD_W},
        "fuel_meter_ratio": 0.97,
        "fuel_meter_r2": 0.999,
    }


SETUP = VehicleSetup(
    gear_ratios=GEAR_RATIOS,
    final_drive_ratio=FINAL_DRIVE,
    fuel_density_kg_per_L=0.74,
    fuel_lhv_MJ_per_kg=LHV_MJ_PER_KG,
    fuel_carbon_weight_fraction=0.86,
    test_weights={"heavy": (ETW_LB, ("udds", "hwfet", "us06", "la92"))},
    cycles={"udds": (0.0, 505.0, 1369.0), "hwfet": (0.0, 765.0), "us06": (0.0, 130.0, 600.0),
            "la92": (0.0, 300.0, 1435.0)},
)


def write_derived(folder: str | Path) -> Path:
    """Write the synthetic derived inputs into ``folder``; returns it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    engine_dataset().to_netcdf(folder / "engine.nc", engine="netcdf4")
    transmission_dataset().to_netcdf(folder / "transmission.nc", engine="netcdf4")
    converter_dataset().to_netcdf(folder / "torque_converter.nc", engine="netcdf4")
    (folder / "vehicle.json").write_text(json.dumps(vehicle_json(), indent=2))
    return folder


from datapaths import CYCLES_MIRROR  # noqa: E402  (honours the CYCLES_MIRROR variable)
