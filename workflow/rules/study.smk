# Sweeps: studies/<study>.yaml -> batches of variants -> one table and a summary page.

import functools  # noqa: E402

from simulate.study_file import batch_size_of, n_batches, read_study  # noqa: E402  (light: read at parse time)

STUDIES = sorted(p.stem for p in Path("studies").glob("*.yaml"))
SWEEP_CODE = ["simulate/__init__.py", "simulate/sweep.py", "simulate/study_file.py", "simulate/errors.py",
              "simulate/params.py", "simulate/scalars.py", "simulate/inputs.py", "simulate/constants.py", "simulate/records.py", "simulate/driver.py", "simulate/engine.py", "simulate/converter.py", "simulate/lockup.py", "simulate/gearbox.py", "simulate/vehicle.py", "simulate/ledger.py",
              "simulate/core.py", "simulate/lookup.py", "simulate/shift.py", "simulate/results.py",
              "simulate/audit.py", "simulate/audit_loop.py", "simulate/columns.py", "simulate/numba_startup.py"]


@functools.lru_cache(maxsize=None)
def _read(name, mtime_ns):
    return read_study(f"studies/{name}.yaml")


def _study(name):
    # the input functions ask once per job: a 10,000-variant table read 300 times cost seconds
    return _read(name, Path(f"studies/{name}.yaml").stat().st_mtime_ns)


def _cores():
    """The cores the default batching divides a study among; None on a cluster executor.

    A cluster's jobs each re-read this file (the job step, remote mode) with other `--cores` and
    `--jobs` than the submitting process, so there the batching must not depend on either; a dry
    run with `--jobs` (the SLURM profile's) shows the cluster's batches."""
    if workflow.non_local_exec or workflow.remote_exec or (workflow.dryrun and workflow.nodes is not None):
        return None
    return workflow.cores


def study_batch_size(name):
    """Variants per batch: the study's `batch_size`, or simulate.study_file.default_batch_size's."""
    settings, table = _study(name)
    return batch_size_of(settings, len(table), _cores())


def study_batches(wildcards):
    _, table = _study(wildcards.study)
    n = n_batches(len(table), study_batch_size(wildcards.study))
    return [f"reports/studies/{wildcards.study}/batches/{i:04d}.csv" for i in range(n)]


def study_inputs(wildcards):
    settings, _ = _study(wildcards.study)
    v = settings["vehicle"]
    kit = validated_kit(v)
    cycles = settings["cycles"] or kit_cycles(v)
    return {
        "setup": f"derived/{v}/simulation.json",
        "engine": f"derived/{v}/engine.nc",
        "transmission": f"derived/{v}/transmission.nc",
        "converter": f"derived/{v}/torque_converter.nc",
        "vehicle_json": f"derived/{v}/vehicle.json",
        "cycles": [cycle_csv(v, c) for c in cycles],
    }


wildcard_constraints:
    study="|".join(STUDIES) if STUDIES else "no-study-found",
    batch="[0-9]{4}",


rule study_batch:
    input:
        unpack(study_inputs),
        study="studies/{study}.yaml",
        code=code(*SWEEP_CODE, "workflow/scripts/study_batch.py"),
        compiled=COMPILED,
    output:
        csv="reports/studies/{study}/batches/{batch}.csv",
    params:
        batch=lambda w: int(w.batch),
        # a params change reruns the batch: the same file name holds other variants at another size
        batch_size=lambda w: study_batch_size(w.study),
    resources:
        runtime=30,
    log:
        "logs/studies/{study}/batch_{batch}.log",
    script:
        "../scripts/study_batch.py"


rule study_traces:
    # the base car and each cycle's lowest- and highest-mpg variant, traced for the page's comparison
    input:
        unpack(study_inputs),
        batches=study_batches,
        study="studies/{study}.yaml",
        code=code(*SWEEP_CODE, "workflow/scripts/study_traces.py"),
        compiled=COMPILED,
    output:
        traces=directory("reports/studies/{study}/traces"),
    log:
        "logs/studies/{study}/traces.log",
    script:
        "../scripts/study_traces.py"


rule study_summary:
    input:
        batches=study_batches,
        study="studies/{study}.yaml",
        traces="reports/studies/{study}/traces",
        code=code("simulate/study_file.py", "reporting/study.py", "reporting/templates/study.html.j2",
                  "reporting/traces.py", "reporting/static/traces.js", "reporting/static/uPlot.iife.min.js",
                  "reporting/static/uPlot.min.css", "reporting/templates/traces.html.j2", "workflow/scripts/study_summary.py"),
    params:
        batch_size=lambda w: study_batch_size(w.study),
    output:
        csv="reports/studies/{study}/results.csv",
        prov="reports/studies/{study}/results.csv.prov.json",
        html="reports/studies/{study}/summary.html",
    log:
        "logs/studies/{study}/summary.log",
    script:
        "../scripts/study_summary.py"
