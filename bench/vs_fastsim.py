"""FASTSim 3.1 beside our simulator over UDDS and HWFET: three comparisons in one run.

    python bench/vs_fastsim.py [vehicle] [--rounds N] [--repeats N] [--fine-repeats N]
                               [--fine-factor N]                              (make bench-vs-fastsim)

a. **At their defaults.** Ours: ``python -m simulate bench <vehicle> --json`` in a child process
   (the public command; it runs each cycle once, then ``--repeats`` warm runs at the kit's own
   step, then one new process per cycle; the first test weight's figures are used, warm = the loop
   with the audit's checks of every step, as the workflow runs it). ``--root`` benchmarks another
   checkout of the project (an older one printing only the text table is read from that).
   FASTSim: its bundled 2012 Ford Fusion over its bundled UDDS and HWFET at their 1 s steps, in
   this process (``SimDrive(vehicle, cycle).run()``, one untimed run first, history kept as the
   vehicle file sets it), and one new Python process per round for one UDDS, timed from here as
   ours is (interpreter start, imports, loading, one run).
b. **On the same schedule.** FASTSim given the same two cycles resampled to our step
   (:func:`resample_schedule`: linear between the 1 s points, as our loop reads its schedule;
   ``--fine-repeats`` warm runs a round) against ours' warm runs of (a), so both take the same
   number of steps. At 0.01 s FASTSim's fuel converter, whose power may rise only by its ramp lag
   per step, falls a few hundredths of a mph short of the trace where the 1 s schedule climbs;
   its default ``trace_miss_opts: Error`` stops the run there, so these runs use
   ``AllowChecked`` (a miss within its own tolerances is allowed and counted).
c. **Each model's step.** The change of fuel per cycle from each model's default step to a fine
   one [% of the fine step's fuel]: ours from its step to ``--fine-factor`` times finer
   (16: ``python -m simulate convergence``'s reference), the first test weight, computed once in
   a child process; FASTSim from 1 s to our step (the runs of (b)). The distance each covered is
   printed beside it: a model that falls behind the trace burns less fuel for it.

Each round runs ours, then FASTSim at 1 s, then FASTSim at our step; the rounds alternate
A B A B so a machine whose load changes shifts both. Printed: warm min and median [ms], new
process [ms] (min and median over the rounds), time per step [ns] and the ratio ours / FASTSim
(below 1: ours is faster). Figures only; nothing here is a pass or fail.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CYCLES = ("udds", "hwfet")
FASTSIM_VEHICLE = "2012_Ford_Fusion.yaml"

# one new process running one FASTSim UDDS, the counterpart of `python -m simulate _cold`
FASTSIM_COLD = """
import fastsim as fsim
veh = fsim.Vehicle.from_resource("2012_Ford_Fusion.yaml")
fsim.SimDrive(veh, fsim.Cycle.from_resource("udds.csv")).run()
"""

# ours at its step and at step / fine_factor, in a new process (argv: root, vehicle, fine factor, cycles):
# fuel [g] and distance [m] per cycle at the first test weight, as JSON; the same runs and targets as
# `python -m simulate convergence` (simulate.diagnostics.convergence_table)
OURS_STEP_CHANGE = """
import json, sys
from pathlib import Path
from simulate import inputs, results
root, vehicle, fine = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
setup, params, derived = inputs.load_vehicle(root / "derived" / vehicle)
tw = next(iter(setup.test_weights))
only = {tw: [c for c in setup.test_weights[tw][1] if c in sys.argv[4:]]}
path = root / "derived" / vehicle / "targets.csv"
targets = inputs.read_targets(path) if params.target_speed == "measured_if_present" and path.is_file() else None
out = {"test_weight": tw, "step_s": params.step_s, "fine_step_s": params.step_s / fine, "cycles": {}}
for label, step in (("default", params.step_s), ("fine", params.step_s / fine)):
    vr = results.simulate_vehicle(derived, setup, params.model_copy(update={"step_s": step}),
                                  root / "derived" / "cycles", only=only, targets=targets)
    for cyc, g in vr.results.groupby("cycle"):
        c = out["cycles"].setdefault(cyc, {})
        c[label + "_fuel_g"] = float(g["fuel_g"].sum())
        c[label + "_distance_m"] = float(g["distance_mi"].sum()) * 1609.344
print(json.dumps(out))
"""

_HEADER = re.compile(r"^\S+: step (?P<step>[0-9.eE+-]+) s,")
_ROW = re.compile(r"^(?P<cycle>[a-z0-9_]+)\s+(?P<warm_min>[0-9.]+)\s+(?P<warm_med>[0-9.]+)\s+"
                  r"(?P<cold>[0-9.]+)\s+(?P<first>[0-9.]+)(\s+[0-9.]+)*\s*$")


@dataclass
class BenchRun:
    """One ``python -m simulate bench`` call: the step [s] and, per cycle, warm min/median and cold [ms]."""

    step_s: float
    warm_min_ms: dict[str, float] = field(default_factory=dict)
    warm_median_ms: dict[str, float] = field(default_factory=dict)
    cold_ms: dict[str, float] = field(default_factory=dict)


def parse_simulate_bench(text: str, cycles=CYCLES) -> BenchRun:
    """Read the table that ``python -m simulate bench`` prints.

    Parameters
    ----------
    text : str
        Its standard output: a header line ``<vehicle>: step <s> s, ...``, a column line, and one
        row per cycle ``<cycle> <warm_min> <warm_med> <cold> <first>`` [ms].
    cycles : sequence of str
        The cycles that must be present.

    Raises
    ------
    ValueError
        Naming what was expected and what was found, when the output is not that table.
    """
    lines = text.splitlines()
    head = next((m for m in map(_HEADER.match, lines) if m), None)
    if head is None:
        raise ValueError("python -m simulate bench: expected a line '<vehicle>: step <s> s, ...'; found:\n" + text)
    run = BenchRun(step_s=float(head["step"]))
    for m in filter(None, map(_ROW.match, lines)):
        c = m["cycle"]
        run.warm_min_ms[c], run.warm_median_ms[c], run.cold_ms[c] = (float(m[k]) for k in ("warm_min", "warm_med", "cold"))
    missing = [c for c in cycles if c not in run.warm_min_ms]
    if missing:
        raise ValueError(f"python -m simulate bench: expected a row '<cycle> <warm_min> <warm_med> <cold> <first>' "
                         f"for {', '.join(missing)}; found:\n{text}")
    return run


def parse_simulate_bench_json(text: str, cycles=CYCLES) -> BenchRun:
    """Read ``python -m simulate bench --json``: the first test weight's runs of ``cycles``.

    Raises
    ------
    ValueError
        Naming what was expected and what was found, when a cycle or a field is missing.
    """
    d = json.loads(text)
    runs = d.get("runs") or []
    if not runs:
        raise ValueError(f"python -m simulate bench --json: expected a non-empty 'runs' list; found:\n{text}")
    first = runs[0]["test_weight"]
    run = BenchRun(step_s=float(d["step_s"]))
    for r in runs:
        if r["test_weight"] == first and r["cycle"] in cycles:
            c = r["cycle"]
            run.warm_min_ms[c], run.warm_median_ms[c], run.cold_ms[c] = r["warm_min_ms"], r["warm_median_ms"], r["cold_ms"]
    missing = [c for c in cycles if c not in run.warm_min_ms]
    if missing:
        raise ValueError(f"python -m simulate bench --json: expected runs of {', '.join(missing)} at test weight "
                         f"{first}; found:\n{text}")
    return run


def ours(vehicle: str, repeats: int, root: Path = ROOT) -> BenchRun:
    """One round of ours: ``python -m simulate bench --json`` over CYCLES in a child process (the text table
    of a checkout without ``--json``)."""
    cmd = [sys.executable, "-m", "simulate", "bench", vehicle, "--repeats", str(repeats), "--root", str(root)]
    for c in CYCLES:
        cmd += ["--cycle", c]
    env = {**os.environ, "PYTHONPATH": str(root)}
    proc = subprocess.run(cmd + ["--json"], capture_output=True, text=True, cwd=root, env=env)
    if proc.returncode == 2 and "--json" in proc.stderr:  # an older bench: its text table
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env=env)
        if proc.returncode == 0:
            return parse_simulate_bench(proc.stdout)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return parse_simulate_bench_json(proc.stdout)


def resample_schedule(time_s: Sequence[float], speed_mps: Sequence[float], step_s: float
                      ) -> tuple[np.ndarray, np.ndarray]:
    r"""A speed schedule at a finer step, linear between its points.

    Parameters
    ----------
    time_s : array_like
        The schedule's times [s], increasing, from 0.
    speed_mps : array_like
        Its speeds [m/s].
    step_s : float
        The new step [s]; the schedule's duration must be a whole number of it.

    Returns
    -------
    time_s, speed_mps : ndarray
        ``k * step_s`` for ``k = 0 .. duration / step_s``, and the speeds there.

    Notes
    -----
    Linear interpolation keeps every original point and the distance the trapezoidal rule gives
    (:math:`\sum \tfrac{1}{2}(v_i + v_{i+1})\,\Delta t`): on a segment where the speed is linear,
    the trapezoids of the finer step add up to the coarse one exactly.

    Raises
    ------
    ValueError
        When the times do not start at 0 and increase, or the duration is not a whole number of steps.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(speed_mps, dtype=float)
    if t.ndim != 1 or len(t) < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0) or len(v) != len(t):
        raise ValueError("a schedule: times from 0, increasing, one speed each; found "
                         f"{len(t)} times from {t[:1]} and {len(v)} speeds")
    n = round(t[-1] / step_s)
    if abs(n * step_s - t[-1]) > 1e-9 * max(1.0, t[-1]):
        raise ValueError(f"a duration that is a whole number of {step_s} s steps; found {t[-1]} s")
    fine_t = np.arange(n + 1) * step_s
    fine_t[-1] = t[-1]  # the last point exactly, not n * step in floating point
    return fine_t, np.interp(fine_t, t, v)


def fastsim_cycle_at(fsim, cyc, step_s: float):
    """A FASTSim cycle resampled to ``step_s`` [s] by :func:`resample_schedule` (grade likewise)."""
    d = cyc.to_dict()
    t, v = resample_schedule(d["time_seconds"], d["speed_meters_per_second"], step_s)
    return fsim.Cycle.from_dict({"init_elev_meters": d["init_elev_meters"], "time_seconds": t.tolist(),
                                 "speed_meters_per_second": v.tolist(),
                                 "grade": np.interp(t, d["time_seconds"], d["grade"]).tolist()})


def fastsim_params(fsim, veh, cyc, trace_miss_opts: str | None):
    """FASTSim's simulation parameters, its defaults with ``trace_miss_opts`` replaced (None: as they are)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        sp = fsim.SimDrive(veh, cyc).to_dict()["sim_params"]
    if trace_miss_opts is not None:
        sp["trace_miss_opts"] = trace_miss_opts
    return fsim.SimParams.from_dict(sp)


def fastsim_run(fsim, veh, cyc, sim_params=None):
    """One FASTSim run; ``SimDrive`` with its own parameters unless ``sim_params`` is given."""
    sd = fsim.SimDrive(veh, cyc) if sim_params is None else fsim.SimDrive(veh, cyc, sim_params)
    sd.run()
    return sd


def fastsim_fuel(sd) -> tuple[float, float]:
    """A finished FASTSim run's fuel energy [J] and distance [m]."""
    d = sd.to_dict()["veh"]
    return float(d["pt_type"]["Conv"]["fc"]["state"]["energy_fuel_joules"]), float(d["state"]["dist_meters"])


def fastsim_warm_ms(fsim, veh, cyc, repeats: int, sim_params=None, first: bool = True) -> list[float]:
    """FASTSim warm times [ms] of ``repeats`` runs after one untimed run (``first``)."""
    if first:
        fastsim_run(fsim, veh, cyc, sim_params)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fastsim_run(fsim, veh, cyc, sim_params)
        out.append((time.perf_counter() - t0) * 1e3)
    return out


def run_rounds(rounds: int, steps: Sequence[tuple[str, Callable[[], object]]],
               report: Callable[[int, dict], None] | None = None) -> dict[str, list]:
    """Run ``steps`` in order, ``rounds`` times (A B C A B C ...): each label's results, one per round.

    ``report(i, results)`` is called after each round (its progress line)."""
    out = {label: [] for label, _ in steps}
    for i in range(rounds):
        for label, fn in steps:
            out[label].append(fn())
        if report:
            report(i, out)
    return out


@dataclass
class StepChange:
    """One model's fuel and distance per cycle at its default step and a fine one."""

    step_s: float
    fine_step_s: float
    fuel: dict[str, tuple[float, float]]       # cycle -> (default, fine), any one unit
    distance_m: dict[str, tuple[float, float]]  # cycle -> (default, fine) [m]
    test_weight: str = ""

    def fuel_change_pct(self, cycle: str) -> float:
        """(default - fine) / fine [% of the fine step's fuel]."""
        f, ref = self.fuel[cycle]
        return 100.0 * (f - ref) / ref

    def distance_change_pct(self, cycle: str) -> float:
        """(default - fine) / fine [% of the fine step's distance]."""
        d, ref = self.distance_m[cycle]
        return 100.0 * (d - ref) / ref


def parse_step_change(text: str, cycles=CYCLES) -> StepChange:
    """Read OURS_STEP_CHANGE's JSON.

    Raises
    ------
    ValueError
        Naming the cycle or field that is missing.
    """
    d = json.loads(text)
    out = StepChange(float(d["step_s"]), float(d["fine_step_s"]), {}, {}, d.get("test_weight", ""))
    for c in cycles:
        r = d["cycles"].get(c)
        keys = ("default_fuel_g", "fine_fuel_g", "default_distance_m", "fine_distance_m")
        if r is None or any(k not in r for k in keys):
            raise ValueError(f"ours' step change: expected {', '.join(keys)} for {c}; found:\n{text}")
        out.fuel[c] = (r["default_fuel_g"], r["fine_fuel_g"])
        out.distance_m[c] = (r["default_distance_m"], r["fine_distance_m"])
    return out


def ours_step_change(vehicle: str, fine_factor: int, root: Path = ROOT) -> StepChange:
    """Ours at the kit's step and ``fine_factor`` times finer, in a child process."""
    cmd = [sys.executable, "-c", OURS_STEP_CHANGE, str(root), vehicle, str(fine_factor), *CYCLES]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env={**os.environ, "PYTHONPATH": str(root)})
    if proc.returncode != 0:
        raise RuntimeError(f"ours' step change failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return parse_step_change(proc.stdout.strip().splitlines()[-1])


def fastsim_cold_ms() -> float:
    """One new Python process running one FASTSim UDDS [ms], timed from here."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", FASTSIM_COLD], check=True)
    return (time.perf_counter() - t0) * 1e3


@dataclass
class Row:
    """A line of the table: a label, ours and FASTSim [ms], and the step counts behind ns per step."""

    label: str
    ours_ms: float
    fastsim_ms: float
    ours_steps: int | None = None
    fastsim_steps: int | None = None

    @property
    def ratio(self) -> float:
        """ours / FASTSim [-]."""
        return self.ours_ms / self.fastsim_ms


def summarise(our_runs: list[BenchRun], fs_warm: dict[str, list[list[float]]], fs_cold: list[float] | None,
              duration_s: dict[str, float], fs_steps: dict[str, int]) -> list[Row]:
    """The table's rows from every round.

    Warm: min of every run, median of the rounds' medians. New process: min and median of the
    rounds (UDDS; no rows when ``fs_cold`` is None). Steps: the cycle's duration over our step, and
    FASTSim's sample count.

    Parameters
    ----------
    our_runs : list of BenchRun
        One per round.
    fs_warm : dict
        Per cycle, one list of warm times [ms] per round.
    fs_cold : list of float or None
        FASTSim new-process times [ms], one per round.
    duration_s : dict
        Cycle duration [s] per cycle.
    fs_steps : dict
        FASTSim's steps per cycle (its schedule's sample count less one).
    """
    rows = []
    for c in CYCLES:
        n_ours = round(duration_s[c] / our_runs[0].step_s)
        rows.append(Row(f"warm {c.upper()} min", min(r.warm_min_ms[c] for r in our_runs),
                        min(min(w) for w in fs_warm[c]), n_ours, fs_steps[c]))
        rows.append(Row(f"warm {c.upper()} median", statistics.median(r.warm_median_ms[c] for r in our_runs),
                        statistics.median(statistics.median(w) for w in fs_warm[c]), n_ours, fs_steps[c]))
    if fs_cold is None:
        return rows
    ours_cold = [r.cold_ms["udds"] for r in our_runs]
    rows.append(Row("new process, one UDDS, min", min(ours_cold), min(fs_cold)))
    rows.append(Row("new process, one UDDS, median", statistics.median(ours_cold), statistics.median(fs_cold)))
    return rows


def format_table(rows: list[Row], ours_label: str, fastsim_label: str) -> str:
    """The rows as a fixed-width table: ms, ns per step where it applies, and the ratio."""
    out = [f"{'[ms]':30s} {ours_label:>24s} {fastsim_label:>24s} {'ours/FASTSim':>13s}   ns per step (ours, FASTSim)"]
    for r in rows:
        per_step = ""
        if r.ours_steps and r.fastsim_steps:
            per_step = f"{r.ours_ms * 1e6 / r.ours_steps:.0f}, {r.fastsim_ms * 1e6 / r.fastsim_steps:.0f}"
        out.append(f"{r.label:30s} {r.ours_ms:24.1f} {r.fastsim_ms:24.1f} {r.ratio:12.3g}x   {per_step}")
    return "\n".join(out)


def format_step_change(ours_sc: StepChange, fs_sc: StepChange) -> str:
    """Part (c): each model's fuel and distance change per cycle from its default step to a fine one."""
    o = f"ours {ours_sc.step_s:g} -> {ours_sc.fine_step_s:g} s"
    f = f"FASTSim {fs_sc.step_s:g} -> {fs_sc.fine_step_s:g} s"
    out = [f"{'[% of the fine step]':22s} {o + ', fuel':>30s} {'distance':>9s} {f + ', fuel':>26s} {'distance':>9s}"]
    for c in CYCLES:
        out.append(f"{c.upper():22s} {ours_sc.fuel_change_pct(c):+30.3f} {ours_sc.distance_change_pct(c):+9.3f} "
                   f"{fs_sc.fuel_change_pct(c):+26.3f} {fs_sc.distance_change_pct(c):+9.3f}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vehicle", nargs="?", default="malibu")
    ap.add_argument("--rounds", type=int, default=5, help="alternations ours, FASTSim (default 5)")
    ap.add_argument("--repeats", type=int, default=10, help="warm runs per cycle per round (default 10)")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout of ours to run (default this one)")
    ap.add_argument("--fine-repeats", type=int, default=2,
                    help="FASTSim warm runs per cycle per round at our step (default 2; about 1 s each)")
    ap.add_argument("--fine-factor", type=int, default=16, help="ours' fine step = its step / this (default 16)")
    args = ap.parse_args(argv)
    try:
        import fastsim as fsim
    except ImportError:
        print("FASTSim is not installed: pip install -e '.[bench]'  (or make bench-vs-fastsim)", file=sys.stderr)
        return 1
    veh = fsim.Vehicle.from_resource(FASTSIM_VEHICLE)
    cycs = {c: fsim.Cycle.from_resource(f"{c}.csv") for c in CYCLES}
    times = {c: cycs[c].to_dict()["time_seconds"] for c in CYCLES}
    duration_s = {c: times[c][-1] - times[c][0] for c in CYCLES}
    fs_steps = {c: len(times[c]) - 1 for c in CYCLES}

    # (c) first: ours in a child process, and the step ours runs at, which (b) gives FASTSim
    ours_sc = ours_step_change(args.vehicle, args.fine_factor, args.root)
    step_s = ours_sc.step_s
    fine = {c: fastsim_cycle_at(fsim, cycs[c], step_s) for c in CYCLES}
    fine_params = fastsim_params(fsim, veh, cycs["udds"], "AllowChecked")
    fs_fine_steps = {c: round(duration_s[c] / step_s) for c in CYCLES}
    fs_sc = StepChange(1.0, step_s, {}, {})
    for c in CYCLES:
        (f1, d1), (f2, d2) = fastsim_fuel(fastsim_run(fsim, veh, cycs[c])), fastsim_fuel(
            fastsim_run(fsim, veh, fine[c], fine_params))
        fs_sc.fuel[c], fs_sc.distance_m[c] = (f1, f2), (d1, d2)

    steps = [("ours", lambda: ours(args.vehicle, args.repeats, args.root)),
             ("fastsim", lambda: {c: fastsim_warm_ms(fsim, veh, cycs[c], args.repeats) for c in CYCLES}),
             ("fastsim_cold", fastsim_cold_ms),
             ("fastsim_fine", lambda: {c: fastsim_warm_ms(fsim, veh, fine[c], args.fine_repeats, fine_params,
                                                          first=False) for c in CYCLES})]

    def report(i, out):
        r, w, wf = out["ours"][-1], out["fastsim"][-1], out["fastsim_fine"][-1]
        print(f"round {i + 1}/{args.rounds}: " + ", ".join(
            f"{c} warm min ours {r.warm_min_ms[c]:.1f} / FASTSim {min(w[c]):.1f} (1 s), {min(wf[c]):.0f} ms "
            f"({step_s:g} s)" for c in CYCLES)
            + f"; new process UDDS ours {r.cold_ms['udds']:.0f} / FASTSim {out['fastsim_cold'][-1]:.0f} ms", flush=True)

    got = run_rounds(args.rounds, steps, report)
    our_runs = got["ours"]
    fs_warm = {c: [w[c] for w in got["fastsim"]] for c in CYCLES}
    fs_fine_warm = {c: [w[c] for w in got["fastsim_fine"]] for c in CYCLES}
    ours_label = f"ours ({args.vehicle}, {step_s:g} s)"
    print()
    print(f"{args.rounds} rounds alternating ours and FASTSim, {args.repeats} warm runs per cycle each "
          f"({args.fine_repeats} of FASTSim at {step_s:g} s); {os.cpu_count()} CPUs, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}; FASTSim {fsim.__version__}; ours from {args.root}")
    print()
    print(f"a. at their defaults: ours at {step_s:g} s (audited), FASTSim at its 1 s")
    print(format_table(summarise(our_runs, fs_warm, got["fastsim_cold"], duration_s, fs_steps),
                       ours_label, "FASTSim (Fusion, 1 s)"))
    print()
    print(f"b. the same {step_s:g} s schedule: FASTSim given UDDS and HWFET resampled (linear), trace_miss_opts "
          "AllowChecked")
    print(format_table(summarise(our_runs, fs_fine_warm, None, duration_s, fs_fine_steps),
                       ours_label, f"FASTSim (Fusion, {step_s:g} s)"))
    print()
    print(f"c. fuel per cycle from each model's default step to a fine one (ours at {ours_sc.fine_step_s:g} s, "
          f"{args.fine_factor}x finer, test weight {ours_sc.test_weight}; FASTSim at {step_s:g} s)")
    print(format_step_change(ours_sc, fs_sc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
