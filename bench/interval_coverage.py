"""Coverage of the uncertainty intervals on the synthetic kit, whose truth is known.

For each generator noise seed, the synthetic kit synth8 is generated afresh
(``kitgen.synthetic.generate`` with that seed: the same car, other test-cell
noise), its nominal derived set is made (``pipeline.uncertainty.resampling.derive_nominal``),
``replicates`` joint replicates are drawn, rederived and simulated, and the 95 %
percentile interval of each phase's mpg (the input alone) and the prediction
interval of ``reports/<v>/uncertainty.csv`` (input and method, with
``--method-replicates``: ``pipeline.uncertainty.validation.with_prediction_interval``, the
function the workflow's summary calls) are compared with the mpg simulated on
the truth inputs (``kitgen.truth.write_truth``). A 95 % interval should cover
the truth in about 95 % of (seed, phase) pairs; the table says, per pair,
whether it does, the nominal's error against the truth and the interval's half
width, so an under-coverage can be traced to a bias the resampling does not see.

    python bench/interval_coverage.py --seeds 1 2 3 4 5 6 7 8 --replicates 100 --out reports/coverage.csv
    make coverage            (the seeds split over COVERAGE_JOBS processes, then summarised with --tables)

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

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kitgen import synthetic as syn  # noqa: E402
from kitgen import truth  # noqa: E402
from pipeline.uncertainty import resampling as unc  # noqa: E402
from pipeline.uncertainty import validation as val  # noqa: E402
from pipeline.uncertainty.sets import present_derivations  # noqa: E402
from pipeline.kit.schema import load_kit  # noqa: E402
from pipeline.workflow.config import DEFAULTS  # noqa: E402
from simulate import results  # noqa: E402

KEY = ["test_weight", "cycle", "phase"]


def simulate_set(derived_dir: Path, cycle_paths: dict) -> pd.DataFrame:
    """Per-phase mpg of one derived set on the schedules (synth8 has no measured traces)."""
    return results.phase_mpg(derived_dir, cycle_paths)


def method_part(kit, ctx, nominal_dir: Path, root: Path, cycle_paths: dict, replicates: int,
                seed: int) -> pd.DataFrame:
    """u_method of one generated kit: the parametric bootstrap of every derivation (pipeline.uncertainty.validation: the map
    against its loose surface, the others against their derived inputs), exactly as the workflow's
    validation_method rules run it (``replicates`` per derivation): ``method.csv``'s table."""
    sim = lambda d: simulate_set(d, cycle_paths)  # noqa: E731
    derivations = present_derivations(kit)
    truth_sets = val.method_truth_table(kit, nominal_dir, ctx, root / "method_truth", sim, derivations,
                                        root / "method_truth_engine.nc")
    reps = [val.method_replicates(d, kit, nominal_dir, ctx, root / f"method_{d}", sim, seed, range(replicates))
            for d in derivations]
    return val.method_summary_all(pd.concat(reps, ignore_index=True), truth_sets)


def one_seed(noise_seed: int, replicates: int, cycles_mirror: Path, work: Path, resample_seed: int,
             method_replicates: int = 0, method_seed: int = DEFAULTS.validation.seed) -> pd.DataFrame:
    """Interval, nominal and truth per phase for one generator seed (and u_method with ``method_replicates``)."""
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
    nominal = simulate_set(nominal_dir, cycle_paths)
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
                       "mpg_replicate_mean": g.mean(), "mpg_sd": g.std(ddof=1)}).reset_index()
    method = (method_part(kit, ctx, nominal_dir, root, cycle_paths, method_replicates, method_seed)
              if method_replicates else None)
    # the interval uncertainty.csv gives (pipeline.uncertainty.validation.with_prediction_interval): mpg_lo95, mpg_hi95 the
    # prediction interval (input and method), mpg_input_lo95, mpg_input_hi95 the joint replicates' percentiles
    iv = val.with_prediction_interval(nominal.merge(iv, on=KEY), method, None, val.K_95)
    print(f"seed {noise_seed}: {replicates} replicates done", file=sys.stderr, flush=True)
    out = true.merge(iv, on=KEY).rename(columns={"mpg": "mpg_nominal"})
    if method is not None:  # each derivation's method bias beside the interval
        m = method.assign(phase=method["phase"].astype(int))
        out = out.merge(m[KEY + [f"bias_{d}_pct" for d in val.method_derivations(m)]], on=KEY, how="left")
    out["mpg_basic_lo95"], out["mpg_basic_hi95"] = unc.basic_interval(out["mpg_nominal"], out["mpg_input_lo95"],
                                                                      out["mpg_input_hi95"])
    out.insert(0, "noise_seed", int(noise_seed))
    return out


def coverage_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Add ``covered`` (truth inside the interval), the nominal's error and the half width, both [%]."""
    out = rows.copy()
    # covered: the joint replicates' percentile interval (the input alone); covered_pred: uncertainty.csv's
    # interval (mpg_lo95, mpg_hi95), the prediction interval when the method's part was computed
    out["covered"] = (out["mpg_truth"] >= out["mpg_input_lo95"]) & (out["mpg_truth"] <= out["mpg_input_hi95"])
    out["covered_pred"] = (out["mpg_truth"] >= out["mpg_lo95"]) & (out["mpg_truth"] <= out["mpg_hi95"])
    out["half_width_pred_pct"] = 50 * (out["mpg_hi95"] - out["mpg_lo95"]) / out["mpg_nominal"]
    out["covered_basic"] = (out["mpg_truth"] >= out["mpg_basic_lo95"]) & (out["mpg_truth"] <= out["mpg_basic_hi95"])
    out["nominal_error_pct"] = 100 * (out["mpg_nominal"] / out["mpg_truth"] - 1)
    out["replicate_shift_pct"] = 100 * (out["mpg_replicate_mean"] / out["mpg_nominal"] - 1)
    out["half_width_pct"] = 50 * (out["mpg_input_hi95"] - out["mpg_input_lo95"]) / out["mpg_nominal"]
    # each part of the prediction interval alone (pipeline.uncertainty.validation.prediction_interval)
    k = val.K_95
    for name, ui, um in (("input", out["u_input_pct"], 0.0), ("method", 0.0, out["u_method_pct"])):
        lo, hi = val.prediction_interval(out["mpg_nominal"], ui + 0 * out["mpg_nominal"],
                                         um + 0 * out["mpg_nominal"], k)
        out[f"covered_{name}"] = (out["mpg_truth"] >= lo) & (out["mpg_truth"] <= hi)
        out[f"half_width_{name}_pct"] = 50 * (hi - lo) / out["mpg_nominal"]
    return out


def run_seeds(args: argparse.Namespace) -> pd.DataFrame:
    """The per-(seed, phase) coverage table of ``args.seeds``, kept in ``args.out`` as each seed finishes."""
    parts = []
    with tempfile.TemporaryDirectory(prefix="coverage-") as tmp:
        for s in args.seeds:
            parts.append(one_seed(s, args.replicates, args.cycles_mirror, Path(tmp), args.resample_seed,
                                  args.method_replicates))
            if args.out is not None:  # each seed kept as it finishes: a long study can be read part-way
                args.out.parent.mkdir(parents=True, exist_ok=True)
                coverage_table(pd.concat(parts, ignore_index=True)).to_csv(args.out, index=False,
                                                                           float_format="%.6g")
    return coverage_table(pd.concat(parts, ignore_index=True))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 9)), help="generator noise seeds")
    ap.add_argument("--replicates", type=int, default=100, help="joint replicates per seed")
    ap.add_argument("--resample-seed", type=int, default=DEFAULTS.uncertainty.seed)
    ap.add_argument("--method-replicates", type=int, default=0,
                    help="replicates of the method's parametric bootstrap per seed (0: the input interval only)")
    ap.add_argument("--cycles-mirror", type=Path, default=ROOT.parent.parent / "shared" / "data" / "cycles")
    ap.add_argument("--out", type=Path, default=None, help="write the per-(seed, phase) table here (CSV)")
    ap.add_argument("--tables", type=Path, nargs="+", default=None,
                    help="summarise per-(seed, phase) tables written by earlier runs (--out) instead of running: "
                         "a study split over processes by seed, e.g. one per core")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.tables is not None:
        table = pd.concat([pd.read_csv(p) for p in args.tables], ignore_index=True)
        repeated = table.duplicated(["noise_seed", *KEY])
        if repeated.any():
            raise SystemExit(f"the tables repeat (seed, phase) pairs: {table.loc[repeated, ['noise_seed', *KEY]]}")
        args.seeds = sorted(table["noise_seed"].unique().tolist())
        if args.out is not None:  # the parts as one table
            args.out.parent.mkdir(parents=True, exist_ok=True)
            table.sort_values(["noise_seed"], kind="stable").to_csv(args.out, index=False, float_format="%.6g")
    else:
        table = run_seeds(args)
    n, k = len(table), int(table["covered"].sum())
    kb = int(table["covered_basic"].sum())
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    each = "replicates as in the runs that wrote the tables" if args.tables else f"{args.replicates} replicates each"
    print(f"\nseeds {args.seeds}, {each}, {n} (seed, phase) pairs: "
          f"the 95 % percentile interval covers the truth's mpg in {k} ({100 * k / n:.1f} %), "
          f"the basic interval in {kb} ({100 * kb / n:.1f} %); "
          f"median |nominal error| {table['nominal_error_pct'].abs().median():.3f} %, "
          f"median half width {table['half_width_pct'].median():.3f} % ({time.perf_counter() - t0:.0f} s)")
    with_method = table["u_method_pct"].notna().all() if args.tables else args.method_replicates
    if with_method:
        for name, what in (("input", "input alone (nominal ± k u_input)"), ("method", "method alone (± k u_method)"),
                           ("pred", "prediction interval (± k sqrt(u_input² + u_method²))")):
            c = int(table[f"covered_{name}"].sum())
            print(f"{what}: covers {c} of {n} ({100 * c / n:.1f} %), mean half width "
                  f"{table[f'half_width_{name}_pct'].mean():.3f} %")
        reps = "method replicates as run" if args.tables else f"{args.method_replicates} method replicates per seed"
        print(f"(k = {val.K_95:g}; {reps})")
    by_phase = table.groupby(["cycle", "phase"]).agg(covered=("covered", "mean"),
                                                     covered_basic=("covered_basic", "mean"),
                                                     error_pct=("nominal_error_pct", "mean"),
                                                     shift_pct=("replicate_shift_pct", "mean"),
                                                     half_width_pct=("half_width_pct", "mean"),
                                                     covered_pred=("covered_pred", "mean"),
                                                     method_bias_pct=("method_bias_pct", "mean"))
    print(by_phase.to_string(float_format=lambda x: f"{x:.3f}"))
    biases = [c for c in table.columns if c.startswith("bias_") and c.endswith("_pct")]
    if biases:  # each derivation's method bias per phase, mean over the seeds [%]
        print(table.groupby(["cycle", "phase"])[biases].mean().to_string(float_format=lambda x: f"{x:+.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
