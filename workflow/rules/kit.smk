# Kit validation: nothing downstream runs on a kit that breaks the contract.


rule kit_check:
    input:
        kit=kit_files_present,
        code=code("workflow/scripts/kit_check.py"),
    output:
        check=KIT_CHECK_FILE,
        prov=KIT_CHECK_FILE + ".prov.json",
    log:
        "logs/{vehicle}/kit_check.log",
    run:
        in_process("kit_check", input, output, params, wildcards, log, rule, threads, config)


def kit_optional(kind):
    """The kit's file of this kind as a list, empty when the kit has none."""

    def _paths(wildcards):
        kit = validated_kit(wildcards.vehicle)
        return [str(p) for p in kit.paths(kind, must_match=False) if p.is_file()]

    return _paths


def kit_provenance_yaml(wildcards):
    """The kit's provenance.yaml (file status, calibration declaration), when it has one."""
    p = validated_kit(wildcards.vehicle).provenance_path
    return [str(p)] if p.is_file() else []


rule test_results:
    input:
        check=KIT_CHECK,
        results=kit_optional("test_results"),
        declaration=kit_provenance_yaml,
        vehicle=kit_file("vehicle"),
        code=code("workflow/scripts/test_results.py", "pipeline/kit/calibration.py"),
    output:
        csv="derived/{vehicle}/test_results.csv",
        prov="derived/{vehicle}/test_results.csv.prov.json",
    log:
        "logs/{vehicle}/test_results.log",
    run:
        in_process("test_results", input, output, params, wildcards, log, rule, threads, config)


rule reference_models:
    input:
        check=KIT_CHECK,
        models=kit_optional("reference_models"),
        vehicle=kit_file("vehicle"),
        code=code("workflow/scripts/reference_models.py"),
    output:
        csv="derived/{vehicle}/reference_models.csv",
        prov="derived/{vehicle}/reference_models.csv.prov.json",
    log:
        "logs/{vehicle}/reference_models.log",
    run:
        in_process("reference_models", input, output, params, wildcards, log, rule, threads, config)


rule kit_cycle:
    input:
        check=KIT_CHECK,
        schedule=lambda w: str(validated_kit(w.vehicle).cycle_file(w.cycle)),
        code=code("workflow/scripts/kit_cycle.py"),
    output:
        csv="derived/{vehicle}/cycles/{cycle}.csv",
        prov="derived/{vehicle}/cycles/{cycle}.csv.prov.json",
    log:
        "logs/{vehicle}/kit_cycle_{cycle}.log",
    run:
        in_process("kit_cycle", input, output, params, wildcards, log, rule, threads, config)


def vehicle_json_parts(wildcards):
    from pathlib import Path as _P

    names = config.get("vehicle_json_parts",
                       ["inertia", "fuel_meter", "rolling_radius", "line_pressure", "road_load", "shift_table",
                        "accessories"])
    return [f"derived/{wildcards.vehicle}/parts/{n}.json" for n in names]


rule vehicle_json:
    input:
        parts=vehicle_json_parts,
        code=code("workflow/scripts/vehicle_json.py"),
    output:
        json="derived/{vehicle}/vehicle.json",
        prov="derived/{vehicle}/vehicle.json.prov.json",
    log:
        "logs/{vehicle}/vehicle_json.log",
    run:
        in_process("vehicle_json", input, output, params, wildcards, log, rule, threads, config)


# A kit whose vehicle.yaml does not load gets no simulate rule (its outputs depend on the kit), so a
# target of it would only say "no rule to produce". This rule stands in for those kits alone: building
# its DAG validates the kit, which stops the run with every problem named.
def _broken_kits():
    from pipeline.errors import KitError

    broken = []
    for v in VEHICLES:
        try:
            load_kit(v)
        except KitError:
            broken.append(v)
    return broken


if _broken_kits():

    rule kit_invalid:
        input:
            check=KIT_CHECK,
        output:
            results="reports/{vehicle}/results.csv",
            audit="reports/{vehicle}/audit.csv",
            performance="reports/{vehicle}/performance.csv",
        wildcard_constraints:
            vehicle="|".join(_broken_kits()),
        log:
            "logs/{vehicle}/kit_invalid.log",
        shell:
            "exit 1"
