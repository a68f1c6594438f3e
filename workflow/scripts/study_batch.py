"""Simulate one batch of a study's variants in one process."""

from pipeline.provenance import write_text
from pipeline.workflow.jobs import run
from simulate import inputs
from simulate.study_file import batch_rows
from simulate.sweep import load_schedules, read_study, run_batch


def main(smk):
    settings, table = read_study(smk.input.study)
    batch = batch_rows(table, smk.params.batch, smk.params.batch_size)  # the rule's size: the file's or the default
    setup, params, derived = inputs.load_vehicle(f"derived/{settings['vehicle']}")
    weights = sorted({tw if isinstance(tw, str) else next(iter(setup.test_weights)) for tw in batch["test_weight"]})
    models = {tw: derived.model(setup, tw, params) for tw in weights}
    cycles = settings["cycles"]
    cycles_of = {tw: list(cycles or setup.test_weights[tw][1]) for tw in weights}
    paths = {}
    for p in smk.input.cycles:
        name = p.rsplit("/", 1)[-1].removesuffix(".csv")
        paths[name] = p
    schedules = load_schedules({c: paths[c] for c in sorted({c for cs in cycles_of.values() for c in cs})})
    out = run_batch(models, setup.gear_ratios, batch, schedules, setup.cycles, cycles_of,
                    setup.fuel_density_kg_per_L, next(iter(setup.test_weights)))
    write_text(smk.output.csv, out.to_csv(index=False, lineterminator="\n", float_format="%.10g"))


run(snakemake, main)  # noqa: F821
