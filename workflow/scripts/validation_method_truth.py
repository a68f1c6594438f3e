"""The method's truths and the simulations on them (pipeline.uncertainty.validation.method_truth_table):
derived/<vehicle>/validation/method_truth.csv (``set``: nominal, truth, noise_free_<derivation>) and the map's
smooth truth derived/<vehicle>/validation/truth/engine.nc (pipeline.uncertainty.validation.method_truth_engine)."""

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
    nominal = Path(smk.input.engine).parent
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    targets = inputs.read_targets(smk.input.targets)
    Path(smk.output.engine).parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="method-truth-") as tmp:
        table = val.method_truth_table(kit, nominal, ctx, tmp, lambda d: results.phase_mpg(d, cycle_paths, targets),
                                       smk.params.derivations, smk.output.engine)
    for r in table.itertuples(index=False):
        logging.info("%s %s %s %d: %.4f mpg", r.set, r.test_weight, r.cycle, r.phase, r.mpg)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_truth_table",
                     inputs={"kit": list(smk.input.kit), "engine": smk.input.engine, "targets": smk.input.targets,
                             "cycles": list(smk.input.cycles)},
                     params={"truth_surface_degree": val.method_settings(ctx), "derivations": smk.params.derivations,
                             "truth_of": {d: val.truth_set_of(d) for d in smk.params.derivations},
                             "derivation": ctx})


run(snakemake, main)  # noqa: F821
