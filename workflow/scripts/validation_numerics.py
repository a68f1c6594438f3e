"""derived/<vehicle>/validation/numerics.csv: the step's error per phase (simulate.diagnostics.convergence_table)."""

import logging
from pathlib import Path

from pipeline.provenance import write_provenance, write_text
from pipeline.uncertainty.validation import numerical_uncertainty
from pipeline.workflow.jobs import run
from simulate import diagnostics, inputs


def main(smk):
    setup, params, derived = inputs.load_vehicle(Path(smk.input.engine).parent)
    targets = inputs.read_targets(smk.input.targets) if params.target_speed == "measured_if_present" else None
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    conv = diagnostics.convergence_table(derived, setup, params, cycle_paths, fine_factor=smk.params.fine_factor,
                                         targets=targets)
    table = numerical_uncertainty(conv)
    for r in table.itertuples(index=False):
        logging.info("%s %s %d: %+.4f %% at the step, %+.4f %% at half of it; u_num %.4f %%", r.test_weight,
                     r.cycle, r.phase, r.num_diff_pct, r.num_diff_half_pct, r.u_num_pct)
    table.insert(3, "step_s", params.step_s)
    table.insert(4, "ref_step_s", params.step_s / smk.params.fine_factor)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="simulate.diagnostics.convergence_table",
                     inputs={"engine": smk.input.engine, "simulation_setup": smk.input.setup,
                             "targets": smk.input.targets, "cycles": list(smk.input.cycles)},
                     params={"fine_factor": smk.params.fine_factor, "step_s": params.step_s})


run(snakemake, main)  # noqa: F821
