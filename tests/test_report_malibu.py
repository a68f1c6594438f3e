"""The product's main output: reports/malibu.html built by the real workflow from a copy of the
project, then opened in headless Chromium (Debian's chromium, driven by playwright)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from datapaths import missing_tool

ROOT = Path(__file__).resolve().parent.parent
ARTIFACTS = ROOT / "test-artifacts"
pytestmark = [pytest.mark.slow, pytest.mark.browser]


# malibu_report: tests/conftest.py (one build for this file and tests/test_report_traces.py)


def test_malibu_report_is_self_contained_and_small(malibu_report):
    html = malibu_report.read_text(encoding="utf-8")
    assert malibu_report.stat().st_size < 5 * 2**20  # aim of the issue: under 5 MB
    assert not re.search(r'(src|href)="(https?:)?//', html)
    # every phase of the kit at both weights: 7 phases x 2 test weights
    assert html.count('class="phase-row"') == 14
    assert "Reconstructed data" in html and "calibration" in html.lower()


def test_malibu_report_lists_the_tip_in_default_per_litre_and_its_override_as_not_set(malibu_report):
    """The kit sets no tip-in fuel: the table of parameters in effect shows the per-litre default
    (0.06 g/L, simulate/params.py) with its source, and the absolute override as "not set", not
    as Python's None."""
    html = malibu_report.read_text(encoding="utf-8")
    assert re.search(r'<code>transient_fuel\.tipin_fuel_g_per_L</code></td><td class="l">0\.06</td>'
                     r'<td class="l">default: assumed: a port/chamber film', html)
    assert '<code>transient_fuel.tipin_fuel_g</code></td><td class="l">not set</td>' in html
    assert '<td class="l">None</td>' not in html


def test_malibu_report_compares_the_change_between_test_weights(malibu_report):
    """Section 2's table between the two test weights: the seven phases both weights run, with the
    measured change where both were measured (BRIEF: UDDS phase 1 29.87 mpg at 4,000 lb, 30.40 at
    3,625 lb, +1.8 %; ALPHA 29.55 and 30.69, +3.9 %), each row's roles (the 4,000 lb phases are
    the calibration set, the 3,625 lb ones validation, LA92 a prediction), and the phase where the
    model's change is furthest from the measured one named with both figures."""
    html = malibu_report.read_text(encoding="utf-8")
    assert "<h3>Between test weights</h3>" in html
    assert html.count('class="weight-row"') == 7
    text = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))
    assert text.count("calibration → validation") == 5 and text.count("calibration → prediction") == 2
    m = re.search(r"Furthest apart: (\w+) phase (\d), emissions \(4,000 lb\) → fuel_economy \(3,625 lb\): "
                  r"measured ([+-]\d+\.\d) %, model ([+-]\d+\.\d) % \(mass ([+-]\d+\.\d) %, road load "
                  r"([+-]\d+\.\d) %\), ALPHA ([+-]\d+\.\d) %", text)
    assert m, "no 'Furthest apart' sentence"
    measured = {("udds", "1"): "+1.8", ("udds", "2"): "+2.5", ("hwfet", "1"): "+9.4", ("us06", "1"): "+6.2",
                ("us06", "2"): "+12.5"}  # BRIEF's measured averages, 3,625 lb over 4,000 lb
    alpha = {("udds", "1"): "+3.9", ("udds", "2"): "+3.3", ("hwfet", "1"): "+9.6", ("us06", "1"): "+7.9",
             ("us06", "2"): "+10.7"}  # BRIEF's ALPHA figures, the same ratio
    key = (m.group(1), m.group(2))
    assert m.group(3) == measured[key] and m.group(7) == alpha[key]


def test_malibu_report_says_how_much_fuel_the_map_estimated(malibu_report):
    """Section 2's table of where the map is measured: a row per phase of every run (2 test weights, each
    UDDS 2 + HWFET 1 + US06 2 + LA92 2 phases: 14, named as the verdict names them), the lowest mapped
    speed the kit's stand ran (BRIEF: "from 1000 to 3000 rpm, none below 1000 rpm"), each row's share
    outside the measured hull split into below that speed and elsewhere (the two add up to the whole, to
    the table's rounding), every share a percentage, and both UDDS phases (idle and loaded idle, where no
    point was mapped) further outside than the highway cycle at each weight."""
    html = malibu_report.read_text(encoding="utf-8")
    assert '<h3 id="map-coverage">Where the fuel map is measured</h3>' in html
    assert "of it below the lowest mapped speed (1,000 rpm: idle, loaded idle) %" in html
    rows = re.findall(r'<tr class="coverage-row"><td class="l">([^<]+)</td><td class="l">(\w+)</td>\s*'
                      r'<td>(\d)</td><td>([\d.]+)</td><td>([\d.]+)</td><td>([\d.]+)</td></tr>', html)
    assert len(rows) == 14
    assert {w for w, *_ in rows} == {"emissions (4,000 lb)", "fuel_economy (3,625 lb)"}
    assert sorted({(c, p) for _, c, p, *_ in rows}) == [("hwfet", "1"), ("la92", "1"), ("la92", "2"),
                                                         ("udds", "1"), ("udds", "2"), ("us06", "1"), ("us06", "2")]
    share = {}
    for weight, cycle, phase, outside, below, elsewhere in rows:
        outside, below, elsewhere = float(outside), float(below), float(elsewhere)
        assert 0.0 <= below <= outside <= 100.0 and elsewhere >= 0.0
        assert below + elsewhere == pytest.approx(outside, abs=0.1 + 1e-9)
        share[(weight, cycle, phase)] = outside
    for weight in ("emissions (4,000 lb)", "fuel_economy (3,625 lb)"):
        for phase in ("1", "2"):
            assert share[(weight, "udds", phase)] > share[(weight, "hwfet", "1")]


def test_malibu_verdict_separates_the_fitted_phases(malibu_report):
    """The seven 4,000 lb phases are the calibration set of efficiency_scale (provenance.yaml); the five
    3,625 lb tests of the BRIEF's held-out table are validation; LA92 at 3,625 lb (no test) is a
    prediction. Both verdict lines and ALPHA's column are shown."""
    html = malibu_report.read_text(encoding="utf-8")
    assert html.count('class="phase-row" data-role="calibration"') == 7
    assert html.count('class="phase-row" data-role="validation"') == 5
    assert html.count('class="phase-row" data-role="prediction"') == 2
    text = re.sub(r"<[^>]+>", "", html)
    assert re.search(r"Calibration: \d of 7 phases within ±3\.0 %, RMS \d+\.\d\d %", text)
    assert re.search(r"Validation, never fitted: \d of 5 phases within ±3\.0 %, RMS \d+\.\d\d %", text)
    assert re.search(r"<code>efficiency_scale</code></td><td>0.9889", html)
    assert "emissions: every cycle and phase" in text
    assert "<th>ALPHA mpg</th>" in html and "emissions (4,000 lb)" in text and "fuel_economy (3,625 lb)" in text
    assert html.count('class="label-row"') == 6  # model, measured, ALPHA at each weight


def test_malibu_report_renders_in_chromium(malibu_report):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        missing_tool("Debian's chromium is not installed (.ci/run installs it)")
    try:
        from playwright import sync_api
    except ImportError:
        missing_tool("playwright is not installed (pip install -e '.[test]')")
    ARTIFACTS.mkdir(exist_ok=True)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 1000})
        errors = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("request", lambda r: errors.append(f"external request {r.url}")
                if not r.url.startswith(("file:", "data:")) else None)
        page.goto(malibu_report.as_uri())
        page.wait_for_load_state("load")
        assert page.locator("tr.phase-row").count() == 14
        decoded = page.evaluate("Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)")
        assert len(decoded) > 20 and all(decoded)
        assert page.get_attribute("body", "data-images-ok") == "true"
        page.screenshot(path=str(ARTIFACTS / "report_malibu.png"))
        browser.close()
    assert errors == []


#: the 4,000 lb band per phase [%]: ±3 % (issue acceptance; the study's own model matched within ±3 %),
#: with no exception: US06 phase 1, which the physics fixes of issue 13 had moved to −3.43 % and was
#: held to ±3.5 % for it, is back inside (−1.79 %) since the shift controller follows the kit's lines
#: (efficiency_scale not refitted). Add an entry only with its reason, never silently.
BAND_4000_LB_PCT: dict[tuple[str, int], float] = {}


def test_malibu_4000_lb_phases_within_3_pct_and_audit_closes(malibu_report):
    """Issue acceptance: every 4,000 lb phase within ±3 % of the BRIEF's average (after the one
    documented global calibration, kitgen/malibu.py CALIBRATION; a phase held to another band only
    by a named entry of ``BAND_4000_LB_PCT``, none today); every run closes to 0.01 %."""
    import pandas as pd

    folder = malibu_report.parent / "malibu"
    r = pd.read_csv(folder / "results.csv")
    em = r[r["test_weight"] == "emissions"]
    assert len(em) == 7 and em["mpg_avg"].notna().all()
    fe = r[r["test_weight"] == "fuel_economy"]
    assert fe["mpg_avg"].notna().sum() == 5 and fe.loc[fe["cycle"] == "la92", "mpg_avg"].isna().all()
    band = [BAND_4000_LB_PCT.get((c, int(ph)), 3.0) for c, ph in zip(em["cycle"], em["phase"])]
    assert (em["error_pct"].abs() <= band).all(), em[["cycle", "phase", "error_pct"]]
    a = pd.read_csv(folder / "audit.csv")
    assert ((a["energy_conservation_pct"] - 100).abs() <= 0.01).all()


def test_malibu_0_60_mph_brackets_the_published_road_tests(malibu_report):
    """0-60 mph against published road tests of this car (2.5 L, about 3,500 lb curb): 7.8 to 8.0 s
    ("just under eight seconds", Car and Driver's drive of the 2013 Malibu 2.5; "most outlets peg
    0-60 at 7.8 s", drivechicago.com review of the 2013 Malibu 2LT).

    A road test runs at curb weight plus driver and instruments: about the 3,625 lb fuel-economy
    ETW (curb + 300 lb by the EPA's definition), and lighter than the 4,000 lb emissions ETW. So
    the 4,000 lb model must not beat the quick end, 7.8 s, and the 3,625 lb model must not be slower
    than the slow end, 8.0 s. (Before issue 13's launch fixes the 4,000 lb model did 7.27 s and
    fails this; the 3,625 lb model, at 7.23 s after them, is still quicker than the road tests.)
    """
    import pandas as pd

    perf = pd.read_csv(malibu_report.parent / "malibu" / "performance.csv").set_index("test_weight")
    assert perf.loc["emissions", "t_0_60_mph_s"] >= 7.8
    assert perf.loc["fuel_economy", "t_0_60_mph_s"] <= 8.0


def test_a_report_without_intervals_says_so(malibu_report):
    """With ``uncertainty.in_report`` off (the default, workflow_config), the verdict shows no
    interval column and says how to get the intervals (docs/uncertainty.md)."""
    html = malibu_report.read_text(encoding="utf-8")
    assert 'id="uncertainty-absent"' in html and "make report-uncertainty" in html
    assert "model 95 % interval" not in html
