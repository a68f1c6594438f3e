"""Rule engine_map: derived/<vehicle>/engine.nc (gridded fuel in vehicle fuel, BSFC, torque curves)."""

import json
import logging

from pipeline.derive import chain
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_netcdf, write_provenance

log = logging.getLogger("engine_map")


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    df, meta = read(kit, "engine_map")
    wot, wmeta = read(kit, "wot_dyno")
    eng = kit.config.engine
    fuels = kit.config.fuels
    map_fuel, veh_fuel = fuels[eng.map_fuel.value], fuels["vehicle"]
    idle = eng.idle_fuel_g_per_s
    inputs = {"engine_map": meta["files"], "wot_dyno": wmeta["files"], "vehicle": str(kit.yaml_path),
              "inertia": smk.input.inertia}
    parts = {}
    if idle.instrument == "fuel_meter":
        with open(smk.input.fuel_meter, encoding="utf-8") as f:
            parts["fuel_meter"] = json.load(f)
        inputs["fuel_meter"] = smk.input.fuel_meter
    ratio = chain.fuel_meter_ratio(kit, parts)
    grid = dict(smk.params.grid)
    with open(smk.input.inertia, encoding="utf-8") as f:
        inertia = json.load(f)["inertia"]
    r, keys, idle_map = chain.engine_piece(kit, df, wot, inertia, grid, ratio, meta["file"], wmeta["file"])
    events = r.events + plausibility.check_engine(kit, keys, meta["file"])
    ds = r.dataset
    for e in r.events:
        log.info("%s: %s (%s)", e.action, e.what, e.reason)
    log.info("grid %d x %d (%g-%g rpm, %g-%g Nm); peak %.1f Nm @ %g rpm, %.1f kW @ %g rpm; min BSFC %.1f g/kWh "
             "(%.1f map fuel), peak efficiency %.3f", ds.sizes["speed_rpm"], ds.sizes["torque_Nm"],
             ds.speed_rpm[0], ds.speed_rpm[-1], ds.torque_Nm[0], ds.torque_Nm[-1], keys["peak_torque_Nm"],
             keys["peak_torque_speed_rpm"], keys["peak_power_kW"], keys["peak_power_speed_rpm"],
             keys["min_bsfc_g_per_kWh"], keys["min_bsfc_map_fuel_g_per_kWh"], keys["peak_efficiency"])
    write_netcdf(smk.output.nc, ds)
    sources = {"engine.idle_speed_rpm": eng.idle_speed_rpm.source, "engine.idle_fuel_g_per_s": idle.source,
               "engine.full_load_throttle_pct": eng.full_load_throttle_pct.source,
               "engine.displacement_L": eng.displacement_L.source,
               "fuels.vehicle.lhv_MJ_per_kg": veh_fuel.lhv_MJ_per_kg.source,
               f"fuels.{eng.map_fuel.value}.lhv_MJ_per_kg": map_fuel.lhv_MJ_per_kg.source}
    params = {**grid, "idle_fuel_instrument": idle.instrument, "idle_fuel_fuel": idle.fuel,
              "idle_fuel_as_given_g_per_s": idle.value, "fuel_meter_ratio": ratio,
              "idle_fuel_map_basis_g_per_s": idle_map, "surface_fit_degree_used": r.degree_used}
    write_provenance(smk.output.nc, rule=smk.rule, function="pipeline.derive.engine_map.build.build_engine_map", inputs=inputs,
                     params=params, events=events, sources=sources)
