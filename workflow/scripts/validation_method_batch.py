"""One batch of the method's parametric bootstrap: raw map data from the truth at the kit's test points with
the kit's scatter (pipeline.uncertainty.validation.method_frames), derived by the chain (pipeline.uncertainty.resampling.derive_set),
simulated; mpg per phase."""

import logging
import tempfile
from pathlib import Path

import pandas as pd

from pipeline.uncertainty import resampling as unc
from pipeline.uncertainty import validation as val
from pipeline.kit.schema import load_kit
from pipeline.provenance import write_provenance, write_text
from pipeline.kit.readers import read
from pipeline.workflow.jobs import run
from pipeline.workflow.config import workflow_config
from simulate import inputs, results


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    cfg = workflow_config({"engine": smk.params.engine, "driveline": smk.params.driveline})
    ctx = unc.derivation_context(cfg, kit, smk.params.parts)
    degree = val.method_settings(ctx)
    batch, size = int(smk.wildcards.batch), smk.params.batch_size
    reps = range(batch * size, min((batch + 1) * size, smk.params.n_replicates))
    nominal = Path(smk.input.engine).parent
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    targets = inputs.read_targets(smk.input.targets)
    engine_map = read(kit, "engine_map")[0]
    rows = []
    with tempfile.TemporaryDirectory(prefix="method-") as tmp:
        for r in reps:
            frames = {"engine_map": val.method_frames(engine_map, degree, val.method_rng(smk.params.seed, r))}
            d = unc.derive_set(kit, frames, nominal, Path(tmp) / f"{r:05d}", ctx)
            out = results.phase_mpg(d, cycle_paths, targets)
            out.insert(0, "replicate", r)
            rows.append(out)
            logging.info("replicate %d: %s", r, " ".join(f"{m:.3f}" for m in out["mpg"]))
    table = pd.concat(rows, ignore_index=True)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_frames",
                     inputs={"kit": list(smk.input.kit), "engine": smk.input.engine, "targets": smk.input.targets,
                             "cycles": list(smk.input.cycles)},
                     params={"seed": smk.params.seed, "replicates": [reps.start, reps.stop - 1],
                             "truth_surface_degree": degree, "derivation": ctx})


run(snakemake, main)  # noqa: F821
