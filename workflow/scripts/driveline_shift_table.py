"""Rule driveline_shift_table: parts/shift_table.json and figures/shift_table.png."""

import logging

from pipeline.derive import figures
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_png, write_provenance
from pipeline.kit.readers import read
from pipeline.derive.shifts import shift_table


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    df, meta = read(kit, "shift_points")
    table, events = shift_table(df, kit.config.transmission.n_gears, file=meta["file"])
    for e in events:
        logging.info("%s: %s (%s)", e.action, e.what, e.reason)
    write_json(sm.output.part, {"shift_table": table})
    inputs = {"shift_points": meta["files"], "vehicle": str(kit.yaml_path)}
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.shifts.shift_table", inputs=inputs, events=events)

    fig = figures.shift_table_figure(table, kit.config.transmission.n_gears, kit.config.name)
    write_png(sm.output.figure, fig)
    write_provenance(sm.output.figure, rule=sm.rule, function="pipeline.derive.figures.shift_table_figure",
                     inputs=inputs)
