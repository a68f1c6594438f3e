"""How often does the kit validation refuse a sound kit for its test-cell noise alone?

The plausibility bounds (``pipeline.kit.plausibility``, ``docs/plausibility.md``) must catch a kit in the
wrong units or with a broken physics, and must not refuse a sound kit because a lab's noise put one
point outside a band. The synthetic car synth8 (``kitgen/SYNTHETIC.md``) is sound by construction;
generated again with other noise seeds (``kitgen.synthetic.generate`` with ``seed``: the same car, other
test-cell noise), each kit should validate. This prints, per kit (synth8 and its gearbox variants) and
seed, every bound that refused it, and the share of seeds refused.

    python bench/noise_refusals.py --seeds 200                # seeds 1..200, synth8 and its variants
    python bench/noise_refusals.py --seeds 50 --variant 10-speed
    make noise-refusals
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kitgen import synthetic as syn  # noqa: E402
from pipeline.errors import KitError  # noqa: E402
from pipeline.kit.schema import load_kit  # noqa: E402
from pipeline.kit.readers import validate  # noqa: E402

BOUND = re.compile(r"\(bound ([a-z_.]+):")


def refusals(seed: int, variant: str | None, work: Path) -> list[str]:
    """The bounds (or other contract problems) that refuse synth8 (or ``variant``) generated with ``seed``."""
    root = work / f"{variant or 'synth8'}_{seed}"
    syn.generate(root, {**syn.variant(variant), "seed": seed}, variant=variant)
    try:
        problems = [p for e in validate(load_kit(syn.VEHICLE, root)) for p in (e, *e.others)]
    except KitError as e:
        problems = [e]
    out = []
    for p in problems:
        m = BOUND.search(p.expected)
        out.append(m.group(1) if m else f"{Path(p.file).name}: {p.expected[:80]}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=100, help="seeds 1..N (default 100)")
    ap.add_argument("--variant", action="append", choices=["synth8", *syn.VARIANTS],
                    help="kit(s) to generate (default: synth8 and every variant)")
    args = ap.parse_args(argv)
    kits = args.variant or ["synth8", *syn.VARIANTS]
    refused_any = 0
    with tempfile.TemporaryDirectory(prefix="noise_refusals_") as tmp:
        for kit in kits:
            variant = None if kit == "synth8" else kit
            n_refused = 0
            for seed in range(1, args.seeds + 1):
                found = refusals(seed, variant, Path(tmp))
                if found:
                    n_refused += 1
                    print(f"{kit} seed {seed}: refused by {', '.join(sorted(set(found)))}", flush=True)
            refused_any += n_refused
            print(f"{kit}: {n_refused} of {args.seeds} noise seeds refused ({100 * n_refused / args.seeds:.1f} %)",
                  flush=True)
    return 1 if refused_any else 0


if __name__ == "__main__":
    sys.exit(main())
