# Engine inputs (issue 4): gridded fuel map, max torque, motoring, idle point, inertia.
# Methods and parameters: docs/engine.md. Parameters: the validated config["engine"] block
# (WORKFLOW_CONFIG.engine, defaults in pipeline/workflow/config.py).

def _engine_fuel_meter(wildcards):
    """The meter/bag ratio is needed only when the kit's idle fuel came from the car's fuel meter."""
    if load_kit(wildcards.vehicle).config.engine.idle_fuel_g_per_s.instrument == "fuel_meter":
        return f"derived/{wildcards.vehicle}/parts/fuel_meter.json"
    return []


rule engine_inertia:
    input:
        kit_check=KIT_CHECK,
        spindown=kit_file("engine_spindown"),
        vehicle=kit_file("vehicle"),
        code=code("pipeline/derive/chain.py", "pipeline/derive/inertia.py", "pipeline/derive/figures.py",
                  "workflow/scripts/engine_inertia.py"),
    output:
        part="derived/{vehicle}/parts/inertia.json",
        prov="derived/{vehicle}/parts/inertia.json.prov.json",
        figure="derived/{vehicle}/figures/engine_spindown.png",
        figure_prov="derived/{vehicle}/figures/engine_spindown.png.prov.json",
    params:
        end_speed_rpm=WORKFLOW_CONFIG.engine.spindown_end_speed_rpm,
    log:
        "logs/{vehicle}/engine_inertia.log",
    run:
        in_process("engine_inertia", input, output, params, wildcards, log, rule, threads, config)


rule engine_map:
    input:
        kit_check=KIT_CHECK,
        engine_map=kit_file("engine_map"),
        wot_dyno=kit_file("wot_dyno"),
        vehicle=kit_file("vehicle"),
        fuel_meter=_engine_fuel_meter,
        inertia="derived/{vehicle}/parts/inertia.json",
        code=code("pipeline/derive/chain.py", *ENGINE_MAP_CODE, "workflow/scripts/engine_map.py"),
    output:
        nc="derived/{vehicle}/engine.nc",
        prov="derived/{vehicle}/engine.nc.prov.json",
    params:
        grid=WORKFLOW_CONFIG.engine.grid_params(),
    log:
        "logs/{vehicle}/engine_map.log",
    run:
        in_process("engine_map", input, output, params, wildcards, log, rule, threads, config)


rule engine_figures:
    input:
        kit_check=KIT_CHECK,
        nc="derived/{vehicle}/engine.nc",
        prov="derived/{vehicle}/engine.nc.prov.json",
        engine_map=kit_file("engine_map"),
        wot_dyno=kit_file("wot_dyno"),
        code=code("pipeline/derive/figures.py",
                  "workflow/scripts/engine_figures.py"),
    output:
        fuel="derived/{vehicle}/figures/engine_fuel_map.png",
        fuel_prov="derived/{vehicle}/figures/engine_fuel_map.png.prov.json",
        bsfc="derived/{vehicle}/figures/engine_bsfc_map.png",
        bsfc_prov="derived/{vehicle}/figures/engine_bsfc_map.png.prov.json",
        area="derived/{vehicle}/figures/engine_operating_area.png",
        area_prov="derived/{vehicle}/figures/engine_operating_area.png.prov.json",
        max_torque="derived/{vehicle}/figures/engine_max_torque.png",
        max_torque_prov="derived/{vehicle}/figures/engine_max_torque.png.prov.json",
    log:
        "logs/{vehicle}/engine_figures.log",
    run:
        in_process("engine_figures", input, output, params, wildcards, log, rule, threads, config)
