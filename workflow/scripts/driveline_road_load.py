"""Rule driveline_road_load: parts/road_load.json and figures/coastdown.png."""

import json
import logging

import xarray as xr

from pipeline.derive import chain, figures
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_png, write_provenance


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    coast, meta = read(kit, "coastdown_drive")
    with xr.open_dataset(sm.input.transmission, engine="netcdf4") as f:
        trans = f.load()
    line_pressure = json.loads(open(sm.input.line_pressure, encoding="utf-8").read())["line_pressure"]
    r = json.loads(open(sm.input.rolling_radius, encoding="utf-8").read())["rolling_radius_m"]
    sim = kit.config.simulation  # oil temperature and mass factor: the kit's, as the simulator runs them
    oil = sim.oil_temp_C
    t_coast = sm.params.coast_engine_torque_Nm
    settings = {"coast_engine_torque_Nm": t_coast}
    part, fits, events, force, pressures = chain.road_load_piece(kit, coast, trans, line_pressure, r,
                                                                 sm.input.engine, settings, meta["file"])
    events += plausibility.check_road_load(kit, part["road_load"], meta["file"])
    for name, fit in fits.items():
        logging.info("%s: dA %.3f N, dB %.4f N/(m/s), rms %.4f m/s over %d samples", name, fit["offset_A_N"],
                     fit["offset_B_N_per_mps"], fit["rms_residual_mps"], fit["n_samples"])
    write_json(sm.output.part, part)
    inputs = {"coastdown_drive": meta["files"], "vehicle": str(kit.yaml_path), "transmission": sm.input.transmission,
              "line_pressure": sm.input.line_pressure, "rolling_radius": sm.input.rolling_radius}
    if t_coast is None:
        inputs["engine"] = sm.input.engine
    params = {"dynamic_mass_factor": sim.dynamic_mass_factor, "oil_temp_C": oil,
              "coast_engine_torque_Nm": "engine.nc motoring_torque_Nm(input speed)" if t_coast is None else t_coast,
              "coast_line_pressure_bar_at_speed_nodes": pressures, "speed_nodes_rpm": trans["input_speed_rpm"].values,
              "rolling_radius_m": r, "fits": fits}
    sim_sources = sim.sources()
    sources = {f"test_weights.{n}.etw_lb": w.etw_lb.source for n, w in kit.config.test_weights.items()}
    sources.update({f"simulation.{k}": sim_sources[k] for k in ("oil_temp_C", "dynamic_mass_factor")})
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.road_load.road_load_part", inputs=inputs,
                     params=params, events=events, sources=sources)

    fig = figures.coastdown_figure(coast, part["road_load"], fits, force, oil, kit.config.name)
    write_png(sm.output.figure, fig)
    write_provenance(sm.output.figure, rule=sm.rule, function="pipeline.derive.figures.coastdown_figure",
                     inputs=inputs, params={"oil_temp_C": oil})
