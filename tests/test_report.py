"""The report page: built from synthetic stage outputs, deterministic,
self-contained, and checked in a real (headless Chromium) browser."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import xarray as xr

from pipeline.provenance import Event, write_png, write_provenance
from pipeline.workflow.config import ReportConfig
from reporting.build import ReportInputs, ReportVehicle, build_report

from datapaths import missing_tool

ARTIFACTS = Path(__file__).resolve().parent.parent / "test-artifacts"


def stage_outputs(tmp: Path) -> dict:
    results = pd.DataFrame([
        ("heavy", "udds", 1, 3.59, 400.0, 0.14, 25.6, 345.0, 25.0, 25.5, 26.0, 0.39, 0.1, 20, 18),
        ("heavy", "udds", 2, 3.86, 480.0, 0.17, 22.7, 390.0, 21.0, 21.5, 22.0, 5.58, 0.0, 25, 24),
        ("light", "udds", 1, 3.59, 380.0, 0.13, 27.0, 330.0, None, None, None, None, 0.2, 20, 18),
    ], columns=["test_weight", "cycle", "phase", "distance_mi", "fuel_g", "fuel_gal", "mpg", "co2_g_per_mi",
                "mpg_min", "mpg_avg", "mpg_max", "error_pct", "pct_time_off_trace_2mph", "upshifts", "downshifts"])
    results.to_csv(tmp / "results.csv", index=False)
    audit = pd.DataFrame({"test_weight": ["heavy"] * 3, "cycle": ["udds"] * 3, "phase": ["1", "2", "all"],
                          "fuel_energy_J": [1.7e7, 2.0e7, 3.7e7], "engine_positive_work_J": [4.0e6, 5.0e6, 9.0e6],
                          "road_load_A_J": [1e6, 1.2e6, 2.2e6], "brake_J": [2e6, 2.5e6, 4.5e6],
                          "accessory_J": [1e6, 1.3e6, 2.3e6], "energy_conservation_pct": [100.0001, 99.9999, 100.0]})
    audit.to_csv(tmp / "audit.csv", index=False)
    pd.DataFrame({"test_weight": ["heavy"], "zero_to_sixty_s": [9.1]}).to_csv(tmp / "performance.csv", index=False)
    t = np.arange(0, 100, 0.1)
    v = 20 * np.sin(t / 30) ** 2
    ds = xr.Dataset({"target_speed_mps": ("time_s", v * 0.447), "speed_mps": ("time_s", v * 0.99 * 0.447),
                     "engine_speed_rpm": ("time_s", 800 + 50 * v), "gear": ("time_s", 1 + (v > 10).astype(int)),
                     "fuel_g_per_s": ("time_s", 0.2 + 0.05 * v), "fuel_map_g_per_s": ("time_s", 0.2 + 0.045 * v),
                     "cumulative_fuel_g": ("time_s", np.cumsum(0.2 + 0.05 * v) * 0.1)},
                    coords={"time_s": t}, attrs={"title": "heavy · udds"})
    (tmp / "traces").mkdir()
    ds.to_netcdf(tmp / "traces" / "heavy_udds.nc", engine="netcdf4")
    raw = tmp / "engine_map.csv"
    raw.write_text("speed_rpm,torque_Nm\n1000,10\n")
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    write_png(tmp / "engine_fuel_map.png", fig)
    write_provenance(tmp / "engine_fuel_map.png", rule="engine_figures", function="pipeline.derive.engine_map.build.plot",
                     inputs={"raw": raw})
    nc = tmp / "engine.nc"
    nc.write_text("x")
    write_provenance(nc, rule="engine_map", function="pipeline.derive.engine_map.build.grid_fuel_map", inputs={"raw": raw},
                     params={"grid": 50}, events=[Event("dropped", "engine_map.csv line 57", "derated: throttle 91 %")])
    (tmp / "provenance.yaml").write_text(
        "files:\n  engine_map.csv: {status: reconstructed, notice: 'modelled, not measured'}\n"
        "parameters:\n  - {name: peak_torque_Nm, value: 259, unit: Nm, origin: brief, source: BRIEF, reason: ''}\n"
        "calibration: []\n")
    return dict(
        name="testcar", kit_name="Test car", kit_description="synthetic",
        results_csv=tmp / "results.csv", audit_csv=tmp / "audit.csv", performance_csv=tmp / "performance.csv",
        traces={"heavy_udds": tmp / "traces" / "heavy_udds.nc"},
        measured_traces={"heavy_udds": pd.DataFrame({"time_s": t, "vehicle_speed_mph": v * 1.01,
                                                     "engine_speed_rpm": 820 + 50 * v})},
        figures={"engine_fuel_map": tmp / "engine_fuel_map.png"},
        provenance_records=[tmp / "engine.nc.prov.json"], kit_provenance_yaml=tmp / "provenance.yaml",
        engine_attrs={"peak_torque_Nm": 259.0, "peak_torque_speed_rpm": 4400.0}, tc_attrs={"stall_k_factor": 140.0},
        vehicle_json={"inertia": {"total_kgm2": 0.2}},
        kit_check={"files": {"engine_map": {"path": "raw/fev/testcar/engine_map.csv", "sha256": "ab" * 32}}},
    )


def render(fields: dict, workers: int = 1) -> str:
    """``build_report`` on a flat dict of the records' fields (as :func:`stage_outputs` gives them)."""
    names = {f.name for f in dataclasses.fields(ReportInputs)}
    inputs = ReportInputs(**{k: v for k, v in fields.items() if k in names})
    vehicle = ReportVehicle(**{k: v for k, v in fields.items() if k not in names})
    return build_report(inputs, vehicle, ReportConfig(), workers=workers)


@pytest.fixture
def report_html(tmp_path):
    return render(stage_outputs(tmp_path)), tmp_path


def test_report_has_every_section_and_row(report_html):
    html, _ = report_html
    for anchor in ("verdict", "differences", "inputs", "audit", "energy"):
        assert f'id="{anchor}"' in html
    assert html.count('class="phase-row"') == 3  # one row per test weight, cycle and phase
    assert "1 of 2" in html  # 0.39 % is within ±3 %, 5.58 % is not
    assert "not measured (prediction)" in html
    assert "derated: throttle 91 %" in html  # the dropped point reaches the audit trail
    assert 'alt="energy audit"' in html  # the stacked bar of sinks
    assert "with the measured trace" in html  # model and test side by side
    assert "Reconstructed data" in html and "engine_map.csv: reconstructed" in html
    assert "modelled, not measured" in html


def test_report_is_self_contained(report_html):
    html, _ = report_html
    assert not re.search(r'(src|href)="(https?:)?//', html)
    assert "http://" not in html and "https://" not in html
    assert all(src.startswith(("data:image/png;base64,", "#")) for src in re.findall(r'src="([^"]+)"', html))


def test_report_is_deterministic(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = render(stage_outputs(tmp_path / "a"))
    b = render(stage_outputs(tmp_path / "b"))
    # identical apart from the folder the inputs sat in
    assert a.replace(str(tmp_path / "a"), "X") == b.replace(str(tmp_path / "b"), "X")


def test_report_is_the_same_drawn_by_two_workers(tmp_path):
    """reporting.build.run_figures: three runs drawn by two forked workers give the one-process page."""
    out = stage_outputs(tmp_path)
    src = out["traces"]["heavy_udds"]
    with xr.open_dataset(src, engine="netcdf4") as ds:
        ds = ds.load()
    for i, key in enumerate(("heavy_hwfet", "light_udds"), start=1):
        path = tmp_path / "traces" / f"{key}.nc"
        ds.assign(speed_mps=ds["speed_mps"] * (1 - 0.1 * i)).assign_attrs(title=key).to_netcdf(path, engine="netcdf4")
        out["traces"][key] = path
    one = render(out, workers=1)
    two = render(out, workers=2)
    assert one.count("data:image/png;base64,") >= 6
    assert one == two


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.browser
def test_report_renders_in_chromium(report_html):
    """Headless Chromium: loads, no console errors, a row per phase, every image decoded."""
    if chromium() is None:
        missing_tool("Debian's chromium is not installed (.ci/run installs it)")
    try:
        from playwright import sync_api
    except ImportError:
        missing_tool("playwright is not installed (pip install -e '.[test]')")
    html, tmp = report_html
    page_path = tmp / "report.html"
    page_path.write_text(html, encoding="utf-8")
    ARTIFACTS.mkdir(exist_ok=True)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium(), args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("request", lambda r: errors.append(f"external request {r.url}")
                if not r.url.startswith(("file:", "data:")) else None)
        page.goto(page_path.as_uri())
        page.wait_for_load_state("load")
        assert page.title().startswith("Test car")
        assert page.locator("tr.phase-row").count() == 3
        decoded = page.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
        assert decoded and all(decoded)
        assert page.get_attribute("body", "data-images-ok") == "true"
        page.screenshot(path=str(ARTIFACTS / "report_synthetic.png"), full_page=False)
        browser.close()
    assert errors == []


def test_report_separates_calibration_from_validation(tmp_path):
    """heavy udds 1 was fitted (0.39 %), heavy udds 2 was not (5.58 %): the verdict gives one line each,
    says what was fitted to what, and puts ALPHA's mpg and error beside ours (25.4 against 25.5:
    100 × (25.4 − 25.5)/25.5 = −0.39 %), with each test weight in lb."""
    kw = stage_outputs(tmp_path)
    pd.DataFrame({"test_weight": ["heavy", "heavy"], "cycle": ["udds", "udds"], "phase": [1, 2],
                  "lab": ["x", "x"], "n_tests": [2, 2], "mpg_min": [25.0, 21.0], "mpg_avg": [25.5, 21.5],
                  "mpg_max": [26.0, 22.0], "role": ["calibration", "validation"],
                  "fitted_parameters": ["fuel_scale", ""]}).to_csv(tmp_path / "measured.csv", index=False)
    pd.DataFrame({"model": ["ALPHA"], "test_weight": ["heavy"], "cycle": ["udds"], "phase": [1], "mpg": [25.4],
                  "source": ["paper"]}).to_csv(tmp_path / "reference.csv", index=False)
    (tmp_path / "provenance.yaml").write_text(
        "files: {}\ncalibration:\n  - {parameter: fuel_scale, value: 0.97, method: least squares on heavy udds 1,"
        " fitted_to: [{test_weight: heavy, cycle: udds, phase: 1}]}\n")
    html = render({**kw, "measured_csv": tmp_path / "measured.csv", "reference_csv": tmp_path / "reference.csv",
                   "test_weight_lb": {"heavy": 4000.0, "light": 3625.0}})
    text = re.sub(r"<[^>]+>", "", html)
    assert "Calibration: 1 of 1 phases within ±3.0 %, RMS 0.39 %" in text
    assert "Validation, never fitted: 0 of 1 phases within ±3.0 %, RMS 5.58 %" in text
    assert html.count('class="phase-row" data-role="calibration"') == 1
    assert html.count('class="phase-row" data-role="validation"') == 1
    assert html.count('class="phase-row" data-role="prediction"') == 1
    assert "heavy (4,000 lb)" in text and "light (3,625 lb)" in text
    assert re.search(r"<code>fuel_scale</code></td><td>0.97</td>\s*<td class=\"l\">heavy udds phase 1</td>", html)
    assert "<th>ALPHA mpg</th><th>ALPHA error %</th>" in html and "<td>25.40</td><td>-0.39</td>" in html
    assert "City, highway and combined (unadjusted)" in text and "40 CFR 600.002" in text


def test_report_without_declaration_calls_every_measured_phase_validation(report_html):
    html, _ = report_html
    text = re.sub(r"<[^>]+>", "", html)
    assert "Calibration:" not in text and "Validation, never fitted: 1 of 2 phases" in text
    assert "declares no parameter fitted" in text


def test_report_shows_the_lab_column_names_and_extra_columns(tmp_path):
    """docs/kit.md: a mapped column shows the lab's name and unit in the audit trail, extra columns are listed."""
    kw = stage_outputs(tmp_path)
    kw["kit_check"] = {"files": {"engine_map": {
        "path": "raw/fev/testcar/engine_map.csv", "sha256": "ab" * 32,
        "columns": {"mapped": {"fuel_g_per_s": {"name": "FuelFlow", "unit": "kg/h"}}, "extra": ["lambda_ratio"]}}}}
    html = render(kw)
    assert "<code>fuel_g_per_s</code> ← lab column <code>FuelFlow</code> [kg/h]" in html
    assert "extra columns kept: <code>lambda_ratio</code>" in html


def _with_a_second_thread(fn):
    """``fn()`` while a second thread runs, as in Snakemake's process (no fork then)."""
    import threading

    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        return fn()
    finally:
        stop.set()
        other.join()


def test_report_drawn_from_a_process_with_threads_is_the_same(tmp_path, monkeypatch):
    """In Snakemake's process (threads running) reporting.runs_worker processes draw, not forks: same page."""
    import multiprocessing.pool as mpp
    import subprocess

    out = stage_outputs(tmp_path)
    src = out["traces"]["heavy_udds"]
    with xr.open_dataset(src, engine="netcdf4") as ds:
        ds = ds.load()
    for i, key in enumerate(("light_udds", "light_hwfet"), start=1):  # three runs: two for one worker
        path = tmp_path / "traces" / f"{key}.nc"
        ds.assign(speed_mps=ds["speed_mps"] * (1 - 0.1 * i)).assign_attrs(title=key).to_netcdf(path, engine="netcdf4")
        out["traces"][key] = path
    one = render(out, workers=1)
    started, real = [], subprocess.Popen

    def spy(args, *a, **k):
        started.append(list(args)[1:])
        return real(args, *a, **k)

    def no_pool(*a, **k):
        raise AssertionError("a multiprocessing pool in a process with threads")

    monkeypatch.setattr(subprocess, "Popen", spy)
    monkeypatch.setattr(mpp.Pool, "__init__", no_pool)
    two = _with_a_second_thread(lambda: render(out, workers=2))
    assert [a for a in started if "reporting.runs_worker" in a] == [["-m", "reporting.runs_worker"]] * 2
    assert one == two


def test_a_failing_figure_worker_names_itself_and_its_error(tmp_path):
    """A run's figure that cannot be drawn in a worker process raises, with the worker's own error."""
    out = stage_outputs(tmp_path)
    bad = tmp_path / "traces" / "light_udds.nc"
    bad.write_text("not a netCDF file\n")
    out["traces"]["light_udds"] = bad
    with pytest.raises(RuntimeError, match=r"(?s)reporting\.runs_worker.*light_udds\.nc"):
        _with_a_second_thread(lambda: render(out, workers=2))


def test_report_without_the_validation_table_says_how_to_get_it(report_html):
    """The V&V 20 table is opt-in (config validation.in_report): the default page names the make target."""
    html, _ = report_html
    assert 'id="validation-absent"' in html and "make report-validation" in html
    assert 'id="validation"' not in html
