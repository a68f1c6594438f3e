"""Fuzzing the readers with hypothesis: whatever a file holds, a reader either
returns data that meets the contract or raises a KitError naming the file —
never another exception, never data outside its bounds."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kitfixture import VEHICLE, write_kit
from pipeline.errors import KitError
from pipeline.kit.schema import load_kit
from pipeline.kit.readers import SPECS, read_csv

cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["", "nan", "map", "motoring", "full_load", "up", "down", "light", "udds", "1", "0", "-",
                     "1e309", " 3 ", "x"]),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\r\n\x00"), max_size=6),
)

KINDS = [k for k in SPECS if k not in ("cycle",)]


def _kit(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzzkit")
    write_kit(root)
    return load_kit(VEHICLE, root), root


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(KINDS), data=st.data())
def test_reader_never_crashes_and_never_lets_bad_values_through(tmp_path_factory, kind, data):
    kit, root = _kit(tmp_path_factory)
    spec = SPECS[kind]
    cols = [c.name for c in spec.columns if c.required]
    if data.draw(st.booleans()):
        cols = data.draw(st.permutations(cols))
    n = data.draw(st.integers(0, 6))
    rows = [[data.draw(cell) for _ in cols] for _ in range(n)]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    w.writerows(rows)
    path = root / f"{kind}.csv"
    path.write_text(buf.getvalue(), encoding="utf-8")
    try:
        df, meta = read_csv(path, spec, kit)
    except KitError as e:
        assert str(path) in str(e)
        return
    for c in spec.columns:
        if c.name not in df or c.dtype == "str":
            continue
        v = df[c.name].dropna().to_numpy(dtype=float)
        assert np.all(np.isfinite(v))
        if c.lo is not None:
            assert np.all(v > c.lo) if c.lo_open else np.all(v >= c.lo)
        if c.hi is not None:
            assert np.all(v <= c.hi)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.lists(st.floats(0.01, 400.0, allow_nan=False), min_size=3, max_size=20),
       unit=st.sampled_from(["g/s", "kg/h", "g/h", "lb/h"]))
def test_unit_conversion_round_trips(tmp_path_factory, values, unit):
    """A fuel column written in any supported unit reads back in g/s (inverse of the factor)."""
    from pipeline.kit.schema import ColumnMap
    from pipeline.units import conversion

    kit, root = _kit(tmp_path_factory)
    scale, offset = conversion("g_per_s", unit)
    theirs = [(v - offset) / scale for v in values]
    n = len(values)
    df = pd.DataFrame({"speed_rpm": np.arange(1, n + 1) * 100.0, "torque_Nm": 50.0, "Fuel": theirs,
                       "throttle_pct": 50.0, "kind": "map"})
    path = root / "em.csv"
    df.to_csv(path, index=False, float_format="%.17g")
    out, _ = read_csv(path, "engine_map", kit, {"fuel_g_per_s": ColumnMap(name="Fuel", unit=unit)})
    np.testing.assert_allclose(out["fuel_g_per_s"], values, rtol=1e-12)
