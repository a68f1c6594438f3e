"""Rule driveline_rolling_radius: parts/rolling_radius.json."""

import logging

from pipeline.kit.schema import load_kit
from pipeline.provenance import Event, write_json, write_provenance
from pipeline.derive.tire import rolling_radius_m


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    tire = kit.config.tire
    factor = sm.params.factor
    given = tire.rolling_radius_m.value if tire.rolling_radius_m is not None else None
    size = tire.size.value if tire.size is not None else None
    r = rolling_radius_m(size, given_m=given, factor=factor, file=str(kit.yaml_path))
    events = []
    if given is None:
        events.append(Event("estimated", "rolling_radius_m", f"no tire.rolling_radius_m in the kit: {factor} x the "
                            f"unloaded radius of {size}", {"rolling_radius_m": r, "factor": factor}))
    sources = {"tire.size": tire.size.source if tire.size is not None else None,
               "tire.rolling_radius_m": tire.rolling_radius_m.source if tire.rolling_radius_m is not None else None}
    logging.info("rolling radius %.4f m (%s)", r, "from the kit" if given is not None else f"{size} x {factor}")
    write_json(sm.output.part, {"rolling_radius_m": r})
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.tire.rolling_radius_m",
                     inputs={"vehicle": str(kit.yaml_path)}, params={"rolling_radius_factor": factor},
                     events=events, sources=sources)
