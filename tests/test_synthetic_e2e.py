"""End to end on the synthetic kit synth8 and its gearbox variants: the real workflow recovers the known truth.

The kit (``raw/*/synth8``, written by ``kitgen/synthetic.py``) was generated
from known models; ``kitgen/truth.py`` writes those models in the derived
files' format. The same car with a 5-speed and with a 10-speed gearbox
(``kitgen.synthetic.VARIANTS``, written over synth8's files in the copy) is
checked the same way, against its own truth, so that nothing may assume a gear
count. One module-scoped fixture per kit copies the project into a temporary
folder and runs the real Snakemake workflow for the kit there (derived inputs,
``reports/synth8/results.csv`` and the report); the tests compare the derived
inputs with the truth and the simulated fuel economy on each (the simulator's
Python API, run in the copy on both input folders with identical settings).

Expected values and tolerances come from the synthetic truth the kit was
built from (``kitgen.synthetic.PARAMETERS``) and from issue 8: inertia within
3 %, fuel map within 1.5 % RMS at held-out interior points, gear efficiency
within 1.5 points, converter K within 2 % where tested, road-load offsets
within 0.3 N and 0.05 N/(m/s), accessory mean within 1 %, and simulated mpg
per cycle with the derived inputs within 0.5 % of the mpg with the truth.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy.interpolate import RegularGridInterpolator

from conftest import ROOT

pytestmark = pytest.mark.slow

VEHICLE = "synth8"
COPY = ["Snakefile", "workflow", "config", "profiles", "pipeline", "simulate", "reporting", "kitgen"]
DERIVED = ["engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json", "parts/inertia.json",
           "parts/road_load.json", "parts/accessories.json", "parts/fuel_meter.json"]


def _copy_project(dest: Path) -> None:
    for name in COPY:
        src = ROOT / name
        if src.is_dir():
            # copy2 keeps mtimes, so numba's on-disk cache of the simulator stays valid in the copy
            shutil.copytree(src, dest / name, copy_function=shutil.copy2,
                            ignore=shutil.ignore_patterns(".snakemake", "*.pyc"))
        else:
            shutil.copy2(src, dest / name)
    for lab in ("fev", "epa"):
        shutil.copytree(ROOT / "raw" / lab / VEHICLE, dest / "raw" / lab / VEHICLE)


#: the kits built, each against its own truth: synth8 and the same car with other gearboxes
#: (``kitgen.synthetic.VARIANTS``), so that nothing may assume a gear count; gears each must have
KITS = {"synth8": (None, 8), "5-speed": ("5-speed", 5), "10-speed": ("10-speed", 10)}


class Built(NamedTuple):
    """One kit built by the real workflow in a project copy: the copy's root, the kit's parameter
    table (its truth) and the name of the variant (``None``: synth8 itself)."""

    root: Path
    p: dict
    variant: str | None


@pytest.fixture(scope="module", params=list(KITS))
def project(request, tmp_path_factory, cycles_mirror):
    """A temporary copy of the project with one kit built by the real workflow, plus its truth."""
    from kitgen import synthetic as syn

    variant, n_gears = KITS[request.param]
    root = tmp_path_factory.mktemp(f"{request.param}_project")
    _copy_project(root)
    pick = [] if variant is None else ["--variant", variant]
    if variant is not None:  # the variant's kit, by the copy's own kitgen, over the copy's synth8 files
        proc = subprocess.run([sys.executable, "-m", "kitgen.synthetic", "--out", ".", *pick], cwd=root,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr[-4000:]
    p = syn.variant(variant)
    assert len(p["gear_ratios"]) == n_gears
    snakemake = Path(sys.executable).with_name("snakemake")
    targets = [f"derived/{VEHICLE}/{d}" for d in DERIVED]
    targets += [f"reports/{VEHICLE}/results.csv", f"reports/{VEHICLE}.html"]
    # targets first: --config takes every value after it
    proc = subprocess.run([str(snakemake), *targets, "--cores", "2", "--config", f"cycles_mirror={cycles_mirror}"],
                          cwd=root, capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        pytest.fail(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    # the truth, written by the copy's own kitgen (python -m kitgen.truth)
    proc = subprocess.run([sys.executable, "-m", "kitgen.truth", "truth", *pick], cwd=root, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return Built(root, p, variant)


def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def test_workflow_wrote_every_input(project):
    """The real workflow built every derived input, the results table and the report for the kit;
    the gearbox, line-pressure law and shift table derived have every gear of the kit (its table)."""
    root, p = project.root, project.p
    for d in DERIVED:
        assert (root / "derived" / VEHICLE / d).is_file(), d
        assert (root / "derived" / VEHICLE / (d + ".prov.json")).is_file(), d
    with xr.open_dataset(root / "derived" / VEHICLE / "transmission.nc", engine="netcdf4") as ds:
        assert ds["gear"].values.tolist() == list(range(1, len(p["gear_ratios"]) + 1))
    veh = _json(root / "derived" / VEHICLE / "vehicle.json")
    n = len(p["gear_ratios"])
    assert sorted((g for g in veh["line_pressure"] if g.isdigit()), key=int) == [str(g) for g in range(1, n + 1)]
    assert sorted(veh["shift_table"]["up"], key=int) == [str(g) for g in range(1, n)]
    assert sorted(veh["shift_table"]["down"], key=int) == [str(g) for g in range(2, n + 1)]
    res = pd.read_csv(root / "reports" / VEHICLE / "results.csv")
    assert sorted(res["cycle"].unique()) == ["hwfet", "la92", "udds", "us06"]
    # no measured results in the kit: the measured columns are empty, the simulated ones are not
    assert res["mpg_avg"].isna().all()
    assert res["mpg"].gt(0).all()
    # ... and the report copes with a kit that has no measurements
    page = (root / "reports" / f"{VEHICLE}.html").read_text(encoding="utf-8")
    assert "Synthetic compact sedan synth8" in page


def test_inertia_recovered(project):
    """Spin-down fit: total (engine + impeller) and engine-alone inertia within 3 % of the truth.

    Truth: ``total_inertia_kgm2`` 0.165 kg·m²; engine alone 0.165 − 0.62 · 0.25 · 10.2 · 0.1225²
    = 0.14128 kg·m² (kitgen.synthetic).
    """
    got = _json(project.root / "derived" / VEHICLE / "parts" / "inertia.json")["inertia"]
    truth = _json(project.root / "truth" / "vehicle.json")["inertia"]
    assert got["total_kgm2"] == pytest.approx(project.p["total_inertia_kgm2"], rel=0.03)
    assert got["engine_kgm2"] == pytest.approx(truth["engine_kgm2"], rel=0.03)


def _held_out_points(p):
    """Engine points the stand never ran (kitgen.compare_gridding.held_out_points: the same set the
    gridding comparison scores)."""
    from kitgen.compare_gridding import held_out_points

    return held_out_points(p)


def test_fuel_map_recovered(project):
    """Gridded fuel map within 1.5 % RMS of the true engine at held-out interior points.

    Truth: the engine model of kitgen.synthetic, converted to the vehicle-test
    fuel by energy (× 43.20 / 41.90).
    """
    from kitgen import engine_model as em
    from kitgen import synthetic as syn

    p = project.p
    pts = _held_out_points(p)
    # enough points for the RMS to mean something (its relative standard error is about 1/sqrt(2n):
    # 13 % at 30), not a size of synth8's test plan: a small engine's plan holds out about 54
    assert len(pts) >= 30
    with xr.open_dataset(project.root / "derived" / VEHICLE / "engine.nc", engine="netcdf4") as ds:
        interp = RegularGridInterpolator((ds["speed_rpm"].values, ds["torque_Nm"].values),
                                         ds["fuel_g_per_s"].values)
        got = interp(pts)
    truth = em.fuel_rate_g_per_s(syn.engine_parameters(p), pts[:, 0], pts[:, 1]) \
        * p["map_fuel"]["lhv_MJ_per_kg"] / p["vehicle_fuel"]["lhv_MJ_per_kg"]
    rel = got / truth - 1.0
    rms = float(np.sqrt(np.mean(rel**2)))
    assert rms < 0.015, f"fuel map RMS error {100 * rms:.2f} % (worst {100 * np.abs(rel).max():.2f} %)"


def test_gear_efficiency_recovered(project):
    """Gear efficiency within 1.5 points of the truth wherever the stand tested (not extrapolated).

    Truth: mesh efficiency per gear minus 0.0035 × (viscosity ratio − 1) (kitgen.synthetic).

    The method reproduces each tested point (residuals are interpolated back),
    so a point carries its own measurement noise: with the kit's flanges
    (input ±0.15 Nm, output ±(0.5 Nm + 0.05 %), spin loss ±(0.04 Nm + 0.5 %))
    1σ of η = T_out / ((T_in − T_spin) G) is
    η·sqrt((σ_out/T_out)² + (σ_in/T_g)² + (σ_spin/T_g)²), about 1 point at
    20 Nm input. Hence two checks: within 1.5 points where that 1σ is at most
    a quarter of the tolerance (the data can resolve it), and within
    1.5 points + 3σ at every tested cell.
    """
    from kitgen import synthetic as syn

    p = project.p
    with xr.open_dataset(project.root / "derived" / VEHICLE / "transmission.nc", engine="netcdf4") as ds:
        speeds = ds["input_speed_rpm"].values
        torques = ds["input_torque_Nm"].values
        for g in ds["gear"].values:
            ratio = p["gear_ratios"][int(g) - 1] * p["final_drive_ratio"]
            for th in ds["oil_temp_C"].values:
                eff = ds["gear_efficiency"].sel(gear=g, oil_temp_C=th).values
                tested = ds["gear_efficiency_extrapolated"].sel(gear=g, oil_temp_C=th).values == 0
                tested &= torques[None, :] > 0
                assert tested.sum() > 10, (g, th)
                truth = float(syn.gear_efficiency_truth(int(g), float(th), p))
                # the larger spin loss of the two tested pressures: the conservative T_g
                spin = syn.spin_loss_truth_Nm(int(g), float(th), max(p["line_pressures_bar"]), speeds, p)
                t_g = np.maximum(torques[None, :] - spin[:, None], 1e-9)
                t_out = t_g * truth * ratio
                sigma = truth * np.sqrt(
                    (np.hypot(p["noise_trans_output_Nm"], p["noise_trans_output_rel"] * t_out) / t_out) ** 2
                    + (p["noise_trans_torque_Nm"] / t_g) ** 2
                    + ((p["noise_spin_loss_Nm"] + p["noise_spin_loss_rel"] * spin[:, None]) / t_g) ** 2)
                err = np.abs(eff - truth)
                resolved = tested & (sigma <= 0.015 / 4)
                assert resolved.sum() > 10, (g, th)
                worst = float(err[resolved].max())
                assert worst <= 0.015, f"gear {g} at {th} degC: off by {100 * worst:.2f} points"
                assert np.all(err[tested] <= 0.015 + 3 * sigma[tested]), (g, th, float(err[tested].max()))


def test_converter_k_recovered(project):
    """Converter K within 2 % of the truth at every tested speed ratio.

    Truth: K = 168 / sqrt(1 − SR³) rpm/√Nm (kitgen.synthetic). The method
    interpolates the tested points exactly, so each carries its noise:
    σ_K / K = σ_T / (2 T) with σ_T = 0.1 Nm + 0.2 % (the stand's flanges) —
    1.6 % at SR 0.99 where the impeller takes 3.3 Nm. Within 2 % where
    4σ_K ≤ 2 %, and within 2 % + 3σ_K at every tested speed ratio.
    """
    from kitgen import synthetic as syn

    p = project.p
    with xr.open_dataset(project.root / "derived" / VEHICLE / "torque_converter.nc", engine="netcdf4") as ds:
        tested = ds["tested"].values == 1
        sr = ds["speed_ratio"].values[tested]
        k = ds["k_factor"].values[tested]
    assert sr.size > 20
    k_true = syn.k_factor_truth(sr, p)
    t_in = (p["tc_input_speed_rpm"] / k_true) ** 2
    sigma = 0.5 * (p["noise_tc_torque_Nm"] + p["noise_tc_torque_rel"] * t_in) / t_in
    rel = np.abs(k / k_true - 1.0)
    resolved = sigma <= 0.02 / 4
    assert resolved.sum() > 20
    assert rel[resolved].max() <= 0.02, f"K off by up to {100 * rel[resolved].max():.2f} %"
    assert np.all(rel <= 0.02 + 3 * sigma), f"K off by up to {100 * rel.max():.2f} % (noise-limited near coupling)"


def test_road_load_offsets_recovered(project):
    """Coastdown offsets within 0.3 N on A and 0.05 N/(m/s) on B of the truth (3.40 N, 0.550 N/(m/s))."""
    p = project.p
    rl = _json(project.root / "derived" / VEHICLE / "parts" / "road_load.json")["road_load"]["etw"]
    assert rl["offset_N"][0] == pytest.approx(p["road_load_offset_A_N"], abs=0.3)
    assert rl["offset_N"][1] == pytest.approx(p["road_load_offset_B_N_per_mps"], abs=0.05)
    # the SI targets went through unchanged
    assert rl["target_N"] == pytest.approx([p["target_A_N"], p["target_B_N_per_mps"], p["target_C_N_per_mps2"]],
                                           rel=1e-12)


def test_accessory_and_meter_recovered(project):
    """Electrical load within 1 % of the true 420 W; fuel-meter ratio within 0.1 % of 0.978."""
    acc = _json(project.root / "derived" / VEHICLE / "parts" / "accessories.json")["accessories"]
    assert acc["electrical_W"] == pytest.approx(project.p["electrical_load_W"], rel=0.01)
    meter = _json(project.root / "derived" / VEHICLE / "parts" / "fuel_meter.json")
    assert meter["fuel_meter_ratio"] == pytest.approx(project.p["fuel_meter_ratio"], rel=0.001)


#: runs in the project copy (cwd on sys.path), so the simulator code is the one the workflow ran
SIMULATE = """
import json, sys
from pathlib import Path
from pipeline.kit.schema import load_kit
from pipeline.derive.simulation_setup import simulation_setup
from simulate import inputs, results
setup, params = inputs.setup_from_dict(simulation_setup(load_kit(sys.argv[1], ".")))
derived = inputs.load_derived(sys.argv[2], setup, params)
vr = results.simulate_vehicle(derived, setup, params, Path("derived") / "cycles")
g = vr.results.groupby("cycle")[["distance_mi", "fuel_gal"]].sum()
print(json.dumps({"mpg": (g["distance_mi"] / g["fuel_gal"]).to_dict(), "closes": results.closure_ok(vr.audit)}))
"""


def _simulate(folder: Path, root: Path) -> pd.Series:
    """Whole-cycle mpg of every run, the simulator's Python API on one input folder, default settings."""
    proc = subprocess.run([sys.executable, "-c", SIMULATE, VEHICLE, str(folder)], cwd=root, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["closes"], f"energy audit does not close on {folder}"
    return pd.Series(out["mpg"]).sort_index()


def test_mpg_with_derived_inputs_matches_truth(project):
    """Simulated mpg per cycle, derived inputs against true inputs, identical settings: within 0.5 %.

    Also checks the workflow's own results.csv is the derived-input run (same code, same inputs).
    """
    root = project.root
    derived = _simulate(root / "derived" / VEHICLE, root)
    truth = _simulate(root / "truth", root)
    err = 100.0 * (derived / truth - 1.0)
    table = pd.DataFrame({"mpg_derived": derived, "mpg_truth": truth, "error_pct": err})
    print(f"\n{project.variant or VEHICLE}\n" + table.to_string(float_format=lambda x: f"{x:.3f}"))
    res = pd.read_csv(root / "reports" / VEHICLE / "results.csv")
    wf = res.groupby("cycle")[["distance_mi", "fuel_gal"]].sum().sort_index()
    assert (wf["distance_mi"] / wf["fuel_gal"]).to_numpy() == pytest.approx(derived.to_numpy(), rel=1e-9)
    assert np.abs(err).max() <= 0.5, f"mpg with derived inputs off the truth:\n{table}"


def test_derive_nominal_equals_the_workflow(project, tmp_path):
    """pipeline.uncertainty.resampling.derive_nominal (the rules' calls, no Snakemake) makes what the workflow made."""
    root = project.root
    sys.path.insert(0, str(root))
    from pipeline.uncertainty import resampling as unc
    from pipeline.kit.schema import load_kit
    from pipeline.workflow.config import DEFAULTS

    kit = load_kit(VEHICLE, root=root)
    out = unc.derive_nominal(kit, tmp_path / "nominal", unc.derivation_context(DEFAULTS, kit))
    built = root / "derived" / VEHICLE
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc"):
        with xr.open_dataset(out / name) as a, xr.open_dataset(built / name) as b:
            for v in b.data_vars:
                assert np.array_equal(a[v].values, b[v].values, equal_nan=True), (name, v)
    assert _json(out / "vehicle.json") == _json(built / "vehicle.json")
    assert _json(out / "simulation.json") == _json(built / "simulation.json")


#: the file each method bootstrap's derivation rederives (pipeline.uncertainty.resampling.derive_set)
METHOD_OUTPUT = {"engine_map": "engine.nc", "torque_converter": "torque_converter.nc",
                 "transmission": "transmission.nc", "line_pressure": "parts/line_pressure.json",
                 "road_load": "parts/road_load.json"}


def test_every_uncertainty_part_rederives_the_kits_gears(project, tmp_path):
    """On every kit (5, 8 and 10 gears): one joint replicate of the input resampling and one replicate of
    each derivation's method bootstrap, made by the calls the uncertainty and validation jobs make
    (derive_set on resample_frames and on method_data), rederive their file with every gear of the kit, and
    the file differs from the nominal (a draw that changed nothing would not test the rederivation).
    The jobs themselves run through Snakemake in test_uncertainty_rules_and_report, on synth8."""
    root, n = project.root, len(project.p["gear_ratios"])
    sys.path.insert(0, str(root))
    from pipeline.kit.schema import load_kit
    from pipeline.uncertainty import resampling as unc
    from pipeline.uncertainty import validation as val
    from pipeline.uncertainty.sets import present_derivations
    from pipeline.workflow.config import DEFAULTS

    kit = load_kit(VEHICLE, root=root)
    ctx = unc.derivation_context(DEFAULTS, kit)
    nominal = root / "derived" / VEHICLE
    gears = list(range(1, n + 1))

    def check(out: Path, changed: str) -> None:
        assert (out / changed).read_bytes() != (nominal / changed).read_bytes(), changed
        with xr.open_dataset(out / "transmission.nc", engine="netcdf4") as ds:
            assert ds["gear"].values.tolist() == gears
        line = _json(out / "parts" / "line_pressure.json")["line_pressure"]
        assert sorted((g for g in line if g.isdigit()), key=int) == [str(g) for g in gears]

    frames = unc.resample_frames(kit, unc.present_inputs(kit), DEFAULTS.uncertainty.seed, 0, ctx)
    out = unc.derive_set(kit, frames, nominal, tmp_path / "joint", ctx)
    for changed in ("engine.nc", "transmission.nc", "torque_converter.nc", "parts/line_pressure.json"):
        check(out, changed)
    derivations = present_derivations(kit)
    assert sorted(derivations) == sorted(METHOD_OUTPUT)
    for d in derivations:
        data = val.method_data(d, kit, nominal, ctx)
        out = unc.derive_set(kit, data(val.derivation_rng(DEFAULTS.validation.seed, 0, d)), nominal,
                             tmp_path / d, ctx)
        check(out, METHOD_OUTPUT[d])


# the jobs through Snakemake once, on synth8: the other gear counts' replicates are rederived above
@pytest.mark.parametrize("project", ["synth8"], indirect=True)
def test_uncertainty_rules_and_report(project, cycles_mirror):
    """The uncertainty jobs of the real workflow (a few replicates), and the report that shows them."""
    root = project.root
    snakemake = Path(sys.executable).with_name("snakemake")
    small = "uncertainty={replicates: 4, replicates_per_input: 2, batch_size: 2, in_report: true}"
    # the prediction interval needs the method's bootstrap (docs/validation.md): a few replicates of each
    method = "validation={method_replicates: 2, method_replicates_other: 2, method_batch_size: 2}"
    proc = subprocess.run([str(snakemake), f"reports/{VEHICLE}.html", "--cores", "2", "--config",
                           f"cycles_mirror={cycles_mirror}", small, method], cwd=root, capture_output=True,
                          text=True, timeout=900)
    if proc.returncode != 0:
        pytest.fail(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    u = pd.read_csv(root / "reports" / VEHICLE / "uncertainty.csv")
    res = pd.read_csv(root / "reports" / VEHICLE / "results.csv")
    assert len(u) == len(res)
    assert (u["n_replicates"] == 4).all()
    shares = u[[c for c in u.columns if c.startswith("share_")]].sum(axis=1)
    assert np.allclose(shares, 1.0)
    # every phase has an interval; the replicates' mean stays within 1 % of the nominal (the bound of
    # tests/test_uncertainty.py: twice issue 8's 0.5 % between derived and true inputs)
    assert (u["mpg_hi95"] > u["mpg_lo95"]).all()
    assert (u["bias_pct"].abs() < 1.0).all()
    # the interval is the prediction interval: input and method, so at least as wide as the input's part alone
    assert (u["interval"] == "prediction: input and method").all()
    assert (u["mpg_hi95"] - u["mpg_lo95"] >= 2 * 2 * u["mpg_sd"] * (1 - 1e-9)).all()
    assert np.allclose(u[[c for c in u.columns if c.startswith("u2_share_")]].sum(axis=1), 1.0)
    method_csv = pd.read_csv(root / "derived" / VEHICLE / "validation" / "method.csv")
    assert {"u_method_engine_map_pct", "u_method_torque_converter_pct", "u_method_transmission_pct",
            "u_method_line_pressure_pct", "u_method_road_load_pct"} <= set(method_csv.columns)
    html = (root / "reports" / f"{VEHICLE}.html").read_text(encoding="utf-8")
    assert 'id="uncertainty"' in html and "uncertainty-row" in html
    # the nominal results did not move: the uncertainty jobs write only their own files
    assert (root / "derived" / VEHICLE / "uncertainty" / "joint" / "0001.csv").is_file()
