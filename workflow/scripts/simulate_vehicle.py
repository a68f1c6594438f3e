"""Simulate every test weight x cycle of one vehicle in one process (numba compiles once).

Writes reports/<vehicle>/results.csv, audit.csv, performance.csv, weight_sensitivity.csv
and one trace per run; this script (orchestration, not the simulator) adds each file's
provenance record.
"""

import logging
from pathlib import Path

from pipeline.provenance import Event, write_provenance
from simulate import audit, inputs, performance, results, weights
from simulate.errors import SimulationError


def main(smk):
    setup, params = inputs.read_setup(smk.input.setup)
    derived = inputs.load_derived(Path(smk.input.engine).parent, setup, params)
    cycle_paths = dict(zip(smk.params.cycles, smk.input.cycles))
    measured = results.read_measured(smk.input.test_results)
    targets = inputs.read_targets(smk.input.targets) if params.target_speed == "measured_if_present" else {}
    vr = results.simulate_vehicle(derived, setup, params, cycle_paths, measured, targets=targets)
    log = logging.getLogger("simulate")
    for r in vr.runs:
        a = results.audit_table(r)
        log.info("%s/%s (%s): %.1f g, closure %.8f %%", r.test_weight, r.cycle, r.target,
                 r.acc[["fuel_map_g", "fuel_accel_g", "fuel_tipin_g"]].to_numpy().sum(),
                 a.loc[a["phase"] == "all", "energy_conservation_pct"].iloc[0])
    if not results.closure_ok(vr.audit, smk.params.closure_tol_pct):
        worst = vr.audit.loc[(vr.audit["energy_conservation_pct"] - 100).abs().idxmax()]
        raise SimulationError(smk.input.engine, f"energy audit does not close within {smk.params.closure_tol_pct} %: "
                              f"{worst['test_weight']}/{worst['cycle']} phase {worst['phase']} "
                              f"{worst['energy_conservation_pct']:.6f} %")
    failed = audit.failures(vr.audit)
    if failed:
        raise SimulationError(smk.input.engine, "the energy audit fails (simulate.audit): " + "; ".join(failed[:5])
                              + (f"; and {len(failed) - 5} more" if len(failed) > 5 else ""))
    models = {tw: derived.model(setup, tw, params) for tw in setup.test_weights}
    perf = performance.performance_table(models)
    traces = {tuple(k.split("|")): p for k, p in zip(smk.params.runs, smk.output.traces)}
    sensitivity = weights.weight_sensitivity(derived, setup, params, cycle_paths, measured, runs=vr.runs)
    results.write_outputs(vr, perf, results_csv=smk.output.results, audit_csv=smk.output.audit,
                          performance_csv=smk.output.performance, trace_paths=traces)
    results.write_text(smk.output.weight_sensitivity, results.format_table(sensitivity))

    ins = {"simulation_setup": smk.input.setup, "targets": smk.input.targets, "engine": smk.input.engine,
           "transmission": smk.input.transmission, "torque_converter": smk.input.converter,
           "vehicle_json": smk.input.vehicle_json, "test_results": smk.input.test_results,
           "cycles": list(smk.input.cycles)}
    prm = {"simulation": params.model_dump(), "runs": list(smk.params.runs),
           "targets": {f"{r.test_weight}|{r.cycle}": r.target for r in vr.runs}}
    src = params.sources()
    events = []
    for r in vr.runs:
        events += [Event(*e) for e in results.table_range_events(r, models[r.test_weight])]
    for out, fn in ((smk.output.results, "simulate.results.phase_results"),
                    (smk.output.audit, "simulate.results.audit_table"),
                    (smk.output.performance, "simulate.performance.performance_table"),
                    (smk.output.weight_sensitivity, "simulate.weights.weight_sensitivity")):
        write_provenance(out, rule="simulate", function=fn, inputs=ins, params=prm, events=events, sources=src)
    for r in vr.runs:
        out = traces[r.test_weight, r.cycle]
        ev = [Event(*e) for e in results.table_range_events(r, models[r.test_weight])]
        write_provenance(out, rule="simulate", function="simulate.results.trace_dataset", inputs=ins,
                         params={**prm, "run": f"{r.test_weight}|{r.cycle}"}, events=ev, sources=src)
