"""Simulate every test weight x cycle of one vehicle in one process (numba compiles once).

Writes reports/<vehicle>/results.csv, audit.csv, performance.csv and one trace
per run, each with its provenance record.
"""

import logging
from pathlib import Path

from pipeline.errors import PipelineError
from pipeline.kit import load_kit
from pipeline.provenance import Event, write_provenance
from pipeline.workflow import run
from simulate import inputs, performance, results


def main(smk):
    vehicle = smk.params.vehicle
    kit = load_kit(vehicle)
    setup = inputs.setup_from_kit(kit)
    params = kit.config.simulation
    derived = inputs.load_derived(Path(smk.input.engine).parent, setup, params)
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    measured = results.read_measured(smk.input.test_results)
    targets, unmatched = ({}, [])
    if params.target_speed == "measured_if_present":
        targets, unmatched = inputs.kit_trace_targets(kit)
    vr = results.simulate_vehicle(derived, setup, params, cycle_paths, measured, targets=targets)
    log = logging.getLogger("simulate")
    for r in vr.runs:
        a = results.audit_table(r)
        log.info("%s/%s (%s): %.1f g, closure %.8f %%", r.test_weight, r.cycle, r.target,
                 r.acc[["fuel_map_g", "fuel_accel_g", "fuel_tipin_g"]].to_numpy().sum(),
                 a.loc[a["phase"] == "all", "energy_conservation_pct"].iloc[0])
    if not results.closure_ok(vr.audit, smk.params.closure_tol_pct):
        worst = vr.audit.loc[(vr.audit["energy_conservation_pct"] - 100).abs().idxmax()]
        raise PipelineError(smk.input.engine, f"energy audit does not close within {smk.params.closure_tol_pct} %: "
                            f"{worst['test_weight']}/{worst['cycle']} phase {worst['phase']} "
                            f"{worst['energy_conservation_pct']:.6f} %")
    models = {tw: derived.model(setup, tw, params) for tw in setup.test_weights}
    perf = performance.performance_table(models)
    traces = {tuple(k.split("|")): p for k, p in zip(smk.params.runs, smk.output.traces)}
    results.write_outputs(vr, perf, results_csv=smk.output.results, audit_csv=smk.output.audit,
                          performance_csv=smk.output.performance, trace_paths=traces)

    ins = {"engine": smk.input.engine, "transmission": smk.input.transmission,
           "torque_converter": smk.input.converter, "vehicle_json": smk.input.vehicle_json,
           "vehicle_yaml": smk.input.vehicle_yaml, "test_results": smk.input.test_results,
           "cycles": list(smk.input.cycles), "traces": list(smk.input.traces)}
    prm = {"simulation": params.model_dump(), "runs": list(smk.params.runs),
           "targets": {f"{r.test_weight}|{r.cycle}": r.target for r in vr.runs}}
    src = params.sources()
    events = [Event("dropped", f"traces/{tid}.csv", "no test_weight and cycle for its test id in "
                    "fuel_meter.csv or accessory_load.csv; the schedule was followed") for tid in unmatched]
    for r in vr.runs:
        events += results.table_range_events(r, models[r.test_weight])
    for out, fn in ((smk.output.results, "simulate.results.phase_results"),
                    (smk.output.audit, "simulate.results.audit_table"),
                    (smk.output.performance, "simulate.performance.performance_table")):
        write_provenance(out, rule="simulate", function=fn, inputs=ins, params=prm, events=events, sources=src)
    for r in vr.runs:
        out = traces[r.test_weight, r.cycle]
        ev = results.table_range_events(r, models[r.test_weight])
        write_provenance(out, rule="simulate", function="simulate.results.trace_dataset", inputs=ins,
                         params={**prm, "run": f"{r.test_weight}|{r.cycle}"}, events=ev, sources=src)


run(snakemake, main)  # noqa: F821
