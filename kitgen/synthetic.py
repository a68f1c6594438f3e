"""The fully synthetic example kit ``synth8``: a car whose truth is known.

A second kit, unlike the Malibu in every component: a 1.8 L naturally
aspirated four, an 8-speed automatic with its own ratios and final drive, a
looser torque converter with another capacity and torque-ratio curve, other
tires, one test weight whose road load is given in SI units, other fuels, and
no measured fuel economy at all (no ``test_results.csv``). Every kit file,
``vehicle.yaml`` included, is written here from the physical models of
:mod:`kitgen.engine_model` and :mod:`kitgen.driveline_model` with seeded
test-cell noise, so that

* the pipeline's derived inputs can be compared with the truth that made the
  data (:mod:`kitgen.truth` writes that truth in the derived files' format),
* a simulation on the derived inputs can be compared with one on the truth.

Every number is a row of :data:`PARAMETERS` (origin ``assumed``, source
``synthetic``, with its reason); the same table goes into the kit's
``provenance.yaml`` and README. The truth helpers and lab procedures shared with
the Malibu generator (engine dyno, gearbox and converter stands, spin loss,
line-pressure law, shift schedule, coastdown drag) are the general functions
of :mod:`kitgen.generators`, which take the parameter table as an argument.

Run ``python -m kitgen.synthetic [--out ROOT]``; see ``kitgen/SYNTHETIC.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from kitgen import driveline_model as dm
from kitgen import engine_model as em
from kitgen.generators import engine_dyno, files, transmission_lab, vehicle
from kitgen.parameters import Param, markdown_table, table, yaml_row, yaml_scalar
from pipeline.provenance import write_text
from pipeline.units import GALLON_L, LB_TO_KG, MPH_TO_MPS

__all__ = [
    "VEHICLE", "SEED", "PARAMETERS", "P", "params", "engine_parameters", "max_torque_Nm", "rolling_radius_m",
    "engine_speed_rpm", "spin_loss_truth_Nm", "pump_loss_truth_Nm", "gear_efficiency_truth",
    "line_pressure_truth_bar", "shift_speed_mph", "coast_gear", "coast_spin_force_N", "k_factor_truth",
    "torque_ratio_truth", "converter_inertia_kgm2", "road_load_SI", "idle_fuel_map_g_per_s",
    "accessory_tests", "VARIANTS", "ENGINE_VARIANTS", "KIT_FILES", "generate_frames", "render_vehicle_yaml", "render_provenance",
    "render_readme", "summary", "generate", "main",
]

VEHICLE = "synth8"
SEED = 8080808  # any fixed number; eight gears

SYN = "synthetic"
# the converter's back-drive, never tested on a stand: the study's method, declared in vehicle.yaml and used by
# the truth (kitgen/truth.py)
BACKDRIVE_TORQUE_RATIO = 0.98
BACKDRIVE_K_GAIN = 1.7
COUPLING_K_MULTIPLE = 7.5


def _p(name, value, unit, reason):
    """A synthetic parameter: chosen, not measured; the reason says why."""
    return Param(name, value, unit, "assumed", SYN, f"synthetic: {reason}")


# ---------------------------------------------------------------------------
# THE parameter table (single source of truth for the generator, vehicle.yaml, provenance.yaml, README)

PARAMETERS: tuple[Param, ...] = (
    # --- vehicle ---
    _p("vehicle_name", "Synthetic compact sedan synth8", "-", "a made-up car; no real vehicle"),
    _p("displacement_L", 1.8, "L", "a 1.8 L inline-4, smaller than the Malibu's 2.5 L"),
    _p("gear_ratios", [4.70, 3.13, 2.10, 1.67, 1.28, 1.00, 0.84, 0.67], "-",
       "an 8-speed planetary automatic, 7.0 ratio spread, 6th direct"),
    _p("final_drive_ratio", 3.23, "-", "final drive of a small-engine 8-speed transaxle"),
    _p("tire_size", "205/55R16", "-", "a compact car's tire"),
    _p("rolling_radius_factor", 0.98, "-",
       "rolling per unloaded radius; the kit states only the tire size, so the truth uses the documented "
       "factor (no kit file measures the radius)"),
    _p("idle_speed_rpm", 700.0, "rpm", "warm idle in drive"),
    _p("test_weight_name", "etw", "-", "one chassis-dyno setting, road load in SI units"),
    _p("etw_lb", 3375.0, "lb", "equivalent test weight of a compact sedan (1531 kg)"),
    _p("target_A_N", 118.6, "N", "coastdown target A"),
    _p("target_B_N_per_mps", 1.42, "N/(m/s)", "coastdown target B"),
    _p("target_C_N_per_mps2", 0.392, "N/(m/s)2", "coastdown target C (CdA about 0.64 m2)"),
    _p("cycles", ["udds", "hwfet", "us06", "la92"], "-", "the four EPA schedules the Malibu also runs"),
    _p("cycle_phases_s", {"udds": [0, 505, 1369], "hwfet": [0, 765], "us06": [0, 130, 600],
                          "la92": [0, 300, 1435]}, "s",
       "the EPA schedules' usual phase boundaries (ends: the schedules' durations)"),
    # fuels: the map fuel carries more energy per gram than the vehicle-test fuel (the Malibu's is the reverse)
    _p("vehicle_fuel", {"name": "synthetic E10 certification fuel", "density_kg_per_L": 0.744,
                        "lhv_MJ_per_kg": 41.90, "carbon_weight_fraction": 0.823}, "-",
       "an E10 test fuel like a Tier 3 certification fuel"),
    _p("map_fuel", {"name": "synthetic E0 reference fuel", "density_kg_per_L": 0.740, "lhv_MJ_per_kg": 43.20,
                    "carbon_weight_fraction": 0.865}, "-", "an ethanol-free reference fuel on the engine dyno"),
    # --- engine ratings and shape ---
    _p("peak_torque_Nm", 176.0, "Nm", "a naturally aspirated 1.8 L four"),
    _p("peak_torque_speed_rpm", 4200.0, "rpm", "peak torque speed"),
    _p("rated_power_W", 103000.0, "W", "rated power"),
    _p("rated_power_speed_rpm", 6200.0, "rpm", "rated power speed"),
    _p("low_speed_torque_Nm", 140.0, "Nm", "80 % of peak torque at 1000 rpm"),
    _p("low_speed_rpm", 1000.0, "rpm", "lowest mapped speed anchors the low-speed torque"),
    _p("max_speed_rpm", 6600.0, "rpm", "top of the mapped speed range"),
    _p("stroke_m", 0.0885, "m", "bore 80.5 mm x stroke 88.5 mm"),
    _p("indicated_efficiency", 0.415, "-", "gross indicated efficiency of a port-injected 10.5:1 engine"),
    _p("heat_loss_coeff", 0.07, "-", "heat loss per cycle grows at low speed"),
    _p("heat_loss_ref_speed_rpm", 2000.0, "rpm", "reference speed of the heat-loss term"),
    _p("light_load_coeff", 0.32, "-", "slower combustion at light load"),
    _p("light_load_imep_Pa", 2.2e5, "Pa", "IMEP over which the light-load loss fades"),
    _p("knock_max_loss", 0.08, "-", "knock-limited spark retard at low speed and full load"),
    _p("knock_end_speed_rpm", 4500.0, "rpm", "knock limit fades with speed"),
    _p("knock_onset_load", 0.75, "-", "knock retard above 75 % load"),
    _p("enrichment_lambda_min", 0.87, "-", "component-protection enrichment at rated power"),
    _p("enrichment_start_speed_rpm", 4500.0, "rpm", "enrichment rises from 4500 rpm to the power peak"),
    _p("enrichment_onset_load", 0.88, "-", "enrichment only above 88 % load"),
    _p("fmep_a_Pa", 0.45e5, "Pa", "Chen-Flynn constant term"),
    _p("fmep_b", 0.035, "-", "Chen-Flynn load term"),
    _p("fmep_c_Pa_s_per_m", 0.07e5, "Pa s/m", "Chen-Flynn linear piston-speed term"),
    _p("fmep_d_Pa_s2_per_m2", 0.0010e5, "Pa s2/m2", "Chen-Flynn quadratic piston-speed term"),
    _p("exhaust_pressure_Pa", 1.04e5, "Pa", "exhaust back pressure at low flow"),
    _p("exhaust_backpressure_Pa_s2_per_m2", 0.0007e5, "Pa s2/m2", "exhaust pressure rises with flow squared"),
    _p("closed_throttle_manifold_Pa", 0.28e5, "Pa", "manifold pressure at closed throttle"),
    _p("wot_manifold_Pa", 0.96e5, "Pa", "manifold pressure at wide-open throttle"),
    _p("throttle_shape", 0.45, "-", "throttle column only"),
    _p("efficiency_scale", 1.0, "-", "global efficiency knob, 1 = as built"),
    _p("friction_scale", 1.0, "-", "global friction knob, 1 = as built"),
    # --- engine dyno test plan ---
    _p("map_speeds_rpm", [1000, 1300, 1600, 1900, 2200, 2500, 2800, 3100, 3600, 4100, 4600, 5100, 5600, 6100, 6600],
       "rpm", "denser at low speed, none below 1000 rpm (as in the study's test plan)"),
    _p("map_dense_until_rpm", 3100.0, "rpm", "the fine load step applies up to this speed"),
    _p("map_torque_step_low_Nm", 15.0, "Nm", "load step at low speed"),
    _p("map_torque_step_high_Nm", 25.0, "Nm", "load step at high speed"),
    _p("map_min_torque_Nm", 8.0, "Nm", "lowest load set point"),
    _p("map_full_load_gap_Nm", 10.0, "Nm", "part-load set points stop this far below full load"),
    _p("full_load_throttle_pct", 98.0, "%", "the car's own full-load throttle"),
    _p("derated_speeds_rpm", [4100, 5600], "rpm", "two stand full-load points with a derated engine"),
    _p("derated_torque_factor", [0.94, 0.95], "-", "derated points fall 5-6 % short of the true curve"),
    _p("derated_throttle_pct", [91.0, 92.5], "%", "throttle below the car's full-load throttle"),
    # --- inertia and spin-down ---
    _p("total_inertia_kgm2", 0.165, "kg m2", "engine plus converter impeller"),
    _p("tc_mass_kg", 10.2, "kg", "a smaller converter than the Malibu's"),
    _p("tc_diameter_m", 0.245, "m", "converter outer diameter"),
    _p("tc_impeller_share", 0.62, "-", "share of the converter's inertia on the impeller side"),
    _p("tc_inertia_k", 0.25, "-",
       "J = k m r2; the kit gives only mass and diameter, so the truth uses the study's estimate rule"),
    _p("spindown_start_rpm", 5800.0, "rpm", "governed speed in park before ignition off"),
    _p("spindown_rate_Hz", 100.0, "Hz", "CAN logging rate"),
    _p("can_torque_resolution_Nm", 0.5, "Nm", "CAN torque signal resolution"),
    # --- chassis-dyno full-pedal points (gear -> held speeds) ---
    _p("wot_points_mph", {"3": [12, 16, 20, 24, 28, 32, 36, 40, 44, 48], "4": [52, 56, 60, 64, 68, 72, 76, 80, 84]},
       "mph", "speed held in 3rd and 4th: about 1100-6200 rpm, the derated speeds covered"),
    # --- transmission ---
    _p("atf_nu_40_cSt", 25.0, "cSt", "a low-viscosity ATF data sheet"),
    _p("atf_nu_100_cSt", 5.5, "cSt", "a low-viscosity ATF data sheet"),
    _p("reference_oil_temp_C", 93.0, "C", "hot oil, reference of the drag laws and the simulator's default"),
    _p("oil_temps_C", [40.0, 93.0], "C", "cold and hot stand oil"),
    _p("line_pressures_bar", [6.0, 12.0], "bar", "stand line pressures"),
    _p("pump_displacement_cm3", 9.0, "cm3", "a small fixed-displacement pump"),
    _p("pump_mech_efficiency", 0.86, "-", "pump mechanical efficiency"),
    _p("pump_leakage_per_krpm", 0.07, "-", "pressure torque rises 7 % per 1000 rpm"),
    _p("pump_viscous_Nm_per_krpm", 0.08, "Nm", "viscous drag of the pump rotor at 93 C"),
    _p("gear_drag_Nm_per_krpm", [0.50, 0.42, 0.38, 0.33, 0.28, 0.04, 0.26, 0.30], "Nm",
       "open-clutch drag per gear at 93 C; 6th (direct) has almost none"),
    _p("drag_viscosity_exponent", 0.55, "-", "wet-clutch drag grows less than linearly with viscosity"),
    _p("mesh_efficiency", [0.958, 0.964, 0.969, 0.973, 0.977, 0.985, 0.980, 0.975], "-",
       "gear-train efficiency including the final drive"),
    _p("mesh_cold_penalty", 0.0035, "-", "efficiency lost per unit viscosity ratio"),
    _p("trans_input_torques_Nm", [20, 45, 70, 100, 140, 190], "Nm", "stand input torque set points"),
    _p("trans_input_speeds_rpm", [600, 1200, 1800, 2400, 3000, 3800, 4600], "rpm", "stand input speed set points"),
    _p("stand_max_output_torque_Nm", 2000.0, "Nm", "output dynamometers' torque limit"),
    _p("stand_max_input_power_W", 90000.0, "W", "input motor's power limit"),
    _p("stand_max_output_speed_rpm", 2000.0, "rpm", "output dynamometers' speed limit"),
    _p("trans_max_input_speed_rpm", [3800, 4600, 4600, 4600, 4600, 4600, 4600, 4600], "rpm",
       "low gears not tested at speeds the schedule never holds them"),
    _p("stand_aborted_fraction", 0.01, "-", "share of points lost to stand faults"),
    _p("spin_max_input_speed_rpm", [3000, 3500, 4000, 4500, 5000, 5000, 5000, 5000], "rpm",
       "spin-loss sweep top speed by gear"),
    _p("spin_speed_step_rpm", 500.0, "rpm", "spin-loss speed sweep step from 500 rpm"),
    # --- torque converter ---
    _p("tc_stall_k", 168.0, "rpm/sqrt(Nm)", "a looser converter for a smaller engine (Malibu 145)"),
    _p("tc_capacity_exponent", 3.0, "-", "K rises earlier towards coupling than the Malibu's (4)"),
    _p("tc_stall_torque_ratio", 2.25, "-", "torque ratio at stall"),
    _p("tc_coupling_speed_ratio", 0.84, "-", "coupling point"),
    _p("tc_torque_ratio_shape", 1.25, "-", "convex torque-ratio fall"),
    _p("tc_input_speed_rpm", 1800.0, "rpm", "input held at 1800 rpm"),
    _p("tc_speed_ratios", [0.30, 0.35, 0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80, 0.84, 0.88, 0.91, 0.94,
                           0.97, 0.99], "-", "speed ratio swept from 0.99 down to 0.30"),
    # --- line pressure law (per gear) ---
    _p("line_pressure_base_bar", [9.5, 7.0, 6.0, 5.0, 4.5, 5.5, 4.0, 3.6], "bar", "pressure at 0 Nm per gear"),
    _p("line_pressure_slope_bar_per_Nm", [0.034, 0.026, 0.022, 0.015, 0.012, 0.030, 0.010, 0.008], "bar/Nm",
       "rise with engine torque per gear"),
    _p("line_pressure_min_bar", 3.0, "bar", "regulator floor"),
    _p("line_pressure_max_bar", 17.0, "bar", "regulator ceiling"),
    _p("line_pressure_stop_bar", 4.5, "bar", "at a stop with the brake applied"),
    _p("line_pressure_rate_Hz", 2.0, "Hz", "in-car log rate (kept low so the kit stays small)"),
    # --- shift schedule ---
    _p("upshift_speed_pedal0_rpm", 1500.0, "rpm", "light-pedal upshift engine speed"),
    _p("upshift_speed_pedal100_rpm", [6300.0, 6200.0, 6100.0, 6000.0, 5600.0, 5000.0, 4200.0], "rpm",
       "full-pedal upshift engine speed per gear pair 1-2..7-8"),
    _p("upshift_pedal_exponent", 1.8, "-", "shift speed grows progressively with pedal"),
    _p("downshift_hysteresis", 0.80, "-", "downshift at 80 % of the upshift speed"),
    _p("shift_pedals_pct", [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100], "%", "fixed pedal positions"),
    # --- road load and coastdown ---
    _p("road_load_offset_A_N", 3.40, "N", "driveline drag included in the targets, on A"),
    _p("road_load_offset_B_N_per_mps", 0.550, "N/(m/s)", "driveline drag included in the targets, on B"),
    _p("coastdown_mass_factor", 1.015, "-", "effective mass = ETW x 1.015 (the simulator's dynamic mass factor)"),
    _p("coastdown_start_mph", 75.0, "mph", "coastdown start speed"),
    _p("coastdown_end_mph", 12.0, "mph", "coastdown end speed"),
    _p("coastdown_rate_Hz", 5.0, "Hz", "dyno logging rate"),
    # --- accessories ---
    _p("electrical_load_W", 420.0, "W", "time-weighted mean electrical load over the logged tests"),
    _p("alternator_efficiency", 0.62, "-", "alternator efficiency"),
    _p("mechanical_accessory_W", 40.0, "W", "mechanical accessory load"),
    _p("system_voltage_V", 14.2, "V", "charging voltage"),
    _p("recharge_extra_W", 200.0, "W", "battery recharge at the start of UDDS and LA92"),
    _p("recharge_time_constant_s", 90.0, "s", "recharge fades over 1.5 minutes"),
    _p("accessory_log_s", 240.0, "s", "each test logged for its first 4 minutes only (keeps the kit small)"),
    # --- fuel meter ---
    _p("fuel_meter_ratio", 0.978, "-", "the in-car meter reads 97.8 % of the bag fuel"),
    _p("nominal_mpg", {"udds": 33.0, "hwfet": 48.0, "us06": 27.0, "la92": 29.0}, "mpg",
       "plausible magnitudes for the bag fuel only (there are no measured results)"),
    _p("cycle_distances_mi", {"udds": 7.45, "hwfet": 10.26, "us06": 8.01, "la92": 9.82}, "mi",
       "nominal schedule distances, scale the bag fuel only"),
    _p("tests_per_cycle", 2, "-", "two fuel-meter tests per cycle"),
    # --- idle ---
    _p("idle_torque_Nm", 0.0, "Nm", "idle fuel at zero brake torque, the pipeline's default idle point"),
    # --- noise (test-cell scatter) ---
    _p("seed", SEED, "-", "fixed seed: the same code gives the same bytes"),
    _p("noise_setpoint_speed_rpm", 4.0, "rpm", "engine dyno speed control scatter"),
    _p("noise_setpoint_torque_Nm", 1.0, "Nm", "engine dyno load control scatter"),
    _p("noise_torque_Nm", 0.3, "Nm", "torque flange uncertainty"),
    _p("noise_fuel_rel", 0.004, "-", "Coriolis fuel meter, relative"),
    _p("noise_fuel_g_per_s", 0.002, "g/s", "Coriolis fuel meter, absolute"),
    _p("noise_throttle_pct", 0.2, "%", "throttle position sensor"),
    _p("noise_can_torque_Nm", 0.5, "Nm", "CAN torque estimate scatter"),
    _p("noise_can_speed_rpm", 2.0, "rpm", "CAN engine speed scatter"),
    _p("noise_wot_torque_Nm", 1.2, "Nm", "in-car torque estimate at full load"),
    _p("noise_trans_torque_Nm", 0.15, "Nm", "stand input torque flange"),
    _p("noise_trans_output_rel", 0.0005, "-", "stand output torque, relative"),
    _p("noise_trans_output_Nm", 0.5, "Nm", "stand output torque, absolute"),
    _p("noise_stand_speed_rpm", 0.5, "rpm", "stand speed encoders"),
    _p("noise_spin_loss_Nm", 0.04, "Nm", "spin-loss torque, absolute"),
    _p("noise_spin_loss_rel", 0.005, "-", "spin-loss torque, relative"),
    _p("noise_tc_torque_Nm", 0.1, "Nm", "converter stand torque flanges, absolute"),
    _p("noise_tc_torque_rel", 0.002, "-", "converter stand torque flanges, relative"),
    _p("noise_tc_speed_ratio", 0.001, "-", "converter speed ratio"),
    _p("noise_line_pressure_bar", 0.08, "bar", "in-car pressure transducer"),
    _p("noise_vehicle_speed_mph", 0.005, "mph", "dyno roll speed"),
    _p("noise_held_speed_mph", 0.05, "mph", "dyno speed control while held"),
    _p("noise_shift_speed_mph", 0.4, "mph", "shift speed read from a trace"),
    _p("noise_voltage_V", 0.03, "V", "voltage logger"),
    _p("noise_current_A", 0.8, "A", "current clamp and load switching"),
    _p("noise_fuel_meter_rel", 0.0012, "-", "test-to-test scatter of meter against bag"),
    _p("noise_bag_fuel_rel", 0.01, "-", "test-to-test spread of the bag fuel"),
)

P = table(PARAMETERS)

#: The same car with other gearboxes (``python -m kitgen.synthetic --variant 10-speed``): the rows that
#: change, each a value per gear where synth8's row has one; every other row is synth8's. They exist so
#: that a test can ask, against a known truth, whether anything in the pipeline or the simulator assumes
#: a gear count (``tests/test_synthetic_e2e.py``). Each has its own noise seed.
VARIANTS: dict[str, tuple[Param, ...]] = {
    "5-speed": (
        _p("gear_ratios", [3.90, 2.30, 1.45, 1.00, 0.75], "-", "a 5-speed automatic, 5.2 ratio spread, 4th direct"),
        _p("final_drive_ratio", 3.60, "-", "a shorter final drive for the wider steps"),
        _p("gear_drag_Nm_per_krpm", [0.50, 0.40, 0.32, 0.04, 0.28], "Nm", "open-clutch drag; 4th (direct) almost none"),
        _p("mesh_efficiency", [0.958, 0.966, 0.972, 0.985, 0.976], "-", "direct 4th best"),
        _p("trans_max_input_speed_rpm", [3800, 4600, 4600, 4600, 4600], "rpm", "1st not tested at high speed"),
        _p("spin_max_input_speed_rpm", [3000, 3500, 4000, 5000, 5000], "rpm", "spin-loss sweep top speed by gear"),
        _p("line_pressure_base_bar", [9.0, 7.0, 5.5, 5.0, 4.0], "bar", "pressure at 0 Nm per gear"),
        _p("line_pressure_slope_bar_per_Nm", [0.032, 0.024, 0.016, 0.028, 0.010], "bar/Nm",
           "rise with engine torque per gear"),
        _p("upshift_speed_pedal100_rpm", [6200.0, 6100.0, 5800.0, 5000.0], "rpm",
           "full-pedal upshift engine speed per gear pair 1-2..4-5"),
        _p("seed", 555, "-", "the 5-speed variant's own noise"),
    ),
    "10-speed": (
        _p("gear_ratios", [4.70, 2.99, 2.15, 1.80, 1.52, 1.28, 1.00, 0.85, 0.69, 0.64], "-",
           "a 10-speed automatic, 7.3 ratio spread, 7th direct, close top ratios"),
        _p("final_drive_ratio", 3.07, "-", "final drive of a 10-speed transaxle"),
        _p("gear_drag_Nm_per_krpm", [0.50, 0.45, 0.42, 0.38, 0.33, 0.28, 0.04, 0.26, 0.28, 0.30], "Nm",
           "open-clutch drag; 7th (direct) almost none"),
        _p("mesh_efficiency", [0.958, 0.962, 0.966, 0.969, 0.972, 0.976, 0.985, 0.980, 0.976, 0.972], "-",
           "direct 7th best"),
        _p("trans_max_input_speed_rpm", [3800] + [4600] * 9, "rpm", "1st not tested at high speed"),
        _p("spin_max_input_speed_rpm", [3000, 3500, 4000, 4500] + [5000] * 6, "rpm", "spin-loss sweep top speed by gear"),
        _p("line_pressure_base_bar", [9.5, 7.5, 6.5, 6.0, 5.0, 4.5, 5.5, 4.0, 3.8, 3.6], "bar",
           "pressure at 0 Nm per gear"),
        _p("line_pressure_slope_bar_per_Nm", [0.034, 0.028, 0.024, 0.020, 0.015, 0.012, 0.030, 0.010, 0.009, 0.008],
           "bar/Nm", "rise with engine torque per gear"),
        _p("upshift_speed_pedal100_rpm", [6300.0, 6250.0, 6200.0, 6100.0, 6000.0, 5800.0, 5400.0, 4800.0, 4200.0],
           "rpm", "full-pedal upshift engine speed per gear pair 1-2..9-10"),
        _p("seed", 101010, "-", "the 10-speed variant's own noise"),
    ),
}


#: The same car with another engine shape (``python -m kitgen.synthetic --variant turbo-1.5``), for
#: the gridding comparison (``kitgen.compare_gridding``): a fuel map's error between its points depends
#: on the engine's curvature against the test plan, so synth8's engine alone cannot show whether a
#: gridding method carries a bias. Each replaces the engine rows (and the test plan and car rows that
#: must follow the engine), keeps synth8's gearbox, and has its own noise seed. Rows synth8 has no
#: row for (:data:`ENGINE_ROWS`) are appended after synth8's.
ENGINE_VARIANTS: dict[str, tuple[Param, ...]] = {
    "turbo-1.5": (
        _p("engine_description", "1.5 L turbocharged I4", "-", "a downsized direct-injection turbo four"),
        _p("displacement_L", 1.5, "L", "a downsized 1.5 L turbocharged inline-4"),
        _p("peak_torque_Nm", 250.0, "Nm", "boost-limited flat torque of a 1.5 L turbo"),
        _p("peak_torque_speed_rpm", 1700.0, "rpm", "the plateau starts once the turbocharger spools up"),
        _p("plateau_end_speed_rpm", 4000.0, "rpm", "end of the flat torque plateau"),
        _p("rated_power_W", 120000.0, "W", "rated power"),
        _p("rated_power_speed_rpm", 5500.0, "rpm", "rated power speed"),
        _p("low_speed_torque_Nm", 160.0, "Nm", "below the boost threshold torque falls steeply"),
        _p("max_speed_rpm", 6000.0, "rpm", "top of the mapped speed range"),
        _p("stroke_m", 0.0872, "m", "bore 74 mm x stroke 87.2 mm"),
        _p("indicated_efficiency", 0.41, "-", "gross indicated efficiency of a direct-injection turbo"),
        _p("knock_max_loss", 0.14, "-", "boosted: more knock-limited spark retard at low speed and high load"),
        _p("knock_end_speed_rpm", 5000.0, "rpm", "knock limit fades with speed"),
        _p("knock_onset_load", 0.6, "-", "knock retard above 60 % load"),
        _p("enrichment_start_speed_rpm", 4200.0, "rpm", "enrichment rises towards the power peak"),
        _p("enrichment_lambda_min", 0.84, "-", "turbine-inlet protection enrichment"),
        _p("wot_manifold_Pa", 1.9e5, "Pa", "boost pressure at full load, once the turbocharger has spooled up"),
        _p("boost_start_speed_rpm", 1000.0, "rpm", "no boost below this speed: too little exhaust energy to drive "
                                                   "the turbine; boost builds up to the peak-torque speed"),
        _p("natural_wot_manifold_Pa", 0.96e5, "Pa", "full-load manifold pressure without boost (synth8's)"),
        _p("map_speeds_rpm", [1000, 1250, 1500, 1750, 2000, 2250, 2500, 2750, 3000, 3500, 4000, 4500, 5000, 5500,
                              6000], "rpm", "denser at low speed, none below 1000 rpm"),
        _p("map_dense_until_rpm", 3000.0, "rpm", "the fine load step applies up to this speed"),
        _p("map_torque_step_low_Nm", 20.0, "Nm", "load step at low speed"),
        _p("map_torque_step_high_Nm", 30.0, "Nm", "load step at high speed"),
        _p("derated_speeds_rpm", [3500, 5000], "rpm", "two stand full-load points with a derated engine"),
        _p("wot_points_mph", {"3": [12, 16, 20, 24, 28, 32, 36, 40, 44, 48], "4": [52, 56, 60, 64, 68, 72, 76, 80]},
           "mph", "speed held in 3rd and 4th: about 1100-5950 rpm, the derated speeds covered"),
        _p("seed", 151515, "-", "the turbo variant's own noise"),
    ),
    "na-3.5": (
        _p("engine_description", "3.5 L NA V6", "-", "a large naturally aspirated V6"),
        _p("displacement_L", 3.5, "L", "a large 3.5 L naturally aspirated V6"),
        _p("peak_torque_Nm", 340.0, "Nm", "a naturally aspirated 3.5 L V6"),
        _p("peak_torque_speed_rpm", 4700.0, "rpm", "peak torque speed"),
        _p("rated_power_W", 205000.0, "W", "rated power"),
        _p("rated_power_speed_rpm", 6400.0, "rpm", "rated power speed"),
        _p("low_speed_torque_Nm", 275.0, "Nm", "81 % of peak torque at 1000 rpm"),
        _p("max_speed_rpm", 6800.0, "rpm", "top of the mapped speed range"),
        _p("stroke_m", 0.083, "m", "bore 94 mm x stroke 83 mm"),
        _p("indicated_efficiency", 0.405, "-", "gross indicated efficiency of a port-injected V6"),
        _p("fmep_a_Pa", 0.52e5, "Pa", "Chen-Flynn constant term: six cylinders, more rubbing surface"),
        _p("map_speeds_rpm", [1000, 1300, 1600, 1900, 2200, 2500, 2800, 3100, 3600, 4100, 4600, 5100, 5600, 6100,
                              6800], "rpm", "denser at low speed, none below 1000 rpm"),
        _p("map_torque_step_low_Nm", 25.0, "Nm", "load step at low speed"),
        _p("map_torque_step_high_Nm", 40.0, "Nm", "load step at high speed"),
        _p("map_full_load_gap_Nm", 15.0, "Nm", "part-load set points stop this far below full load"),
        _p("tc_stall_k", 125.0, "rpm/sqrt(Nm)", "a tighter converter for a larger engine"),
        _p("etw_lb", 4250.0, "lb", "a larger car for the larger engine (1928 kg)"),
        _p("target_A_N", 150.0, "N", "coastdown target A"),
        _p("target_B_N_per_mps", 1.80, "N/(m/s)", "coastdown target B"),
        _p("target_C_N_per_mps2", 0.445, "N/(m/s)2", "coastdown target C"),
        _p("seed", 353535, "-", "the V6 variant's own noise"),
    ),
}
#: rows an engine variant may add that synth8's table has none for (synth8's defaults apply otherwise)
ENGINE_ROWS = ("engine_description", "plateau_end_speed_rpm", "boost_start_speed_rpm", "natural_wot_manifold_Pa")


def variant_parameters(variant: str | None = None) -> tuple[Param, ...]:
    """The parameter table of synth8 (``None``) or of one of its :data:`VARIANTS` or :data:`ENGINE_VARIANTS`,
    rows in synth8's order (an engine variant's rows of :data:`ENGINE_ROWS` after them)."""
    if variant is None:
        return PARAMETERS
    rows = {**VARIANTS, **ENGINE_VARIANTS}.get(variant)
    if rows is None:
        raise ValueError(f"unknown synth8 variant {variant!r}; known: {', '.join([*VARIANTS, *ENGINE_VARIANTS])}")
    over = {r.name: r for r in rows}
    extra = set(ENGINE_ROWS) if variant in ENGINE_VARIANTS else set()
    unknown = set(over) - {r.name for r in PARAMETERS} - extra
    if unknown:
        raise ValueError(f"variant {variant!r} sets parameters synth8 does not have: {sorted(unknown)}")
    return tuple(over.get(r.name, r) for r in PARAMETERS) + tuple(over[n] for n in ENGINE_ROWS if n in over)


def variant(name: str | None = None) -> dict:
    """Parameter values by name of synth8 (``None``) or of one of its :data:`VARIANTS` (a new dict)."""
    return table(variant_parameters(name))


def params() -> dict:
    """The parameter values by name (a copy)."""
    return dict(P)


def _with_malibu_keys(p: dict) -> dict:
    """The table under the key names the shared truth helpers of `kitgen.generators` read."""
    q = dict(p)
    q["map_fuel_lhv_MJ_per_kg"] = p["map_fuel"]["lhv_MJ_per_kg"]
    return q


# ---------------------------------------------------------------------------
# the truth (also read by kitgen.truth)


def engine_parameters(p: dict | None = None) -> em.EngineParameters:
    """The engine model's parameters (map fuel's heating value)."""
    return engine_dyno.engine_parameters(_with_malibu_keys(P if p is None else p))


def max_torque_Nm(speed_rpm, p: dict | None = None):
    """True full-load torque curve [Nm] (see :func:`kitgen.engine_model.max_torque_Nm`)."""
    return engine_dyno.max_torque_of(engine_parameters(p), speed_rpm)


def rolling_radius_m(p: dict | None = None) -> float:
    """True rolling radius [m]: factor x unloaded radius of the tire size."""
    return vehicle.rolling_radius_m(P if p is None else p)


def engine_speed_rpm(vehicle_speed_mps, gear, p: dict | None = None):
    """Engine speed of a locked driveline in a gear [rpm]."""
    return vehicle.engine_speed_rpm(P if p is None else p, vehicle_speed_mps, gear)


def spin_loss_truth_Nm(gear, oil_temp_C, line_pressure_bar, input_speed_rpm, p: dict | None = None):
    """True spin loss at the input, pump plus gear drag [Nm]."""
    return transmission_lab.trans_spin_loss_truth(P if p is None else p, gear, oil_temp_C, line_pressure_bar, input_speed_rpm)


def pump_loss_truth_Nm(oil_temp_C, line_pressure_bar, input_speed_rpm, p: dict | None = None):
    """True oil-pump loss at the input [Nm]."""
    return transmission_lab.trans_pump_loss_truth(P if p is None else p, oil_temp_C, line_pressure_bar, input_speed_rpm)


def gear_efficiency_truth(gear, oil_temp_C, p: dict | None = None):
    """True gear-train efficiency (mesh loss proportional to torque) [-]."""
    return transmission_lab.trans_efficiency_truth(P if p is None else p, gear, oil_temp_C)


def line_pressure_truth_bar(gear, engine_torque_Nm, p: dict | None = None):
    """True line-pressure law, brake released [bar]."""
    return vehicle.line_pressure_truth(P if p is None else p, gear, engine_torque_Nm)


def shift_speed_mph(direction: str, from_gear: int, pedal_pct, p: dict | None = None):
    """True shift speed of the schedule [mph] (see :func:`kitgen.generators.vehicle.shift_speed_mph`)."""
    return vehicle.shift_speed_mph(P if p is None else p, direction, from_gear, pedal_pct)


def coast_gear(speed_mph, p: dict | None = None) -> int:
    """Gear of a coast in drive at pedal 0."""
    return vehicle.coast_gear(P if p is None else p, speed_mph)


def coast_spin_force_N(speed_mps, gear, p: dict | None = None) -> float:
    """Transmission drag at the wheel in a coast in drive [N] (see :func:`kitgen.generators.vehicle.coastdown_spin_force_N`)."""
    return vehicle.coastdown_spin_force_N(_with_malibu_keys(P if p is None else p), speed_mps, gear)


def k_factor_truth(speed_ratio, p: dict | None = None):
    """True converter K factor in drive [rpm/sqrt(Nm)]."""
    p = P if p is None else p
    return dm.k_factor(speed_ratio, p["tc_stall_k"], p["tc_capacity_exponent"])


def torque_ratio_truth(speed_ratio, p: dict | None = None):
    """True converter torque ratio in drive [-]."""
    p = P if p is None else p
    return dm.torque_ratio(speed_ratio, p["tc_stall_torque_ratio"], p["tc_coupling_speed_ratio"],
                           p["tc_torque_ratio_shape"])


def converter_inertia_kgm2(p: dict | None = None) -> tuple[float, float, float]:
    """True converter inertia: total, impeller and turbine [kg·m²].

    Notes
    -----
    .. math:: J = k\\, m\\, (d/2)^2, \\quad J_{imp} = s\\, J, \\quad J_{tur} = (1 - s)\\, J

    References
    ----------
    SAE 2015-01-1140, Benchmarking and Modeling of a Conventional Mid-Size Car
    Using ALPHA (converter inertia estimated from mass and diameter, split
    between impeller and turbine).
    """
    p = P if p is None else p
    j = p["tc_inertia_k"] * p["tc_mass_kg"] * (0.5 * p["tc_diameter_m"]) ** 2
    return j, p["tc_impeller_share"] * j, (1.0 - p["tc_impeller_share"]) * j


def road_load_SI(p: dict | None = None) -> tuple[float, float, float, float]:
    """Target road load ``(A [N], B [N/(m/s)], C [N/(m/s)²], ETW [kg])``."""
    p = P if p is None else p
    return p["target_A_N"], p["target_B_N_per_mps"], p["target_C_N_per_mps2"], p["etw_lb"] * LB_TO_KG


def idle_fuel_map_g_per_s(p: dict | None = None) -> float:
    """Engine fuel at idle speed and idle torque, map fuel, engine dyno [g/s]."""
    p = P if p is None else p
    return float(em.fuel_rate_g_per_s(engine_parameters(p), p["idle_speed_rpm"], p["idle_torque_Nm"]))


def _overall(p, gear):
    return np.asarray(p["gear_ratios"])[np.asarray(gear) - 1] * p["final_drive_ratio"]


# ---------------------------------------------------------------------------
# file generators: each returns a DataFrame with the KIT.md columns


def _rng(name: str, p=P) -> np.random.Generator:
    # one independent stream per file, so a change to one file leaves the others' bytes alone; the table's
    # seed (a copy of P with another seed gives the same kit with other noise: the coverage study)
    return np.random.default_rng([p["seed"], sum(ord(c) * 31**i for i, c in enumerate(name)) % (2**32)])


def gen_engine_map(p=P) -> pd.DataFrame:
    """Steady-state engine dyno points: the Malibu's engine-dyno procedure on this kit's engine."""
    return engine_dyno.gen_engine_map(p, engine=engine_parameters(p), rng=_rng("engine_map", p),
                             dense_until_rpm=p["map_dense_until_rpm"], full_load_gap_Nm=p["map_full_load_gap_Nm"],
                             throttle_max_pct=97.0)


def gen_engine_spindown(p=P) -> pd.DataFrame:
    """Ignition-off spin-down in park: the Malibu's procedure on this kit's engine and inertia."""
    return engine_dyno.gen_engine_spindown(p, engine=engine_parameters(p), rng=_rng("engine_spindown", p))


def gen_wot_dyno(p=P) -> pd.DataFrame:
    """Chassis-dyno full-pedal points, speed held, converter locked."""
    rng = _rng("wot_dyno", p)
    rows = []
    for gear_key, speeds in p["wot_points_mph"].items():
        gear = int(gear_key)
        for v_mph in speeds:
            v = v_mph + p["noise_held_speed_mph"] * rng.standard_normal()
            n = float(engine_speed_rpm(v * MPH_TO_MPS, gear, p))
            t = float(max_torque_Nm(n, p)) + p["noise_wot_torque_Nm"] * rng.standard_normal()
            th = p["full_load_throttle_pct"] + abs(p["noise_throttle_pct"] * rng.standard_normal())
            rows.append({"vehicle_speed_mph": v, "gear": gear,
                         "engine_speed_rpm": n + p["noise_can_speed_rpm"] * rng.standard_normal(),
                         "engine_torque_Nm": t, "throttle_pct": min(th, 100.0)})
    return pd.DataFrame(rows)


def gen_trans_efficiency(p=P) -> pd.DataFrame:
    """Transmission stand points: the Malibu's stand plan and limits run on this kit's gearbox."""
    return transmission_lab.gen_trans_efficiency(
        p, efficiency=lambda p, gear, temp: gear_efficiency_truth(gear, temp, p),
        spin=lambda p, gear, temp, press, n_in: spin_loss_truth_Nm(gear, temp, press, n_in, p),
        rng=_rng("trans_efficiency", p))


def gen_trans_spin_loss(p=P) -> pd.DataFrame:
    """Spin losses, no output load, each gear to its top speed (the Malibu's stand procedure)."""
    return transmission_lab.gen_trans_spin_loss(
        p, spin=lambda p, gear, temp, press, n_in: spin_loss_truth_Nm(gear, temp, press, n_in, p),
        rng=_rng("trans_spin_loss", p))


def gen_torque_converter(p=P) -> pd.DataFrame:
    """Converter unlocked, input held, speed ratio swept (the Malibu's procedure, this kit's converter)."""
    return transmission_lab.gen_torque_converter(p, k_factor=lambda p, sr: k_factor_truth(sr, p),
                                   torque_ratio=lambda p, sr: torque_ratio_truth(sr, p), rng=_rng("torque_converter", p))


def gen_shift_points(p=P) -> pd.DataFrame:
    """Upshift and downshift speeds at fixed pedal positions (the Malibu's procedure, this kit's shifting)."""
    return vehicle.gen_shift_points(p, shift_speed=lambda p, d, fg, ped: shift_speed_mph(d, fg, ped, p),
                               rng=_rng("shift_points", p))


def gen_coastdown_drive(p=P) -> pd.DataFrame:
    """Chassis-dyno coastdown in drive at the one test weight.

    Notes
    -----
    .. math::
        f_m\\, m_{ETW} \\frac{dv}{dt} = -[(A_t - \\Delta A) + (B_t - \\Delta B) v + C_t v^2 + F_{spin}(v, g)]

    with :func:`coast_spin_force_N` in the pedal-0 coast gear.
    """
    rng = _rng("coastdown_drive", p)
    a, b, c, m = road_load_SI(p)
    a_d, b_d = a - p["road_load_offset_A_N"], b - p["road_load_offset_B_N_per_mps"]

    def force(v):
        return a_d + b_d * v + c * v * v + coast_spin_force_N(v, coast_gear(v / MPH_TO_MPS, p), p)

    t, v = dm.coastdown(p["coastdown_start_mph"] * MPH_TO_MPS, p["coastdown_end_mph"] * MPH_TO_MPS,
                        1.0 / p["coastdown_rate_Hz"], p["coastdown_mass_factor"] * m, force)
    mph = v / MPH_TO_MPS
    return pd.DataFrame({"time_s": t,
                         "vehicle_speed_mph": mph + p["noise_vehicle_speed_mph"] * rng.standard_normal(v.size),
                         "gear": [coast_gear(x, p) for x in mph], "test_weight": p["test_weight_name"]})


def _drive_pattern(p):
    """A synthetic in-car drive: speed, acceleration, pedal and brake at the log rate.

    Stop - launch - cruise - coast - brake trips, city to highway, so that
    every gear is driven under load and while coasting.
    """
    dt = 1.0 / p["line_pressure_rate_Hz"]
    # (stop s, accel m/s2, pedal %, cruise mph, cruise s, coast s, braking decel m/s2)
    trips = [(10, 1.3, 35, 22, 16, 6, 1.6), (8, 1.9, 60, 38, 14, 6, 2.0), (12, 1.0, 25, 48, 24, 8, 1.3),
             (8, 1.5, 45, 58, 30, 10, 1.5), (10, 0.9, 30, 68, 40, 12, 1.2), (8, 2.3, 85, 52, 16, 6, 2.2),
             (10, 1.1, 50, 76, 36, 14, 1.4), (8, 1.4, 40, 30, 20, 6, 1.8)]
    speed, acc, pedal, brake = [], [], [], []
    for stop_s, a, ped, v_mph, cruise_s, coast_s, dec in trips:
        for _ in range(int(stop_s / dt)):
            speed.append(0.0); acc.append(0.0); pedal.append(0.0); brake.append(1)  # noqa: E702
        v, vt = 0.0, v_mph * MPH_TO_MPS
        while v < vt:
            ai = a * max(0.35, 1.0 - v / 45.0)  # acceleration fades with speed as power runs out
            v = min(vt, v + ai * dt)
            speed.append(v); acc.append(ai); pedal.append(ped); brake.append(0)  # noqa: E702
        for _ in range(int(cruise_s / dt)):
            speed.append(v); acc.append(0.0); pedal.append(12.0); brake.append(0)  # noqa: E702
        for _ in range(int(coast_s / dt)):
            v = max(0.0, v - 0.45 * dt)
            speed.append(v); acc.append(-0.45); pedal.append(0.0); brake.append(0)  # noqa: E702
        while v > 0.0:
            v = max(0.0, v - dec * dt)
            speed.append(v); acc.append(-dec); pedal.append(0.0); brake.append(1)  # noqa: E702
    for _ in range(int(8 / dt)):
        speed.append(0.0); acc.append(0.0); pedal.append(0.0); brake.append(1)  # noqa: E702
    return dt, np.array(speed), np.array(acc), np.array(pedal), np.array(brake, dtype=int)


def gen_line_pressure(p=P) -> pd.DataFrame:
    """In-car line-pressure log over a synthetic drive: the law plus sensor noise."""
    rng = _rng("line_pressure", p)
    e = engine_parameters(p)
    a, b, c, m = road_load_SI(p)
    a, b = a - p["road_load_offset_A_N"], b - p["road_load_offset_B_N_per_mps"]
    r = rolling_radius_m(p)
    dt, v, acc, pedal, brake = _drive_pattern(p)
    n_gears = len(p["gear_ratios"])
    t_ref = p["reference_oil_temp_C"]
    gear, rows = 1, []
    for i in range(v.size):
        v_mph = v[i] / MPH_TO_MPS
        if v[i] == 0.0:
            gear = 1
        else:
            while gear < n_gears and v_mph > float(shift_speed_mph("up", gear, pedal[i], p)):
                gear += 1
            while gear > 1 and v_mph < float(shift_speed_mph("down", gear, pedal[i], p)):
                gear -= 1
        n = max(float(engine_speed_rpm(v[i], gear, p)), p["idle_speed_rpm"])
        if v[i] == 0.0:
            t_eng = (p["idle_speed_rpm"] / p["tc_stall_k"]) ** 2  # idle in drive: converter stall drag
        elif acc[i] < 0.0 or pedal[i] == 0.0:
            t_eng = float(em.motoring_torque_Nm(e, n))  # foot off: fuel cut, engine back-driven
        else:
            force = p["coastdown_mass_factor"] * m * acc[i] + a + b * v[i] + c * v[i] ** 2
            eta = float(gear_efficiency_truth(gear, t_ref, p))
            t_eng = force * r / (float(_overall(p, gear)) * eta)
            t_eng += float(spin_loss_truth_Nm(gear, t_ref, float(line_pressure_truth_bar(gear, t_eng, p)), n, p))
            t_eng = min(t_eng, float(max_torque_Nm(n, p)))
        if v[i] == 0.0 and brake[i] == 1:
            pl = p["line_pressure_stop_bar"]
        else:
            pl = float(line_pressure_truth_bar(gear, t_eng, p))
        rows.append({"time_s": i * dt, "gear": gear,
                     "engine_torque_Nm": t_eng + 2.0 * p["noise_can_torque_Nm"] * rng.standard_normal(),
                     "line_pressure_bar": pl + p["noise_line_pressure_bar"] * rng.standard_normal(),
                     "brake": int(brake[i])})
    return pd.DataFrame(rows)


def accessory_tests(p=P) -> list[tuple[str, str, str, float]]:
    """(test_id, test_weight, cycle, logged duration [s]) of every accessory log."""
    return [(f"{p['test_weight_name']}_{c}_1", p["test_weight_name"], c,
             min(float(p["accessory_log_s"]), float(p["cycle_phases_s"][c][-1]))) for c in p["cycles"]]


def gen_accessory_load(p=P) -> pd.DataFrame:
    """Electrical logs (1 Hz voltage and current) of each test's first minutes.

    Notes
    -----
    :math:`P(t) = P_0 + P_r e^{-t/\\tau}` (recharge term only in UDDS and LA92)
    plus load-switching noise; :math:`P_0` is solved so the time-weighted
    (trapezoidal) mean over all logs is exactly ``electrical_load_W`` before
    rounding: that mean is the truth.
    """
    rng = _rng("accessory_load", p)
    logs = []
    for test_id, tw, cyc, dur in accessory_tests(p):
        t = np.arange(0.0, dur + 0.5, 1.0)
        extra = p["recharge_extra_W"] * np.exp(-t / p["recharge_time_constant_s"]) if cyc in ("udds", "la92") \
            else np.zeros_like(t)
        volt = p["system_voltage_V"] + 0.05 * np.sin(2 * np.pi * t / 83.0) \
            + p["noise_voltage_V"] * rng.standard_normal(t.size)
        noise_A = p["noise_current_A"] * rng.standard_normal(t.size)
        logs.append((test_id, tw, cyc, t, volt, extra, noise_A))

    def trapz(t, y):
        return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))

    # P = V I with I = (P0 + extra)/V + noise: P = P0 + extra + V noise; solve the mean for P0
    energy_rest = sum(trapz(t, e + v * nA) for _, _, _, t, v, e, nA in logs)
    duration = sum(float(t[-1] - t[0]) for _, _, _, t, _, _, _ in logs)
    p0 = p["electrical_load_W"] - energy_rest / duration
    frames = []
    for test_id, tw, cyc, t, v, e, nA in logs:
        frames.append(pd.DataFrame({"test_id": test_id, "test_weight": tw, "cycle": cyc, "time_s": t,
                                    "voltage_V": v, "current_A": (p0 + e) / v + nA}))
    return pd.concat(frames, ignore_index=True)


def gen_fuel_meter(p=P) -> pd.DataFrame:
    """Bag and fuel-meter fuel per test; meter = ratio x bag through the origin exactly."""
    rng = _rng("fuel_meter", p)
    rows = []
    dens = p["vehicle_fuel"]["density_kg_per_L"]
    for cyc in p["cycles"]:
        for k in range(1, p["tests_per_cycle"] + 1):
            bag = p["cycle_distances_mi"][cyc] / p["nominal_mpg"][cyc] * GALLON_L * dens * 1000.0
            bag *= 1.0 + p["noise_bag_fuel_rel"] * rng.standard_normal()
            rows.append({"test_id": f"{p['test_weight_name']}_{cyc}_{k}", "test_weight": p["test_weight_name"],
                         "cycle": cyc, "bag_fuel_g": bag})
    df = pd.DataFrame(rows)
    bag = df["bag_fuel_g"].to_numpy()
    eps = p["noise_fuel_meter_rel"] * rng.standard_normal(bag.size) * bag
    eps -= bag * (bag @ eps) / (bag @ bag)  # scatter orthogonal to bag: the fit through the origin is exact
    df.loc[:, "meter_fuel_g"] = p["fuel_meter_ratio"] * (bag + eps)
    return df


# ---------------------------------------------------------------------------
# writing

#: kit file -> (lab folder, generator, column formats): the Malibu kit's layout, this kit's generators
KIT_FILES: dict[str, tuple[str, Callable, dict]] = files.kit_files(globals())

NOTICES = {
    "vehicle.yaml": "synthetic: every value chosen for the synthetic car (each key's source says so)",
    "engine_map.csv": "synthetic: engine-model points on a synthetic test plan, with noise",
    "engine_spindown.csv": "synthetic: spin-down integrated with the true inertia and motoring torque, with noise",
    "trans_efficiency.csv": "synthetic: pump, drag and mesh-loss model on a synthetic test plan, with noise",
    "trans_spin_loss.csv": "synthetic: pump and per-gear drag model, with noise",
    "torque_converter.csv": "synthetic: true K and torque-ratio curves on a synthetic sweep, with noise",
    "wot_dyno.csv": "synthetic: the true full-load curve at held speeds, with noise",
    "line_pressure.csv": "synthetic: the true per-gear line-pressure law over a synthetic drive, with noise",
    "coastdown_drive.csv": "synthetic: coastdown integrated from the targets, the true offsets and the true "
                           "transmission drag, with noise",
    "shift_points.csv": "synthetic: the true shift schedule at fixed pedal positions, with noise",
    "accessory_load.csv": "synthetic: electrical logs whose time-weighted mean is the true load",
    "fuel_meter.csv": "synthetic: bag fuel of plausible size, meter fuel at the true ratio",
}


def generate_frames(p=P) -> dict[str, pd.DataFrame]:
    """Every CSV of the kit as a DataFrame, by file name."""
    return {name: gen(p) for name, (_, gen, _) in KIT_FILES.items()}


def _q(value, why: str) -> str:
    """A ``vehicle.yaml`` value with its source, as YAML flow text."""
    return f"{{value: {yaml_scalar(value)}, source: {json.dumps('synthetic: ' + why)}}}"


def render_vehicle_yaml(p=P) -> str:
    """The kit's ``vehicle.yaml``: every value from the table, each with a ``synthetic:`` source."""
    vf, mf = p["vehicle_fuel"], p["map_fuel"]
    idle = round(idle_fuel_map_g_per_s(p), 4)
    j, _, _ = converter_inertia_kgm2(p)
    tw = p["test_weight_name"]
    lines = [
        "# The synthetic car synth8: no real vehicle. Every value below is the truth the kit's data were",
        "# generated from (kitgen/synthetic.py); written by `python -m kitgen.synthetic`, do not edit.",
        "# There is no test_results.csv: the car was never measured.",
        f"name: {p['vehicle_name']}",
        f"description: synthetic compact sedan, {p.get('engine_description', '1.8 L NA I4')}, "
        f"{len(p['gear_ratios'])}-speed automatic, SI road load, "
        "no measured results",
        "engine:",
        f"  displacement_L: {_q(p['displacement_L'], 'the synthetic engine')}",
        f"  idle_speed_rpm: {_q(p['idle_speed_rpm'], 'warm idle in drive')}",
        f"  idle_fuel_g_per_s: {{value: {idle!r}, fuel: map, instrument: engine_dyno, "
        f"source: {json.dumps('synthetic: engine model at idle speed and 0 Nm, map fuel, engine dyno')}}}",
        "  full_load_throttle_pct: " + _q(p["full_load_throttle_pct"], "the car's own full-load throttle"),
        f"  map_fuel: {_q('map', 'the engine dyno ran on the reference fuel')}",
        "torque_converter:",
        f"  mass_kg: {_q(p['tc_mass_kg'], 'converter mass')}",
        f"  diameter_m: {_q(p['tc_diameter_m'], 'converter diameter')}",
        f"  impeller_share: {_q(p['tc_impeller_share'], f'impeller share of {j:.5f} kg m2')}",
        f"  inertia_k: {_q(p['tc_inertia_k'], 'J = k m r^2 of the converter inertia')}",
        f"  backdrive_torque_ratio: {_q(BACKDRIVE_TORQUE_RATIO, 'back-drive torque ratio (the study method)')}",
        f"  backdrive_k_gain: {_q(BACKDRIVE_K_GAIN, 'back-drive K per mirrored drive K (the study method)')}",
        f"  coupling_k_multiple: {_q(COUPLING_K_MULTIPLE, 'K at SR 1 per highest drive K (the study method)')}",
        "transmission:",
        f"  gear_ratios: {_q(p['gear_ratios'], str(len(p['gear_ratios'])) + '-speed automatic')}",
        f"  final_drive_ratio: {_q(p['final_drive_ratio'], 'final drive')}",
        "tire:",
        f"  size: {_q(p['tire_size'], 'compact car tire (rolling radius from the size)')}",
        "fuels:",
    ]
    for key, f, why in (("vehicle", vf, "vehicle-test fuel"), ("map", mf, "engine-dyno fuel")):
        lines += [f"  {key}:", f"    name: {f['name']}"]
        for k in ("density_kg_per_L", "lhv_MJ_per_kg", "carbon_weight_fraction"):
            lines.append(f"    {k}: {_q(f[k], why)}")
    lines += [
        "test_weights:",
        f"  {tw}:",
        f"    etw_lb: {_q(p['etw_lb'], 'equivalent test weight')}",
        f"    target_A_N: {_q(p['target_A_N'], 'coastdown target A, SI')}",
        f"    target_B_N_per_mps: {_q(p['target_B_N_per_mps'], 'coastdown target B, SI')}",
        f"    target_C_N_per_mps2: {_q(p['target_C_N_per_mps2'], 'coastdown target C, SI')}",
        f"    cycles: {_q(p['cycles'], 'the four EPA schedules')}",
        "accessories:",
        f"  alternator_efficiency: {_q(p['alternator_efficiency'], 'alternator efficiency')}",
        f"  mechanical_W: {_q(p['mechanical_accessory_W'], 'mechanical accessory load')}",
        f"  electrical_load_from: {_q(tw, 'the only test weight')}",
        "cycles:",
    ]
    for c in p["cycles"]:
        lines.append(f"  {c}: {{phases_s: " + _q(p["cycle_phases_s"][c], "the EPA schedule's phase boundaries") + "}")
    lines += ["files: {}", "columns: {}", "simulation: {}"]
    return "\n".join(lines) + "\n"


def render_provenance(p=P, rows: tuple[Param, ...] = PARAMETERS) -> str:
    """The kit's ``provenance.yaml``: every file synthetic, and the parameter table ``rows``."""
    lines = ["# Provenance of the synth8 kit: every file is synthetic (no measurement of any real car).",
             "# Written by `python -m kitgen.synthetic` from the parameter table in kitgen/synthetic.py; do not edit.",
             "# test_results.csv is absent on purpose: the car has no measured fuel economy.",
             "files:"]
    for name in ["vehicle.yaml", *KIT_FILES]:
        lines.append(f"  {name}: {{status: synthetic, generator: \"kitgen.synthetic\", "
                     f"notice: {json.dumps(NOTICES[name])}}}")
    lines.append("parameters:")
    lines += ["  - " + yaml_row(row) for row in rows]
    lines.append("calibration: []")
    return "\n".join(lines) + "\n"


def summary(p=P) -> dict:
    """Key numbers of the truth, for the README, SYNTHETIC.md and tests."""
    e = engine_parameters(p)
    n = np.arange(p["low_speed_rpm"], p["max_speed_rpm"] + 1.0, 10.0)
    tmax = max_torque_Nm(n, p)
    power = tmax * n * math.pi / 30.0
    nn, tt = np.meshgrid(n, np.linspace(1.0, float(tmax.max()), 200))
    eff = np.where(tt <= np.interp(nn, n, tmax), em.brake_efficiency(e, nn, tt), np.nan)
    i = int(np.nanargmax(eff))
    eta = float(np.nanmax(eff))
    j, j_imp, j_tur = converter_inertia_kgm2(p)
    return {
        "max_torque_Nm": float(tmax.max()), "max_torque_speed_rpm": float(n[tmax.argmax()]),
        "max_power_W": float(power.max()), "max_power_speed_rpm": float(n[power.argmax()]),
        "peak_brake_efficiency": eta, "peak_efficiency_speed_rpm": float(nn.flat[i]),
        "peak_efficiency_torque_Nm": float(tt.flat[i]),
        "min_bsfc_map_fuel_g_per_kWh": 3600.0 / (eta * p["map_fuel"]["lhv_MJ_per_kg"]),
        "motoring_2000_Nm": float(em.motoring_torque_Nm(e, 2000.0)),
        "idle_fuel_map_g_per_s": idle_fuel_map_g_per_s(p),
        "rolling_radius_m": rolling_radius_m(p),
        "total_inertia_kgm2": p["total_inertia_kgm2"], "tc_inertia_kgm2": j,
        "engine_inertia_kgm2": p["total_inertia_kgm2"] - j_imp,
    }


def render_readme(p=P, rows: tuple[Param, ...] = PARAMETERS) -> str:
    """The kit's README: what the car is, its key truth numbers and the parameter table ``rows``."""
    s = summary(p)
    return (
        "# synth8: a fully synthetic kit whose truth is known\n\n"
        "No real car: every file here, `vehicle.yaml` included, was generated by `python -m kitgen.synthetic` "
        "(`kitgen/synthetic.py`) from physical models with seeded test-cell noise. It exists so that the "
        "pipeline's derived inputs and the simulated fuel economy can be checked against a known truth "
        "(`kitgen/truth.py` writes the truth in the derived files' format; see `kitgen/SYNTHETIC.md`). "
        "There is no `test_results.csv`: the car has no measured fuel economy.\n\n"
        "## Key numbers of the truth\n\n"
        f"* engine: {p.get('engine_description', str(p['displacement_L']) + ' L NA inline-4')}, "
        f"{s['max_torque_Nm']:.1f} Nm at "
        f"{s['max_torque_speed_rpm']:.0f} rpm, {s['max_power_W'] / 1000:.1f} kW at "
        f"{s['max_power_speed_rpm']:.0f} rpm; peak brake efficiency {100 * s['peak_brake_efficiency']:.1f} % at "
        f"{s['peak_efficiency_speed_rpm']:.0f} rpm and {s['peak_efficiency_torque_Nm']:.0f} Nm "
        f"(min BSFC {s['min_bsfc_map_fuel_g_per_kWh']:.0f} g/kWh in the map fuel); idle "
        f"{p['idle_speed_rpm']:.0f} rpm at {s['idle_fuel_map_g_per_s']:.4f} g/s (map fuel)\n"
        f"* inertia: {s['total_inertia_kgm2']} kg m2 engine plus impeller; converter "
        f"{s['tc_inertia_kgm2']:.5f} kg m2; engine alone {s['engine_inertia_kgm2']:.5f} kg m2\n"
        f"* transmission: {len(p['gear_ratios'])} speeds {p['gear_ratios']}, final drive {p['final_drive_ratio']}\n"
        f"* converter: stall K {p['tc_stall_k']} rpm/sqrt(Nm), stall torque ratio {p['tc_stall_torque_ratio']}\n"
        f"* tire {p['tire_size']}, rolling radius {s['rolling_radius_m']:.4f} m\n"
        f"* road load (SI) A {p['target_A_N']} N, B {p['target_B_N_per_mps']} N/(m/s), "
        f"C {p['target_C_N_per_mps2']} N/(m/s)2 at {p['etw_lb']:.0f} lb; driveline offsets "
        f"{p['road_load_offset_A_N']} N and {p['road_load_offset_B_N_per_mps']} N/(m/s)\n"
        f"* accessories: {p['electrical_load_W']} W electrical, alternator {p['alternator_efficiency']}, "
        f"{p['mechanical_accessory_W']} W mechanical; fuel meter reads {p['fuel_meter_ratio']} of the bag fuel\n\n"
        "## Parameter table\n\n" + markdown_table(rows)
    )


def generate(root: str | Path = ".", p: dict | None = None, *, variant: str | None = None) -> list[Path]:
    """Write the whole kit under ``root``: ``raw/fev/synth8/*``, ``raw/epa/synth8/*``.

    Parameters
    ----------
    root : path
        The folder ``raw/`` is written under.
    p : dict, optional
        Parameter values (default: the table of ``variant``); a copy of the table with another
        ``seed`` writes the same car with other test-cell noise.
    variant : str, optional
        One of :data:`VARIANTS` (default: synth8 itself); its table is the one the kit's
        provenance and README list.

    Returns
    -------
    list of Path
        The files written (each atomically).
    """
    root = Path(root)
    rows = variant_parameters(variant)
    p = table(rows) if p is None else p
    written = []
    for name, (lab, gen, formats) in KIT_FILES.items():
        path = root / "raw" / lab / VEHICLE / name
        write_text(path, files.to_csv_text(gen(p), formats))
        written.append(path)
    epa = root / "raw" / "epa" / VEHICLE
    for name, text in (("vehicle.yaml", render_vehicle_yaml(p)), ("provenance.yaml", render_provenance(p, rows)),
                       ("README.md", render_readme(p, rows))):
        write_text(epa / name, text)
        written.append(epa / name)
    return written


REPO_ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    """``python -m kitgen.synthetic [--out ROOT]``: write the synth8 kit."""
    parser = argparse.ArgumentParser(prog="python -m kitgen.synthetic",
                                     description="Write the fully synthetic kit synth8 (raw/fev and raw/epa).")
    parser.add_argument("--out", type=Path, default=REPO_ROOT,
                        help="root folder to write raw/... under (default: the repository root)")
    parser.add_argument("--variant", choices=[*VARIANTS, *ENGINE_VARIANTS], default=None,
                        help="the same car with another gearbox (kitgen.synthetic.VARIANTS) or engine "
                             "(ENGINE_VARIANTS); default: synth8 itself")
    args = parser.parse_args(argv)
    for path in generate(args.out, variant=args.variant):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
