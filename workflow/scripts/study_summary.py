"""Gather a study's batches into one table and its summary page."""

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.workflow.jobs import run
from reporting.study import build_summary
from simulate.study_file import gather_batches, read_study


def main(smk):
    settings, table = read_study(smk.input.study)
    results = gather_batches([pd.read_csv(p) for p in smk.input.batches], table, smk.input.study)
    write_text(smk.output.csv, results.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule="study_summary", function="simulate.sweep.run_batch",
                     inputs={"study": smk.input.study, "batches": list(smk.input.batches)},
                     params={"settings": settings, "n_variants": len(table),
                             "batch_size": smk.params.batch_size, "n_batches": len(smk.input.batches)})
    write_text(smk.output.html, build_summary(smk.wildcards.study, settings, results, traces=smk.input.traces))


run(snakemake, main)  # noqa: F821
