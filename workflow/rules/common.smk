# Helpers shared by every rule file.

import sys
from pathlib import Path

sys.path.insert(0, str(Path(workflow.basedir).resolve()))

from pipeline.kit.schema import STANDARD_CYCLES, invalid_vehicles, load_kit, vehicles as _kit_vehicles  # noqa: E402
from pipeline.workflow.jobs import in_process  # noqa: E402,F401  (the run: rules' body)
from snakemake.exceptions import WorkflowError  # noqa: E402

# kits whose folder names are valid kit names (pipeline.kit.schema.VEHICLE_NAME); any other folder is ignored,
# so a stray raw/epa/a(b/ cannot break the targets of the others
VEHICLES = _kit_vehicles(".")
for _bad in invalid_vehicles("."):
    print(f"warning: raw/*/{_bad}/ ignored: not a kit name (letters, digits, '_' and '-')", file=sys.stderr)

# modules every derivation relies on: an edit to any of them reruns the rules
CORE_CODE = ["pipeline/kit/schema.py", "pipeline/kit/readers.py", "pipeline/kit/labtext.py", "pipeline/kit/labfiles.py",
             "pipeline/kit/steady_state.py", "pipeline/units.py", "pipeline/provenance.py",
             "pipeline/errors.py", "pipeline/kit/plausibility.py", "simulate/errors.py", "simulate/files.py"]
# the engine map's modules (pipeline/derive/engine_map/, one per concern): what the engine_map rule runs
ENGINE_MAP_CODE = [f"pipeline/derive/engine_map/{m}.py" for m in ("build", "checks", "coverage", "curves", "fuels",
                                                                   "gridding", "surfaces")]


wildcard_constraints:
    vehicle="|".join(VEHICLES) if VEHICLES else "no-kit-found",  # names checked by VEHICLE_NAME: regex-safe
    cycle="[a-z0-9_]+",
    test_weight="[A-Za-z0-9_]+",


# Every kit is validated when the DAG is built, before any job runs: an invalid kit stops the
# workflow with every problem listed and nothing written. (A kit_check job that every rule depends
# on would rerun everything after any raw-file edit; this way a change to one raw file reruns only
# the rules that read it.) The kit_check rule still writes the record of the kit's file hashes.
# A kit that passed is remembered in .snakemake/kit_check/<vehicle>.json, keyed by the hashes of its
# files and of the validators' code (pipeline/kit/check_cache.py): a no-op run reads no kit file.
KIT_CHECK_FILE = "derived/{vehicle}/kit_check.json"
_VALID_KITS = {}


def validated_kit(vehicle):
    """The loaded kit, once it passes the whole contract (cached for this invocation and across them)."""
    if vehicle not in _VALID_KITS:
        from pipeline.errors import KitError
        from pipeline.kit.check_cache import validate_remembered

        try:
            kit = load_kit(vehicle)
        except KitError as e:
            raise WorkflowError(f"kit '{vehicle}' breaks the kit contract; nothing was run:\n"
                                + "\n".join(str(p) for p in [e, *e.others])) from None
        problems, _ = validate_remembered(kit)
        if problems:
            raise WorkflowError(f"kit '{vehicle}' breaks the kit contract ({len(problems)} problem(s)); "
                                "nothing was run:\n" + "\n".join(str(p) for p in problems))
        _VALID_KITS[vehicle] = kit
    return _VALID_KITS[vehicle]


def kit_valid(vehicle):
    """No file, but the vehicle's kit must validate first."""
    validated_kit(vehicle)
    return []


def KIT_CHECK(wildcards):
    """Input function: no file, but the kit of the rule's vehicle must validate first."""
    return kit_valid(wildcards.vehicle)


def kit_file(kind):
    """Input function: the file(s) of one kit kind of the ``vehicle`` wildcard (several when ``files:`` lists
    or globs them)."""

    def _path(wildcards):
        return [str(p) for p in validated_kit(wildcards.vehicle).paths(kind)]

    return _path


def kit_files_present(wildcards):
    """Every file of the kit that exists (optional ones only when present)."""
    from pipeline.kit.schema import KIT_FILES

    kit = validated_kit(wildcards.vehicle)
    paths = [p for kind in KIT_FILES for p in kit.paths(kind, must_match=False)]
    paths += [kit.cycle_file(c) for c in kit.config.cycles if kit.cycle_file(c) is not None]
    paths += list(kit.trace_files().values())
    paths.append(kit.provenance_path)
    return [str(p) for p in paths if p.is_file()]


def kit_simulation(*names):
    """A ``params:`` function: the named values of the kit's ``simulation:`` block (validated, defaults filled).

    The block is the one home of these knobs (``simulate.params.SimulationParameters``); a rule that
    reads them from the kit lists them here, so changing one (or its default) reruns the rule.
    """
    def values(wildcards):
        sim = load_kit(wildcards.vehicle).config.simulation
        return {name: getattr(sim, name) for name in names}

    return values


def code(*paths):
    """Source files a rule runs, as an input, so editing them reruns the rule."""
    return list(paths) + CORE_CODE


def cycle_csv(vehicle, cycle):
    """The checked schedule a simulation of ``cycle`` reads (called at parse time: loads, does not validate)."""
    kit = load_kit(vehicle)
    if kit.cycle_file(cycle) is None and cycle in STANDARD_CYCLES:
        return f"derived/cycles/{cycle}.csv"
    return f"derived/{vehicle}/cycles/{cycle}.csv"


def kit_cycles(vehicle):
    """All cycles any test weight of the kit runs (called at parse time: loads, does not validate)."""
    kit = load_kit(vehicle)
    return sorted({c for tw in kit.config.test_weights.values() for c in tw.cycles.value})
