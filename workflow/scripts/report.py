"""Render reports/<vehicle>.html from the stages' outputs."""

import json
from pathlib import Path

import xarray as xr

from pipeline.kit.schema import load_kit
from pipeline.provenance import write_text
from pipeline.kit.readers import read_trace
from pipeline.derive.targets import kit_trace_targets
from pipeline.workflow.config import ReportConfig
from reporting.build import ReportInputs, ReportVehicle, build_report


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    traces = {Path(p).stem: Path(p) for p in smk.input.traces}
    # a measured run is drawn beside the simulated run it was the target of (same test weight, cycle)
    targets, _ = kit_trace_targets(kit)
    measured = {}
    for (tw, cyc), (test_id, _, _) in targets.items():
        df, _ = read_trace(kit, test_id)
        measured[f"{tw}_{cyc}"] = df.reset_index(drop=True)
    with xr.open_dataset(smk.input.engine, engine="netcdf4") as ds:
        engine_attrs = dict(ds.attrs)
    with xr.open_dataset(smk.input.converter, engine="netcdf4") as ds:
        tc_attrs = dict(ds.attrs)
    with open(smk.input.vehicle_json, encoding="utf-8") as f:
        vehicle_json = json.load(f)
    with open(smk.input.kit_check, encoding="utf-8") as f:
        kit_check = json.load(f)
    sim = kit.config.simulation
    sim_params = {}
    if hasattr(sim, "sources"):
        dumped = sim.model_dump()

        def value(path):
            v = dumped
            for part in path.split("."):
                v = v[part]
            return v

        sim_params = {k: {"value": value(k), "source": s} for k, s in sim.sources().items()}
    inputs = ReportInputs(
        results_csv=Path(smk.input.results), audit_csv=Path(smk.input.audit),
        performance_csv=Path(smk.input.performance), traces=traces,
        figures={n: Path(p) for n, p in zip(smk.params.figure_names, smk.input.figures)},
        provenance_records=[Path(p) for p in smk.input.provenance],
        kit_provenance_yaml=Path(smk.input.kit_provenance[0]) if smk.input.kit_provenance else None,
        measured_csv=Path(smk.input.measured), reference_csv=Path(smk.input.reference_models),
        uncertainty_csv=Path(smk.input.uncertainty[0]) if smk.input.uncertainty else None,
        weight_sensitivity_csv=Path(smk.input.weight_sensitivity),
        validation_csv=Path(smk.input.validation[0]) if smk.input.validation else None,
        simulation_json=Path(smk.input.setup),
    )
    vehicle = ReportVehicle(
        name=kit.vehicle, kit_name=kit.config.name, kit_description=kit.config.description,
        measured_traces=measured, engine_attrs=engine_attrs, tc_attrs=tc_attrs, vehicle_json=vehicle_json,
        kit_check=kit_check, sim_parameters=sim_params,
        test_weight_lb={name: float(tw.etw_lb.value) for name, tw in kit.config.test_weights.items()},
    )
    html = build_report(inputs, vehicle, ReportConfig(**smk.params.report), workers=smk.threads)
    write_text(smk.output.html, html)
