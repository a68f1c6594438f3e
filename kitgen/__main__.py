"""Command line: ``python -m kitgen malibu [--out ROOT]``.

Writes the reconstructed part of a kit under ``ROOT`` (default: the
repository root), i.e. ``ROOT/raw/fev/<vehicle>/*.csv`` and
``ROOT/raw/epa/<vehicle>/*`` except the hand-written measured files.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

GENERATORS = ("malibu",)
REPO_ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m kitgen", description=__doc__.splitlines()[0])
    parser.add_argument("kit", choices=GENERATORS, help="which kit to generate")
    parser.add_argument("--out", type=Path, default=REPO_ROOT,
                        help="root folder to write raw/... under (default: the repository root)")
    args = parser.parse_args(argv)
    if args.kit == "malibu":
        from kitgen import malibu

        written = malibu.generate(args.out)
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
