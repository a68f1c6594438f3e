"""Rule driveline_transmission: transmission.nc and its two figures."""

import logging

import numpy as np

from pipeline.derive import chain, figures
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_netcdf, write_png, write_provenance


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    tr = kit.config.transmission
    eff, eff_meta = read(kit, "trans_efficiency")
    spin, spin_meta = read(kit, "trans_spin_loss")
    lp, lp_meta = read(kit, "line_pressure")
    params = dict(sm.params.tables)
    ds, points, events, p_range = chain.transmission_piece(kit, eff, spin, lp, params, eff_meta["file"],
                                                           spin_meta["file"])
    events += plausibility.check_transmission(kit, ds, eff_meta["file"])
    for e in events:
        logging.info("%s: %s", e.action, e.what)
    write_netcdf(sm.output.nc, ds)
    inputs = {"trans_efficiency": eff_meta["files"], "trans_spin_loss": spin_meta["files"],
              "line_pressure": lp_meta["files"], "vehicle": str(kit.yaml_path)}
    all_params = {**params, "pressure_range_bar": p_range}
    sources = {"gear_ratios": tr.gear_ratios.source, "final_drive_ratio": tr.final_drive_ratio.source}
    write_provenance(sm.output.nc, rule=sm.rule, function="pipeline.derive.transmission.transmission_tables",
                     inputs=inputs, params=all_params, events=events, sources=sources)

    temps = ds.oil_temp_C.to_numpy()
    th = float(temps[np.argmin(np.abs(temps - kit.config.simulation.oil_temp_C))])  # the tested one nearest
    fig = figures.gear_efficiency_figure(ds, points, th, kit.config.name)
    write_png(sm.output.fig_eff, fig)
    write_provenance(sm.output.fig_eff, rule=sm.rule, function="pipeline.derive.figures.gear_efficiency_figure",
                     inputs=inputs, params={"oil_temp_C": th})

    fig = figures.spin_loss_figure(ds, spin, th, kit.config.name)
    write_png(sm.output.fig_spin, fig)
    write_provenance(sm.output.fig_spin, rule=sm.rule, function="pipeline.derive.figures.spin_loss_figure",
                     inputs=inputs, params={"oil_temp_C": th})
