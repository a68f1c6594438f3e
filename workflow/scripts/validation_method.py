"""derived/<vehicle>/validation/method.csv: the derivation's bias and spread against its truth per phase."""

import logging

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.validation import method_summary
from pipeline.workflow.jobs import run


def main(smk):
    reps = pd.concat([pd.read_csv(p) for p in smk.input.batches], ignore_index=True)
    truth = pd.read_csv(smk.input.truth)
    table = method_summary(reps, truth.loc[truth["set"] == "truth"], truth.loc[truth["set"] == "noise_free"])
    for r in table.itertuples(index=False):
        logging.info("%s %s %d: bias %+.3f %% (noise-free %+.3f %%), sd %.3f %%, u_method %.3f %%", r.test_weight,
                     r.cycle, r.phase, r.method_bias_pct, r.method_noise_free_pct, r.method_sd_pct, r.u_method_pct)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_summary",
                     inputs={"batches": list(smk.input.batches), "truth": smk.input.truth},
                     params={"n_replicates": smk.params.n_replicates})


run(snakemake, main)  # noqa: F821
