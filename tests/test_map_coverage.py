"""Where the fuel map is measured (pipeline.derive.engine_map.coverage) and the report's table of it.

Expected values are hand calculations on hand-built points: a rectangle of stand points from 1000 to
3000 rpm and 10 to 100 Nm with the idle point at 650 rpm and 10 Nm has a hull of the idle point and three of the corners; a
point's side of each edge and a run's fuel shares follow by hand.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pipeline.derive.engine_map.coverage import (fuel_outside_pct, inside_hull, measured_region,
                                                 region_attributes, region_from_attributes)


@pytest.fixture()
def points():
    grid = [(n, t) for n in (1000.0, 2000.0, 3000.0) for t in (10.0, 55.0, 100.0)]
    rows = [{"speed_rpm": n, "torque_Nm": t, "origin": "measured"} for n, t in grid]
    rows += [{"speed_rpm": 650.0, "torque_Nm": 10.0, "origin": "idle"},
             # what the method adds is not measured: an edge estimate, the motoring curve, a max-torque point
             {"speed_rpm": 500.0, "torque_Nm": 150.0, "origin": "edge"},
             {"speed_rpm": 2000.0, "torque_Nm": -30.0, "origin": "motoring"},
             {"speed_rpm": 2500.0, "torque_Nm": 130.0, "origin": "max_torque"}]
    return pd.DataFrame(rows).assign(fuel_g_per_s=1.0)


def test_hull_of_the_measured_firing_points_only(points):
    """The hull's corners: the idle point and three corners of the stand's rectangle, counter-clockwise
    ((1000, 10) lies on the bottom edge from the idle point to (3000, 10), so it is no vertex); no added
    point; the lowest mapped speed is the stand's 1000 rpm, not the idle point's 650."""
    region = measured_region(points)
    hull = [tuple(v) for v in region["hull"]]
    assert sorted(hull) == [(650.0, 10.0), (1000.0, 100.0), (3000.0, 10.0), (3000.0, 100.0)]
    h = np.asarray(region["hull"])
    signed_area = 0.5 * np.sum(h[:, 0] * np.roll(h[:, 1], -1) - np.roll(h[:, 0], -1) * h[:, 1])
    assert signed_area > 0  # counter-clockwise
    assert region["lowest_mapped_speed_rpm"] == 1000.0
    assert region_from_attributes(region_attributes(region)) == region
    assert json.loads(region_attributes(region)["measured_hull_json"]) == region["hull"]
    assert region_from_attributes({}) is None


def test_inside_the_hull_by_hand(points):
    """(2000, 50) inside; (800, 10) on the edge from the idle point to (1000, 10): inside; (800, 50) above the
    edge from (650, 10) to (1000, 100), whose torque at 800 rpm is 10 + 150 / 350 · 90 = 48.57 Nm: outside;
    (2000, 5) below the lowest load and (3500, 50) above the highest speed: outside."""
    region = measured_region(points)
    got = inside_hull(region, [2000.0, 800.0, 800.0, 800.0, 2000.0, 3500.0], [50.0, 10.0, 48.0, 50.0, 5.0, 50.0])
    assert got.tolist() == [True, True, True, False, False, False]


def test_fuel_shares_by_hand(points):
    """A run of five samples: 3 g/s inside, 0.5 g/s at 800 rpm above the hull (below the lowest mapped
    speed) and 1.5 g/s at 2000 rpm, 5 Nm (below the lowest load): 2 of 5 g/s outside = 40 %, of it 0.5 of
    5 = 10 % below the lowest mapped speed. A run that burnt nothing has no share."""
    region = measured_region(points)
    n = [2000.0, 2500.0, 1500.0, 800.0, 2000.0]
    t = [50.0, 80.0, 20.0, 50.0, 5.0]
    f = [1.0, 1.0, 1.0, 0.5, 1.5]
    got = fuel_outside_pct(region, n, t, f)
    assert got["outside_pct"] == pytest.approx(40.0)
    assert got["below_speed_pct"] == pytest.approx(10.0)
    assert fuel_outside_pct(region, n, t, np.zeros(5)) == {"outside_pct": 0.0, "below_speed_pct": 0.0}


def test_the_reports_table_per_phase_joins_a_phases_segments(points, tmp_path):
    """A nine-sample run (1 s apart) of a cycle with segments [0, 3), [3, 6), [6, 9) s in phases 1, 2, 1
    (as US06's): 1 g/s at every sample, outside the hull at 0 s (800 rpm, 50 Nm: below the lowest mapped
    speed) and at 7 s (2000 rpm, 5 Nm: below the lowest load). Phase 1 is both end segments: 2 of its 6 g/s
    outside = 33.3 %, 1 of 6 = 16.7 % below the lowest mapped speed; phase 2 burns nothing outside. Rows
    name the test weight with its ETW, as the verdict does."""
    import xarray as xr

    from reporting.build import map_coverage_section

    t = np.arange(9.0)
    n = np.full(9, 2000.0)
    torque = np.full(9, 50.0)
    n[0], torque[7] = 800.0, 5.0
    ds = xr.Dataset({"engine_speed_rpm": ("time_s", n), "engine_torque_Nm": ("time_s", torque),
                     "fuel_map_g_per_s": ("time_s", np.ones(9))}, coords={"time_s": t},
                    attrs={"test_weight": "fuel_economy", "cycle": "us06"})
    path = tmp_path / "fuel_economy_us06.nc"
    ds.to_netcdf(path, engine="netcdf4")
    attrs = region_attributes(measured_region(points))
    cycles = [{"name": "us06", "phases_s": [0.0, 3.0, 6.0, 9.0], "segment_phases": [1, 2, 1]}]
    sec = map_coverage_section({"fuel_economy_us06": path}, attrs, {"fuel_economy": 3625.0}, cycles)
    rows = {r["phase"]: r for r in sec["rows"]}
    assert set(rows) == {"1", "2"}
    assert (rows["1"]["outside"], rows["1"]["below_speed"], rows["1"]["elsewhere"]) == ("33.3", "16.7", "16.7")
    assert (rows["2"]["outside"], rows["2"]["below_speed"]) == ("0.0", "0.0")
    assert rows["1"]["test_weight"] == "fuel_economy (3,625 lb)"
    assert sec["lowest_mapped_speed_rpm"] == "1,000"
    whole = map_coverage_section({"fuel_economy_us06": path}, attrs)["rows"]
    assert [(r["phase"], r["outside"]) for r in whole] == [("all", "22.2")]  # 2 of 9 g/s
    assert map_coverage_section({"fuel_economy_us06": path}, {}) is None


def test_points_that_span_no_area_have_no_hull():
    """Two points, or three on one line (the same torque at three speeds), enclose nothing: no region, and
    engine.nc gets no hull attributes (the report then shows no coverage table), never a failed rule."""
    line = pd.DataFrame({"speed_rpm": [1000.0, 2000.0, 3000.0], "torque_Nm": [50.0, 50.0, 50.0],
                         "origin": "measured"})
    assert measured_region(line) is None
    assert measured_region(line.iloc[:2]) is None
    slanted = line.assign(torque_Nm=[10.0, 20.0, 30.0])
    assert measured_region(slanted) is None
    assert region_attributes(None) == {}
