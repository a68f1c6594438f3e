"""Command line: ``python -m simulate run|bench|diagnose|convergence <vehicle>``.

``run`` simulates the kit's test weights and cycles from ``derived/<vehicle>/``
(``simulation.json`` names them; the pipeline makes every file the simulator
reads) and prints the results and the energy closure (``--write`` also writes
``reports/<vehicle>/`` as the workflow would, without provenance).
``bench`` prints, per test weight and cycle, milliseconds per run at the kit's step: warm
(in this process, after a first run: min and median, with and without the audit's checks,
and with the run's tables), cold (a new process, imports included) and steps per second;
``--json`` prints the same figures as JSON.
``diagnose`` prints what a road test and a calibration engineer would measure
(``simulate.diagnostics``: 0-60 / 30-50 / 50-70 mph, fuel cut-off coverage,
shifts against the kit's table, pump loss at a stop, cruise torque swing,
engine speed against its cap; ``--json`` for the full record).
``convergence`` prints each phase's fuel at the kit's step and at half of it
against a reference 16 times finer.
"""

from __future__ import annotations

import argparse
import atexit
import gc
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

# At exit, first put every object beyond the cyclic garbage collector's reach: the interpreter's
# last collections walk every object numba and numpy made otherwise, about 0.13 s of a new process
# running one UDDS (0.61-0.65 s against 0.74-0.78 s, five pairs alternated). The run's files are
# written and closed before; an atexit function runs before those collections.
atexit.register(gc.freeze)


def _derived_dir(args) -> Path:
    return Path(args.derived) if args.derived else Path(args.root) / "derived" / args.vehicle


def _setup(args):
    from simulate import inputs

    return inputs.load_vehicle(_derived_dir(args))


def _cycles_dir(args) -> Path:
    return Path(args.cycles) if args.cycles else Path(args.root) / "derived" / "cycles"


def _only(args, setup):
    if not (args.test_weight or args.cycle):
        return None
    return {tw: [c for c in cyc if not args.cycle or c in args.cycle]
            for tw, (_, cyc) in setup.test_weights.items() if not args.test_weight or tw in args.test_weight}


def _targets(args, params):
    from simulate import inputs

    path = _derived_dir(args) / "targets.csv"
    if params.target_speed == "measured_if_present" and path.is_file():
        return inputs.read_targets(path)
    return None


def cmd_run(args) -> int:
    import pandas as pd

    from simulate import audit, performance, results

    setup, params, derived = _setup(args)
    only = _only(args, setup)
    measured = results.read_measured(_derived_dir(args) / "test_results.csv")
    targets = _targets(args, params)
    t0 = time.perf_counter()
    vr = results.simulate_vehicle(derived, setup, params, _cycles_dir(args), measured, only=only, targets=targets)
    elapsed = time.perf_counter() - t0
    cols = ["test_weight", "cycle", "phase", "distance_mi", "fuel_g", "mpg", "mpg_avg", "error_pct",
            "co2_g_per_mi", "pct_time_off_trace_2mph", "upshifts", "downshifts"]
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.float_format", "{:.3f}".format):
        print(vr.results[cols].to_string(index=False))
        a = vr.audit.loc[vr.audit["phase"] == "all", ["test_weight", "cycle", "energy_conservation_pct"]]
        print(a.to_string(index=False, float_format="{:.6f}".format))
    print(f"{len(vr.runs)} runs in {elapsed:.2f} s")
    if args.write:
        out = Path(args.root) / "reports" / args.vehicle
        models = {tw: derived.model(setup, tw, params) for tw in {r.test_weight for r in vr.runs}}
        perf = performance.performance_table(models)
        traces = {(r.test_weight, r.cycle): out / "traces" / f"{r.test_weight}_{r.cycle}.nc" for r in vr.runs}
        results.write_outputs(vr, perf, results_csv=out / "results.csv", audit_csv=out / "audit.csv",
                              performance_csv=out / "performance.csv", trace_paths=traces)
        print(f"wrote {out}")
    failed = audit.failures(vr.audit)
    for msg in failed:
        print(f"audit: {msg}", file=sys.stderr)
    return 0 if results.closure_ok(vr.audit) and not failed else 2


def cmd_diagnose(args) -> int:
    import json

    from simulate import diagnostics

    setup, params, derived = _setup(args)
    d = diagnostics.diagnose_vehicle(derived, setup, params, _cycles_dir(args), targets=_targets(args, params),
                                     only=_only(args, setup), hunt_window_s=args.hunt_window_s)
    if args.json:
        print(json.dumps(d, indent=1, default=float))
    else:
        print(diagnostics.format_report(d))
    return 0


def cmd_convergence(args) -> int:
    from simulate import diagnostics

    setup, params, derived = _setup(args)
    df = diagnostics.convergence_table(derived, setup, params, _cycles_dir(args), fine_factor=args.fine_factor,
                                       targets=_targets(args, params), only=_only(args, setup))
    print(diagnostics.format_convergence(df))
    return 0


def _bench_run(setup, params, derived, args, tw: str, cycle: str, repeats: int) -> dict:
    """Times of one (test weight, cycle) in this process [ms]: the first run, then ``repeats`` warm ones.

    ``loop``: :func:`simulate.core.run_audited`, the compiled loop with the audit's checks of every
    step, as the workflow runs it; ``unaudited``: :func:`simulate.core.run`; ``simulate_run``:
    :func:`simulate.results.simulate_run`, the loop and the run's tables with the audit's columns.
    """
    import numpy as np

    from simulate import audit, core, inputs

    model = derived.model(setup, tw, params)
    sdt, sched = inputs.read_cycle(inputs.cycle_path(setup, cycle, _cycles_dir(args)))
    bounds = np.asarray(setup.cycles[cycle], dtype=float)
    ref = audit.read_engine_reference(derived.files["engine"])
    arrays = ref.arrays
    opts = core.default_options(trace_every=max(1, round(0.1 / model.scalars.step_s)))

    def timed(fn) -> list[float]:
        out = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            out.append((time.perf_counter() - t0) * 1e3)
        return out

    t0 = time.perf_counter()
    core.run_audited(model, arrays, sched, sdt, bounds, opts)
    first = (time.perf_counter() - t0) * 1e3
    if repeats == 0:
        return {"first_ms": first}
    from simulate import results  # the run's tables (pandas): timed below, not part of the cold run

    loop = timed(lambda: core.run_audited(model, arrays, sched, sdt, bounds, opts))
    bare = timed(lambda: core.run(model, sched, sdt, bounds, opts))
    whole = timed(lambda: results.simulate_run(model, sdt, sched, bounds, test_weight=tw, cycle=cycle,
                                               segment_phases=setup.segment_phases.get(cycle), reference=ref))
    steps = int(round(bounds[-1] / model.scalars.step_s))
    return {"test_weight": tw, "cycle": cycle, "steps": steps, "first_ms": first,
            "warm_min_ms": min(loop), "warm_median_ms": statistics.median(loop),
            "steps_per_s": steps / (min(loop) * 1e-3),
            "unaudited_warm_min_ms": min(bare), "unaudited_warm_median_ms": statistics.median(bare),
            "simulate_run_warm_min_ms": min(whole), "simulate_run_warm_median_ms": statistics.median(whole)}


def cmd_cold(args) -> int:
    """One audited run in this fresh process; prints nothing (the parent times the process)."""
    setup, params, derived = _setup(args)
    tw = args.test_weight[0] if args.test_weight else next(iter(setup.test_weights))
    _bench_run(setup, params, derived, args, tw, args.cycle[0], 0)
    return 0


def _cold_ms(args, tw: str, cycle: str) -> float:
    """A new process running one audited run, imports and cache loading included [ms]."""
    cmd = [sys.executable, "-m", "simulate", "_cold", args.vehicle, "--cycle", cycle, "--root", args.root,
           "--test-weight", tw]
    if args.derived:
        cmd += ["--derived", args.derived]
    if args.cycles:
        cmd += ["--cycles", args.cycles]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    return (time.perf_counter() - t0) * 1e3


def cmd_bench(args) -> int:
    import json

    setup, params, derived = _setup(args)
    weights = [tw for tw in setup.test_weights if not args.test_weight or tw in args.test_weight]
    rows = []
    for tw in weights:
        for cyc in setup.test_weights[tw][1]:
            if args.cycle and cyc not in args.cycle:
                continue
            row = _bench_run(setup, params, derived, args, tw, cyc, args.repeats)
            row["cold_ms"] = _cold_ms(args, tw, cyc) if not args.no_cold else None
            rows.append(row)
    if args.json:
        print(json.dumps({"vehicle": args.vehicle, "step_s": params.step_s, "repeats": args.repeats,
                          "load_average": list(os.getloadavg()), "cpus": os.cpu_count(), "runs": rows}, indent=1))
        return 0
    print(f"{args.vehicle}: step {params.step_s} s, ms per run (warm: min/median of {args.repeats} after a first "
          "run, the loop with the audit's checks; bare: without them; run: with the tables; cold: new process)")
    print(f"{'weight':8s} {'cycle':8s} {'warm_min':>9s} {'warm_med':>9s} {'bare_min':>9s} {'run_med':>9s} "
          f"{'cold':>9s} {'first':>9s} {'Msteps/s':>9s}")
    for r in rows:
        cold = f"{r['cold_ms']:9.1f}" if r["cold_ms"] is not None else f"{'-':>9s}"
        print(f"{r['test_weight']:8s} {r['cycle']:8s} {r['warm_min_ms']:9.2f} {r['warm_median_ms']:9.2f} "
              f"{r['unaudited_warm_min_ms']:9.2f} {r['simulate_run_warm_median_ms']:9.2f} {cold} "
              f"{r['first_ms']:9.1f} {r['steps_per_s'] / 1e6:9.2f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m simulate", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    for name, fn, helptext in (("run", cmd_run, "simulate and print results"),
                               ("bench", cmd_bench, "ms per run per cycle, warm and cold"),
                               ("diagnose", cmd_diagnose, "acceleration, fuel cut, shifts, pump loss, cruise torque"),
                               ("convergence", cmd_convergence, "phase fuel at the step against a finer reference"),
                               ("_cold", cmd_cold, argparse.SUPPRESS)):
        p = sub.add_parser(name, help=helptext)
        p.add_argument("vehicle")
        p.add_argument("--root", default=".", help="project folder holding derived/")
        p.add_argument("--derived", help="folder of the derived inputs (default derived/<vehicle>)")
        p.add_argument("--cycles", help="folder of the schedules (default derived/cycles)")
        p.add_argument("--test-weight", action="append", help="only this test weight (repeatable)")
        p.add_argument("--cycle", action="append", help="only this cycle (repeatable)")
        p.set_defaults(fn=fn)
        if name == "run":
            p.add_argument("--write", action="store_true", help="also write reports/<vehicle>/")
        if name == "bench":
            p.add_argument("--repeats", type=int, default=10)
            p.add_argument("--json", action="store_true", help="print the figures as JSON")
            p.add_argument("--no-cold", action="store_true", help="skip the new-process runs")
        if name == "diagnose":
            p.add_argument("--json", action="store_true", help="print the full record as JSON")
            p.add_argument("--hunt-window-s", type=float, default=5.0,
                           help="a shift undone within this time counts as hunting [s]")
        if name == "convergence":
            p.add_argument("--fine-factor", type=int, default=16, help="reference step = step / this")
    args = ap.parse_args(argv)
    from simulate.errors import InputError, SimulationError

    try:
        return args.fn(args)
    except (InputError, SimulationError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
