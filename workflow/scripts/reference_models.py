"""Validated, canonical copy of other models' results on the same car (may be empty)."""

import pandas as pd

from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.kit.readers import SPECS, read


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cols = [c.name for c in SPECS["reference_models"].columns]
    if kit.has("reference_models"):
        df, _ = read(kit, "reference_models")
        inputs = {"reference_models": kit.path("reference_models")}
    else:
        df = pd.DataFrame(columns=cols)
        inputs = {}
    write_text(smk.output.csv, df[cols].to_csv(index=False, lineterminator="\n"))
    write_provenance(smk.output.csv, rule="reference_models", function="pipeline.kit.readers.read", inputs=inputs,
                     params={"present": kit.has("reference_models")})
