"""reports/<vehicle>/validation.csv: ASME V&V 20's comparison per measured phase (pipeline.uncertainty.validation)."""

import logging

import pandas as pd

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.validation import KEYS, validation_table
from pipeline.workflow.jobs import run


def main(smk):
    results = pd.read_csv(smk.input.results)
    measured = pd.read_csv(smk.input.measured, keep_default_na=False, na_values=[""])
    numerics = pd.read_csv(smk.input.numerics)
    unc = None
    if smk.input.uncertainty:  # the joint replicates' spread per phase, beside the nominal mpg
        joint = pd.concat([pd.read_csv(p) for p in smk.input.uncertainty], ignore_index=True)
        sd = joint.groupby(KEYS, as_index=False)["mpg"].std(ddof=1).rename(columns={"mpg": "mpg_sd"})
        unc = results[KEYS + ["mpg"]].merge(sd, on=KEYS, how="left")
    method = pd.read_csv(smk.input.method[0]) if smk.input.method else None
    table = validation_table(results, measured, numerics, unc, method, smk.params.k,
                             smk.params.repeatability_default_pct, smk.params.repeatability_default_source)
    for r in table.itertuples(index=False):
        logging.info("%s %s %d (%s): E %+.2f %%, u_val %.2f %%: %s", r.test_weight, r.cycle, r.phase, r.role,
                     r.E_pct, r.u_val_pct, r.verdict)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.6g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.validation_table",
                     inputs={"results": smk.input.results, "test_results": smk.input.measured,
                             "numerics": smk.input.numerics, "uncertainty": list(smk.input.uncertainty),
                             "method": list(smk.input.method)},
                     # u_input: the standard deviation of the joint replicates (reports/<v>/uncertainty.csv mpg_sd)
                     params={"k": smk.params.k, "repeatability_default_pct": smk.params.repeatability_default_pct,
                             "repeatability_default_source": smk.params.repeatability_default_source,
                             "independence": "the parts of u_val are taken as independent (ASME V&V 20 sec. 1-5)"})


run(snakemake, main)  # noqa: F821
