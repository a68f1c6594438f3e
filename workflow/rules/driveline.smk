# Driveline and vehicle inputs (issue 5): transmission, torque converter,
# line pressure, road load, shifts, accessories, fuel meter, rolling radius.
# Methods: docs/driveline.md. Parameters: the validated config["driveline"] block
# (WORKFLOW_CONFIG.driveline, defaults in pipeline/workflow/config.py).

DRIVELINE = WORKFLOW_CONFIG.driveline


rule driveline_fuel_meter:
    input:
        kit_check=KIT_CHECK,
        data=kit_file("fuel_meter"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/fuel_meter.py", "workflow/scripts/driveline_fuel_meter.py"),
    output:
        part="derived/{vehicle}/parts/fuel_meter.json",
        prov="derived/{vehicle}/parts/fuel_meter.json.prov.json",
    log:
        "logs/{vehicle}/driveline_fuel_meter.log",
    run:
        in_process("driveline_fuel_meter", input, output, params, wildcards, log, rule, threads, config)


rule driveline_rolling_radius:
    input:
        kit_check=KIT_CHECK,
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/tire.py", "workflow/scripts/driveline_rolling_radius.py"),
    output:
        part="derived/{vehicle}/parts/rolling_radius.json",
        prov="derived/{vehicle}/parts/rolling_radius.json.prov.json",
    params:
        factor=DRIVELINE.rolling_radius_factor,
    log:
        "logs/{vehicle}/driveline_rolling_radius.log",
    run:
        in_process("driveline_rolling_radius", input, output, params, wildcards, log, rule, threads, config)


rule driveline_accessories:
    input:
        kit_check=KIT_CHECK,
        data=kit_file("accessory_load"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/accessories.py", "workflow/scripts/driveline_accessories.py"),
    output:
        part="derived/{vehicle}/parts/accessories.json",
        prov="derived/{vehicle}/parts/accessories.json.prov.json",
    log:
        "logs/{vehicle}/driveline_accessories.log",
    run:
        in_process("driveline_accessories", input, output, params, wildcards, log, rule, threads, config)


rule driveline_shift_table:
    input:
        kit_check=KIT_CHECK,
        data=kit_file("shift_points"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/shifts.py", "pipeline/derive/figures.py",
                  "workflow/scripts/driveline_shift_table.py"),
    output:
        part="derived/{vehicle}/parts/shift_table.json",
        prov="derived/{vehicle}/parts/shift_table.json.prov.json",
        figure="derived/{vehicle}/figures/shift_table.png",
        figure_prov="derived/{vehicle}/figures/shift_table.png.prov.json",
    log:
        "logs/{vehicle}/driveline_shift_table.log",
    run:
        in_process("driveline_shift_table", input, output, params, wildcards, log, rule, threads, config)


rule driveline_line_pressure:
    input:
        kit_check=KIT_CHECK,
        data=kit_file("line_pressure"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/line_pressure.py", "pipeline/derive/figures.py",
                  "workflow/scripts/driveline_line_pressure.py"),
    output:
        part="derived/{vehicle}/parts/line_pressure.json",
        prov="derived/{vehicle}/parts/line_pressure.json.prov.json",
        figure="derived/{vehicle}/figures/line_pressure.png",
        figure_prov="derived/{vehicle}/figures/line_pressure.png.prov.json",
    params:
        breakpoints=DRIVELINE.line_pressure_breakpoints,
    log:
        "logs/{vehicle}/driveline_line_pressure.log",
    run:
        in_process("driveline_line_pressure", input, output, params, wildcards, log, rule, threads, config)


rule driveline_torque_converter:
    input:
        kit_check=KIT_CHECK,
        data=kit_file("torque_converter"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/torque_converter.py", "pipeline/derive/figures.py",
                  "workflow/scripts/driveline_torque_converter.py"),
    output:
        nc="derived/{vehicle}/torque_converter.nc",
        prov="derived/{vehicle}/torque_converter.nc.prov.json",
        figure="derived/{vehicle}/figures/tc_curves.png",
        figure_prov="derived/{vehicle}/figures/tc_curves.png.prov.json",
    params:
        converter=DRIVELINE.converter_params(),
    log:
        "logs/{vehicle}/driveline_torque_converter.log",
    run:
        in_process("driveline_torque_converter", input, output, params, wildcards, log, rule, threads, config)


rule driveline_transmission:
    input:
        kit_check=KIT_CHECK,
        efficiency=kit_file("trans_efficiency"),
        spin=kit_file("trans_spin_loss"),
        line_pressure=kit_file("line_pressure"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/transmission.py", "pipeline/derive/figures.py",
                  "workflow/scripts/driveline_transmission.py"),
    output:
        nc="derived/{vehicle}/transmission.nc",
        prov="derived/{vehicle}/transmission.nc.prov.json",
        fig_eff="derived/{vehicle}/figures/trans_gear_efficiency.png",
        fig_eff_prov="derived/{vehicle}/figures/trans_gear_efficiency.png.prov.json",
        fig_spin="derived/{vehicle}/figures/trans_spin_loss.png",
        fig_spin_prov="derived/{vehicle}/figures/trans_spin_loss.png.prov.json",
    params:
        tables=DRIVELINE.transmission_params(),
        simulation=kit_simulation("oil_temp_C"),  # the figures' temperature, read from the kit by the script
    log:
        "logs/{vehicle}/driveline_transmission.log",
    run:
        in_process("driveline_transmission", input, output, params, wildcards, log, rule, threads, config)


rule driveline_road_load:
    input:
        kit_check=KIT_CHECK,
        coastdown=kit_file("coastdown_drive"),
        vehicle=kit_file("vehicle"),
        transmission="derived/{vehicle}/transmission.nc",
        engine="derived/{vehicle}/engine.nc",
        line_pressure="derived/{vehicle}/parts/line_pressure.json",
        rolling_radius="derived/{vehicle}/parts/rolling_radius.json",
        code=code("pipeline/derive/chain.py", "pipeline/derive/road_load.py", "pipeline/derive/transmission.py", "pipeline/derive/line_pressure.py",
                  "pipeline/derive/figures.py",
                  "workflow/scripts/driveline_road_load.py"),
    output:
        part="derived/{vehicle}/parts/road_load.json",
        prov="derived/{vehicle}/parts/road_load.json.prov.json",
        figure="derived/{vehicle}/figures/coastdown.png",
        figure_prov="derived/{vehicle}/figures/coastdown.png.prov.json",
    params:
        coast_engine_torque_Nm=DRIVELINE.coast_engine_torque_Nm,
        # the drag's oil temperature and the coast's mass factor: the kit's, read by pipeline.derive.chain
        simulation=kit_simulation("oil_temp_C", "dynamic_mass_factor"),
    log:
        "logs/{vehicle}/driveline_road_load.log",
    run:
        in_process("driveline_road_load", input, output, params, wildcards, log, rule, threads, config)
