"""Merge the rules' parts into derived/<vehicle>/vehicle.json."""

import json

from pipeline.errors import PipelineError
from pipeline.provenance import write_json, write_provenance


def main(smk):
    merged = {}
    for path in smk.input.parts:
        with open(path, encoding="utf-8") as f:
            part = json.load(f)
        clash = sorted(set(part) & set(merged))
        if clash:
            raise PipelineError(path, f"keys not already given by another part, found {clash}")
        merged.update(part)
    write_json(smk.output.json, merged)
    write_provenance(smk.output.json, rule="vehicle_json", function="workflow/scripts/vehicle_json.py",
                     inputs={"parts": list(smk.input.parts)})
