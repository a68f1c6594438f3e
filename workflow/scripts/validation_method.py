"""derived/<vehicle>/validation/method.csv: each derivation's bias and spread against its truth per phase, and
their combination u_method (pipeline.uncertainty.validation.method_summary_all)."""

import logging

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.validation import method_derivations, method_summary_all
from pipeline.workflow.jobs import run


def main(smk):
    reps = pd.concat([pd.read_csv(p) for p in smk.input.batches], ignore_index=True)
    truth = pd.read_csv(smk.input.truth)
    table = method_summary_all(reps, truth)
    for r in table.to_dict("records"):
        parts = ", ".join(f"{d} {r[f'bias_{d}_pct']:+.3f} ± {r[f'sd_{d}_pct']:.3f}" for d in method_derivations(table))
        logging.info("%s %s %d: u_method %.3f %% (bias %+.3f %%; %s)", r["test_weight"], r["cycle"], r["phase"],
                     r["u_method_pct"], r["method_bias_pct"], parts)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_summary_all",
                     inputs={"batches": list(smk.input.batches), "truth": smk.input.truth},
                     params={"n_replicates": smk.params.n_replicates,
                             "combination": "u_method^2 = sum over derivations of bias^2 + sd^2/n (independent)"})


run(snakemake, main)  # noqa: F821
