"""reports/<vehicle>/uncertainty.csv: the prediction interval (input and method), the input-only interval, the
variance shares per input and every part's share of the prediction's variance, per test weight, cycle and phase
(pipeline.uncertainty.resampling.summarise, pipeline.uncertainty.validation.with_prediction_interval)."""

import logging

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.resampling import summarise
from pipeline.uncertainty.validation import with_prediction_interval
from pipeline.workflow.jobs import run


def main(smk):
    reps = pd.concat([pd.read_csv(p) for p in smk.input.batches], ignore_index=True)
    nominal = pd.read_csv(smk.input.results)
    method = pd.read_csv(smk.input.method[0]) if smk.input.method else None
    numerics = pd.read_csv(smk.input.numerics)
    table = with_prediction_interval(summarise(nominal, reps, smk.params.inputs), method, numerics, smk.params.k)
    for row in table.itertuples(index=False):
        logging.info("%s %s %d: %.3f, prediction [%.3f, %.3f] (method bias %+.3f %%), input alone [%.3f, %.3f], "
                     "additivity %.2f; %s", row.test_weight, row.cycle, row.phase, row.mpg, row.mpg_lo95,
                     row.mpg_hi95, row.method_bias_pct, row.mpg_input_lo95, row.mpg_input_hi95, row.additivity,
                     row.ranking)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.with_prediction_interval",
                     inputs={"batches": list(smk.input.batches), "results": smk.input.results,
                             "method": list(smk.input.method), "numerics": smk.input.numerics},
                     params={"inputs": list(smk.params.inputs), "seed": smk.params.seed, "k": smk.params.k,
                             "n_rows_per_set": reps.groupby("set").size().to_dict()})


run(snakemake, main)  # noqa: F821
