# Uncertainty (docs/uncertainty.md): every resampled kit file's scatter -> replicate derived sets ->
# the simulator -> reports/<vehicle>/uncertainty.csv. One joint set (every input resampled) gives the
# interval; one set per input (only it resampled) gives its share of the variance. Each set runs in
# batches of replicates, one Snakemake job each, so the work scales out like a study's batches.
# Settings: the validated config["uncertainty"] block (pipeline/workflow/config.py).

from pipeline.uncertainty.sets import INPUT_NAMES, JOINT, present_inputs  # noqa: E402  (light: read at parse time)

UNCERTAINTY = WORKFLOW_CONFIG.uncertainty
UNCERTAINTY_CODE = ["pipeline/uncertainty/resampling.py", "pipeline/uncertainty/sets.py", "pipeline/derive/chain.py", *ENGINE_MAP_CODE, "pipeline/derive/inertia.py",
                    "pipeline/derive/transmission.py", "pipeline/derive/torque_converter.py", "pipeline/derive/line_pressure.py",
                    "pipeline/derive/road_load.py", "pipeline/derive/fuel_meter.py", "pipeline/derive/accessories.py",
                    "workflow/scripts/uncertainty_batch.py"]


def _uncertainty_n(set_name):
    return UNCERTAINTY.replicates if set_name == JOINT else UNCERTAINTY.replicates_per_input


def uncertainty_batches(wildcards):
    """Every batch file of every set of the vehicle."""
    kit = validated_kit(wildcards.vehicle)
    out = []
    for s in [JOINT, *present_inputs(kit)]:
        n = -(-_uncertainty_n(s) // UNCERTAINTY.batch_size)
        out += [f"derived/{wildcards.vehicle}/uncertainty/{s}/{b:04d}.csv" for b in range(n)]
    return out


def _uncertainty_kit_files(wildcards):
    kit = validated_kit(wildcards.vehicle)
    kinds = ["engine_map", "wot_dyno", "engine_spindown", "trans_efficiency", "trans_spin_loss", "torque_converter",
             "line_pressure", "coastdown_drive", "fuel_meter", "accessory_load", "vehicle"]
    return [str(kit.path(k)) for k in kinds if kit.has(k)]


rule uncertainty_batch:
    input:
        kit_check=KIT_CHECK,
        kit=_uncertainty_kit_files,
        setup="derived/{vehicle}/simulation.json",
        targets="derived/{vehicle}/targets.csv",
        engine="derived/{vehicle}/engine.nc",
        transmission="derived/{vehicle}/transmission.nc",
        converter="derived/{vehicle}/torque_converter.nc",
        vehicle_json="derived/{vehicle}/vehicle.json",
        parts=vehicle_json_parts,
        cycles=lambda w: [cycle_csv(w.vehicle, c) for c in kit_cycles(w.vehicle)],
        code=code(*UNCERTAINTY_CODE, *SIMULATE_CODE),
    output:
        csv="derived/{vehicle}/uncertainty/{set}/{batch}.csv",
        prov="derived/{vehicle}/uncertainty/{set}/{batch}.csv.prov.json",
    wildcard_constraints:
        set="|".join([JOINT, *INPUT_NAMES]),
        batch="[0-9]{4}",
    params:
        seed=UNCERTAINTY.seed,
        batch_size=UNCERTAINTY.batch_size,
        n_replicates=lambda w: _uncertainty_n(w.set),
        cycles=lambda w: kit_cycles(w.vehicle),
        engine=WORKFLOW_CONFIG.engine.model_dump(),
        driveline=WORKFLOW_CONFIG.driveline.model_dump(),
        parts=lambda w: [Path(p).stem for p in vehicle_json_parts(w)],
    resources:
        runtime=30,
    log:
        "logs/{vehicle}/uncertainty/{set}_{batch}.log",
    script:
        "../scripts/uncertainty_batch.py"


rule uncertainty_summary:
    input:
        batches=uncertainty_batches,
        results="reports/{vehicle}/results.csv",
        # the prediction interval adds the derivation's own error (the V&V 20 step's method bootstrap, its
        # batched jobs; config validation.u_method) and ranks the step's error beside the inputs
        method=lambda w: [f"derived/{w.vehicle}/validation/method.csv"] if VALIDATION.u_method else [],
        numerics="derived/{vehicle}/validation/numerics.csv",
        code=code("pipeline/uncertainty/resampling.py", "pipeline/uncertainty/sets.py", "pipeline/uncertainty/validation.py",
                  "workflow/scripts/uncertainty_summary.py"),
    output:
        csv="reports/{vehicle}/uncertainty.csv",
        prov="reports/{vehicle}/uncertainty.csv.prov.json",
    params:
        inputs=lambda w: present_inputs(validated_kit(w.vehicle)),
        seed=UNCERTAINTY.seed,
        k=lambda w: VALIDATION.k,
    log:
        "logs/{vehicle}/uncertainty_summary.log",
    script:
        "../scripts/uncertainty_summary.py"
