# Validation in the sense of ASME V&V 20 (docs/validation.md): per phase the comparison error E = S - D
# against u_val, the root sum of squares of the step's numerical error (validation_numerics), the raw
# data's scatter (reports/<v>/uncertainty.csv), the derivation's own error (a parametric bootstrap of the
# method: validation_method_truth, validation_method_batch, validation_method) and the test's
# repeatability -> reports/<vehicle>/validation.csv. Settings: config["validation"]
# (pipeline/workflow/config.py). The method's replicates run in batches, one job each, like the
# uncertainty step's, so --profile profiles/slurm spreads them.

from pipeline.uncertainty.sets import METHOD_NAMES, present_derivations  # noqa: E402  (light: read at parse time)

VALIDATION = WORKFLOW_CONFIG.validation
VALIDATION_CODE = ["pipeline/uncertainty/validation.py", "pipeline/uncertainty/resampling.py", "pipeline/uncertainty/sets.py", "pipeline/derive/chain.py",
                   *ENGINE_MAP_CODE, "pipeline/derive/transmission.py", "pipeline/derive/torque_converter.py",
                   "pipeline/derive/line_pressure.py", "pipeline/derive/road_load.py"]


def _derived_set(v):
    return {"setup": f"derived/{v}/simulation.json", "targets": f"derived/{v}/targets.csv",
            "engine": f"derived/{v}/engine.nc", "transmission": f"derived/{v}/transmission.nc",
            "converter": f"derived/{v}/torque_converter.nc", "vehicle_json": f"derived/{v}/vehicle.json"}


def joint_batches(wildcards):
    """The uncertainty step's joint batches (every input resampled) of the vehicle."""
    n = -(-UNCERTAINTY.replicates // UNCERTAINTY.batch_size)
    return [f"derived/{wildcards.vehicle}/uncertainty/{JOINT}/{b:04d}.csv" for b in range(n)]


def _method_n(derivation):
    """Replicates of one derivation's bootstrap: the map's own count, the others' (config validation)."""
    return VALIDATION.method_replicates if derivation == "engine_map" else VALIDATION.method_replicates_other


def method_batches(wildcards):
    """Every batch of every derivation of the method's bootstrap the kit has the files for."""
    out = []
    for d in present_derivations(validated_kit(wildcards.vehicle)):
        n = -(-_method_n(d) // VALIDATION.method_batch_size)
        out += [f"derived/{wildcards.vehicle}/validation/method/{d}/{b:04d}.csv" for b in range(n)]
    return out


rule validation_numerics:
    input:
        unpack(lambda w: _derived_set(w.vehicle)),
        parts=vehicle_json_parts,
        cycles=lambda w: [cycle_csv(w.vehicle, c) for c in kit_cycles(w.vehicle)],
        code=code("pipeline/uncertainty/validation.py", "simulate/diagnostics.py", "workflow/scripts/validation_numerics.py",
                  *SIMULATE_CODE),
    output:
        csv="derived/{vehicle}/validation/numerics.csv",
        prov="derived/{vehicle}/validation/numerics.csv.prov.json",
    params:
        fine_factor=VALIDATION.fine_factor,
        cycles=lambda w: kit_cycles(w.vehicle),
    resources:
        runtime=10,
    log:
        "logs/{vehicle}/validation_numerics.log",
    script:
        "../scripts/validation_numerics.py"


rule validation_method_truth:
    input:
        unpack(lambda w: _derived_set(w.vehicle)),
        kit_check=KIT_CHECK,
        kit=_uncertainty_kit_files,
        parts=vehicle_json_parts,
        cycles=lambda w: [cycle_csv(w.vehicle, c) for c in kit_cycles(w.vehicle)],
        code=code(*VALIDATION_CODE, "workflow/scripts/validation_method_truth.py", *SIMULATE_CODE),
    output:
        csv="derived/{vehicle}/validation/method_truth.csv",
        prov="derived/{vehicle}/validation/method_truth.csv.prov.json",
        engine="derived/{vehicle}/validation/truth/engine.nc",
    params:
        cycles=lambda w: kit_cycles(w.vehicle),
        derivations=lambda w: present_derivations(validated_kit(w.vehicle)),
        engine=WORKFLOW_CONFIG.engine.model_dump(),
        driveline=WORKFLOW_CONFIG.driveline.model_dump(),
        parts=lambda w: [Path(p).stem for p in vehicle_json_parts(w)],
    resources:
        runtime=10,
    log:
        "logs/{vehicle}/validation_method_truth.log",
    script:
        "../scripts/validation_method_truth.py"


rule validation_method_batch:
    input:
        unpack(lambda w: _derived_set(w.vehicle)),
        kit_check=KIT_CHECK,
        kit=_uncertainty_kit_files,
        parts=vehicle_json_parts,
        cycles=lambda w: [cycle_csv(w.vehicle, c) for c in kit_cycles(w.vehicle)],
        code=code(*VALIDATION_CODE, "workflow/scripts/validation_method_batch.py", *SIMULATE_CODE),
    output:
        csv="derived/{vehicle}/validation/method/{derivation}/{batch}.csv",
        prov="derived/{vehicle}/validation/method/{derivation}/{batch}.csv.prov.json",
    wildcard_constraints:
        derivation="|".join(METHOD_NAMES),
        batch="[0-9]{4}",
    params:
        seed=VALIDATION.seed,
        batch_size=VALIDATION.method_batch_size,
        n_replicates=lambda w: _method_n(w.derivation),
        cycles=lambda w: kit_cycles(w.vehicle),
        engine=WORKFLOW_CONFIG.engine.model_dump(),
        driveline=WORKFLOW_CONFIG.driveline.model_dump(),
        parts=lambda w: [Path(p).stem for p in vehicle_json_parts(w)],
    resources:
        runtime=30,
    log:
        "logs/{vehicle}/validation_method/{derivation}_{batch}.log",
    script:
        "../scripts/validation_method_batch.py"


rule validation_method:
    input:
        batches=method_batches,
        truth="derived/{vehicle}/validation/method_truth.csv",
        code=code("pipeline/uncertainty/validation.py", "workflow/scripts/validation_method.py"),
    output:
        csv="derived/{vehicle}/validation/method.csv",
        prov="derived/{vehicle}/validation/method.csv.prov.json",
    params:
        n_replicates=lambda w: {d: _method_n(d) for d in present_derivations(validated_kit(w.vehicle))},
    log:
        "logs/{vehicle}/validation_method.log",
    script:
        "../scripts/validation_method.py"


rule validation:
    input:
        results="reports/{vehicle}/results.csv",
        measured="derived/{vehicle}/test_results.csv",
        numerics="derived/{vehicle}/validation/numerics.csv",
        # u_input and u_method only when declared (config validation.u_input / u_method): they cost minutes.
        # u_input is the spread of the uncertainty step's joint replicates (its batches: the one-at-a-time
        # sets, which only rank the inputs, are not needed for the comparison)
        uncertainty=lambda w: joint_batches(w) if VALIDATION.u_input else [],
        method=lambda w: [f"derived/{w.vehicle}/validation/method.csv"] if VALIDATION.u_method else [],
        code=code("pipeline/uncertainty/validation.py", "workflow/scripts/validation.py"),
    output:
        csv="reports/{vehicle}/validation.csv",
        prov="reports/{vehicle}/validation.csv.prov.json",
    params:
        k=VALIDATION.k,
        repeatability_default_pct=VALIDATION.repeatability_default_pct,
        repeatability_default_source=VALIDATION.repeatability_default_source,
    log:
        "logs/{vehicle}/validation.log",
    script:
        "../scripts/validation.py"
