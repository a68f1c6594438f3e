"""Compare the engine map's gridding methods on synthetic kits whose truth is known.

``python -m kitgen.compare_gridding --cycles-mirror DIR [--kits NAME ...] [--methods NAME ...] [--out FILE]``

The kits (:data:`KITS`): synth8, its 5- and 10-speed gearbox variants, synth8
with three other test-cell noise seeds, and two other engine shapes
(``kitgen.synthetic.ENGINE_VARIANTS``: a downsized turbo with a flat torque
plateau, a large naturally aspirated V6). For each kit, in a temporary copy of
the project, the real workflow builds every derived input once (default
settings), and :mod:`kitgen.truth` writes the true inputs. Then for every
method of :data:`pipeline.derive.engine_map.gridding.GRIDDING_METHODS`, ``engine.nc`` is made
by the engine rule's own call (``pipeline.derive.engine_map.build.kit_engine_map``, only
``gridding_method`` changed) and scored:

* **map error** against the true engine (:mod:`kitgen.engine_model`, converted
  to the vehicle-test fuel by energy), in % of the true fuel flow: RMS and max
  at the held-out interior points (midway between mapped speeds and load set
  points, which the stand never ran), and RMS and mean over the operating
  region's grid nodes (idle to the top mapped speed, 0 Nm < torque <= the
  true max torque);
* **mpg per phase**, the simulator's Python API with default settings, against
  the mpg of the true inputs, in %: with only ``engine.nc`` swapped into the
  true set (the map's own error; the engine's inertia attribute is the
  truth's, so nothing but the map and its torque curves differs), and with
  every input derived (the method's ``engine.nc`` in the workflow's folder).

The figures are printed as Markdown tables (and written as CSV with
``--out``). Nothing in the project itself is written.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO_ROOT = Path(__file__).resolve().parent.parent
VEHICLE = "synth8"
COPY = ["Snakefile", "workflow", "config", "profiles", "pipeline", "simulate", "reporting", "kitgen"]
TARGETS = ["engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json", "simulation.json"]
INPUTS = ["engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json"]

#: the kit's test-cell noise switched off: every ``noise_*`` row of the table 0 (the methods' own bias)
NO_NOISE = "no noise"

#: kit name -> (variant of kitgen.synthetic, noise seed, or None for the table's own, or :data:`NO_NOISE`)
KITS: dict[str, tuple[str | None, int | str | None]] = {
    "synth8": (None, None),
    "synth8 seed 1": (None, 1),
    "synth8 seed 2": (None, 2),
    "synth8 seed 3": (None, 3),
    "5-speed": ("5-speed", None),
    "10-speed": ("10-speed", None),
    "turbo-1.5": ("turbo-1.5", None),
    "na-3.5": ("na-3.5", None),
    "synth8 no noise": (None, NO_NOISE),
    "turbo-1.5 no noise": ("turbo-1.5", NO_NOISE),
    "na-3.5 no noise": ("na-3.5", NO_NOISE),
}

#: the same engines on the test plan the study's lessons ask for (BRIEF: "map idle, loaded idle and zero
#: torque at every speed"): a mapped speed at the kit's idle speed and the lowest load set point at 0 Nm.
#: Not in the default set (``--kits`` names them): they show what the gridding does where the stand
#: has measured the region the cycles run in, against the default plan's extrapolation below 1000 rpm
#: and below the lowest load step
LESSON_PLAN = "lesson plan"
LESSON_KITS: dict[str, str] = {f"{kit} {LESSON_PLAN}": kit for kit in
                               ("synth8", "synth8 no noise", "turbo-1.5", "turbo-1.5 no noise", "na-3.5",
                                "na-3.5 no noise")}


def lesson_plan(p: dict) -> dict:
    """``p`` with the study's lesson in its engine test plan (:data:`LESSON_KITS`): the idle speed mapped
    (below the lowest mapped speed) and the lowest load set point at 0 Nm."""
    speeds, idle = list(p["map_speeds_rpm"]), p["idle_speed_rpm"]
    return {**p, "map_speeds_rpm": ([idle] if idle < min(speeds) else []) + speeds, "map_min_torque_Nm": 0.0}


def kit_variant(name: str) -> str | None:
    """The ``kitgen.synthetic`` variant of a kit of :data:`KITS` or :data:`LESSON_KITS`."""
    return KITS[LESSON_KITS.get(name, name)][0]


def kit_table(name: str) -> dict:
    """The parameter table of a kit of :data:`KITS` or :data:`LESSON_KITS`."""
    from kitgen import synthetic as syn

    if name in LESSON_KITS:
        return lesson_plan(kit_table(LESSON_KITS[name]))
    variant, seed = KITS[name]
    p = syn.variant(variant)
    if seed == NO_NOISE:
        return {k: (0.0 if k.startswith("noise_") else v) for k, v in p.items()}
    return p if seed is None else {**p, "seed": seed}


def _copy_project(dest: Path, root: Path = REPO_ROOT) -> None:
    dest.mkdir(parents=True)
    for name in COPY:
        src = root / name
        if src.is_dir():
            # copy2 keeps mtimes, so numba's on-disk cache of the simulator stays valid in the copy
            shutil.copytree(src, dest / name, copy_function=shutil.copy2,
                            ignore=shutil.ignore_patterns(".snakemake", "*.pyc", "__pycache__"))
        else:
            shutil.copy2(src, dest / name)


def _run(cmd: list[str], cwd: Path, timeout_s: float) -> str:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout_s)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])} ... failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n"
                           f"{proc.stderr[-3000:]}")
    return proc.stdout


def build_kit(project: Path, name: str, cycles_mirror: str | None) -> dict:
    """Write a kit of :data:`KITS` into the project copy, build its derived inputs and its truth."""
    from kitgen import synthetic as syn
    from kitgen import truth

    p = kit_table(name)
    syn.generate(project, p, variant=kit_variant(name))
    snakemake = str(Path(sys.executable).with_name("snakemake"))
    targets = [f"derived/{VEHICLE}/{t}" for t in TARGETS] + [f"derived/cycles/{c}.csv"
                                                            for c in ("udds", "hwfet", "us06", "la92")]
    cmd = [snakemake, *targets, "--cores", "1"]
    if cycles_mirror:
        cmd += ["--config", f"cycles_mirror={cycles_mirror}"]
    _run(cmd, project, 900)
    truth.write_truth(project / "truth", p)
    return p


def method_engine(project: Path, method: str, inertia: dict):
    """``engine.nc`` (a Dataset) of the kit in ``project`` gridded by ``method``: the engine rule's call."""
    from pipeline.derive.engine_map import build as em
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read
    from pipeline.workflow.config import DEFAULTS

    kit = load_kit(VEHICLE, project)
    df, meta = read(kit, "engine_map")
    wot, wmeta = read(kit, "wot_dyno")
    grid = em.GridSettings(**{**DEFAULTS.engine.grid_params(), "gridding_method": method})
    ratio = None
    if kit.config.engine.idle_fuel_g_per_s.instrument == "fuel_meter":
        ratio = json.loads((project / "derived" / VEHICLE / "parts" / "fuel_meter.json").read_text())[
            "fuel_meter_ratio"]
    r, _, _ = em.kit_engine_map(kit, df, wot, inertia=inertia, grid=grid, fuel_meter_ratio=ratio,
                                file=meta["file"], wot_file=wmeta["file"])
    return r.dataset


def simulate_phases(project: Path, folder: Path, *, runs: bool = False):
    """mpg per (cycle, phase) of the simulator run on one input folder (default settings); with ``runs``,
    also the runs (their traces)."""
    from pipeline.kit.schema import load_kit
    from pipeline.derive.simulation_setup import simulation_setup
    from simulate import inputs, results

    setup, params = inputs.setup_from_dict(simulation_setup(load_kit(VEHICLE, project)))
    derived = inputs.load_derived(folder, setup, params)
    vr = results.simulate_vehicle(derived, setup, params, project / "derived" / "cycles")
    if not results.closure_ok(vr.audit):
        raise RuntimeError(f"the energy audit does not close on {folder}")
    r = vr.results.assign(phase=vr.results["phase"].astype(str))
    g = r.groupby(["cycle", "phase"], sort=True)[["distance_mi", "fuel_gal"]].sum()
    mpg = g["distance_mi"] / g["fuel_gal"]
    return (mpg, vr.runs) if runs else mpg


def trace_map_error_pct(runs, ds, truth_ds) -> pd.Series:
    """Fuel along the true inputs' operating points, a map against the true map, per (cycle, phase) [%].

    The engine speed and torque of every trace row of the truth run where the
    map is read (fuel flowing), looked up bilinearly in both grids:
    :math:`100 (\\sum \\dot m_{map}(n_i, T_i) / \\sum \\dot m_{true}(n_i, T_i) - 1)`.
    It is the map's own error weighted by where the cycle runs the engine, free
    of the gear choices a different map makes.
    """
    from scipy.interpolate import RegularGridInterpolator

    def lookup(d):
        return RegularGridInterpolator((d["speed_rpm"].values, d["torque_Nm"].values), d["fuel_g_per_s"].values,
                                       bounds_error=False, fill_value=None)

    got, want = lookup(ds), lookup(truth_ds)
    out = {}
    for run in runs:
        tr = run.trace
        use = (tr["fuel_map_g_per_s"].to_numpy() > 0) & (tr["fuel_cut"].to_numpy() == 0)
        pts = np.c_[tr["engine_speed_rpm"].to_numpy(), tr["engine_torque_Nm"].to_numpy()]
        phase = np.searchsorted(np.asarray(run.phases_s)[1:-1], tr["time_s"].to_numpy(), side="right") + 1
        a, b = got(pts), want(pts)
        for k in np.unique(phase):
            m = use & (phase == k)
            out[(run.cycle, str(k))] = 100.0 * (a[m].sum() / b[m].sum() - 1.0)
    return pd.Series(out)


def held_out_points(p: dict) -> np.ndarray:
    """Engine points the stand never ran: midway between mapped speeds and between load set points."""
    from kitgen import synthetic as syn

    speeds = np.asarray(p["map_speeds_rpm"], dtype=float)
    pts = []
    for lo, hi in zip(speeds[:-1], speeds[1:]):
        n = 0.5 * (lo + hi)
        step = p["map_torque_step_low_Nm"] if hi <= p["map_dense_until_rpm"] else p["map_torque_step_high_Nm"]
        top = min(float(syn.max_torque_Nm(lo, p)), float(syn.max_torque_Nm(hi, p))) - p["map_full_load_gap_Nm"]
        t = p["map_min_torque_Nm"] + 0.5 * step
        while t <= top - 0.5 * step:
            pts.append((n, t))
            t += step
    return np.array(pts)


def map_errors_pct(ds, p: dict | None = None) -> dict[str, float]:
    """RMS and max |error| of a gridded fuel map against the true engine [% of true fuel].

    ``ds`` is an ``engine.nc`` Dataset (or a path to one); ``p`` the kit's table
    (default synth8's). Bilinear lookup of the grid (as the simulator does) at
    the held-out interior points; the grid's own nodes over the operating
    region.
    """
    import xarray as xr
    from scipy.interpolate import RegularGridInterpolator

    from kitgen import engine_model as em
    from kitgen import synthetic as syn

    p = syn.P if p is None else p
    if not isinstance(ds, xr.Dataset):
        with xr.open_dataset(ds, engine="netcdf4") as f:
            ds = f.load()
    e = syn.engine_parameters(p)
    to_vehicle = p["map_fuel"]["lhv_MJ_per_kg"] / p["vehicle_fuel"]["lhv_MJ_per_kg"]
    s, t, f = ds["speed_rpm"].values, ds["torque_Nm"].values, ds["fuel_g_per_s"].values
    interp = RegularGridInterpolator((s, t), f)
    pts = held_out_points(p)
    rel_held = interp(pts) / (np.asarray(em.fuel_rate_g_per_s(e, pts[:, 0], pts[:, 1])) * to_vehicle) - 1.0
    nn, tt = np.meshgrid(s, t, indexing="ij")
    region = ((nn >= p["idle_speed_rpm"]) & (nn <= max(p["map_speeds_rpm"])) & (tt > 0)
              & (tt <= np.asarray(syn.max_torque_Nm(nn, p))))
    truth = np.asarray(em.fuel_rate_g_per_s(e, nn[region], tt[region])) * to_vehicle
    rel_region = f[region] / truth - 1.0
    return {"held_out_rms_pct": 100 * float(np.sqrt(np.mean(rel_held**2))),
            "held_out_max_pct": 100 * float(np.abs(rel_held).max()),
            "held_out_mean_pct": 100 * float(np.mean(rel_held)), "held_out_n": int(len(pts)),
            "region_rms_pct": 100 * float(np.sqrt(np.mean(rel_region**2))),
            "region_mean_pct": 100 * float(np.mean(rel_region)),
            "region_max_pct": 100 * float(np.abs(rel_region).max()), "region_n": int(region.sum())}


def trace_map_error_by_region_pct(runs, ds, truth_ds, lowest_speed_rpm: float, lowest_torque_Nm: float
                                  ) -> dict[str, float]:
    """:func:`trace_map_error_pct` over every run at once, split by where the engine ran [% of all true fuel].

    Regions: ``below_speed`` (under the lowest mapped speed: idle and loaded idle, where the map
    is extrapolated), ``below_load`` (at or above it, under the lowest mapped load: between the
    motoring curve and the first firing points), ``between`` (the rest: between measured points).
    For each, its share of the true fuel and its contribution to the error (the three add up to the
    whole-run error).
    """
    from scipy.interpolate import RegularGridInterpolator

    def lookup(d):
        return RegularGridInterpolator((d["speed_rpm"].values, d["torque_Nm"].values), d["fuel_g_per_s"].values,
                                       bounds_error=False, fill_value=None)

    got, want = lookup(ds), lookup(truth_ds)
    diff = {"below_speed": 0.0, "below_load": 0.0, "between": 0.0}
    share = dict.fromkeys(diff, 0.0)
    total = 0.0
    for run in runs:
        tr = run.trace
        use = (tr["fuel_map_g_per_s"].to_numpy() > 0) & (tr["fuel_cut"].to_numpy() == 0)
        n, t = tr["engine_speed_rpm"].to_numpy()[use], tr["engine_torque_Nm"].to_numpy()[use]
        a, b = got(np.c_[n, t]), want(np.c_[n, t])
        region = np.where(n < lowest_speed_rpm - 5.0, "below_speed", np.where(t < lowest_torque_Nm, "below_load",
                                                                              "between"))
        for k in diff:
            diff[k] += float((a - b)[region == k].sum())
            share[k] += float(b[region == k].sum())
        total += float(b.sum())
    return {**{f"{k}_share_pct": 100.0 * v / total for k, v in share.items()},
            **{f"{k}_error_pct": 100.0 * v / total for k, v in diff.items()}}


#: perturbations of the true engine's torque curves far below any stand's resolution (variable, offset [Nm]):
#: a phase whose mpg moves by more than :data:`KNIFE_EDGE_PCT` under one of them sits on a decision (a shift
#: or lockup choice that flips with any change of input), so its error against the truth says nothing of a map
TRUTH_NUDGES = (("max_torque_Nm", 0.1), ("max_torque_Nm", -0.1), ("motoring_torque_Nm", 0.05),
                ("motoring_torque_Nm", -0.05))
KNIFE_EDGE_PCT = 0.05


def truth_jitter_pct(project: Path, mpg_truth: pd.Series) -> pd.Series:
    """Per (cycle, phase): the largest mpg change of the true inputs under :data:`TRUTH_NUDGES` [%].

    Each nudge is the truth's ``engine.nc`` with one curve moved by a constant (0.1 Nm of max torque,
    0.05 Nm of motoring torque: a thousandth of the torques, below what a stand resolves), simulated as
    the truth is. A phase that jumps under such a nudge has no stable truth to score a map against.
    """
    import xarray as xr

    from pipeline.provenance import write_netcdf

    with xr.open_dataset(project / "truth" / "engine.nc", engine="netcdf4") as f:
        truth_engine = f.load()
    worst = pd.Series(0.0, index=mpg_truth.index)
    for i, (var, offset_Nm) in enumerate(TRUTH_NUDGES):
        folder = project / "inputs" / "truth_nudge" / str(i)
        folder.mkdir(parents=True)
        for f in INPUTS:
            shutil.copy2(project / "truth" / f, folder / f)
        ds = truth_engine.copy(deep=True)
        ds[var] = ds[var] + offset_Nm
        (folder / "engine.nc").unlink()
        write_netcdf(folder / "engine.nc", ds)
        moved = (100.0 * (simulate_phases(project, folder) / mpg_truth - 1.0)).abs()
        worst = np.maximum(worst, moved.reindex(mpg_truth.index))
    return worst


def compare_kit(name: str, methods: list[str], cycles_mirror: str | None, work: Path
                ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One kit: map errors per method, and mpg per phase per method (engine swapped; all derived)."""
    from pipeline.errors import PipelineError
    from pipeline.provenance import write_netcdf

    project = work / name.replace(" ", "_")
    _copy_project(project)
    p = build_kit(project, name, cycles_mirror)
    true_inertia = json.loads((project / "truth" / "vehicle.json").read_text())["inertia"]
    derived_inertia = json.loads((project / "derived" / VEHICLE / "parts" / "inertia.json").read_text())["inertia"]
    import xarray as xr

    mpg_truth, truth_runs = simulate_phases(project, project / "truth", runs=True)
    with xr.open_dataset(project / "truth" / "engine.nc", engine="netcdf4") as f:
        truth_engine = f.load()
    jitter = truth_jitter_pct(project, mpg_truth)
    maps, rows = [], []
    for m in methods:
        try:
            method_engine(project, m, true_inertia)
        except PipelineError as e:  # a method that cannot grid this kit is reported, not scored
            print(f"{name}: {m} refused: {e}", file=sys.stderr, flush=True)
            continue
        folders = {}
        for label, base, inertia in (("swap", project / "truth", true_inertia),
                                     ("derived", project / "derived" / VEHICLE, derived_inertia)):
            folder = project / "inputs" / m / label
            folder.mkdir(parents=True)
            for f in INPUTS:
                shutil.copy2(base / f, folder / f)
            ds = method_engine(project, m, inertia)
            write_netcdf(folder / "engine.nc", ds)
            folders[label] = folder
            if label == "swap":
                along = trace_map_error_pct(truth_runs, ds, truth_engine)
        swapped = project / "inputs" / m / "swap" / "engine.nc"
        with xr.open_dataset(swapped, engine="netcdf4") as f:
            split = trace_map_error_by_region_pct(truth_runs, f.load(), truth_engine, min(p["map_speeds_rpm"]),
                                                  p["map_min_torque_Nm"])
        maps.append({"kit": name, "method": m, **map_errors_pct(swapped, p), **split})
        mpg = {label: simulate_phases(project, folder) for label, folder in folders.items()}
        for (cycle, phase), truth in mpg_truth.items():
            rows.append({"kit": name, "method": m, "cycle": cycle, "phase": phase, "mpg_truth": truth,
                         "truth_jitter_pct": float(jitter[(cycle, phase)]),
                         "trace_fuel_error_pct": float(along[(cycle, phase)]),
                         "swap_error_pct": 100.0 * (mpg["swap"][(cycle, phase)] / truth - 1.0),
                         "derived_error_pct": 100.0 * (mpg["derived"][(cycle, phase)] / truth - 1.0)})
    return pd.DataFrame(maps), pd.DataFrame(rows)


def summary(maps: pd.DataFrame, mpg: pd.DataFrame) -> pd.DataFrame:
    """Per method over every kit: map RMS and max (worst kit), and phase mpg mean, worst and sign split."""
    out = {}
    for m, g in mpg.groupby("method", sort=False):
        mm = maps.loc[maps["method"] == m]
        row = {"held_out_rms_pct": float(np.sqrt(np.mean(mm["held_out_rms_pct"] ** 2))),
               "held_out_max_pct": float(mm["held_out_max_pct"].max()),
               "region_rms_pct": float(np.sqrt(np.mean(mm["region_rms_pct"] ** 2))),
               "region_mean_pct": float(mm["region_mean_pct"].mean())}
        row["trace_fuel_mean_pct"] = float(g["trace_fuel_error_pct"].mean())
        for col, label in (("swap_error_pct", "swap"), ("derived_error_pct", "derived")):
            e = g[col].to_numpy(float)
            row.update({f"{label}_mean_pct": float(e.mean()), f"{label}_worst_pct": float(e[np.argmax(np.abs(e))]),
                        f"{label}_split": f"{int((e > 0).sum())}+/{int((e < 0).sum())}-"})
        if "truth_jitter_pct" in g:
            # the same, over the phases whose truth is stable (no decision flips under TRUTH_NUDGES)
            steady = g["truth_jitter_pct"].to_numpy(float) <= KNIFE_EDGE_PCT
            e = g.loc[steady, "swap_error_pct"].to_numpy(float)
            row.update({"knife_edge_phases": int((~steady).sum()), "steady_swap_mean_pct": float(e.mean()),
                        "steady_swap_worst_pct": float(e[np.argmax(np.abs(e))])})
        out[m] = row
    return pd.DataFrame(out).T


def markdown(df: pd.DataFrame, index_name: str = "") -> str:
    """A DataFrame as a Markdown table, floats to three decimals."""
    cols = [index_name or " / ".join(str(n) for n in df.index.names if n) or " "] + [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for idx, row in df.iterrows():
        key = " ".join(str(i) for i in idx) if isinstance(idx, tuple) else str(idx)
        cells = [f"{v:.0f}" if str(c).endswith("_n") else f"{v:.3f}" if isinstance(v, float) else str(v)
                 for c, v in zip(df.columns, row.tolist())]
        lines.append("| " + " | ".join([key, *cells]) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    from pipeline.derive.engine_map.gridding import GRIDDING_METHODS

    parser = argparse.ArgumentParser(prog="python -m kitgen.compare_gridding", description=__doc__.splitlines()[0])
    parser.add_argument("--cycles-mirror", default=None, help="folder of EPA schedules (udds.csv, ...)")
    parser.add_argument("--methods", nargs="+", default=list(GRIDDING_METHODS), choices=list(GRIDDING_METHODS))
    parser.add_argument("--kits", nargs="+", default=list(KITS), choices=[*KITS, *LESSON_KITS])
    parser.add_argument("--out", type=Path, default=None, help="write the tables as <out>_map.csv, <out>_mpg.csv")
    args = parser.parse_args(argv)
    mirror = str(Path(args.cycles_mirror).resolve()) if args.cycles_mirror else None
    t0 = time.perf_counter()
    maps, mpg = [], []
    with tempfile.TemporaryDirectory(prefix="compare_gridding_") as tmp:
        for name in args.kits:
            a, b = compare_kit(name, args.methods, mirror, Path(tmp))
            maps.append(a)
            mpg.append(b)
            print(f"{name}: done at {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    maps, mpg = pd.concat(maps, ignore_index=True), pd.concat(mpg, ignore_index=True)
    print(f"Kits: {', '.join(args.kits)}; {len(mpg) // len(args.methods)} phases per method.\n")
    print("Per method, over every kit (map RMS over kits; max: the worst kit's; mpg: derived against true inputs,\n"
          "'swap' = only engine.nc derived, 'derived' = every input derived) [%]\n")
    print(markdown(summary(maps, mpg), "method"))
    print("\nFuel map against the true engine, per kit [% of true fuel]\n")
    print(markdown(maps.set_index(["kit", "method"])))
    print("\nmpg per phase, engine.nc swapped into the true inputs [%]\n")
    print(markdown(mpg.pivot_table(index=["kit", "cycle", "phase"], columns="method", values="swap_error_pct",
                                   sort=False)[args.methods]))
    cols = [c for c in maps.columns if c.endswith("_error_pct") and not c.startswith("held")]
    print("\nfuel along the true inputs' operating points, all runs, by region: contribution to the error "
          "[% of all true fuel]\n")
    print(markdown(maps.groupby("method", sort=False)[cols].mean(), "method (mean over kits)"))
    print(markdown(maps.set_index(["kit", "method"])[[c for c in maps.columns if c.endswith("_share_pct")] + cols]))
    edge = mpg.loc[mpg["truth_jitter_pct"] > KNIFE_EDGE_PCT].drop_duplicates(["kit", "cycle", "phase"])
    print(f"\nphases on a decision: the true inputs' mpg moves by more than {KNIFE_EDGE_PCT} % when a torque curve "
          "of the true engine is nudged (TRUTH_NUDGES) [%]\n")
    print(markdown(edge.set_index(["kit", "cycle", "phase"])[["truth_jitter_pct"]]) if len(edge) else "none")
    print("\nfuel along the true inputs' operating points, map against true map [%]\n")
    print(markdown(mpg.pivot_table(index=["kit", "cycle", "phase"], columns="method", values="trace_fuel_error_pct",
                                   sort=False)[args.methods]))
    print(f"\nrun time {time.perf_counter() - t0:.0f} s")
    if args.out:
        maps.to_csv(f"{args.out}_map.csv", index=False)
        mpg.to_csv(f"{args.out}_mpg.csv", index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
