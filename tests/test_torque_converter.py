"""Torque converter curves: synthetic truth, the back-drive rules, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.errors import KitError
from pipeline.kit.schema import TorqueConverter
from pipeline.derive.torque_converter import converter_table as _converter_table
from pipeline.derive.torque_converter import k_factor, mirror_backdrive
from pipeline.workflow.config import DEFAULTS

ROOT = Path(__file__).resolve().parent.parent
# the workflow's method settings and a kit's default converter constants (vehicle.yaml keys left out)
_TC = TorqueConverter(mass_kg=10.0, diameter_m=0.25)
SETTINGS = {**DEFAULTS.driveline.converter_params(), "backdrive_torque_ratio": _TC.backdrive_torque_ratio.value,
            "backdrive_k_gain": _TC.backdrive_k_gain.value, "coupling_k_multiple": _TC.coupling_k_multiple.value}


def converter_table(df, **kw):
    return _converter_table(df, **{**SETTINGS, **kw})


def k_true(sr):
    """Synthetic K [rpm/sqrt(Nm)]: 140 at stall, capacity 1/K² falling as 1 - SR², steep towards coupling."""
    sr = np.asarray(sr, dtype=float)
    return 140.0 / np.sqrt(1.0 - sr**2)


def tr_true(sr):
    """Synthetic torque ratio: 2.1 at stall falling linearly to 1 at the coupling point SR 0.85."""
    sr = np.asarray(sr, dtype=float)
    return np.where(sr < 0.85, 2.1 - (1.1 / 0.85) * sr, 1.0)


def _stand(sr, speed_rpm=2000.0):
    t_in = (speed_rpm / k_true(sr)) ** 2
    df = pd.DataFrame({"speed_ratio": sr, "input_speed_rpm": speed_rpm, "input_torque_Nm": t_in,
                       "output_torque_Nm": t_in * tr_true(sr)})
    df.index = np.arange(2, len(df) + 2)
    return df


def test_k_factor_hand_calculation():
    """Hand calc: 2000 rpm at 200 Nm → 2000/√200 = 141.42 rpm/√Nm."""
    assert k_factor(2000.0, 200.0) == pytest.approx(141.421, abs=1e-3)


def test_synthetic_truth_recovered_within_2pct():
    """Stand sweep SR 0.35 to 0.95 step 0.05; K within 2 % where tested, also between nodes and
    at the extrapolated SR below 0.35 (the truth's capacity is quadratic in SR and its torque ratio linear
    there, so the extension holds)."""
    sr = np.round(np.arange(0.35, 0.951, 0.05), 4)
    ds, events = converter_table(_stand(sr))
    k = ds["k_factor"]
    for s in np.round(np.arange(0.35, 0.951, 0.01), 4):
        assert float(k.sel(speed_ratio=s)) == pytest.approx(float(k_true(s)), rel=0.02)
    for s in (0.0, 0.1, 0.2, 0.3):
        assert float(k.sel(speed_ratio=s)) == pytest.approx(float(k_true(s)), rel=0.02)
        assert float(ds["torque_ratio"].sel(speed_ratio=s)) == pytest.approx(float(tr_true(s)), rel=0.02)
    # stall K is K(0) of the truth (140), the normalised curve is 1 there
    assert ds.attrs["stall_k_factor"] == pytest.approx(140.0, rel=0.02)
    assert float(ds["k_factor_norm"].sel(speed_ratio=0.0)) == pytest.approx(1.0)
    assert any(e.action == "extrapolated" for e in events)


def test_backdrive_rules():
    """Study rules: TR 0.98 above SR 1; K(1+x) = 1.7 K(1-x); K(1) = 7.5 × highest drive K."""
    sr = np.round(np.arange(0.35, 0.951, 0.05), 4)
    ds, _ = converter_table(_stand(sr))
    s = ds["speed_ratio"].to_numpy()
    assert s[0] == 0.0 and s[-1] == 2.0 and 1.0 in s
    k = ds["k_factor"]
    np.testing.assert_allclose(ds["torque_ratio"].where(ds.speed_ratio > 1, drop=True), 0.98)
    for x in (0.05, 0.3, 0.65, 1.0):
        back, mirrored = float(k.sel(speed_ratio=round(1 + x, 6))), float(k.sel(speed_ratio=round(1 - x, 6)))
        assert back == pytest.approx(1.7 * mirrored)
    assert float(k.sel(speed_ratio=1.0)) == pytest.approx(7.5 * k_true(sr).max())
    assert np.all(ds["k_factor_norm"] > 0) and np.all(np.isfinite(ds["k_factor_norm"]))


def test_mirror_function():
    """K(1+x) = 1.7 K(1-x) on a linear drive curve K = 100 + 10 SR: K(1.25) = 1.7 (100 + 7.5)."""
    assert mirror_backdrive(1.25, lambda s: 100 + 10 * s, gain=1.7) == pytest.approx(1.7 * 107.5)


def test_near_coupling_point_dropped():
    """A point at SR 1 with almost no torque (K would be huge) is dropped, not used."""
    sr = np.round(np.arange(0.35, 0.951, 0.05), 4)
    df = _stand(sr)
    df.loc[len(df) + 2] = [1.0, 2000.0, 0.01, 0.01]
    ds, events = converter_table(df)
    assert any(e.action == "dropped" for e in events)
    assert float(ds["k_factor"].sel(speed_ratio=1.0)) == pytest.approx(7.5 * k_true(sr).max())


def test_bad_speed_ratio_names_line():
    df = _stand(np.array([0.4, 0.5, 0.6]))
    df.loc[4, "speed_ratio"] = 1.3
    with pytest.raises(KitError, match="line 4.*speed_ratio"):
        converter_table(df)


def test_malibu_converter_physics():
    """Physics: K grows from stall towards coupling in drive; all values finite and positive."""
    from pipeline.kit.schema import load_kit
    from pipeline.kit.readers import read

    df, meta = read(load_kit("malibu", root=ROOT), "torque_converter")
    ds, _ = converter_table(df, file=meta["file"])
    drive = ds["k_factor_norm"].where(ds.speed_ratio <= 1, drop=True).to_numpy()
    assert drive[-1] > drive[0] and np.all(drive > 0)


def test_stall_k_of_a_steeper_capacity_curve():
    """Synthetic truth K = 150/√(1 - SR⁴) (capacity flat longer, then falling fast), stand SR 0.35 to 0.95:
    the stall K is recovered within 3 % although the extrapolation's form (a + c SR²) is not the truth's."""
    sr = np.round(np.arange(0.35, 0.951, 0.05), 4)
    t_in = (2000.0 / (150.0 / np.sqrt(1 - sr**4))) ** 2
    df = pd.DataFrame({"speed_ratio": sr, "input_speed_rpm": 2000.0, "input_torque_Nm": t_in,
                       "output_torque_Nm": t_in * tr_true(sr)})
    df.index = np.arange(2, len(df) + 2)
    ds, _ = converter_table(df)
    assert ds.attrs["stall_k_factor"] == pytest.approx(150.0, rel=0.03)
    # K never falls from stall towards the tested range (no overshoot of the extrapolation)
    k = ds["k_factor"].where(ds.speed_ratio <= 0.35, drop=True).to_numpy()
    assert np.all(np.diff(k) >= -1e-9)


def test_torque_ratio_held_where_the_converter_would_create_energy():
    """Nodes SR 0.9, 0.95, 1 with TR 1.2, 1.08, 1.02 (efficiencies 1.08, 1.026, 1.02): each is held
    at 1 / (next SR), 1/0.95 = 1.0526 and 1/1 = 1, and at SR 1 at 1; then TR·SR <= 1 everywhere
    between the nodes too (checked densely), and nothing changes on a table that creates no energy."""
    from pipeline.derive.torque_converter import hold_efficiency_at_most_one

    sr = np.array([0.0, 0.9, 0.95, 1.0, 1.5])
    tr = np.array([2.0, 1.2, 1.08, 1.02, 0.98])
    ev = hold_efficiency_at_most_one(sr, tr)
    assert tr == pytest.approx([2.0, 1 / 0.95, 1.0, 1.0, 0.98])  # the stall segment 0-0.9 creates none
    assert [e.action for e in ev] == ["replaced"]
    s = np.linspace(0.0, 1.0, 10001)
    assert np.all(np.interp(s, sr, tr) * s <= 1.0 + 1e-12)
    ok = np.array([2.0, 1.05, 1.0, 1.0, 0.98])
    assert hold_efficiency_at_most_one(sr, ok.copy()) == []
