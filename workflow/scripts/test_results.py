"""Validated, canonical copy of the kit's measured fuel economy (may be empty)."""

import pandas as pd

from pipeline.kit import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.readers import SPECS, read
from pipeline.workflow import run


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cols = [c.name for c in SPECS["test_results"].columns]
    if kit.has("test_results"):
        df, _ = read(kit, "test_results")
        inputs = {"test_results": kit.path("test_results")}
    else:
        df = pd.DataFrame(columns=cols)
        inputs = {}
    write_text(smk.output.csv, df[cols].to_csv(index=False, lineterminator="\n"))
    write_provenance(smk.output.csv, rule="test_results", function="pipeline.readers.read", inputs=inputs,
                     params={"present": kit.has("test_results")})


run(snakemake, main)  # noqa: F821
