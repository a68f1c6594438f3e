"""Rule driveline_accessories: parts/accessories.json."""

import logging

from pipeline.derive import chain
from pipeline.kit import plausibility
from pipeline.kit.readers import read
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_json, write_provenance


def main(sm):
    kit = load_kit(sm.wildcards.vehicle)
    acc = kit.config.accessories
    df, meta = read(kit, "accessory_load")
    part, per_test = chain.accessories_piece(kit, df, meta["file"])
    events = plausibility.check_accessories(kit, part["accessories"]["electrical_W"], meta["file"])
    for p in per_test:
        logging.info("test %s: %.0f s, mean %.1f W", p["test_id"], p["duration_s"], p["mean_W"])
    logging.info("accessories: %s", part["accessories"])
    write_json(sm.output.part, part)
    write_provenance(sm.output.part, rule=sm.rule, function="pipeline.derive.accessories.accessory_part",
                     inputs={"accessory_load": meta["files"], "vehicle": str(kit.yaml_path)},
                     params={"electrical_load_from": acc.electrical_load_from.value, "per_test": per_test},
                     sources={k: getattr(acc, k).source for k in ("alternator_efficiency", "mechanical_W",
                                                                  "electrical_load_from")},
                     events=events)
