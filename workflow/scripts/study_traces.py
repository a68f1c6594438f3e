"""The traces a study's page compares: the base car and the study's extreme variants on each cycle.

The base is the kit's car unvaried at each test weight a traced variant runs at; the variants are
those of :func:`simulate.sweep.traced_variants` (each cycle's lowest and highest mpg in the batches).
Each run is written as ``<folder>/<name>_<cycle>.nc`` (``simulate.results.trace_dataset``), ``name``
``base_<test weight>`` or ``variant_<n>``, with ``title`` and ``variant`` attributes.
"""

import json
from pathlib import Path

import pandas as pd

from pipeline.workflow.jobs import run
from simulate import inputs, results
from simulate.files import atomic_path
from simulate.study_file import FACTORS
from simulate.sweep import load_schedules, read_study, traced_variants, variant_model


def main(smk):
    settings, table = read_study(smk.input.study)
    done = pd.concat([pd.read_csv(p) for p in smk.input.batches], ignore_index=True)
    picked = traced_variants(done)
    setup, params, derived = inputs.load_vehicle(f"derived/{settings['vehicle']}")
    default_tw = next(iter(setup.test_weights))
    rows = table.set_index("variant").loc[picked].reset_index()
    weights = sorted({tw if isinstance(tw, str) else default_tw for tw in rows["test_weight"]})
    models = {tw: derived.model(setup, tw, params) for tw in weights}
    cycles_of = {tw: list(settings["cycles"] or setup.test_weights[tw][1]) for tw in weights}
    paths = {p.rsplit("/", 1)[-1].removesuffix(".csv"): p for p in smk.input.cycles}
    schedules = load_schedules({c: paths[c] for c in sorted({c for cs in cycles_of.values() for c in cs})})
    runs = [(f"base_{tw}", f"base ({tw}, the kit's car)", tw, models[tw], "base") for tw in weights]
    for v in rows.itertuples(index=False):
        tw, model = variant_model(models, setup.gear_ratios, v, default_tw)
        factors = ", ".join(f"{f} {getattr(v, f)}" for f in FACTORS if not pd.isna(getattr(v, f)))
        runs.append((f"variant_{v.variant}", f"variant {v.variant} ({factors})", tw, model, str(v.variant)))
    folder = Path(smk.output.traces)
    folder.mkdir(parents=True, exist_ok=True)
    for name, title, tw, model, variant in runs:
        for cyc in cycles_of[tw]:
            sdt, sched = schedules[cyc]
            r = results.simulate_run(model, sdt, sched, (0.0, float(setup.cycles[cyc][-1])), test_weight=tw, cycle=cyc)
            ds = results.trace_dataset(r).assign_attrs(title=f"{title} · {cyc}", variant=variant)
            for var in ds.data_vars:
                ds[var].encoding = {"zlib": True, "complevel": 4}  # as the simulate job writes its traces
            with atomic_path(folder / f"{name}_{cyc}.nc") as tmp:
                ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4")
    (folder / "runs.json").write_text(json.dumps(
        [{"name": n, "title": t, "test_weight": tw, "variant": v, "cycles": cycles_of[tw]} for n, t, tw, _, v in runs],
        indent=1) + "\n", encoding="utf-8")


run(snakemake, main)  # noqa: F821
