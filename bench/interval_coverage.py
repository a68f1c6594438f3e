"""Coverage of the uncertainty intervals on the synthetic kit, whose truth is known.

For each generator noise seed, the synthetic kit synth8 is generated afresh
(``kitgen.synthetic.generate`` with that seed: the same car, other test-cell
noise), its nominal derived set is made (``pipeline.uncertainty.derive_nominal``),
``replicates`` joint replicates are drawn, rederived and simulated, and the 95 %
percentile interval of each phase's mpg is compared with the mpg simulated on
the truth inputs (``kitgen.truth.write_truth``). A 95 % interval should cover
the truth in about 95 % of (seed, phase) pairs; the table says, per pair,
whether it does, the nominal's error against the truth and the interval's half
width, so an under-coverage can be traced to a bias the resampling does not see.

    python bench/interval_coverage.py --seeds 1 2 3 4 5 6 7 8 --replicates 100 --out reports/coverage.csv
    make coverage

References
----------
Efron, B. and Tibshirani, R. J. (1993), An Introduction to the Bootstrap, ch. 13
(percentile intervals) and ch. 12 (coverage of bootstrap intervals).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kitgen import synthetic as syn  # noqa: E402
from kitgen import truth  # noqa: E402
from pipeline import uncertainty as unc  # noqa: E402
from pipeline.kit import load_kit  # noqa: E402
from pipeline.workflow_config import DEFAULTS  # noqa: E402
from simulate import inputs, results  # noqa: E402

KEY = ["test_weight", "cycle", "phase"]


def simulate_set(derived_dir: Path, cycle_paths: dict) -> pd.DataFrame:
    """Per-phase mpg of one derived set on the schedules (synth8 has no measured traces)."""
    setup, params, derived = inputs.load_vehicle(derived_dir)
    vr = results.simulate_vehicle(derived, setup, params, cycle_paths, None, trace_every=10**9)
    return vr.results[KEY + ["mpg"]]


def one_seed(noise_seed: int, replicates: int, cycles_mirror: Path, work: Path, resample_seed: int) -> pd.DataFrame:
    """Interval, nominal and truth per phase for one generator seed."""
    p = {**syn.P, "seed": int(noise_seed)}
    root = work / f"seed{noise_seed}"
    syn.generate(root, p)
    kit = load_kit(syn.VEHICLE, root=root)
    ctx = unc.derivation_context(DEFAULTS, kit)
    cycles = sorted({c for tw in kit.config.test_weights.values() for c in tw.cycles.value})
    cycle_paths = {c: cycles_mirror / f"{c}.csv" for c in cycles}
    nominal_dir = unc.derive_nominal(kit, root / "derived", ctx)
    truth_dir = root / "truth"
    truth.write_truth(truth_dir, p)
    shutil.copyfile(nominal_dir / "simulation.json", truth_dir / "simulation.json")
    nominal = simulate_set(nominal_dir, cycle_paths).rename(columns={"mpg": "mpg_nominal"})
    true = simulate_set(truth_dir, cycle_paths).rename(columns={"mpg": "mpg_truth"})
    names = unc.present_inputs(kit)
    reps = []
    for r in range(replicates):
        frames = unc.resample_frames(kit, names, resample_seed, r, ctx)
        d = unc.derive_set(kit, frames, nominal_dir, root / "rep", ctx)
        reps.append(simulate_set(d, cycle_paths).assign(replicate=r))
    rep = pd.concat(reps, ignore_index=True)
    g = rep.groupby(KEY)["mpg"]
    iv = pd.DataFrame({"mpg_lo95": g.quantile(0.025), "mpg_hi95": g.quantile(0.975),
                       "mpg_replicate_mean": g.mean()}).reset_index()
    print(f"seed {noise_seed}: {replicates} replicates done", file=sys.stderr, flush=True)
    out = nominal.merge(true, on=KEY).merge(iv, on=KEY)
    out["mpg_basic_lo95"], out["mpg_basic_hi95"] = unc.basic_interval(out["mpg_nominal"], out["mpg_lo95"],
                                                                      out["mpg_hi95"])
    out.insert(0, "noise_seed", int(noise_seed))
    return out


def coverage_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Add ``covered`` (truth inside the interval), the nominal's error and the half width, both [%]."""
    out = rows.copy()
    out["covered"] = (out["mpg_truth"] >= out["mpg_lo95"]) & (out["mpg_truth"] <= out["mpg_hi95"])
    out["covered_basic"] = (out["mpg_truth"] >= out["mpg_basic_lo95"]) & (out["mpg_truth"] <= out["mpg_basic_hi95"])
    out["nominal_error_pct"] = 100 * (out["mpg_nominal"] / out["mpg_truth"] - 1)
    out["replicate_shift_pct"] = 100 * (out["mpg_replicate_mean"] / out["mpg_nominal"] - 1)
    out["half_width_pct"] = 50 * (out["mpg_hi95"] - out["mpg_lo95"]) / out["mpg_nominal"]
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)), help="generator noise seeds")
    ap.add_argument("--replicates", type=int, default=100, help="joint replicates per seed")
    ap.add_argument("--resample-seed", type=int, default=DEFAULTS.uncertainty.seed)
    ap.add_argument("--cycles-mirror", type=Path, default=ROOT.parent.parent / "shared" / "data" / "cycles")
    ap.add_argument("--out", type=Path, default=None, help="write the per-(seed, phase) table here (CSV)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    parts = []
    with tempfile.TemporaryDirectory(prefix="coverage-") as tmp:
        for s in args.seeds:
            parts.append(one_seed(s, args.replicates, args.cycles_mirror, Path(tmp), args.resample_seed))
            if args.out is not None:  # each seed kept as it finishes: a long study can be read part-way
                args.out.parent.mkdir(parents=True, exist_ok=True)
                coverage_table(pd.concat(parts, ignore_index=True)).to_csv(args.out, index=False,
                                                                           float_format="%.6g")
    table = coverage_table(pd.concat(parts, ignore_index=True))
    n, k = len(table), int(table["covered"].sum())
    kb = int(table["covered_basic"].sum())
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    print(f"\nseeds {args.seeds}, {args.replicates} replicates each, {n} (seed, phase) pairs: "
          f"the 95 % percentile interval covers the truth's mpg in {k} ({100 * k / n:.1f} %), "
          f"the basic interval in {kb} ({100 * kb / n:.1f} %); "
          f"median |nominal error| {table['nominal_error_pct'].abs().median():.3f} %, "
          f"median half width {table['half_width_pct'].median():.3f} % ({time.perf_counter() - t0:.0f} s)")
    by_phase = table.groupby(["cycle", "phase"]).agg(covered=("covered", "mean"),
                                                     covered_basic=("covered_basic", "mean"),
                                                     error_pct=("nominal_error_pct", "mean"),
                                                     shift_pct=("replicate_shift_pct", "mean"),
                                                     half_width_pct=("half_width_pct", "mean"))
    print(by_phase.to_string(float_format=lambda x: f"{x:.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
