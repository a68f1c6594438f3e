"""Validate a whole kit; write the check record only when it passes."""

import logging

from pipeline.errors import KitError
from pipeline.kit import plausibility
from pipeline.kit.schema import KIT_FILES, load_kit
from pipeline.provenance import noted_columns, sha256_file, write_json, write_provenance
from pipeline.kit.readers import validate


def main(smk):
    kit = load_kit(smk.wildcards.vehicle)
    problems = validate(kit)
    log = logging.getLogger("kit_check")
    for p in problems:
        log.error("%s", p)
    if problems:
        raise KitError(kit.yaml_path.parent, f"a kit that passes its contract ({len(problems)} problem(s) above)")
    files = {}
    for kind in KIT_FILES:
        if kit.has(kind):
            paths = [p for p in kit.paths(kind) if p.is_file()]
            for i, path in enumerate(paths):
                # a mapped column's lab name and unit, extra columns, and how a lab's file was read (format,
                # dialect, sheet or channels, value maps, steady windows) stay in the audit trail
                key = kind if len(paths) == 1 else f"{kind} ({i + 1}/{len(paths)})"
                files[key] = {"path": path.as_posix(), "sha256": sha256_file(path), **(
                    {"columns": noted_columns(path)} if noted_columns(path) else {})}
    record = {"vehicle": kit.vehicle, "name": kit.config.name, "valid": True, "files": files}
    accepted = plausibility.audit_kit(kit)  # bounds vehicle.yaml accepts on purpose, with their reasons
    if accepted:
        record["plausibility_accepted"] = accepted
    write_json(smk.output.check, record)
    write_provenance(smk.output.check, rule="kit_check", function="pipeline.kit.readers.validate",
                     inputs={"kit": list(smk.input.kit)})
