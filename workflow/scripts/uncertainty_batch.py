"""One batch of one uncertainty set: resample, rederive (pipeline.uncertainty.resampling), simulate; mpg per phase."""

import logging
import tempfile
from pathlib import Path

import pandas as pd

from pipeline.uncertainty import resampling as unc
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.workflow.jobs import run
from pipeline.workflow.config import workflow_config
from simulate import inputs, results


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cfg = workflow_config({"engine": smk.params.engine, "driveline": smk.params.driveline})
    ctx = unc.derivation_context(cfg, kit, smk.params.parts)
    names = unc.inputs_of_set(smk.wildcards.set, unc.present_inputs(kit))
    batch, size = int(smk.wildcards.batch), smk.params.batch_size
    reps = range(batch * size, min((batch + 1) * size, smk.params.n_replicates))
    nominal = Path(smk.input.engine).parent
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    targets = inputs.read_targets(smk.input.targets)
    rows = []
    with tempfile.TemporaryDirectory(prefix="uncertainty-") as tmp:
        for r in reps:
            frames = unc.resample_frames(kit, names, smk.params.seed, r, ctx)
            d = unc.derive_set(kit, frames, nominal, Path(tmp) / f"{r:05d}", ctx)
            out = results.phase_mpg(d, cycle_paths, targets)
            out.insert(0, "replicate", r)
            out.insert(0, "set", smk.wildcards.set)
            rows.append(out)
            logging.info("replicate %d: %s", r, " ".join(f"{m:.3f}" for m in out["mpg"]))
    table = pd.concat(rows, ignore_index=True)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.resampling.derive_set",
                     inputs={"kit": list(smk.input.kit), "engine": smk.input.engine,
                             "transmission": smk.input.transmission, "torque_converter": smk.input.converter,
                             "vehicle_json": smk.input.vehicle_json, "simulation_setup": smk.input.setup,
                             "targets": smk.input.targets, "cycles": list(smk.input.cycles)},
                     params={"set": smk.wildcards.set, "inputs_resampled": names, "seed": smk.params.seed,
                             "replicates": [reps.start, reps.stop - 1],
                             "methods": {i.name: i.method for i in unc.INPUTS if i.name in names},
                             "derivation": ctx})


run(snakemake, main)  # noqa: F821
