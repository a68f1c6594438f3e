"""Rule driveline_fuel_meter: parts/fuel_meter.json (meter/bag fuel ratio)."""

import logging

from pipeline.derive import chain
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_provenance


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    df, meta = read(kit, "fuel_meter")
    part = chain.fuel_meter_piece(df, meta["file"])
    events = plausibility.check_fuel_meter(kit, part["fuel_meter_ratio"], meta["file"])
    logging.info("fuel meter / bag = %.5f (R² %.6f) over %d tests", part["fuel_meter_ratio"], part["fuel_meter_r2"],
                 len(df))
    write_json(sm.output.part, part)
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.fuel_meter.fuel_meter_ratio",
                     inputs={"fuel_meter": meta["files"], "vehicle": str(kit.yaml_path)},
                     params={"n_tests": len(df)}, events=events)
