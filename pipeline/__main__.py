"""Command line.

``python -m pipeline check <vehicle>`` validates a kit, building nothing;
``python -m pipeline new <vehicle>`` scaffolds an empty kit.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.errors import KitError


def check(vehicle: str, root: Path) -> int:
    """Validate every file of a kit; print each problem; return the exit code."""
    from pipeline.kit import KIT_FILES, OPTIONAL_FILES, load_kit
    from pipeline.readers import validate

    try:
        kit = load_kit(vehicle, root)
    except KitError as e:
        for problem in [e, *e.others]:
            print(f"FAIL {problem}")
        print(f"{vehicle}: vehicle.yaml has {1 + len(e.others)} problem(s); fix them first")
        return 1
    problems = validate(kit)
    for kind in KIT_FILES:
        if kind == "vehicle":
            continue
        path = kit.path(kind)
        mark = "ok  " if path.is_file() and not any(p.file == str(path) for p in problems) else "    "
        if not path.is_file():
            mark = "--  " if kind in OPTIONAL_FILES else "MISS"
        print(f"{mark} {path.as_posix()}")
    for p in problems:
        print(f"FAIL {p}")
    if problems:
        print(f"{vehicle}: {len(problems)} problem(s)")
        return 1
    print(f"{vehicle}: kit is valid ({kit.config.name})")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipeline", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("check", help="validate a kit without building anything")
    p.add_argument("vehicle")
    p.add_argument("--root", type=Path, default=Path("."), help="project folder holding raw/ (default: .)")
    p = sub.add_parser("new", help="scaffold an empty kit: every file's header and a commented vehicle.yaml")
    p.add_argument("vehicle")
    p.add_argument("--gears", type=int, default=6, help="number of forward gears (default 6)")
    p.add_argument("--root", type=Path, default=Path("."), help="project folder holding raw/ (default: .)")
    args = parser.parse_args(argv)
    if args.command == "check":
        return check(args.vehicle, args.root)
    if args.command == "new":
        from pipeline.scaffold import scaffold

        try:
            written = scaffold(args.vehicle, args.root, args.gears)
        except FileExistsError as e:
            print(f"FAIL {e}")
            return 1
        for path in written:
            print(f"wrote {path.as_posix()}")
        print(f"next: fill them in, then python -m pipeline check {args.vehicle}")
        return 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
