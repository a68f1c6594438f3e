"""Sweeps: study files, variant physics, and the sweep DAG under the SLURM profile."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from simulate.errors import InputError
from simulate.study_file import batch_rows, batch_size_of, default_batch_size, gather_batches
from simulate.sweep import n_batches, read_study, vary_model

ROOT = Path(__file__).resolve().parent.parent


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_full_factorial_has_the_product_of_levels(tmp_path):
    """2 x 3 x 2 levels = 12 variants (hand count); an omitted factor keeps the kit's value."""
    p = write(tmp_path, "vehicle: v\nfactors:\n  road_load_scale: [0.9, 1.1]\n  final_drive_ratio: [2.5, 3, 3.5]\n"
                        "  shift_strategy: [alphashift, table]\n")
    settings, table = read_study(p)
    assert len(table) == 12 and table["variant"].tolist() == list(range(12))
    assert table["displacement_scale"].isna().all()
    assert settings["batch_size"] is None and n_batches(12, 5) == 3  # unset: the workflow chooses


def test_an_explicit_batch_size_wins(tmp_path):
    """batch_size: 7 is used whatever the variants and cores; left out, the default batching's
    (10,000 variants on 2 cores: 1,250, the hand-worked case below)."""
    settings, _ = read_study(write(tmp_path, "vehicle: v\nbatch_size: 7\nfactors: {road_load_scale: [1]}\n"))
    assert settings["batch_size"] == 7
    assert batch_size_of(settings, 10_000, 2) == batch_size_of(settings, 10_000, None) == 7
    assert batch_size_of({**settings, "batch_size": None}, 10_000, 2) == 1_250


@pytest.mark.parametrize("n_variants, cores, size, count", [
    # hand-worked: r = min(max(1, N // (500 P)), 4) rounds; B = min(r P, max(1, N // 50), 200); size ceil(N / B)
    (10_000, 2, 1_250, 8),     # r = min(10, 4) = 4: bench10000's hand-set 8 batches of 1,250
    (3_000, 2, 500, 6),        # r = 3
    (2_000, 2, 500, 4),        # r = 2
    (1_001, 2, 501, 2),        # r = 1: one batch a core, ceil(1001 / 2) = 501
    (350, 2, 175, 2),          # r = 1 (a round below 500 a batch, but one batch a core halves the wall time)
    (100, 2, 50, 2),           # min(2, 100 // 50) = 2
    (99, 2, 99, 1),            # min(2, 1) = 1: seconds of runs, a second start would cost what it saves
    (7, 2, 7, 1),              # at least one batch
    (10_000, 3, 834, 12),      # r = min(6, 4) = 4; ceil(10000 / 12) = 834
    (10_000, 64, 157, 64),     # r = 1: one round of 64
    (10_000, None, 500, 20),   # cluster: 10000 // 500 = 20
    (10_000_000, None, 50_000, 200),  # cluster: capped at 200 batches
    (499, None, 499, 1),       # cluster: below one batch's minimum
])
def test_default_batching_from_variants_and_cores(n_variants, cores, size, count):
    assert default_batch_size(n_variants, cores) == size
    assert n_batches(n_variants, size) == count


def test_default_batching_refuses_nonsense():
    with pytest.raises(ValueError, match="at least one variant"):
        default_batch_size(0, 2)
    with pytest.raises(ValueError, match="cores >= 1"):
        default_batch_size(100, 0)


def _fake_batch(rows):
    """run_batch's rows for variants ``rows`` on two cycles (fuel = 10 x variant + cycle index)."""
    return pd.DataFrame([{"variant": v, "cycle": c, "fuel_g": 10.0 * v + i} for v in rows
                         for i, c in enumerate(("udds", "hwfet"))])


@pytest.mark.parametrize("size", [1, 3, 4, 10])
def test_gathered_batches_are_the_same_whatever_the_batching(size):
    """Ten variants cut into batches of 1, 3, 4 or 10 (batch_rows, as study_batch cuts them) and gathered
    in any order give one table, sorted by variant and cycle: the same CSV text as one batch of all."""
    table = pd.DataFrame({"variant": np.arange(10)})
    batches = [_fake_batch(batch_rows(table, b, size)["variant"]) for b in range(n_batches(10, size))]
    got = gather_batches(batches[::-1], table).to_csv(index=False)
    assert got == gather_batches([_fake_batch(range(10))], table).to_csv(index=False)
    assert got.splitlines()[1:3] == ["0,hwfet,1.0", "0,udds,0.0"]


def test_batches_of_another_batching_are_refused():
    """Batch files left from another batch size: a variant twice, or one missing, is named."""
    table = pd.DataFrame({"variant": np.arange(6)})
    with pytest.raises(InputError, match="variant 2 twice on hwfet"):
        gather_batches([_fake_batch([0, 1, 2]), _fake_batch([2, 3, 4, 5])], table, "s.yaml")
    with pytest.raises(InputError, match="1 missing, the first 3"):
        gather_batches([_fake_batch([0, 1, 2]), _fake_batch([4, 5])], table, "s.yaml")


@pytest.mark.parametrize("text, pattern", [
    ("vehicle: v\nfactors: {road_load: [1]}\n", r"factors\.road_load"),
    ("vehicle: v\nfactors: {road_load_scale: [-1]}\n", r"road_load_scale > 0"),
    ("vehicle: v\nfactors: {shift_strategy: [fuzzy]}\n", r"shift_strategy one of"),
    ("factors: {road_load_scale: [1]}\n", r"column 'vehicle'"),
    ("vehicle: v\n", r"exactly one of factors"),
    ("vehicle: v\nvariants: [{final_drive: 3}]\n", r"variants\[0\]\.final_drive"),
    ("vehicle: v\nbatchsize: 3\nfactors: {road_load_scale: [1]}\n", r"column 'batchsize'"),
])
def test_bad_study_is_named(tmp_path, text, pattern):
    with pytest.raises(InputError, match=pattern):
        read_study(write(tmp_path, text))


@pytest.fixture(scope="module")
def base_model(tmp_path_factory):
    """The simulator tests' synthetic vehicle (tests/simfixtures.py), at its 'heavy' weight."""
    import simfixtures as fx
    from simulate.params import SimulationParameters
    from simulate import inputs

    p = SimulationParameters()
    d = inputs.load_derived(fx.write_derived(tmp_path_factory.mktemp("derived")), fx.SETUP, p)
    return d.model(fx.SETUP, "heavy", p)


def test_displacement_scaling_keeps_bsfc(base_model):
    """Constant BMEP and BSFC: fuel at (n, s·T) is s·fuel(n, T); inertia and max torque scale by s;
    K by 1/sqrt(s) so the stall speed at the scaled torque is unchanged (hand derivation)."""
    m = base_model
    s = 1.4
    v = vary_model(m, [1.0] * len(m.ratio), displacement_scale=s)
    np.testing.assert_allclose(v.e_t, m.e_t * s)
    np.testing.assert_allclose(v.e_fuel, m.e_fuel * s)
    np.testing.assert_allclose(v.e_tmax, m.e_tmax * s)
    assert v.scalars.engine_inertia_kgm2 == pytest.approx(m.scalars.engine_inertia_kgm2 * s)
    # stall: n = K sqrt(T) -> with T' = sT and K' = K/sqrt(s), n' = n
    np.testing.assert_allclose(v.c_k * np.sqrt(s * 100.0), m.c_k * np.sqrt(100.0))
    assert m.e_t[0] != v.e_t[0]  # the base is not modified


def test_road_load_final_drive_and_strategy(base_model):
    m = base_model
    ratios = [3.0, 2.0, 1.0, 0.8][: len(m.ratio)]
    v = vary_model(m, ratios, road_load_scale=0.8, final_drive_ratio=4.0, shift_strategy="table")
    for k in ("road_load_A_N", "road_load_B_N_per_mps", "road_load_C_N_per_mps2"):
        assert getattr(v.scalars, k) == pytest.approx(0.8 * getattr(m.scalars, k))
    np.testing.assert_allclose(v.ratio, np.asarray(ratios) * 4.0)
    assert v.scalars.shift_strategy_code == 1.0


@pytest.mark.slow
def test_sweep_dag_is_valid_under_the_slurm_profile():
    """Dry run of a sweep with the cluster profile: the DAG builds with Snakemake's SLURM executor."""
    pytest.importorskip("snakemake_executor_plugin_slurm")
    exe = Path(sys.executable).with_name("snakemake")
    r = subprocess.run([str(exe), "--profile", "profiles/slurm", "-n", "--forceall",
                        "reports/studies/example/summary.html"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:] + r.stdout[-3000:]
    out = r.stdout + r.stderr
    assert "study_batch" in out and "study_summary" in out


def test_unvaried_batch_equals_a_plain_run(base_model, cycles_mirror):
    """A variant that changes nothing gives the simulator's own fuel for the cycle (same loop)."""
    from simulate import results
    from simulate.inputs import read_cycle
    from simulate.sweep import run_batch

    sdt, sched = read_cycle(cycles_mirror / "hwfet.csv")
    plain = results.simulate_run(base_model, sdt, sched, (0.0, 765.0))
    fuel_plain = plain.acc[["fuel_map_g", "fuel_accel_g", "fuel_tipin_g"]].to_numpy().sum()
    variants = pd.DataFrame([{"variant": 0, "test_weight": "heavy", "road_load_scale": None,
                              "displacement_scale": None, "final_drive_ratio": None, "shift_strategy": None}])
    out = run_batch({"heavy": base_model}, [1.0], variants, {"hwfet": (sdt, sched)}, {"hwfet": (0.0, 765.0)},
                    {"heavy": ["hwfet"]}, 0.742, "heavy")
    assert out.loc[0, "fuel_g"] == pytest.approx(fuel_plain, rel=1e-12)
    assert abs(out.loc[0, "energy_conservation_pct"] - 100) <= 0.01


@pytest.mark.slow
def test_a_study_gives_the_same_results_whatever_its_batching(example_study_page, cycles_mirror):
    """The example study (batch_size 25: 54 variants in 3 batches) run again by the workflow with its
    batch_size left out (the default on 2 cores: min(2, 54 // 50) = one batch of 54) and with batch_size 7
    (8 batches, the last of 5): the same results.csv, byte for byte."""
    import re

    work = example_study_page.parents[3]
    spec = (work / "studies" / "example.yaml").read_text()
    unset = re.sub(r"^batch_size:.*\n", "", spec, flags=re.M)
    assert unset != spec
    (work / "studies" / "example_unset.yaml").write_text(unset)
    (work / "studies" / "example_by7.yaml").write_text(unset + "batch_size: 7\n")
    exe = Path(sys.executable).with_name("snakemake")
    r = subprocess.run([str(exe), "--cores", "2", "reports/studies/example_unset/results.csv",
                        "reports/studies/example_by7/results.csv", "--config", f"cycles_mirror={cycles_mirror}"],
                       cwd=work, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-4000:]
    studies = work / "reports" / "studies"
    assert [len(list((studies / s / "batches").glob("*.csv"))) for s in ("example", "example_unset", "example_by7")] \
        == [3, 1, 8]
    reference = (studies / "example" / "results.csv").read_bytes()
    assert (studies / "example_unset" / "results.csv").read_bytes() == reference
    assert (studies / "example_by7" / "results.csv").read_bytes() == reference
