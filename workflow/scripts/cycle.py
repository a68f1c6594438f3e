"""Obtain one EPA schedule (download or mirror), check it, cache it."""

from pipeline.cycles import SCHEDULES, obtain, to_csv_text
from pipeline.provenance import write_provenance, write_text
from pipeline.workflow import run


def main(smk):
    name = smk.wildcards.cycle
    df, origin = obtain(name, smk.params.mirror, smk.params.timeout_s)
    write_text(smk.output.csv, to_csv_text(df))
    inputs = {"mirrored": list(smk.input.mirrored)} if origin["kind"] == "mirror" else {}
    write_provenance(smk.output.csv, rule="cycle", function="pipeline.cycles.obtain", inputs=inputs,
                     params={"mirror": smk.params.mirror, "epa_url": SCHEDULES[name].url},
                     sources={"schedule": origin})


run(snakemake, main)  # noqa: F821
