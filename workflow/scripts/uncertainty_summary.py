"""reports/<vehicle>/uncertainty.csv: interval and variance shares per test weight, cycle and phase."""

import logging

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.resampling import summarise
from pipeline.workflow.jobs import run


def main(smk):
    reps = pd.concat([pd.read_csv(p) for p in smk.input.batches], ignore_index=True)
    nominal = pd.read_csv(smk.input.results)
    table = summarise(nominal, reps, smk.params.inputs)
    for row in table.itertuples(index=False):
        logging.info("%s %s %d: %.3f [%.3f, %.3f] additivity %.2f", row.test_weight, row.cycle, row.phase, row.mpg,
                     row.mpg_lo95, row.mpg_hi95, row.additivity)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.resampling.summarise",
                     inputs={"batches": list(smk.input.batches), "results": smk.input.results},
                     params={"inputs": list(smk.params.inputs), "seed": smk.params.seed,
                             "n_rows_per_set": reps.groupby("set").size().to_dict()})


run(snakemake, main)  # noqa: F821
