"""Command line.

``python -m pipeline check <vehicle>`` validates a kit, building nothing;
``python -m pipeline new <vehicle>`` scaffolds a kit of example rows that passes ``check``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.errors import KitError


def check(vehicle: str, root: Path) -> int:
    """Validate every file of a kit; print each file's status and each problem; return the exit code.

    Each file is listed as ``ok``, ``FAIL`` (a problem below names it), ``MISS``
    (required and absent) or ``--`` (optional and absent).
    """
    from pipeline.kit.schema import KIT_FILES, OPTIONAL_FILES, load_kit
    from pipeline.kit.readers import validate

    try:
        kit = load_kit(vehicle, root)
    except KitError as e:
        for problem in [e, *e.others]:
            print(f"FAIL {problem}")
        print(f"{vehicle}: vehicle.yaml has {1 + len(e.others)} problem(s); fix them first")
        return 1
    problems = validate(kit)
    failed = {p.file for p in problems}
    listed = [(p, kind in OPTIONAL_FILES) for kind in KIT_FILES if kind != "vehicle"
              for p in kit.paths(kind, must_match=False)]
    listed += [(kit.cycle_file(c), False) for c in kit.config.cycles if kit.cycle_file(c) is not None]
    listed += [(p, True) for p in kit.trace_files().values()]
    listed += [(kit.provenance_path, True)]
    for path, optional in listed:
        if any(f == str(path) or f.startswith(f"{path} (sheet") or f.startswith(f"{path}, ") for f in failed):
            mark = "FAIL"
        elif path.is_file():
            mark = "ok  "
        else:
            mark = "--  " if optional else "MISS"
        print(f"{mark} {path.as_posix()}")
    for p in problems:
        print(f"FAIL {p}")
    if problems:
        print(f"{vehicle}: {len(problems)} problem(s)")
        return 1
    print(f"{vehicle}: kit is valid ({kit.config.name})")
    examples = kit.yaml_path.read_text(encoding="utf-8").count("example: written by python -m pipeline new")
    if examples:
        print(f"note: {examples} value(s) of vehicle.yaml still carry the example source of `python -m pipeline new`; "
              "replace them (and the example rows of every file) with the kit's own")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("check", help="validate a kit without building anything")
    p.add_argument("vehicle")
    p.add_argument("--root", type=Path, default=Path("."), help="project folder holding raw/ (default: .)")
    p = sub.add_parser("new", help="scaffold a kit: every file with example rows and a commented vehicle.yaml")
    p.add_argument("vehicle")
    p.add_argument("--gears", type=int, default=6, help="number of forward gears (default 6)")
    p.add_argument("--root", type=Path, default=Path("."), help="project folder holding raw/ (default: .)")
    args = parser.parse_args(argv)
    if args.command == "check":
        return check(args.vehicle, args.root)
    if args.command == "new":
        from pipeline.kit.scaffold import scaffold

        try:
            written = scaffold(args.vehicle, args.root, args.gears)
        except (FileExistsError, KitError, ValueError) as e:
            print(f"FAIL {e}")
            return 1
        for path in written:
            print(f"wrote {path.as_posix()}")
        print(f"next: replace the example rows and values with the kit's own, then python -m pipeline check "
              f"{args.vehicle}")
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
