# The validation report: reports/<vehicle>.html, one self-contained page.

REPORT_FIGURES = ["engine_fuel_map", "engine_bsfc_map", "engine_operating_area", "engine_max_torque",
                  "engine_spindown", "trans_gear_efficiency", "trans_spin_loss", "tc_curves", "line_pressure",
                  "coastdown", "shift_table"]


def report_traces(wildcards):
    kit = load_kit(wildcards.vehicle)
    return [f"reports/{wildcards.vehicle}/traces/{tw}_{c}.nc"
            for tw, w in kit.config.test_weights.items() for c in w.cycles.value]


def report_provenance(wildcards):
    v = wildcards.vehicle
    derived = [f"derived/{v}/{n}" for n in ("kit_check.json", "engine.nc", "transmission.nc",
                                            "torque_converter.nc", "vehicle.json", "test_results.csv",
                                            "reference_models.csv")]
    parts = [p for p in vehicle_json_parts(wildcards)]
    figs = [f"derived/{v}/figures/{n}.png" for n in REPORT_FIGURES]
    cycles = [cycle_csv(v, c) for c in kit_cycles(v)]
    return [p + ".prov.json" for p in derived + parts + figs + cycles]


rule report:
    input:
        results="reports/{vehicle}/results.csv",
        audit="reports/{vehicle}/audit.csv",
        performance="reports/{vehicle}/performance.csv",
        weight_sensitivity="reports/{vehicle}/weight_sensitivity.csv",
        measured="derived/{vehicle}/test_results.csv",
        reference_models="derived/{vehicle}/reference_models.csv",
        traces=report_traces,
        figures=expand("derived/{{vehicle}}/figures/{name}.png", name=REPORT_FIGURES),
        provenance=report_provenance,
        engine="derived/{vehicle}/engine.nc",
        converter="derived/{vehicle}/torque_converter.nc",
        vehicle_json="derived/{vehicle}/vehicle.json",
        setup="derived/{vehicle}/simulation.json",  # the cycles' phases (the map's coverage per phase)
        kit_check=KIT_CHECK_FILE,
        vehicle_yaml=kit_file("vehicle"),
        kit_provenance=kit_provenance_yaml,
        measured_traces=lambda w: [str(p) for p in load_kit(w.vehicle).trace_files().values()],
        # the intervals only when declared (config uncertainty.in_report): they cost minutes, the report seconds
        uncertainty=lambda w: ([f"reports/{w.vehicle}/uncertainty.csv"] if WORKFLOW_CONFIG.uncertainty.in_report
                               else []),
        # the V&V 20 table only when declared (config validation.in_report): its replicates cost minutes
        validation=lambda w: ([f"reports/{w.vehicle}/validation.csv"] if WORKFLOW_CONFIG.validation.in_report
                              else []),
        code=code("reporting/build.py", "reporting/figures.py", "reporting/verdict.py", "reporting/runs.py", "reporting/runs_worker.py",
                  "reporting/traces.py", "reporting/static/traces.js", "reporting/static/uPlot.iife.min.js",
                  "reporting/static/uPlot.min.css", "reporting/templates/report.html.j2", "reporting/templates/traces.html.j2", "pipeline/kit/calibration.py", "pipeline/derive/targets.py",
                  "pipeline/workflow/config.py",  # ReportConfig, the block build_report takes
                  "pipeline/derive/engine_map/coverage.py",  # the share of fuel outside the measured hull
                  "simulate/columns.py",
                  "workflow/scripts/report.py"),
    output:
        html="reports/{vehicle}.html",
    # the runs' figures are drawn by worker processes (reporting.build.drawing_figures) while the rest of
    # the page is built; bytes do not depend on it
    threads: 2
    params:
        report=WORKFLOW_CONFIG.report.model_dump(),  # the validated block, as plain values
        figure_names=REPORT_FIGURES,
    log:
        "logs/{vehicle}/report.log",
    run:
        in_process("report", input, output, params, wildcards, log, rule, threads, config)
