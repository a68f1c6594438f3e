"""The synthetic kit synth8 and its truth writer: valid, reproducible, self-consistent (fast).

Expected values come from the synthetic truth itself (``kitgen.synthetic.PARAMETERS``)
or from the kit contract (``docs/kit.md``); the slow end-to-end comparison with the
pipeline's derived inputs is ``tests/test_synthetic_e2e.py``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from pydantic import BaseModel

from conftest import ROOT

VEHICLE = "synth8"


def _kit_files(root: Path) -> dict[str, bytes]:
    out = {}
    for lab in ("fev", "epa"):
        for p in sorted((root / "raw" / lab / VEHICLE).glob("*")):
            out[f"{lab}/{p.name}"] = p.read_bytes()
    return out


def test_kit_validates_with_pipeline_check():
    """``python -m pipeline check synth8`` accepts the committed kit; test_results.csv is absent on purpose."""
    proc = subprocess.run([sys.executable, "-m", "pipeline", "check", VEHICLE], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"{VEHICLE}: kit is valid" in proc.stdout
    assert "FAIL" not in proc.stdout and "MISS" not in proc.stdout
    assert not (ROOT / "raw" / "epa" / VEHICLE / "test_results.csv").exists()


def test_regeneration_is_byte_identical(tmp_path):
    """``python -m kitgen.synthetic --out TMP`` writes exactly the committed bytes, file for file."""
    proc = subprocess.run([sys.executable, "-m", "kitgen.synthetic", "--out", str(tmp_path)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    fresh, committed = _kit_files(tmp_path), _kit_files(ROOT)
    assert sorted(fresh) == sorted(committed)
    changed = [name for name in fresh if fresh[name] != committed[name]]
    assert not changed, f"regenerated files differ from the committed kit: {changed}"


def _write_and_check_variant(root: Path, variant: str) -> None:
    """``python -m kitgen.synthetic --variant V --out ROOT``, then ``pipeline check`` accepts the kit there."""
    proc = subprocess.run([sys.executable, "-m", "kitgen.synthetic", "--out", str(root), "--variant", variant],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run([sys.executable, "-m", "pipeline", "check", VEHICLE, "--root", str(root)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"{VEHICLE}: kit is valid" in proc.stdout


@pytest.mark.parametrize("variant, n_gears", [("5-speed", 5), ("10-speed", 10)])
def test_variant_kit_validates_and_lists_its_own_table(tmp_path, variant, n_gears):
    """``python -m kitgen.synthetic --variant V`` writes a kit that ``pipeline check`` accepts, with V's gears
    in ``vehicle.yaml`` and V's rows (not synth8's) in ``provenance.yaml``; rows V does not set stay synth8's."""
    from kitgen import synthetic as syn

    _write_and_check_variant(tmp_path, variant)
    epa = tmp_path / "raw" / "epa" / VEHICLE
    gears = yaml.safe_load((epa / "vehicle.yaml").read_text())["transmission"]["gear_ratios"]["value"]
    assert len(gears) == n_gears
    rows = {r["name"]: r["value"] for r in yaml.safe_load((epa / "provenance.yaml").read_text())["parameters"]}
    p = syn.variant(variant)
    assert rows["gear_ratios"] == p["gear_ratios"] != syn.P["gear_ratios"]
    set_here = {r.name for r in syn.VARIANTS[variant]}
    assert {k for k in syn.P if p[k] != syn.P[k]} == set_here
    for name in ("gear_ratios", "mesh_efficiency", "gear_drag_Nm_per_krpm", "line_pressure_base_bar",
                 "line_pressure_slope_bar_per_Nm", "trans_max_input_speed_rpm", "spin_max_input_speed_rpm"):
        assert len(p[name]) == n_gears, name
    assert len(p["upshift_speed_pedal100_rpm"]) == n_gears - 1


@pytest.mark.parametrize("variant", ["turbo-1.5", "na-3.5"])
def test_engine_variant_kit_validates_with_its_own_engine(tmp_path, variant):
    """``--variant turbo-1.5`` / ``na-3.5`` (``kitgen.synthetic.ENGINE_VARIANTS``) write a kit ``pipeline check``
    accepts, whose vehicle.yaml states the variant's displacement and whose provenance lists its rows
    (engine rows synth8 has none for after synth8's); synth8's gearbox is kept."""
    from kitgen import synthetic as syn

    _write_and_check_variant(tmp_path, variant)
    epa = tmp_path / "raw" / "epa" / VEHICLE
    p = syn.variant(variant)
    vy = yaml.safe_load((epa / "vehicle.yaml").read_text())
    assert vy["engine"]["displacement_L"]["value"] == p["displacement_L"] != syn.P["displacement_L"]
    assert vy["transmission"]["gear_ratios"]["value"] == syn.P["gear_ratios"]
    rows = [r["name"] for r in yaml.safe_load((epa / "provenance.yaml").read_text())["parameters"]]
    assert rows[: len(syn.PARAMETERS)] == [r.name for r in syn.PARAMETERS]
    assert set(rows[len(syn.PARAMETERS):]) <= set(syn.ENGINE_ROWS)


def test_turbo_variant_has_a_flat_plateau_and_its_ratings():
    """Analytic: the turbo's full-load torque is 250 Nm flat from 1700 to 4000 rpm (its table), its power is
    the rated 120 kW at 5500 rpm (T(N_P) = P / omega_P = 120000 / 575.96 = 208.35 Nm) with dP/dN = 0 there,
    and without a plateau row the curve is synth8's (the cubic tail from the peak-torque speed)."""
    from kitgen import synthetic as syn

    p = syn.variant("turbo-1.5")
    n = np.arange(1700.0, 4000.1, 50.0)
    np.testing.assert_allclose(syn.max_torque_Nm(n, p), 250.0, rtol=0, atol=1e-9)
    assert float(syn.max_torque_Nm(5500.0, p)) == pytest.approx(120000.0 / (5500.0 * np.pi / 30.0), rel=1e-12)
    assert float(syn.max_torque_Nm(5500.0, p)) == pytest.approx(208.35, abs=0.01)
    nn = np.arange(4000.0, p["max_speed_rpm"] + 0.1, 1.0)
    power = syn.max_torque_Nm(nn, p) * nn * np.pi / 30.0
    k = int(np.argmin(np.abs(nn - 5500.0)))
    assert (power[k + 1] - power[k - 1]) / 2.0 == pytest.approx(0.0, abs=1e-3)  # dP/dN = 0 at the rating [W/rpm]
    # the cubic tail flattens there rather than peaks: up to the top mapped speed power stays within 0.5 %
    assert power.max() <= 1.005 * 120000.0
    assert float(syn.max_torque_Nm(1650.0, p)) < 250.0  # below the plateau the torque falls
    assert float(syn.max_torque_Nm(4200.0, syn.P)) == pytest.approx(176.0, abs=1e-9)  # synth8: no plateau row


def test_turbo_has_no_boost_below_its_threshold():
    """Hand values from the turbo's table: the full-load manifold is the natural 96 kPa up to the boost
    threshold (1000 rpm), 190 kPa from the spool-up (peak-torque) speed 1700 rpm on, and halfway between at
    1350 rpm: 96 + (190 - 96) x 350 / 700 = 143 kPa. An engine without a threshold row (synth8) has its
    one value at every speed. So at 700 rpm the turbo's light-load pumping is an unboosted engine's:
    its fuel per revolution at 20 Nm within 5 % of 1000 rpm's (the Willans line's weak speed
    dependence), where a boosted manifold at 700 rpm read 12 % below it."""
    from kitgen import engine_model as em
    from kitgen import synthetic as syn

    e = syn.engine_parameters(syn.variant("turbo-1.5"))
    wot = em.wot_manifold_Pa(e, np.array([630.0, 1000.0, 1350.0, 1700.0, 4000.0]))
    np.testing.assert_allclose(wot, [96e3, 96e3, 143e3, 190e3, 190e3], rtol=1e-12)
    e8 = syn.engine_parameters(syn.P)
    assert em.wot_manifold_Pa(e8, 700.0) == em.wot_manifold_Pa(e8, 3000.0) == syn.P["wot_manifold_Pa"]
    q = em.fuel_rate_g_per_s(e, np.array([700.0, 1000.0]), 20.0) / (np.array([700.0, 1000.0]) / 60.0)
    assert abs(q[0] / q[1] - 1.0) < 0.05


def test_variants_refuse_unknown_names():
    """An unknown variant, or a variant row synth8 does not have, is refused by name."""
    from kitgen import synthetic as syn

    with pytest.raises(ValueError, match="unknown synth8 variant '7-speed'"):
        syn.variant("7-speed")
    bad = {"x": (syn._p("gear_ratioz", [1.0], "-", "a typo"),)}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(syn, "VARIANTS", bad)
        with pytest.raises(ValueError, match="gear_ratioz"):
            syn.variant("x")


def test_kit_is_small():
    """The committed kit stays a few hundred kB (issue 8)."""
    assert sum(len(b) for b in _kit_files(ROOT).values()) < 400_000


def test_every_value_and_file_is_labelled_synthetic():
    """Every vehicle.yaml value names a ``synthetic:`` source; provenance.yaml marks every file synthetic."""
    from pipeline.kit.schema import KIT_FILES, Quantity, load_kit

    kit = load_kit(VEHICLE, ROOT)
    sources = []

    def walk(obj):
        if isinstance(obj, Quantity):
            sources.append(obj.source)
        elif isinstance(obj, BaseModel):
            for name in type(obj).model_fields:
                walk(getattr(obj, name))
        elif isinstance(obj, dict):
            for v in obj.values():
                walk(v)

    cfg = kit.config
    for block in (cfg.engine, cfg.torque_converter, cfg.transmission, cfg.tire, cfg.fuels, cfg.test_weights,
                  cfg.accessories, cfg.cycles):
        walk(block)
    assert len(sources) > 25
    assert all(s is not None and s.startswith("synthetic:") for s in sources), sources
    prov = yaml.safe_load((ROOT / "raw" / "epa" / VEHICLE / "provenance.yaml").read_text(encoding="utf-8"))
    present = {kit.path(k).name for k in KIT_FILES if kit.has(k)}
    assert set(prov["files"]) == present
    assert {v["status"] for v in prov["files"].values()} == {"synthetic"}


def test_kit_differs_from_the_malibu_where_issue_8_asks():
    """Another engine, converter, gearbox and tire, SI road-load keys (the Malibu: 6 speeds, 2.89, 215/60R16)."""
    from kitgen import synthetic as syn
    from pipeline.kit.schema import load_kit

    cfg = load_kit(VEHICLE, ROOT).config
    assert cfg.transmission.n_gears == 8
    assert cfg.transmission.final_drive_ratio.value != 2.89
    assert cfg.tire.size.value != "215/60R16"
    assert cfg.engine.displacement_L.value != 2.5
    assert syn.P["tc_stall_k"] != 145.0
    (tw,) = cfg.test_weights.values()
    assert tw.target_A_N is not None and tw.target_A_lbf is None
    assert tw.road_load_SI() == (118.6, 1.42, 0.392)


def test_accessory_log_mean_is_the_truth():
    """Time-weighted (trapezoidal) mean of the logs equals the true 420 W up to the files' rounding.

    Rounding: current to 0.01 A at 14.2 V is ±0.07 W per sample, far below 0.05 %.
    """
    from pipeline.derive.accessories import mean_electrical_power_W
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    df, _ = read(load_kit(VEHICLE, ROOT), "accessory_load")
    mean_W, per_test = mean_electrical_power_W(df)
    assert mean_W == pytest.approx(420.0, rel=5e-4)
    assert len(per_test) == 4


@pytest.fixture(scope="module")
def truth_dir(tmp_path_factory):
    from kitgen.truth import write_truth

    d = tmp_path_factory.mktemp("synth8_truth")
    write_truth(d)
    return d


def test_truth_files_load_in_the_simulator(truth_dir):
    """The truth is in the derived files' format: the simulator's reader accepts it and builds a model."""
    from pipeline.kit.schema import load_kit
    from pipeline.derive.simulation_setup import simulation_setup
    from simulate import inputs

    setup, params = inputs.setup_from_dict(simulation_setup(load_kit(VEHICLE, ROOT)))
    derived = inputs.load_derived(truth_dir, setup, params)
    model = derived.model(setup, "etw", params)
    assert model.ratio.size == 8
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json"):
        assert (truth_dir / (name + ".prov.json")).is_file()


def test_truth_is_deterministic(truth_dir, tmp_path):
    """Writing the truth twice gives the same bytes."""
    from kitgen.truth import write_truth

    write_truth(tmp_path)
    for name in ("engine.nc", "transmission.nc", "torque_converter.nc", "vehicle.json"):
        assert (tmp_path / name).read_bytes() == (truth_dir / name).read_bytes(), name


def test_truth_engine_invariants(truth_dir):
    """Fuel zero at or below motoring, positive above it; exact model values at the nodes; idle as stated.

    Truth at a node: the engine model's fuel x LHV_map / LHV_vehicle = 43.20 / 41.90.
    """
    from kitgen import engine_model as em
    from kitgen import synthetic as syn
    from pipeline.kit.schema import load_kit

    with xr.open_dataset(truth_dir / "engine.nc", engine="netcdf4") as ds:
        fuel = ds["fuel_g_per_s"].values
        n = ds["speed_rpm"].values
        t = ds["torque_Nm"].values
        mot = ds["motoring_torque_Nm"].values
        idle = ds.attrs["idle_speed_rpm"]
    below = t[None, :] <= mot[:, None]
    assert np.all(fuel[below] == 0.0)
    assert np.all(fuel[~below] > 0.0)
    i, j = int(np.searchsorted(n, 2000.0)), int(np.searchsorted(t, 80.0))
    expect = float(em.fuel_rate_g_per_s(syn.engine_parameters(), n[i], t[j])) * 43.20 / 41.90
    assert fuel[i, j] == pytest.approx(expect, rel=1e-12)
    assert idle in n and 0.0 in t  # a bilinear lookup at idle returns the idle point itself
    stated = load_kit(VEHICLE, ROOT).config.engine.idle_fuel_g_per_s.value  # map fuel, rounded to 1e-4 g/s
    assert fuel[np.searchsorted(n, idle), np.searchsorted(t, 0.0)] == pytest.approx(stated * 43.20 / 41.90,
                                                                                    abs=1e-4)


def test_truth_driveline_invariants(truth_dir):
    """Efficiency in (0, 1]; spin loss above pump loss; K positive with a large finite coupling value."""
    with xr.open_dataset(truth_dir / "transmission.nc", engine="netcdf4") as ds:
        eff = ds["gear_efficiency"].values
        assert np.all((eff > 0) & (eff <= 1))
        spin = ds["spin_loss_Nm"].values
        pump = ds["pump_loss_Nm"].values
        assert np.all(spin >= pump[None, ...] - 1e-12)
    with xr.open_dataset(truth_dir / "torque_converter.nc", engine="netcdf4") as ds:
        sr = ds["speed_ratio"].values
        k = ds["k_factor"].values
        assert np.all(np.isfinite(k) & (k > 0))
        assert ds.attrs["stall_k_factor"] == pytest.approx(168.0, rel=1e-12)
        i1 = int(np.flatnonzero(np.isclose(sr, 1.0))[0])
        assert k[i1] == pytest.approx(7.5 * k[i1 - 1], rel=1e-12)  # SR 0.99 is the highest tested
        assert k[i1 + 10] == pytest.approx(1.7 * k[i1 - 10], rel=1e-12)  # mirrored and raised 70 %


def test_line_pressure_knots_reproduce_the_law():
    """The stored truth curve (np.interp on its knots) equals clip(p0 + k T, 3, 17) bar at any torque in range."""
    from kitgen import synthetic as syn
    from kitgen.truth import line_pressure_knots

    torque = np.linspace(-150.0, 400.0, 1101)
    for g in range(1, 9):
        x, y = line_pressure_knots(g)
        np.testing.assert_allclose(np.interp(torque, x, y), syn.line_pressure_truth_bar(g, torque), atol=1e-12)


def _noise_refusals():
    import importlib.util

    spec = importlib.util.spec_from_file_location("noise_refusals", ROOT / "bench" / "noise_refusals.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_noise_refusal_scan_names_the_refusing_bound(tmp_path, monkeypatch):
    """``bench/noise_refusals.py`` on seed 14 (synth8's SR 0.99 point reads a torque ratio of 0.8627, the
    pooled ratio past SR 0.85 is 0.9888): nothing refuses it; with the coupling bound's lower limit raised
    to 0.99 for the test, the scan names that bound; the 10-speed variant at seed 14 validates too."""
    import dataclasses

    from pipeline.kit import plausibility

    scan = _noise_refusals()
    assert scan.refusals(14, None, tmp_path) == []
    assert scan.refusals(14, "10-speed", tmp_path) == []
    name = "torque_converter.coupling_torque_ratio"
    monkeypatch.setitem(plausibility.BOUNDS, name, dataclasses.replace(plausibility.BOUNDS[name], low=0.99))
    assert scan.refusals(14, None, tmp_path) == [name]
