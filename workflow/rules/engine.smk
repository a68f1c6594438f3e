# Engine inputs (issue 4): gridded fuel map, max torque, motoring, idle point, inertia.
# Methods and parameters: docs/engine.md. Parameters: config["engine"] (defaults below).

ENGINE_DEFAULTS = {
    # fuel-map grid
    "speed_step_rpm": 50.0,
    "torque_step_Nm": 5.0,
    "idle_margin_frac": 0.1,
    "speed_margin_frac": 0.05,
    "torque_margin_frac": 0.05,
    "fit_degree": 2,
    "edge_points_per_side": 12,
    "n_neighbours": 8,
    "throttle_tolerance_pct": 2.0,
    "idle_torque_Nm": 0.0,
    "wot_merge_tol_rpm": 25.0,
    # inertia
    "spindown_end_speed_rpm": 500.0,
    "converter_inertia_k": 0.25,
}
ENGINE_GRID_KEYS = ("speed_step_rpm", "torque_step_Nm", "idle_margin_frac", "speed_margin_frac",
                    "torque_margin_frac", "fit_degree", "edge_points_per_side", "n_neighbours",
                    "throttle_tolerance_pct", "idle_torque_Nm", "wot_merge_tol_rpm")


def _eng(key):
    """An engine parameter from config["engine"], with its documented default."""
    return config.get("engine", {}).get(key, ENGINE_DEFAULTS[key])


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
        code=code("pipeline/inertia.py", "workflow/scripts/engine_inertia.py"),
    output:
        part="derived/{vehicle}/parts/inertia.json",
        prov="derived/{vehicle}/parts/inertia.json.prov.json",
        figure="derived/{vehicle}/figures/engine_spindown.png",
        figure_prov="derived/{vehicle}/figures/engine_spindown.png.prov.json",
    params:
        end_speed_rpm=lambda w: _eng("spindown_end_speed_rpm"),
        converter_k=lambda w: _eng("converter_inertia_k"),
    log:
        "logs/{vehicle}/engine_inertia.log",
    script:
        "../scripts/engine_inertia.py"


rule engine_map:
    input:
        kit_check=KIT_CHECK,
        engine_map=kit_file("engine_map"),
        wot_dyno=kit_file("wot_dyno"),
        vehicle=kit_file("vehicle"),
        fuel_meter=_engine_fuel_meter,
        inertia="derived/{vehicle}/parts/inertia.json",
        code=code("pipeline/engine_map.py", "workflow/scripts/engine_map.py"),
    output:
        nc="derived/{vehicle}/engine.nc",
        prov="derived/{vehicle}/engine.nc.prov.json",
    params:
        grid=lambda w: {k: _eng(k) for k in ENGINE_GRID_KEYS},
    log:
        "logs/{vehicle}/engine_map.log",
    script:
        "../scripts/engine_map.py"


rule engine_figures:
    input:
        kit_check=KIT_CHECK,
        nc="derived/{vehicle}/engine.nc",
        prov="derived/{vehicle}/engine.nc.prov.json",
        engine_map=kit_file("engine_map"),
        wot_dyno=kit_file("wot_dyno"),
        code=code("workflow/scripts/engine_figures.py"),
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
    script:
        "../scripts/engine_figures.py"
