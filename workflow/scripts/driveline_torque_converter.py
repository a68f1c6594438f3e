"""Rule driveline_torque_converter: torque_converter.nc and figures/tc_curves.png."""

import logging

from pipeline.derive import chain, figures
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_netcdf, write_png, write_provenance


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    df, meta = read(kit, "torque_converter")
    tc = kit.config.torque_converter
    # the workflow's method settings, and the car's own converter constants from vehicle.yaml
    ds, events, params = chain.converter_piece(kit, df, sm.params.converter, meta["file"])
    events += plausibility.check_converter(kit, ds, meta["file"])
    logging.info("stall K %.2f rpm/sqrt(Nm); %d events", ds.attrs["stall_k_factor"], len(events))
    write_netcdf(sm.output.nc, ds)
    inputs = {"torque_converter": meta["files"], "vehicle": str(kit.yaml_path)}
    sources = {f"torque_converter.{k}": getattr(tc, k).source
               for k in ("backdrive_torque_ratio", "backdrive_k_gain", "coupling_k_multiple")}
    write_provenance(sm.output.nc, rule=sm.rule, function="pipeline.derive.torque_converter.converter_table",
                     inputs=inputs, params=params, events=events, sources=sources)

    fig = figures.converter_figure(ds, df, kit.config.name)
    write_png(sm.output.figure, fig)
    write_provenance(sm.output.figure, rule=sm.rule, function="pipeline.derive.figures.converter_figure",
                     inputs=inputs, params=params)
