# Provenance of the synth8 kit: every file is synthetic (no measurement of any real car).
# Written by `python -m kitgen.synthetic` from the parameter table in kitgen/synthetic.py; do not edit.
# test_results.csv is absent on purpose: the car has no measured fuel economy.
files:
  vehicle.yaml: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: every value chosen for the synthetic car (each key's source says so)"}
  engine_map.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: engine-model points on a synthetic test plan, with noise"}
  engine_spindown.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: spin-down integrated with the true inertia and motoring torque, with noise"}
  trans_efficiency.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: pump, drag and mesh-loss model on a synthetic test plan, with noise"}
  trans_spin_loss.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: pump and per-gear drag model, with noise"}
  torque_converter.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: true K and torque-ratio curves on a synthetic sweep, with noise"}
  wot_dyno.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: the true full-load curve at held speeds, with noise"}
  line_pressure.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: the true per-gear line-pressure law over a synthetic drive, with noise"}
  coastdown_drive.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: coastdown integrated from the targets, the true offsets and the true transmission drag, with noise"}
  shift_points.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: the true shift schedule at fixed pedal positions, with noise"}
  accessory_load.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: electrical logs whose time-weighted mean is the true load"}
  fuel_meter.csv: {status: synthetic, generator: "kitgen.synthetic", notice: "synthetic: bag fuel of plausible size, meter fuel at the true ratio"}
parameters:
  - {name: "vehicle_name", value: "Synthetic compact sedan synth8", unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: a made-up car; no real vehicle"}
  - {name: "displacement_L", value: 1.8, unit: "L", origin: "assumed", source: "synthetic", reason: "synthetic: a 1.8 L inline-4, smaller than the Malibu's 2.5 L"}
  - {name: "gear_ratios", value: [4.7, 3.13, 2.1, 1.67, 1.28, 1.0, 0.84, 0.67], unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: an 8-speed planetary automatic, 7.0 ratio spread, 6th direct"}
  - {name: "final_drive_ratio", value: 3.23, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: final drive of a small-engine 8-speed transaxle"}
  - {name: "tire_size", value: "205/55R16", unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: a compact car's tire"}
  - {name: "rolling_radius_factor", value: 0.98, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: rolling per unloaded radius; the kit states only the tire size, so the truth uses the documented factor (no kit file measures the radius)"}
  - {name: "idle_speed_rpm", value: 700.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: warm idle in drive"}
  - {name: "test_weight_name", value: "etw", unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: one chassis-dyno setting, road load in SI units"}
  - {name: "etw_lb", value: 3375.0, unit: "lb", origin: "assumed", source: "synthetic", reason: "synthetic: equivalent test weight of a compact sedan (1531 kg)"}
  - {name: "target_A_N", value: 118.6, unit: "N", origin: "assumed", source: "synthetic", reason: "synthetic: coastdown target A"}
  - {name: "target_B_N_per_mps", value: 1.42, unit: "N/(m/s)", origin: "assumed", source: "synthetic", reason: "synthetic: coastdown target B"}
  - {name: "target_C_N_per_mps2", value: 0.392, unit: "N/(m/s)2", origin: "assumed", source: "synthetic", reason: "synthetic: coastdown target C (CdA about 0.64 m2)"}
  - {name: "cycles", value: ["udds", "hwfet", "us06", "la92"], unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: the four EPA schedules the Malibu also runs"}
  - {name: "cycle_phases_s", value: {udds: [0, 505, 1369], hwfet: [0, 765], us06: [0, 130, 600], la92: [0, 300, 1435]}, unit: "s", origin: "assumed", source: "synthetic", reason: "synthetic: the EPA schedules' usual phase boundaries (ends: the schedules' durations)"}
  - {name: "vehicle_fuel", value: {name: "synthetic E10 certification fuel", density_kg_per_L: 0.744, lhv_MJ_per_kg: 41.9, carbon_weight_fraction: 0.823}, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: an E10 test fuel like a Tier 3 certification fuel"}
  - {name: "map_fuel", value: {name: "synthetic E0 reference fuel", density_kg_per_L: 0.74, lhv_MJ_per_kg: 43.2, carbon_weight_fraction: 0.865}, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: an ethanol-free reference fuel on the engine dyno"}
  - {name: "peak_torque_Nm", value: 176.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: a naturally aspirated 1.8 L four"}
  - {name: "peak_torque_speed_rpm", value: 4200.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: peak torque speed"}
  - {name: "rated_power_W", value: 103000.0, unit: "W", origin: "assumed", source: "synthetic", reason: "synthetic: rated power"}
  - {name: "rated_power_speed_rpm", value: 6200.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: rated power speed"}
  - {name: "low_speed_torque_Nm", value: 140.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: 80 % of peak torque at 1000 rpm"}
  - {name: "low_speed_rpm", value: 1000.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: lowest mapped speed anchors the low-speed torque"}
  - {name: "max_speed_rpm", value: 6600.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: top of the mapped speed range"}
  - {name: "stroke_m", value: 0.0885, unit: "m", origin: "assumed", source: "synthetic", reason: "synthetic: bore 80.5 mm x stroke 88.5 mm"}
  - {name: "indicated_efficiency", value: 0.415, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: gross indicated efficiency of a port-injected 10.5:1 engine"}
  - {name: "heat_loss_coeff", value: 0.07, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: heat loss per cycle grows at low speed"}
  - {name: "heat_loss_ref_speed_rpm", value: 2000.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: reference speed of the heat-loss term"}
  - {name: "light_load_coeff", value: 0.32, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: slower combustion at light load"}
  - {name: "light_load_imep_Pa", value: 220000.0, unit: "Pa", origin: "assumed", source: "synthetic", reason: "synthetic: IMEP over which the light-load loss fades"}
  - {name: "knock_max_loss", value: 0.08, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: knock-limited spark retard at low speed and full load"}
  - {name: "knock_end_speed_rpm", value: 4500.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: knock limit fades with speed"}
  - {name: "knock_onset_load", value: 0.75, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: knock retard above 75 % load"}
  - {name: "enrichment_lambda_min", value: 0.87, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: component-protection enrichment at rated power"}
  - {name: "enrichment_start_speed_rpm", value: 4500.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: enrichment rises from 4500 rpm to the power peak"}
  - {name: "enrichment_onset_load", value: 0.88, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: enrichment only above 88 % load"}
  - {name: "fmep_a_Pa", value: 45000.0, unit: "Pa", origin: "assumed", source: "synthetic", reason: "synthetic: Chen-Flynn constant term"}
  - {name: "fmep_b", value: 0.035, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: Chen-Flynn load term"}
  - {name: "fmep_c_Pa_s_per_m", value: 7000.0, unit: "Pa s/m", origin: "assumed", source: "synthetic", reason: "synthetic: Chen-Flynn linear piston-speed term"}
  - {name: "fmep_d_Pa_s2_per_m2", value: 100.0, unit: "Pa s2/m2", origin: "assumed", source: "synthetic", reason: "synthetic: Chen-Flynn quadratic piston-speed term"}
  - {name: "exhaust_pressure_Pa", value: 104000.0, unit: "Pa", origin: "assumed", source: "synthetic", reason: "synthetic: exhaust back pressure at low flow"}
  - {name: "exhaust_backpressure_Pa_s2_per_m2", value: 70.0, unit: "Pa s2/m2", origin: "assumed", source: "synthetic", reason: "synthetic: exhaust pressure rises with flow squared"}
  - {name: "closed_throttle_manifold_Pa", value: 28000.0, unit: "Pa", origin: "assumed", source: "synthetic", reason: "synthetic: manifold pressure at closed throttle"}
  - {name: "wot_manifold_Pa", value: 96000.0, unit: "Pa", origin: "assumed", source: "synthetic", reason: "synthetic: manifold pressure at wide-open throttle"}
  - {name: "throttle_shape", value: 0.45, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: throttle column only"}
  - {name: "efficiency_scale", value: 1.0, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: global efficiency knob, 1 = as built"}
  - {name: "friction_scale", value: 1.0, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: global friction knob, 1 = as built"}
  - {name: "map_speeds_rpm", value: [1000, 1300, 1600, 1900, 2200, 2500, 2800, 3100, 3600, 4100, 4600, 5100, 5600, 6100, 6600], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: denser at low speed, none below 1000 rpm (as in the study's test plan)"}
  - {name: "map_dense_until_rpm", value: 3100.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: the fine load step applies up to this speed"}
  - {name: "map_torque_step_low_Nm", value: 15.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: load step at low speed"}
  - {name: "map_torque_step_high_Nm", value: 25.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: load step at high speed"}
  - {name: "map_min_torque_Nm", value: 8.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: lowest load set point"}
  - {name: "map_full_load_gap_Nm", value: 10.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: part-load set points stop this far below full load"}
  - {name: "full_load_throttle_pct", value: 98.0, unit: "%", origin: "assumed", source: "synthetic", reason: "synthetic: the car's own full-load throttle"}
  - {name: "derated_speeds_rpm", value: [4100, 5600], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: two stand full-load points with a derated engine"}
  - {name: "derated_torque_factor", value: [0.94, 0.95], unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: derated points fall 5-6 % short of the true curve"}
  - {name: "derated_throttle_pct", value: [91.0, 92.5], unit: "%", origin: "assumed", source: "synthetic", reason: "synthetic: throttle below the car's full-load throttle"}
  - {name: "total_inertia_kgm2", value: 0.165, unit: "kg m2", origin: "assumed", source: "synthetic", reason: "synthetic: engine plus converter impeller"}
  - {name: "tc_mass_kg", value: 10.2, unit: "kg", origin: "assumed", source: "synthetic", reason: "synthetic: a smaller converter than the Malibu's"}
  - {name: "tc_diameter_m", value: 0.245, unit: "m", origin: "assumed", source: "synthetic", reason: "synthetic: converter outer diameter"}
  - {name: "tc_impeller_share", value: 0.62, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: share of the converter's inertia on the impeller side"}
  - {name: "tc_inertia_k", value: 0.25, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: J = k m r2; the kit gives only mass and diameter, so the truth uses the study's estimate rule"}
  - {name: "spindown_start_rpm", value: 5800.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: governed speed in park before ignition off"}
  - {name: "spindown_rate_Hz", value: 100.0, unit: "Hz", origin: "assumed", source: "synthetic", reason: "synthetic: CAN logging rate"}
  - {name: "can_torque_resolution_Nm", value: 0.5, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: CAN torque signal resolution"}
  - {name: "wot_points_mph", value: {3: [12, 16, 20, 24, 28, 32, 36, 40, 44, 48], 4: [52, 56, 60, 64, 68, 72, 76, 80, 84]}, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: speed held in 3rd and 4th: about 1100-6200 rpm, the derated speeds covered"}
  - {name: "atf_nu_40_cSt", value: 25.0, unit: "cSt", origin: "assumed", source: "synthetic", reason: "synthetic: a low-viscosity ATF data sheet"}
  - {name: "atf_nu_100_cSt", value: 5.5, unit: "cSt", origin: "assumed", source: "synthetic", reason: "synthetic: a low-viscosity ATF data sheet"}
  - {name: "reference_oil_temp_C", value: 93.0, unit: "C", origin: "assumed", source: "synthetic", reason: "synthetic: hot oil, reference of the drag laws and the simulator's default"}
  - {name: "oil_temps_C", value: [40.0, 93.0], unit: "C", origin: "assumed", source: "synthetic", reason: "synthetic: cold and hot stand oil"}
  - {name: "line_pressures_bar", value: [6.0, 12.0], unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: stand line pressures"}
  - {name: "pump_displacement_cm3", value: 9.0, unit: "cm3", origin: "assumed", source: "synthetic", reason: "synthetic: a small fixed-displacement pump"}
  - {name: "pump_mech_efficiency", value: 0.86, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: pump mechanical efficiency"}
  - {name: "pump_leakage_per_krpm", value: 0.07, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: pressure torque rises 7 % per 1000 rpm"}
  - {name: "pump_viscous_Nm_per_krpm", value: 0.08, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: viscous drag of the pump rotor at 93 C"}
  - {name: "gear_drag_Nm_per_krpm", value: [0.5, 0.42, 0.38, 0.33, 0.28, 0.04, 0.26, 0.3], unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: open-clutch drag per gear at 93 C; 6th (direct) has almost none"}
  - {name: "drag_viscosity_exponent", value: 0.55, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: wet-clutch drag grows less than linearly with viscosity"}
  - {name: "mesh_efficiency", value: [0.958, 0.964, 0.969, 0.973, 0.977, 0.985, 0.98, 0.975], unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: gear-train efficiency including the final drive"}
  - {name: "mesh_cold_penalty", value: 0.0035, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: efficiency lost per unit viscosity ratio"}
  - {name: "trans_input_torques_Nm", value: [20, 45, 70, 100, 140, 190], unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: stand input torque set points"}
  - {name: "trans_input_speeds_rpm", value: [600, 1200, 1800, 2400, 3000, 3800, 4600], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: stand input speed set points"}
  - {name: "stand_max_output_torque_Nm", value: 2000.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: output dynamometers' torque limit"}
  - {name: "stand_max_input_power_W", value: 90000.0, unit: "W", origin: "assumed", source: "synthetic", reason: "synthetic: input motor's power limit"}
  - {name: "stand_max_output_speed_rpm", value: 2000.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: output dynamometers' speed limit"}
  - {name: "trans_max_input_speed_rpm", value: [3800, 4600, 4600, 4600, 4600, 4600, 4600, 4600], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: low gears not tested at speeds the schedule never holds them"}
  - {name: "stand_aborted_fraction", value: 0.01, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: share of points lost to stand faults"}
  - {name: "spin_max_input_speed_rpm", value: [3000, 3500, 4000, 4500, 5000, 5000, 5000, 5000], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: spin-loss sweep top speed by gear"}
  - {name: "spin_speed_step_rpm", value: 500.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: spin-loss speed sweep step from 500 rpm"}
  - {name: "tc_stall_k", value: 168.0, unit: "rpm/sqrt(Nm)", origin: "assumed", source: "synthetic", reason: "synthetic: a looser converter for a smaller engine (Malibu 145)"}
  - {name: "tc_capacity_exponent", value: 3.0, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: K rises earlier towards coupling than the Malibu's (4)"}
  - {name: "tc_stall_torque_ratio", value: 2.25, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: torque ratio at stall"}
  - {name: "tc_coupling_speed_ratio", value: 0.84, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: coupling point"}
  - {name: "tc_torque_ratio_shape", value: 1.25, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: convex torque-ratio fall"}
  - {name: "tc_input_speed_rpm", value: 1800.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: input held at 1800 rpm"}
  - {name: "tc_speed_ratios", value: [0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.84, 0.88, 0.91, 0.94, 0.97, 0.99], unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: speed ratio swept from 0.99 down to 0.30"}
  - {name: "line_pressure_base_bar", value: [9.5, 7.0, 6.0, 5.0, 4.5, 5.5, 4.0, 3.6], unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: pressure at 0 Nm per gear"}
  - {name: "line_pressure_slope_bar_per_Nm", value: [0.034, 0.026, 0.022, 0.015, 0.012, 0.03, 0.01, 0.008], unit: "bar/Nm", origin: "assumed", source: "synthetic", reason: "synthetic: rise with engine torque per gear"}
  - {name: "line_pressure_min_bar", value: 3.0, unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: regulator floor"}
  - {name: "line_pressure_max_bar", value: 17.0, unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: regulator ceiling"}
  - {name: "line_pressure_stop_bar", value: 4.5, unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: at a stop with the brake applied"}
  - {name: "line_pressure_rate_Hz", value: 2.0, unit: "Hz", origin: "assumed", source: "synthetic", reason: "synthetic: in-car log rate (kept low so the kit stays small)"}
  - {name: "upshift_speed_pedal0_rpm", value: 1500.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: light-pedal upshift engine speed"}
  - {name: "upshift_speed_pedal100_rpm", value: [6300.0, 6200.0, 6100.0, 6000.0, 5600.0, 5000.0, 4200.0], unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: full-pedal upshift engine speed per gear pair 1-2..7-8"}
  - {name: "upshift_pedal_exponent", value: 1.8, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: shift speed grows progressively with pedal"}
  - {name: "downshift_hysteresis", value: 0.8, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: downshift at 80 % of the upshift speed"}
  - {name: "shift_pedals_pct", value: [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100], unit: "%", origin: "assumed", source: "synthetic", reason: "synthetic: fixed pedal positions"}
  - {name: "road_load_offset_A_N", value: 3.4, unit: "N", origin: "assumed", source: "synthetic", reason: "synthetic: driveline drag included in the targets, on A"}
  - {name: "road_load_offset_B_N_per_mps", value: 0.55, unit: "N/(m/s)", origin: "assumed", source: "synthetic", reason: "synthetic: driveline drag included in the targets, on B"}
  - {name: "coastdown_mass_factor", value: 1.015, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: effective mass = ETW x 1.015 (the simulator's dynamic mass factor)"}
  - {name: "coastdown_start_mph", value: 75.0, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: coastdown start speed"}
  - {name: "coastdown_end_mph", value: 12.0, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: coastdown end speed"}
  - {name: "coastdown_rate_Hz", value: 5.0, unit: "Hz", origin: "assumed", source: "synthetic", reason: "synthetic: dyno logging rate"}
  - {name: "electrical_load_W", value: 420.0, unit: "W", origin: "assumed", source: "synthetic", reason: "synthetic: time-weighted mean electrical load over the logged tests"}
  - {name: "alternator_efficiency", value: 0.62, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: alternator efficiency"}
  - {name: "mechanical_accessory_W", value: 40.0, unit: "W", origin: "assumed", source: "synthetic", reason: "synthetic: mechanical accessory load"}
  - {name: "system_voltage_V", value: 14.2, unit: "V", origin: "assumed", source: "synthetic", reason: "synthetic: charging voltage"}
  - {name: "recharge_extra_W", value: 200.0, unit: "W", origin: "assumed", source: "synthetic", reason: "synthetic: battery recharge at the start of UDDS and LA92"}
  - {name: "recharge_time_constant_s", value: 90.0, unit: "s", origin: "assumed", source: "synthetic", reason: "synthetic: recharge fades over 1.5 minutes"}
  - {name: "accessory_log_s", value: 240.0, unit: "s", origin: "assumed", source: "synthetic", reason: "synthetic: each test logged for its first 4 minutes only (keeps the kit small)"}
  - {name: "fuel_meter_ratio", value: 0.978, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: the in-car meter reads 97.8 % of the bag fuel"}
  - {name: "nominal_mpg", value: {udds: 33.0, hwfet: 48.0, us06: 27.0, la92: 29.0}, unit: "mpg", origin: "assumed", source: "synthetic", reason: "synthetic: plausible magnitudes for the bag fuel only (there are no measured results)"}
  - {name: "cycle_distances_mi", value: {udds: 7.45, hwfet: 10.26, us06: 8.01, la92: 9.82}, unit: "mi", origin: "assumed", source: "synthetic", reason: "synthetic: nominal schedule distances, scale the bag fuel only"}
  - {name: "tests_per_cycle", value: 2, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: two fuel-meter tests per cycle"}
  - {name: "idle_torque_Nm", value: 0.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: idle fuel at zero brake torque, the pipeline's default idle point"}
  - {name: "seed", value: 8080808, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: fixed seed: the same code gives the same bytes"}
  - {name: "noise_setpoint_speed_rpm", value: 4.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: engine dyno speed control scatter"}
  - {name: "noise_setpoint_torque_Nm", value: 1.0, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: engine dyno load control scatter"}
  - {name: "noise_torque_Nm", value: 0.3, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: torque flange uncertainty"}
  - {name: "noise_fuel_rel", value: 0.004, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: Coriolis fuel meter, relative"}
  - {name: "noise_fuel_g_per_s", value: 0.002, unit: "g/s", origin: "assumed", source: "synthetic", reason: "synthetic: Coriolis fuel meter, absolute"}
  - {name: "noise_throttle_pct", value: 0.2, unit: "%", origin: "assumed", source: "synthetic", reason: "synthetic: throttle position sensor"}
  - {name: "noise_can_torque_Nm", value: 0.5, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: CAN torque estimate scatter"}
  - {name: "noise_can_speed_rpm", value: 2.0, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: CAN engine speed scatter"}
  - {name: "noise_wot_torque_Nm", value: 1.2, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: in-car torque estimate at full load"}
  - {name: "noise_trans_torque_Nm", value: 0.15, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: stand input torque flange"}
  - {name: "noise_trans_output_rel", value: 0.0005, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: stand output torque, relative"}
  - {name: "noise_trans_output_Nm", value: 0.5, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: stand output torque, absolute"}
  - {name: "noise_stand_speed_rpm", value: 0.5, unit: "rpm", origin: "assumed", source: "synthetic", reason: "synthetic: stand speed encoders"}
  - {name: "noise_spin_loss_Nm", value: 0.04, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: spin-loss torque, absolute"}
  - {name: "noise_spin_loss_rel", value: 0.005, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: spin-loss torque, relative"}
  - {name: "noise_tc_torque_Nm", value: 0.1, unit: "Nm", origin: "assumed", source: "synthetic", reason: "synthetic: converter stand torque flanges, absolute"}
  - {name: "noise_tc_torque_rel", value: 0.002, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: converter stand torque flanges, relative"}
  - {name: "noise_tc_speed_ratio", value: 0.001, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: converter speed ratio"}
  - {name: "noise_line_pressure_bar", value: 0.08, unit: "bar", origin: "assumed", source: "synthetic", reason: "synthetic: in-car pressure transducer"}
  - {name: "noise_vehicle_speed_mph", value: 0.005, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: dyno roll speed"}
  - {name: "noise_held_speed_mph", value: 0.05, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: dyno speed control while held"}
  - {name: "noise_shift_speed_mph", value: 0.4, unit: "mph", origin: "assumed", source: "synthetic", reason: "synthetic: shift speed read from a trace"}
  - {name: "noise_voltage_V", value: 0.03, unit: "V", origin: "assumed", source: "synthetic", reason: "synthetic: voltage logger"}
  - {name: "noise_current_A", value: 0.8, unit: "A", origin: "assumed", source: "synthetic", reason: "synthetic: current clamp and load switching"}
  - {name: "noise_fuel_meter_rel", value: 0.0012, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: test-to-test scatter of meter against bag"}
  - {name: "noise_bag_fuel_rel", value: 0.01, unit: "-", origin: "assumed", source: "synthetic", reason: "synthetic: test-to-test spread of the bag fuel"}
calibration: []
