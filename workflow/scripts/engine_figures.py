"""Rule engine_figures: report pictures of the engine map (fuel, BSFC, operating area, max torque)."""

import json
import logging

import xarray as xr

from pipeline.derive import figures
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_png, write_provenance
from pipeline.kit.readers import read

log = logging.getLogger("engine_figures")
FUNCTIONS = {"fuel": "pipeline.derive.figures.engine_fuel_map_figure", "bsfc": "pipeline.derive.figures.engine_bsfc_figure",
             "area": "pipeline.derive.figures.engine_operating_area_figure",
             "max_torque": "pipeline.derive.figures.engine_max_torque_figure"}


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    df, meta = read(kit, "engine_map")
    wot, wmeta = read(kit, "wot_dyno")
    with open(smk.input.prov, encoding="utf-8") as f:
        events = json.load(f)["events"]
    marks = figures.engine_figure_marks(events)
    inputs = {"engine": smk.input.nc, "engine_prov": smk.input.prov, "engine_map": meta["files"],
              "wot_dyno": wmeta["files"]}
    with xr.open_dataset(smk.input.nc, engine="netcdf4") as ds:
        ds = ds.load()
    name = kit.config.name
    drawn = {"fuel": figures.engine_fuel_map_figure(ds, df, marks, name),
             "bsfc": figures.engine_bsfc_figure(ds, name),
             "area": figures.engine_operating_area_figure(ds, df, marks, name),
             "max_torque": figures.engine_max_torque_figure(ds, df, wot, marks, name)}
    for key, fig in drawn.items():
        write_png(smk.output[key], fig)
        write_provenance(smk.output[key], rule=smk.rule, function=FUNCTIONS[key], inputs=inputs)
    log.info("wrote 4 engine figures")
