"""FASTSim 3.1 beside our simulator over UDDS and HWFET, the two alternated in one window.

    python bench/vs_fastsim.py [vehicle] [--rounds N] [--repeats N]      (make bench-vs-fastsim)

Ours: ``python -m simulate bench <vehicle> --json`` in a child process (the public command; it
runs each cycle once, then ``--repeats`` warm runs at the kit's own step, then one new process per
cycle; the first test weight's figures are used, warm = the loop with the audit's checks of
every step, as the workflow runs it). ``--root`` benchmarks another checkout of the project
(an older one printing only the text table is read from that). FASTSim: its bundled 2012 Ford Fusion over its bundled UDDS and HWFET at their 1 s
steps, in this process (``SimDrive(vehicle, cycle).run()``, one untimed run first, history
kept as the vehicle file sets it), and one new Python process per round for one UDDS, timed
from here as ours is (interpreter start, imports, loading, one run).

Each round runs ours, then FASTSim; the rounds alternate A B A B so a machine whose load
changes shifts both. Printed: warm min and median [ms], new process [ms] (min and median over
the rounds), time per step [ns] and the ratio ours / FASTSim (below 1: ours is faster).
Figures only; nothing here is a pass or fail.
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
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CYCLES = ("udds", "hwfet")
FASTSIM_VEHICLE = "2012_Ford_Fusion.yaml"

# one new process running one FASTSim UDDS, the counterpart of `python -m simulate _cold`
FASTSIM_COLD = """
import fastsim as fsim
veh = fsim.Vehicle.from_resource("2012_Ford_Fusion.yaml")
fsim.SimDrive(veh, fsim.Cycle.from_resource("udds.csv")).run()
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


def fastsim_warm_ms(fsim, veh, cyc, repeats: int) -> list[float]:
    """FASTSim warm times [ms] of ``repeats`` runs after one untimed run."""
    fsim.SimDrive(veh, cyc).run()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fsim.SimDrive(veh, cyc).run()
        out.append((time.perf_counter() - t0) * 1e3)
    return out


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


def summarise(our_runs: list[BenchRun], fs_warm: dict[str, list[list[float]]], fs_cold: list[float],
              duration_s: dict[str, float], fs_steps: dict[str, int]) -> list[Row]:
    """The table's rows from every round.

    Warm: min of every run, median of the rounds' medians. New process: min and median of the
    rounds (UDDS). Steps: the cycle's duration over our step, and FASTSim's sample count.

    Parameters
    ----------
    our_runs : list of BenchRun
        One per round.
    fs_warm : dict
        Per cycle, one list of warm times [ms] per round.
    fs_cold : list of float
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
        out.append(f"{r.label:30s} {r.ours_ms:24.1f} {r.fastsim_ms:24.1f} {r.ratio:12.2f}x   {per_step}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("vehicle", nargs="?", default="malibu")
    ap.add_argument("--rounds", type=int, default=5, help="alternations ours, FASTSim (default 5)")
    ap.add_argument("--repeats", type=int, default=10, help="warm runs per cycle per round (default 10)")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout of ours to run (default this one)")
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

    our_runs, fs_warm, fs_cold = [], {c: [] for c in CYCLES}, []
    for i in range(args.rounds):
        our_runs.append(ours(args.vehicle, args.repeats, args.root))
        for c in CYCLES:
            fs_warm[c].append(fastsim_warm_ms(fsim, veh, cycs[c], args.repeats))
        fs_cold.append(fastsim_cold_ms())
        r = our_runs[-1]
        print(f"round {i + 1}/{args.rounds}: " + ", ".join(
            f"{c} warm min ours {r.warm_min_ms[c]:.1f} / FASTSim {min(fs_warm[c][-1]):.1f} ms" for c in CYCLES)
            + f"; new process UDDS ours {r.cold_ms['udds']:.0f} / FASTSim {fs_cold[-1]:.0f} ms", flush=True)

    rows = summarise(our_runs, fs_warm, fs_cold, duration_s, fs_steps)
    print()
    print(f"{args.rounds} rounds alternating ours and FASTSim, {args.repeats} warm runs per cycle each; "
          f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"FASTSim {fsim.__version__}; ours from {args.root}")
    print(format_table(rows, f"ours ({args.vehicle}, {our_runs[0].step_s:g} s)", "FASTSim (Fusion, 1 s)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
