"""bench/vs_fastsim.py: reading `python -m simulate bench`'s table and summarising the rounds.

No timing is tested. The sample output below is the layout cmd_bench in simulate/__main__.py
prints (a header line, a column line, one row per cycle); the summary's expected values are
hand calculations on the synthetic rounds built here. FASTSim is not needed (CI does not install the
bench extra): the FASTSim calls themselves run only in `make bench-vs-fastsim`."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("vs_fastsim", ROOT / "bench" / "vs_fastsim.py")
vs = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = vs  # dataclasses look their module up there
_spec.loader.exec_module(vs)

SAMPLE = """malibu: step 0.01 s, ms per run (warm: min/median of 10 after a first run; cold: new process, imports included)
cycle     warm_min  warm_med      cold     first
udds          20.9      22.4    1903.2     310.5
hwfet         12.0      12.6    1850.0     290.1
"""


def test_the_bench_table_is_read_per_cycle():
    run = vs.parse_simulate_bench(SAMPLE)
    assert run.step_s == 0.01
    assert run.warm_min_ms == {"udds": 20.9, "hwfet": 12.0}
    assert run.warm_median_ms == {"udds": 22.4, "hwfet": 12.6}
    assert run.cold_ms == {"udds": 1903.2, "hwfet": 1850.0}


def test_a_missing_cycle_or_header_is_named():
    with pytest.raises(ValueError, match="for hwfet"):
        vs.parse_simulate_bench(SAMPLE.replace("hwfet ", "us06  "))
    with pytest.raises(ValueError, match="expected a line '<vehicle>: step <s> s"):
        vs.parse_simulate_bench(SAMPLE.split("\n", 1)[1])


def test_summary_takes_min_of_all_runs_median_of_round_medians_and_the_ratio():
    r1 = vs.BenchRun(0.01, {"udds": 20.0, "hwfet": 12.0}, {"udds": 24.0, "hwfet": 13.0}, {"udds": 1900.0, "hwfet": 1800.0})
    r2 = vs.BenchRun(0.01, {"udds": 22.0, "hwfet": 11.0}, {"udds": 26.0, "hwfet": 15.0}, {"udds": 2100.0, "hwfet": 1700.0})
    fs_warm = {"udds": [[8.0, 10.0, 9.0], [7.0, 11.0, 12.0]], "hwfet": [[4.0, 5.0, 6.0], [5.0, 5.0, 5.0]]}
    rows = {r.label: r for r in vs.summarise([r1, r2], fs_warm, [800.0, 1000.0], {"udds": 1369.0, "hwfet": 765.0},
                                             {"udds": 1369, "hwfet": 765})}
    # min over rounds: ours min(20, 22) = 20, FASTSim min(8, 10, 9, 7, 11, 12) = 7
    assert (rows["warm UDDS min"].ours_ms, rows["warm UDDS min"].fastsim_ms) == (20.0, 7.0)
    assert rows["warm UDDS min"].ratio == pytest.approx(20.0 / 7.0)
    # median of round medians: ours median(24, 26) = 25; FASTSim median(9, 11) = 10
    assert (rows["warm UDDS median"].ours_ms, rows["warm UDDS median"].fastsim_ms) == (25.0, 10.0)
    assert (rows["warm HWFET min"].ours_ms, rows["warm HWFET min"].fastsim_ms) == (11.0, 4.0)
    # 1369 s at 0.01 s = 136,900 of our steps; FASTSim's 1369 steps at 1 s
    assert (rows["warm UDDS min"].ours_steps, rows["warm UDDS min"].fastsim_steps) == (136900, 1369)
    assert (rows["new process, one UDDS, min"].ours_ms, rows["new process, one UDDS, min"].fastsim_ms) == (1900.0, 800.0)
    assert rows["new process, one UDDS, median"].ratio == pytest.approx(2000.0 / 900.0)


JSON_SAMPLE = """{"vehicle": "malibu", "step_s": 0.01, "repeats": 10, "load_average": [1.0, 1.0, 1.0], "cpus": 2,
 "runs": [{"test_weight": "emissions", "cycle": "udds", "warm_min_ms": 47.1, "warm_median_ms": 48.2, "cold_ms": 1171.0},
          {"test_weight": "emissions", "cycle": "hwfet", "warm_min_ms": 26.2, "warm_median_ms": 26.9, "cold_ms": 1204.6},
          {"test_weight": "fuel_economy", "cycle": "udds", "warm_min_ms": 99.0, "warm_median_ms": 99.0, "cold_ms": 9.0}]}"""


def test_the_bench_json_is_read_at_the_first_test_weight():
    """The figures of the first test weight's rows (emissions), not the later weight's."""
    run = vs.parse_simulate_bench_json(JSON_SAMPLE)
    assert run.step_s == 0.01
    assert run.warm_min_ms == {"udds": 47.1, "hwfet": 26.2}
    assert run.warm_median_ms == {"udds": 48.2, "hwfet": 26.9}
    assert run.cold_ms == {"udds": 1171.0, "hwfet": 1204.6}
    with pytest.raises(ValueError, match="expected runs of hwfet at test weight emissions"):
        vs.parse_simulate_bench_json(JSON_SAMPLE.replace('"hwfet"', '"us06"'))


def test_an_older_table_with_more_columns_is_read():
    """The bench of an older checkout printed an audit column after `first`."""
    text = SAMPLE.replace("310.5", "310.5     125.3").replace("290.1", "290.1      64.0")
    assert vs.parse_simulate_bench(text).warm_min_ms == {"udds": 20.9, "hwfet": 12.0}


def test_a_schedule_resampled_to_a_finer_step_keeps_its_points_and_distance():
    """Hand-made: 0, 2, 2, 0 m/s at 1 s steps -> 0.5 s steps is 0, 1, 2, 2, 2, 1, 0 (linear);
    trapezoidal distance 1 + 2 + 1 = 4 m at either step."""
    t, v = vs.resample_schedule([0.0, 1.0, 2.0, 3.0], [0.0, 2.0, 2.0, 0.0], 0.5)
    assert t.tolist() == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    assert v.tolist() == [0.0, 1.0, 2.0, 2.0, 2.0, 1.0, 0.0]
    assert np.trapezoid(v, t) == pytest.approx(4.0, rel=1e-15)


def test_a_cycle_resampled_to_our_step_keeps_its_points_and_distance(cycles_mirror):
    """UDDS (1 s points) at 0.01 s: 136,901 points (1369 s / 0.01 s + 1), every whole second's speed
    unchanged, the same trapezoidal distance (within rounding)."""
    import csv

    with open(cycles_mirror / "udds.csv", newline="") as f:
        rows = [r for r in csv.reader(f) if r and r[0].replace(".", "", 1).isdigit()]
    t0 = np.array([float(r[0]) for r in rows])
    v0 = np.array([float(r[1]) for r in rows])
    t, v = vs.resample_schedule(t0, v0, 0.01)
    assert len(t) == round(t0[-1] / 0.01) + 1 and t[-1] == t0[-1]
    np.testing.assert_array_equal(v[::100], v0)
    assert np.trapezoid(v, t) == pytest.approx(np.trapezoid(v0, t0), rel=1e-12)


def test_a_schedule_that_is_not_whole_steps_is_refused():
    with pytest.raises(ValueError, match="whole number of 0.3 s steps; found 1.0 s"):
        vs.resample_schedule([0.0, 1.0], [0.0, 1.0], 0.3)
    with pytest.raises(ValueError, match="times from 0, increasing"):
        vs.resample_schedule([0.0, 2.0, 1.0], [0.0, 1.0, 1.0], 0.5)


def test_rounds_alternate_every_step_in_turn():
    """Three rounds of ours, FASTSim at 1 s, FASTSim fine: A B C A B C A B C, each label's results in
    round order, the report called after each round."""
    log, reports = [], []

    def step(label):
        def fn():
            log.append(label)
            return f"{label}{sum(x == label for x in log)}"
        return fn

    got = vs.run_rounds(3, [(x, step(x)) for x in ("ours", "fastsim", "fine")],
                        lambda i, out: reports.append((i, len(out["fine"]))))
    assert log == ["ours", "fastsim", "fine"] * 3
    assert got == {"ours": ["ours1", "ours2", "ours3"], "fastsim": ["fastsim1", "fastsim2", "fastsim3"],
                   "fine": ["fine1", "fine2", "fine3"]}
    assert reports == [(0, 1), (1, 2), (2, 3)]


STEP_JSON = """{"test_weight": "emissions", "step_s": 0.01, "fine_step_s": 0.000625, "cycles": {
 "udds": {"default_fuel_g": 1003.0, "fine_fuel_g": 1000.0, "default_distance_m": 11990.0, "fine_distance_m": 11990.0},
 "hwfet": {"default_fuel_g": 999.0, "fine_fuel_g": 1000.0, "default_distance_m": 16000.0, "fine_distance_m": 16016.0}}}"""


def test_the_step_change_is_read_and_given_in_percent_of_the_fine_step():
    """Hand calculation: (1003 - 1000) / 1000 = +0.3 %; (999 - 1000) / 1000 = -0.1 %;
    distance (16000 - 16016) / 16016 = -0.0999 %."""
    sc = vs.parse_step_change(STEP_JSON)
    assert (sc.step_s, sc.fine_step_s, sc.test_weight) == (0.01, 0.000625, "emissions")
    assert sc.fuel_change_pct("udds") == pytest.approx(0.3)
    assert sc.fuel_change_pct("hwfet") == pytest.approx(-0.1)
    assert sc.distance_change_pct("udds") == 0.0
    assert sc.distance_change_pct("hwfet") == pytest.approx(-16 / 160.16)
    fs = vs.StepChange(1.0, 0.01, {"udds": (2.0, 1.0), "hwfet": (1.0, 1.0)}, {"udds": (1.0, 1.0), "hwfet": (1.0, 2.0)})
    text = vs.format_step_change(sc, fs)
    assert "ours 0.01 -> 0.000625 s" in text and "FASTSim 1 -> 0.01 s" in text
    assert text.splitlines()[1].split() == ["UDDS", "+0.300", "+0.000", "+100.000", "+0.000"]
    assert text.splitlines()[2].split() == ["HWFET", "-0.100", "-0.100", "+0.000", "-50.000"]
    with pytest.raises(ValueError, match="fine_fuel_g.*for hwfet"):
        vs.parse_step_change(STEP_JSON.replace('"fine_fuel_g": 1000.0, "default_distance_m": 16000.0',
                                               '"default_distance_m": 16000.0'))


def test_the_same_schedule_table_has_no_new_process_rows():
    """(b): warm rows only, FASTSim's steps at our step (1369 s / 0.01 s = 136,900 both)."""
    r1 = vs.BenchRun(0.01, {"udds": 20.0, "hwfet": 12.0}, {"udds": 24.0, "hwfet": 13.0}, {"udds": 1.0, "hwfet": 1.0})
    fine = {"udds": [[1300.0, 1250.0]], "hwfet": [[700.0, 720.0]]}
    rows = vs.summarise([r1], fine, None, {"udds": 1369.0, "hwfet": 765.0}, {"udds": 136900, "hwfet": 76500})
    assert [r.label for r in rows] == ["warm UDDS min", "warm UDDS median", "warm HWFET min", "warm HWFET median"]
    assert rows[0].fastsim_ms == 1250.0 and rows[0].ratio == pytest.approx(20.0 / 1250.0)
    assert rows[0].ours_steps == rows[0].fastsim_steps == 136900
