"""The method's truth (pipeline.uncertainty.validation.method_truth_engine) and the simulations on it and on the set derived
from its noise-free data: derived/<vehicle>/validation/method_truth.csv (``set``: truth, noise_free)."""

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
    nominal = Path(smk.input.engine).parent
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    targets = inputs.read_targets(smk.input.targets)
    engine_map = read(kit, "engine_map")[0]
    val.method_truth_engine(smk.input.engine, engine_map, degree, smk.output.engine)
    with tempfile.TemporaryDirectory(prefix="method-truth-") as tmp:
        truth_dir = val.copy_nominal(nominal, Path(tmp) / "truth", unc.DERIVED_FILES)
        Path(smk.output.engine).parent.mkdir(parents=True, exist_ok=True)
        (truth_dir / "engine.nc").write_bytes(Path(smk.output.engine).read_bytes())
        truth = results.phase_mpg(truth_dir, cycle_paths, targets).assign(set="truth")
        d = unc.derive_set(kit, {"engine_map": val.method_frames(engine_map, degree, None)}, nominal,
                           Path(tmp) / "noise_free", ctx)
        free = results.phase_mpg(d, cycle_paths, targets).assign(set="noise_free")
    table = pd.concat([truth, free], ignore_index=True)[["set", *val.KEYS, "mpg"]]
    for r in table.itertuples(index=False):
        logging.info("%s %s %s %d: %.4f mpg", r.set, r.test_weight, r.cycle, r.phase, r.mpg)
    write_text(smk.output.csv, table.to_csv(index=False, lineterminator="\n", float_format="%.10g"))
    write_provenance(smk.output.csv, rule=smk.rule, function="pipeline.uncertainty.validation.method_truth_engine",
                     inputs={"kit": list(smk.input.kit), "engine": smk.input.engine, "targets": smk.input.targets,
                             "cycles": list(smk.input.cycles)},
                     params={"truth_surface_degree": degree, "derivation": ctx})


run(snakemake, main)  # noqa: F821
