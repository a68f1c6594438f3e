"""One batch of one derivation's parametric bootstrap: raw data from its truth at the kit's test points with
the kit's scatter (pipeline.uncertainty.validation.method_data), derived by the chain (pipeline.uncertainty.resampling.derive_set),
simulated; mpg per phase (pipeline.uncertainty.validation.method_replicates)."""

import logging
import tempfile
from pathlib import Path

from pipeline.uncertainty import resampling as unc
from pipeline.uncertainty import validation as val
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.workflow.jobs import run
from pipeline.workflow.config import workflow_config
from simulate import inputs, results


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cfg = workflow_config({"engine": smk.params.engine, "driveline": smk.params.driveline})
    ctx = unc.derivation_context(cfg, kit, smk.params.parts)
    derivation = smk.wildcards.derivation
    batch, size = int(smk.wildcards.batch), smk.params.batch_size
    reps = range(batch * size, min((batch + 1) * size, smk.params.n_replicates))
    nominal = Path(smk.input.engine).parent
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    targets = inputs.read_targets(smk.input.targets)
    with tempfile.TemporaryDirectory(prefix="method-") as tmp:
        table = val.method_replicates(derivation, kit, nominal, ctx, tmp,
                                      lambda d: results.phase_mpg(d, cycle_paths, targets), smk.params.seed, reps,
                                      log=logging.info)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_replicates",
                     inputs={"kit": list(smk.input.kit), "engine": smk.input.engine,
                             "transmission": smk.input.transmission, "torque_converter": smk.input.converter,
                             "vehicle_json": smk.input.vehicle_json, "targets": smk.input.targets,
                             "cycles": list(smk.input.cycles)},
                     params={"derivation": derivation, "truth": val.truth_set_of(derivation), "seed": smk.params.seed,
                             "replicates": [reps.start, reps.stop - 1],
                             "truth_surface_degree": val.method_settings(ctx), "derivation_settings": ctx})


run(snakemake, main)  # noqa: F821
