"""EPA schedules: parsed, checked against EPA's sample counts and distances,
cached with provenance by the ``cycle`` rule (from the mirror in tests)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.kit.cycles import SCHEDULES, check_schedule, distance_mi, obtain, parse_epa_text
from pipeline.errors import PipelineError

ROOT = Path(__file__).resolve().parent.parent


def test_distance_of_a_constant_speed_is_speed_times_time():
    """36 mph for 100 s is 1.0 mi (hand calculation)."""
    assert distance_mi(np.arange(101), np.full(101, 36.0)) == pytest.approx(1.0)


@pytest.mark.parametrize("name", list(SCHEDULES))
def test_mirror_schedules_pass_epa_checks(cycles_mirror, name):
    """Distances within 0.1 % of EPA's 7.45, 10.26, 8.01, 9.82 mi (BRIEF / issue)."""
    df, origin = obtain(name, cycles_mirror)
    s = SCHEDULES[name]
    assert len(df) == s.samples
    assert abs(origin["distance_mi"] / s.distance_mi - 1) <= 1e-3
    assert origin["kind"] == "mirror" and len(origin["sha256"]) == 64


def test_parse_epa_text_format():
    text = "UDDS.TXT Urban Dynamometer Driving Schedule\r\nTest Time, secs\tTarget Speed, mph\r\n0\t0.0\r\n1\t0.0\r\n2\t3.0\r\n"
    df = parse_epa_text(text, "uddscol.txt")
    assert df["time_s"].tolist() == [0, 1, 2] and df["speed_mph"].tolist() == [0, 0, 3.0]


def test_truncated_schedule_is_an_error(tmp_path, cycles_mirror):
    df = pd.read_csv(cycles_mirror / "hwfet.csv").iloc[:-10]
    df.to_csv(tmp_path / "hwfet.csv", index=False)
    with pytest.raises(PipelineError, match=r"hwfet\.csv: hwfet: 766 samples at 1 Hz \(EPA\), found 756"):
        obtain("hwfet", tmp_path)


def test_wrong_distance_is_an_error(tmp_path, cycles_mirror):
    df = pd.read_csv(cycles_mirror / "us06.csv")
    df["speed_mph"] = df["speed_mph"] * 1.01  # 1 % too far
    df.to_csv(tmp_path / "us06.csv", index=False)
    with pytest.raises(PipelineError, match=r"distance 8\.01 mi within 0\.1 %"):
        obtain("us06", tmp_path)


def test_missing_mirror_file_is_an_error(tmp_path):
    with pytest.raises(PipelineError, match=r"la92\.csv: the mirrored la92 schedule"):
        obtain("la92", tmp_path)


def test_check_rejects_a_gap():
    t = np.r_[np.arange(500), np.arange(501, 1371)]
    df = pd.DataFrame({"time_s": t, "speed_mph": 0.0})
    with pytest.raises(PipelineError, match="1 Hz samples"):
        check_schedule(SCHEDULES["udds"], df, "x")


def copy_workflow(dst: Path) -> Path:
    for item in ("Snakefile", "workflow", "config", "pipeline", "simulate", "profiles"):  # pipeline uses simulate's contract
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, dst / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dst / item)
    return dst


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("snakemake")
    return subprocess.run([str(exe), "--cores", "1", *args], cwd=workdir, capture_output=True, text=True,
                          timeout=300)


@pytest.mark.slow
def test_rule_writes_schedule_and_provenance_from_mirror(tmp_path, cycles_mirror):
    work = copy_workflow(tmp_path)
    r = snakemake(work, "derived/cycles/udds.csv", "--config", f"cycles_mirror={cycles_mirror}")
    assert r.returncode == 0, r.stderr[-3000:]
    out = work / "derived" / "cycles" / "udds.csv"
    df = pd.read_csv(out)
    assert list(df.columns) == ["time_s", "speed_mph"] and len(df) == 1370
    prov = json.loads((work / "derived" / "cycles" / "udds.csv.prov.json").read_text())
    assert prov["rule"] == "cycle" and prov["sources"]["schedule"]["kind"] == "mirror"
    assert prov["inputs"]["mirrored"][0]["sha256"] == prov["sources"]["schedule"]["sha256"]
    first = out.read_bytes(), (work / "derived" / "cycles" / "udds.csv.prov.json").read_bytes()
    out.unlink()
    r = snakemake(work, "derived/cycles/udds.csv", "--config", f"cycles_mirror={cycles_mirror}")
    assert r.returncode == 0
    assert (out.read_bytes(), (work / "derived" / "cycles" / "udds.csv.prov.json").read_bytes()) == first


@pytest.mark.slow
def test_rule_fails_cleanly_without_schedule(tmp_path):
    work = copy_workflow(tmp_path)
    (tmp_path / "empty").mkdir()
    r = snakemake(work, "derived/cycles/hwfet.csv", "--config", f"cycles_mirror={tmp_path / 'empty'}")
    assert r.returncode != 0
    assert not (work / "derived" / "cycles" / "hwfet.csv").exists()
