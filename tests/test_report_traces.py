"""The report's interactive traces (reporting/traces.py, reporting/static/traces.js).

The encoding is checked in Python against the trace it encodes. In headless
Chromium (Debian's chromium, driven by playwright), on the Malibu report built
by the real workflow: a run's panels zoomed to a 10 s window by script and by a
mouse drag all show that window; the cursor's readout at a known time, and
sample by sample across a shift, is the trace file's (``reports/malibu/traces/*.nc``,
read here); every run carries its own trace; two runs overlay on one time axis.
On the synthetic report of tests/test_report.py: the measured trace drawn on top
reads the measured values; the static figure is what prints and what a browser
without scripts shows; the panels say what they show in words and answer keys.
"""

from __future__ import annotations

import base64
import hashlib
import re
import shutil
import zlib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from reporting import traces as T

from datapaths import missing_tool
from test_report import render, stage_outputs

ROOT = Path(__file__).resolve().parent.parent
STATIC = ROOT / "reporting" / "static"
MPH_PER_MPS = 3600.0 / 1609.344  # 1 mile = 1,609.344 m (exact)


# ---------------------------------------------------------------------------- encoding, no browser

def decode(payload: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The payload's series as (time, values), decoded as docs/report.md describes it (not with the
    module's own code): base64, zlib, byte planes to int32, running sums over 10^decimals."""
    planes = zlib.decompress(base64.b64decode(payload["data"]))
    n = len(planes) // 4
    b = np.frombuffer(planes, np.uint8).reshape(4, n).astype(np.uint32)
    ints = (b[0] | b[1] << 8 | b[2] << 16 | b[3] << 24).view(np.int32)

    def channel(spec):
        x = np.cumsum(ints[spec["offset"]:spec["offset"] + spec["n"]].astype(np.int64)) / 10.0 ** spec["decimals"]
        for a, z in spec["gaps"]:
            x[a:z] = np.nan
        return x

    times = {s: channel(v["time"]) for s, v in payload["sources"].items()}
    return {s["id"]: (times[s["source"]], channel(s)) for p in payload["panels"] for s in p["series"]}


def test_vendored_library_is_the_one_its_record_names():
    """reporting/static/README.md records each vendored file's SHA-256; the files are those."""
    readme = (STATIC / "README.md").read_text(encoding="utf-8")
    for name in ("uPlot.iife.min.js", "uPlot.min.css", "uPlot.LICENSE"):
        row = next(line for line in readme.splitlines() if line.startswith(f"| `{name}`"))
        recorded = re.findall(r"`([0-9a-f]{64})`", row)[-1]
        assert hashlib.sha256((STATIC / name).read_bytes()).hexdigest() == recorded, name
    assert (STATIC / "uPlot.iife.min.js").read_text(encoding="utf-8").startswith(
        f"/*! https://github.com/leeoniya/uPlot (v{T.UPLOT_VERSION}) */")


def synthetic_trace() -> xr.Dataset:
    """A 100 s trace at 0.1 s with a shift (gear 1 to 2 at 50 s) and a fuel cut (60-65 s)."""
    t = np.round(np.arange(0, 100, 0.1), 1)
    v = 10 * np.sin(t / 30) ** 2
    cut = ((t >= 60) & (t < 65)).astype(float)
    return xr.Dataset({"target_speed_mps": ("time_s", v), "speed_mps": ("time_s", 0.99 * v),
                       "engine_speed_rpm": ("time_s", 800 + 100 * v), "gear": ("time_s", np.where(t < 50, 1.0, 2.0)),
                       "fuel_g_per_s": ("time_s", np.where(cut > 0, 0.0, 0.2 + 0.05 * v)),
                       "fuel_map_g_per_s": ("time_s", 0.2 + 0.045 * v), "fuel_cut": ("time_s", cut),
                       "cumulative_fuel_g": ("time_s", np.cumsum(0.2 + 0.05 * v) * 0.1)}, coords={"time_s": t})


def test_payload_decodes_to_the_trace_within_its_rounding():
    """Every stored sample of every series equals the trace's within half its last decimal."""
    ds = synthetic_trace()
    p = T.run_payload("k", "k", ds)
    got = decode(p)
    assert p["step_s"] == 0.1
    want = {"model:vehicle_speed_mph": ds["speed_mps"].values * MPH_PER_MPS,
            "model:target_speed_mph": ds["target_speed_mps"].values * MPH_PER_MPS,
            "model:engine_speed_rpm": ds["engine_speed_rpm"].values, "model:gear": ds["gear"].values,
            "model:fuel_cut": ds["fuel_cut"].values, "model:cumulative_fuel_g": ds["cumulative_fuel_g"].values}
    decimals = {s["id"]: s["decimals"] for panel in p["panels"] for s in panel["series"]}
    for sid, y in want.items():
        t, x = got[sid]
        np.testing.assert_array_equal(t, ds["time_s"].values)  # every sample: 0.1 s apart
        assert np.abs(x - y).max() <= 0.5 * 10.0 ** -decimals[sid] + 1e-9, sid


def test_payload_is_deterministic_and_keeps_gaps_of_a_measured_trace():
    """Same trace, same bytes; a measured trace logged at 100 Hz is stored at 0.1 s, its gaps as gaps."""
    ds = synthetic_trace()
    t = np.round(np.arange(0, 100, 0.01), 2)
    meas = pd.DataFrame({"time_s": t, "vehicle_speed_mph": 5 + t / 10, "engine_speed_rpm": 900.0 + t})
    meas.loc[(meas["time_s"] >= 20) & (meas["time_s"] < 21), "engine_speed_rpm"] = np.nan
    a = T.payload_json(T.run_payload("k", "k", ds, meas))
    assert a == T.payload_json(T.run_payload("k", "k", ds.copy(deep=True), meas.copy()))
    got = decode(T.run_payload("k", "k", ds, meas))
    tt, rpm = got["test:engine_speed_rpm"]
    np.testing.assert_allclose(np.diff(tt), 0.1, atol=1e-9)
    assert np.isnan(rpm[(tt >= 20) & (tt < 21)]).all() and np.isfinite(rpm[(tt < 20) | (tt >= 21)]).all()
    np.testing.assert_allclose(rpm[tt >= 21], 900.0 + tt[tt >= 21], atol=0.5)


# ---------------------------------------------------------------------------- in Chromium

def chromium() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        missing_tool("Debian's chromium is not installed (.ci/run installs it)")
    return path


class Page:
    """A report open in headless Chromium; collects console errors and any request off the page."""

    def __init__(self, path: Path, *, scripts: bool = True, media: str | None = None):
        self.path, self.scripts, self.media = path, scripts, media

    def __enter__(self):
        exe = chromium()
        try:
            from playwright import sync_api
        except ImportError:
            missing_tool("playwright is not installed (pip install -e '.[test]')")
        self._pw = sync_api.sync_playwright().start()
        self.browser = self._pw.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        context = self.browser.new_context(viewport={"width": 1400, "height": 1000}, java_script_enabled=self.scripts)
        self.page = context.new_page()
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.errors.append(f"external request {r.url}")
                     if not r.url.startswith(("file:", "data:", "blob:")) else None)
        if self.media:
            self.page.emulate_media(media=self.media)
        self.page.goto(self.path.as_uri())
        self.page.wait_for_load_state("load")
        return self

    def __exit__(self, *exc):
        self.browser.close()
        self._pw.stop()

    def js(self, expr: str, arg=None):
        return self.page.evaluate(expr, arg)

    def ready(self, key: str) -> None:
        self.js("key => teardownTraces.ready(key).then(() => true)", key)

    def windows(self, key: str) -> list[list[float]]:
        return self.js("key => teardownTraces.windows(key)", key)

    def readout(self, key: str) -> dict[str, tuple[str, str]]:
        """The readout table of a group as shown: series id -> (text, time of its sample)."""
        return self.js("""key => Object.fromEntries(Array.from(document.querySelectorAll(
            `table.readout[data-readout="${key}"] output[data-series]`)).map(o =>
            [o.dataset.series, [o.textContent, o.dataset.time || ""]]))""", key)

    def x_of(self, key: str, panel: str, t: float) -> tuple[float, float]:
        """The page position [CSS px] of time ``t`` in a panel of a group, at the plot's mid-height."""
        return tuple(self.js("""([key, panel, t]) => { const g = teardownTraces.groups[key];
            const u = g.plots[g.panels.findIndex(p => p.id === panel)]; const r = u.over.getBoundingClientRect();
            return [r.left + u.valToPos(t, "x"), r.top + r.height / 2]; }""", [key, panel, t]))


def open_run(pg: Page, key: str) -> None:
    """Open a run's section, bring it into view and wait for its plots."""
    pg.js("""key => { const b = document.querySelector(`.traces[data-run="${key}"]`);
        b.closest("details").open = true; b.scrollIntoView(); }""", key)
    pg.ready(key)


def trace(report: Path, key: str) -> xr.Dataset:
    with xr.open_dataset(report.parent / "malibu" / "traces" / f"{key}.nc", engine="netcdf4") as ds:
        return ds.load()


#: each readout series and the trace-file variable it shows (speeds converted to mph here)
MODEL_VARIABLES = {"model:target_speed_mph": "target_speed_mps", "model:vehicle_speed_mph": "speed_mps",
                   "model:gear": "gear", "model:engine_speed_rpm": "engine_speed_rpm",
                   "model:converter_slip_rpm": "converter_slip_rpm", "model:engine_torque_Nm": "engine_torque_Nm",
                   "model:trans_output_torque_Nm": "trans_output_torque_Nm",
                   "model:fuel_map_g_per_s": "fuel_map_g_per_s", "model:fuel_g_per_s": "fuel_g_per_s",
                   "model:cumulative_fuel_g": "cumulative_fuel_g", "model:lockup": "lockup",
                   "model:fuel_cut": "fuel_cut"}


def assert_readout_is_the_trace(shown: dict, ds: xr.Dataset, t: float, prefix: str = "", skip=()) -> None:
    """Each series of the readout (but ``skip``) is the trace file's value at sample time ``t``, within
    half the last decimal shown (the page rounds; float32 adds at most a few ulps)."""
    i = int(np.argmin(np.abs(ds["time_s"].values - t)))
    assert abs(float(ds["time_s"].values[i]) - t) < 1e-6, f"no sample of the trace at {t} s"
    for sid, var in MODEL_VARIABLES.items():
        if sid in skip:
            continue
        text, at = shown[prefix + sid]
        assert abs(float(at) - t) < 1e-6, f"{prefix + sid}: the readout's sample is at {at} s, not {t} s"
        want = float(ds[var].values[i]) * (MPH_PER_MPS if sid.endswith("_mph") else 1.0)
        decimals = len(text.partition(".")[2])
        assert abs(float(text) - want) <= 0.5 * 10.0 ** -decimals + 1e-5 * max(1.0, abs(want)), \
            f"{prefix + sid} at {t} s: shown {text}, the trace file has {want}"


def first_upshift_s(ds: xr.Dataset, after_s: float = 0.0) -> float:
    """The time of the first sample in a higher gear than the one before, after ``after_s`` [s]."""
    t, g = ds["time_s"].values, ds["gear"].values
    i = next(k for k in range(1, len(t)) if g[k] > g[k - 1] and t[k] > after_s)
    return float(t[i])


KEY = "emissions_udds"


def assert_same_window(windows, lo, hi, tol):
    assert len(windows) >= 9, windows  # speed, gear, engine speed, slip, two torques, two fuels, two states
    for w in windows:
        assert w == windows[0], f"the panels of one run show different windows: {windows}"
    assert abs(windows[0][0] - lo) <= tol and abs(windows[0][1] - hi) <= tol, (windows[0], lo, hi)


@pytest.mark.slow
@pytest.mark.browser
def test_zoom_by_script_shows_one_window_in_every_panel(malibu_report):
    """The run's window fields (what a script or a keyboard user fills) set 10 s around the first
    upshift after 30 s of the trace file; every panel of the run shows it, the fields read it back."""
    ds = trace(malibu_report, KEY)
    ts = first_upshift_s(ds, 30.0)
    with Page(malibu_report) as pg:
        open_run(pg, KEY)
        form = pg.page.locator(f'.traces[data-run="{KEY}"] form.window')
        form.locator("input[name=from]").fill(f"{ts - 5:.1f}")
        form.locator("input[name=to]").fill(f"{ts + 5:.1f}")
        form.locator("button[type=submit]").click()
        assert_same_window(pg.windows(KEY), round(ts - 5, 1), round(ts + 5, 1), 1e-9)
        pg.js("([k, a, b]) => teardownTraces.setWindow(k, a, b)", [KEY, 100.0, 110.0])
        assert_same_window(pg.windows(KEY), 100.0, 110.0, 1e-9)
        assert form.locator("input[name=from]").input_value() == "100.0"
        assert form.locator("input[name=to]").input_value() == "110.0"
        open_run(pg, "emissions_hwfet")  # another run keeps its own window: the whole run
        hwfet = trace(malibu_report, "emissions_hwfet")["time_s"].values
        assert_same_window(pg.windows("emissions_hwfet"), float(hwfet[0]), float(hwfet[-1]), 1e-6)
    assert pg.errors == []


@pytest.mark.slow
@pytest.mark.browser
def test_zoom_by_mouse_drag_shows_one_window_in_every_panel(malibu_report):
    """A drag across the engine-speed panel from 5 s before to 5 s after a shift (positions from the
    plot's own scale) zooms every panel of the run to that window, to within a pixel or two."""
    ds = trace(malibu_report, KEY)
    ts = first_upshift_s(ds, 30.0)
    with Page(malibu_report) as pg:
        open_run(pg, KEY)
        whole = pg.windows(KEY)[0]
        x0, y = pg.x_of(KEY, "engine_speed", ts - 5)
        x1, _ = pg.x_of(KEY, "engine_speed", ts + 5)
        s_per_px = (whole[1] - whole[0]) / pg.js("k => teardownTraces.groups[k].plots[0].over.clientWidth", KEY)
        pg.page.mouse.move(x0, y)
        pg.page.mouse.down()
        pg.page.mouse.move((x0 + x1) / 2, y, steps=4)
        pg.page.mouse.move(x1, y, steps=4)
        pg.page.mouse.up()
        windows = pg.windows(KEY)
        assert_same_window(windows, ts - 5, ts + 5, 2 * s_per_px)
        assert 10 - 4 * s_per_px < windows[0][1] - windows[0][0] < 10 + 4 * s_per_px
        pg.page.mouse.dblclick(x0, y)  # back to the whole run, every panel
        assert_same_window(pg.windows(KEY), whole[0], whole[1], 1e-9)
    assert pg.errors == []


@pytest.mark.slow
@pytest.mark.browser
def test_cursor_readout_is_the_trace_file_across_a_shift(malibu_report):
    """Zoomed to 10 s around a shift, the mouse at the shift's time: every series of the readout is the
    trace file's value at that time; then the Right key, sample by sample through the shift (0.1 s
    apart: the trace's own times), each readout is the trace's next sample. A shift lasts about 0.3 s:
    stored more coarsely, its samples would not all be there."""
    ds = trace(malibu_report, KEY)
    ts = first_upshift_s(ds, 30.0)
    times = ds["time_s"].values
    i = int(np.argmin(np.abs(times - ts)))
    with Page(malibu_report) as pg:
        open_run(pg, KEY)
        pg.js("([k, a, b]) => teardownTraces.setWindow(k, a, b)", [KEY, ts - 5, ts + 5])
        x, y = pg.x_of(KEY, "gear", ts)
        pg.page.mouse.move(x, y)
        shown = pg.readout(KEY)
        assert shown["time"][0] == f"{ts:.2f}"
        assert_readout_is_the_trace(shown, ds, ts)
        pg.page.locator(f'.traces[data-run="{KEY}"] .plots').focus()
        for k in range(1, 6):
            pg.page.keyboard.press("ArrowRight")
            assert_readout_is_the_trace(pg.readout(KEY), ds, float(times[i + k]))
        gears = [int(pg.readout(KEY)["model:gear"][0])]
        assert gears[0] == int(ds["gear"].values[i + 5])
    assert pg.errors == []


@pytest.mark.slow
@pytest.mark.browser
def test_every_run_shows_its_own_trace_file(malibu_report):
    """Each run's readout, at the time of that run's highest engine speed in its own trace file, is
    that file's (a run showing another run's data fails here)."""
    folder = malibu_report.parent / "malibu" / "traces"
    keys = sorted(p.stem for p in folder.glob("*.nc"))
    assert len(keys) == 8  # two test weights x UDDS, HWFET, US06, LA92
    with Page(malibu_report) as pg:
        assert sorted(pg.js("() => Array.from(document.querySelectorAll('.traces[data-run]')).map(b => b.dataset.run)")) \
            == keys
        for key in keys:
            ds = trace(malibu_report, key)
            t = float(ds["time_s"].values[int(np.argmax(ds["engine_speed_rpm"].values))])
            open_run(pg, key)
            pg.js("([k, t]) => teardownTraces.setCursor(k, t)", [key, t])
            assert_readout_is_the_trace(pg.readout(key), ds, t)
    assert pg.errors == []


@pytest.mark.slow
@pytest.mark.browser
def test_two_runs_overlay_on_one_time_axis(malibu_report):
    """The comparison view opens on the UDDS at the two test weights; its readout is each run's trace
    file at one time, its panels share one window; choosing another pair draws that pair."""
    a, b = "emissions_udds", "fuel_economy_udds"
    da, db = trace(malibu_report, a), trace(malibu_report, b)
    with Page(malibu_report) as pg:
        pg.page.locator("#compare").scroll_into_view_if_needed()
        pg.page.wait_for_function("document.getElementById('compare').dataset.state === 'ready'")
        assert pg.js("() => document.getElementById('compare').dataset.pair") == f"{a} {b}"
        pg.js("() => teardownTraces.setWindow('compare', 300, 310)")
        assert_same_window(pg.windows("compare"), 300.0, 310.0, 1e-9)
        pg.js("() => teardownTraces.setCursor('compare', 305.3)")
        shown = pg.readout("compare")
        assert_readout_is_the_trace(shown, da, 305.3, prefix="A:")
        assert_readout_is_the_trace(shown, db, 305.3, prefix="B:", skip=("model:target_speed_mph",))
        assert "B:model:target_speed_mph" not in shown  # one target: the cycle's
        assert shown["A:model:cumulative_fuel_g"] != shown["B:model:cumulative_fuel_g"]
        pg.page.select_option("#compare select[name=b]", "emissions_hwfet")
        pg.page.wait_for_function("document.getElementById('compare').dataset.pair === 'emissions_udds emissions_hwfet'")
        pg.js("() => teardownTraces.setCursor('compare', 400.0)")
        shown = pg.readout("compare")
        dh = trace(malibu_report, "emissions_hwfet")
        assert_readout_is_the_trace(shown, dh, 400.0, prefix="B:", skip=("model:target_speed_mph",))
    assert pg.errors == []


def test_traced_variants_are_each_cycles_lowest_and_highest_mpg():
    """simulate.sweep.traced_variants: udds lowest 2 (20.0), highest 0 (31.0); hwfet lowest 2 (30.0),
    highest 1 (45.0); a variant without mpg is never picked."""
    from simulate.sweep import traced_variants

    rows = pd.DataFrame({"variant": [0, 1, 2, 3, 0, 1, 2, 3], "cycle": ["udds"] * 4 + ["hwfet"] * 4,
                         "mpg": [31.0, 25.0, 20.0, np.nan, 40.0, 45.0, 30.0, np.nan]})
    assert traced_variants(rows) == [0, 1, 2]


@pytest.mark.slow
@pytest.mark.browser
def test_study_page_overlays_a_variant_on_its_base(example_study_page):
    """The example study's page opens its comparison on the base car against a traced variant on the
    UDDS; the readout is each one's trace file (reports/studies/example/traces/*.nc) at one time, and
    the base is the simulate job's own run of the kit's car (reports/malibu/traces/emissions_udds.nc)."""
    folder = example_study_page.parent / "traces"
    with Page(example_study_page) as pg:
        pg.page.locator("#compare").scroll_into_view_if_needed()
        pg.page.wait_for_function("document.getElementById('compare').dataset.state === 'ready'")
        a, b = pg.js("() => document.getElementById('compare').dataset.pair").split()
        assert a == "base_emissions_udds" and b.startswith("variant_") and b.endswith("_udds")
        pg.js("() => teardownTraces.setWindow('compare', 180, 200)")
        assert_same_window(pg.windows("compare"), 180.0, 200.0, 1e-9)
        pg.js("() => teardownTraces.setCursor('compare', 190.0)")
        shown = pg.readout("compare")
        with xr.open_dataset(folder / f"{a}.nc", engine="netcdf4") as da, \
                xr.open_dataset(folder / f"{b}.nc", engine="netcdf4") as db:
            assert_readout_is_the_trace(shown, da.load(), 190.0, prefix="A:")
            assert_readout_is_the_trace(shown, db.load(), 190.0, prefix="B:", skip=("model:target_speed_mph",))
        assert_readout_is_the_trace(shown, trace(example_study_page.parent.parent.parent / "malibu.html",
                                                 "emissions_udds"), 190.0, prefix="A:")
    assert pg.errors == []


# ---------------------------------------------------------------------------- the synthetic report

@pytest.fixture
def synthetic_page(tmp_path):
    kw = stage_outputs(tmp_path)
    path = tmp_path / "report.html"
    path.write_text(render(kw), encoding="utf-8")
    return path, kw


@pytest.mark.browser
def test_measured_trace_is_drawn_and_read_on_top(synthetic_page):
    """The kit's measured run (stage_outputs: speed 1.01 v, engine 820 + 50 v) is a series of its
    panels, and the readout at 42.0 s shows its values there."""
    path, kw = synthetic_page
    meas = kw["measured_traces"]["heavy_udds"]
    row = meas.iloc[int(np.argmin(np.abs(meas["time_s"].to_numpy() - 42.0)))]
    with Page(path) as pg:
        pg.ready("heavy_udds")
        pg.js("() => teardownTraces.setCursor('heavy_udds', 42.0)")
        shown = pg.readout("heavy_udds")
        assert abs(float(shown["test:vehicle_speed_mph"][0]) - row["vehicle_speed_mph"]) <= 0.005 + 1e-9
        assert abs(float(shown["test:engine_speed_rpm"][0]) - row["engine_speed_rpm"]) <= 0.5 + 1e-9
        keys = pg.js("() => Array.from(document.querySelectorAll('.traces[data-run=heavy_udds] .panel-label .key'))"
                     ".map(k => k.textContent)")
        assert "test" in keys
    assert pg.errors == []


@pytest.mark.browser
def test_panels_say_what_they_show_and_answer_keys(synthetic_page):
    """Each plot is an image with its content in words (label, run, ranges); the run's panels are one
    focusable group: + halves the window around the cursor, Home shows the whole run again."""
    path, _ = synthetic_page
    with Page(path) as pg:
        pg.ready("heavy_udds")
        labels = pg.js("() => Array.from(document.querySelectorAll('.traces[data-run=heavy_udds] [role=img]'))"
                       ".map(e => e.getAttribute('aria-label'))")
        assert len(labels) == 5  # speed, gear, engine speed, fuel rate, cumulative fuel: what the trace has
        assert all("against time, heavy · udds:" in s and re.search(r"\d to -?\d", s) for s in labels), labels
        plots = pg.page.locator(".traces[data-run=heavy_udds] .plots")
        assert plots.get_attribute("tabindex") == "0" and "Left and Right arrows" in plots.get_attribute("aria-label")
        whole = pg.windows("heavy_udds")[0]
        pg.js("() => teardownTraces.setCursor('heavy_udds', 50.0)")
        plots.focus()
        pg.page.keyboard.press("+")
        w = pg.windows("heavy_udds")
        assert all(x == w[0] for x in w) and w[0][1] - w[0][0] == pytest.approx((whole[1] - whole[0]) / 2)
        pg.page.keyboard.press("Home")
        assert pg.windows("heavy_udds")[0] == whole
    assert pg.errors == []


@pytest.mark.browser
def test_the_static_figure_prints_and_serves_a_browser_without_scripts(synthetic_page):
    """In print, and with scripts off, the run's static PNG panel is shown (decoded) and no interactive
    plot; on screen with scripts the interactive plots replace it."""
    path, _ = synthetic_page
    shown = ("() => { const b = document.querySelector('.traces[data-run=heavy_udds]'); const img = b.querySelector('.static img');"
             " return [getComputedStyle(b.querySelector('.static')).display, img.complete && img.naturalWidth > 0,"
             " getComputedStyle(b.querySelector('.interactive')).display]; }")
    with Page(path, scripts=False) as pg:
        assert pg.js(shown) == ["block", True, "none"]
    with Page(path, media="print") as pg:
        pg.ready("heavy_udds")
        assert pg.js(shown) == ["block", True, "none"]
    with Page(path) as pg:
        pg.ready("heavy_udds")
        assert pg.js(shown) == ["none", True, "block"]
    assert pg.errors == []
