"""bench/vs_fastsim.py: reading `python -m simulate bench`'s table and summarising the rounds.

No timing is tested. The sample output below is the layout cmd_bench in simulate/__main__.py
prints (a header line, a column line, one row per cycle); the summary's expected values are
hand calculations on the synthetic rounds built here."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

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
