# The bundled simulator: every test weight x cycle of a vehicle in ONE job, so numba's
# compile (or cache load) is paid once. The outputs depend on the kit (one trace per run),
# so one rule is made per vehicle at parse time; a kit that does not load gets none (its
# kit_check rule reports why).

SIMULATE_CODE = ["simulate/__init__.py", "simulate/errors.py", "simulate/params.py", "simulate/scalars.py",
                 "simulate/inputs.py", "simulate/lookup.py", "simulate/constants.py", "simulate/records.py", "simulate/driver.py", "simulate/engine.py", "simulate/converter.py", "simulate/lockup.py", "simulate/gearbox.py", "simulate/vehicle.py", "simulate/ledger.py", "simulate/core.py",
                 "simulate/shift.py", "simulate/results.py", "simulate/files.py", "simulate/audit.py", "simulate/audit_loop.py", "simulate/columns.py",
                 "simulate/compiled.py", "simulate/performance.py", "simulate/numba_startup.py",
                 "simulate/weights.py", "workflow/scripts/simulate_vehicle.py"]


# numba's machine code for the step loop depends only on these sources (simulate.compiled): the
# first job of a build compiles it, beside the derivation jobs, and the simulate and study jobs,
# which take its stamp as an input, load the cache rather than compile (docs/architecture.md)
JIT_CODE = ["simulate/core.py", "simulate/constants.py", "simulate/records.py", "simulate/driver.py", "simulate/engine.py", "simulate/converter.py", "simulate/lockup.py", "simulate/gearbox.py", "simulate/vehicle.py", "simulate/ledger.py", "simulate/audit_loop.py", "simulate/columns.py", "simulate/shift.py", "simulate/lookup.py",
            "simulate/scalars.py", "simulate/params.py", "simulate/inputs.py", "simulate/errors.py",
            "simulate/files.py", "simulate/compiled.py", "simulate/numba_startup.py"]
COMPILED = "build/simulator_compiled.json"


# the loop's callees that are real calls, in two groups (simulate.compiled.PARTS) compiled side by side
# before the loop: the compile's longest path is one group and the loop, not everything in turn
COMPILE_PARTS = ["audit", "gears"]


rule simulator_compile_part:
    input:
        code=JIT_CODE + ["pipeline/workflow/jobs.py", "pipeline/errors.py", "workflow/scripts/simulator_compile.py"],
    output:
        stamp="build/simulator_compiled_{part}.json",
    wildcard_constraints:
        part="|".join(COMPILE_PARTS),
    params:
        part=lambda w: w.part,
    priority: 100
    log:
        "logs/simulator_compile_{part}.log",
    script:
        "../scripts/simulator_compile.py"


rule simulator_compile:
    input:
        code=JIT_CODE + ["pipeline/workflow/jobs.py", "pipeline/errors.py", "workflow/scripts/simulator_compile.py"],
        parts=expand("build/simulator_compiled_{part}.json", part=COMPILE_PARTS),
    output:
        stamp=COMPILED,
    params:
        part="",
    priority: 100
    log:
        "logs/simulator_compile.log",
    script:
        "../scripts/simulator_compile.py"


# ---- the contract between pipeline and simulator: everything the simulator reads is in derived/


rule simulation_setup:
    input:
        kit_check=KIT_CHECK,
        vehicle_yaml=lambda w: str(load_kit(w.vehicle).path("vehicle")),
        code=code("pipeline/derive/simulation_setup.py", "workflow/scripts/simulation_setup.py"),
    output:
        setup="derived/{vehicle}/simulation.json",
    params:
        vehicle=lambda w: w.vehicle,
    log:
        "logs/{vehicle}/simulation_setup.log",
    run:
        in_process("simulation_setup", input, output, params, wildcards, log, rule, threads, config)


def _trace_inputs(wildcards):
    """Measured traces and the files tying their test ids to test weights and cycles."""
    kit = load_kit(wildcards.vehicle)
    traces = [str(p) for p in kit.trace_files().values()]
    if traces:
        traces += [str(kit.path(k)) for k in ("fuel_meter", "accessory_load") if kit.has(k)]
    return traces


rule targets:
    input:
        kit_check=KIT_CHECK,
        vehicle_yaml=lambda w: str(load_kit(w.vehicle).path("vehicle")),
        traces=_trace_inputs,
        code=code("pipeline/derive/targets.py", "workflow/scripts/targets.py"),
    output:
        targets="derived/{vehicle}/targets.csv",
    params:
        vehicle=lambda w: w.vehicle,
    log:
        "logs/{vehicle}/targets.log",
    run:
        in_process("targets", input, output, params, wildcards, log, rule, threads, config)


# ---- the simulator


def _simulate_runs(vehicle):
    kit = load_kit(vehicle)
    return [(tw, c) for tw, w in kit.config.test_weights.items() for c in w.cycles.value]


for _v in VEHICLES:
    try:
        _runs = _simulate_runs(_v)
    except Exception:  # an invalid kit: kit_check says why
        continue
    _cycles = sorted({c for _, c in _runs})

    rule:
        name:
            f"simulate_{_v}"
        input:
            kit_check=lambda w, v=_v: kit_valid(v),
            setup=f"derived/{_v}/simulation.json",
            targets=f"derived/{_v}/targets.csv",
            engine=f"derived/{_v}/engine.nc",
            transmission=f"derived/{_v}/transmission.nc",
            converter=f"derived/{_v}/torque_converter.nc",
            vehicle_json=f"derived/{_v}/vehicle.json",
            test_results=f"derived/{_v}/test_results.csv",
            cycles=[cycle_csv(_v, c) for c in _cycles],
            code=code(*SIMULATE_CODE),
            compiled=COMPILED,
        output:
            results=f"reports/{_v}/results.csv",
            audit=f"reports/{_v}/audit.csv",
            performance=f"reports/{_v}/performance.csv",
            weight_sensitivity=f"reports/{_v}/weight_sensitivity.csv",
            traces=[f"reports/{_v}/traces/{tw}_{c}.nc" for tw, c in _runs],
        params:
            vehicle=_v,
            cycles=_cycles,
            runs=[f"{tw}|{c}" for tw, c in _runs],
            closure_tol_pct=WORKFLOW_CONFIG.simulate.closure_tol_pct,
        log:
            f"logs/{_v}/simulate.log",
        run:
            in_process("simulate_vehicle", input, output, params, wildcards, log, rule, threads, config)
