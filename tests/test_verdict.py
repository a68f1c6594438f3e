"""The verdict: which measured results were fitted, other models beside ours, label-style values.

Expected values are hand calculations (in each docstring), the BRIEF's held-out
tables, or tables the test builds. The tiny kit (``tests/kitfixture.py``:
one test weight ``light``, UDDS in two phases and HWFET) is not the Malibu.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kitfixture import VEHICLE
from pipeline.kit.calibration import FittedParameter, Selector, assign_roles, read_calibration
from pipeline.errors import KitError
from pipeline.kit.schema import load_kit
from pipeline.kit.readers import read, validate
from reporting import verdict as V

ROOT = Path(__file__).resolve().parent.parent
MALIBU = ROOT / "raw" / "epa" / "malibu"


def measured_table(rows):
    return pd.DataFrame(rows, columns=["test_weight", "cycle", "phase", "mpg_avg"])


TWO_WEIGHTS = measured_table([("heavy", "udds", 1, 25.0), ("heavy", "udds", 2, 22.0), ("heavy", "hwfet", 1, 38.0),
                              ("light", "udds", 1, 27.0), ("light", "udds", 2, 24.0), ("light", "hwfet", 1, 41.0)])


def fitted(name, *selectors):
    return FittedParameter(parameter=name, value=1.0, method="test", fitted_to=tuple(selectors))


# ---------------------------------------------------------------------------
# roles


def test_no_declaration_gives_all_validation(tmp_path):
    """No provenance.yaml, an empty one, or ``calibration: []``: nothing fitted, every row validation."""
    assert read_calibration(None) == [] and read_calibration(tmp_path / "absent.yaml") == []
    (tmp_path / "p.yaml").write_text("files: {}\ncalibration: []\n")
    assert read_calibration(tmp_path / "p.yaml") == []
    out = assign_roles(TWO_WEIGHTS, [])
    assert (out["role"] == "validation").all() and (out["fitted_parameters"] == "").all()
    table = V.verdict_table(TWO_WEIGHTS.assign(mpg=30.0, error_pct=1.0), None)
    assert (table["role"] == "validation").all()


def test_fitted_rows_are_calibration_and_only_those():
    """A whole-weight selector takes its three phases; a phase selector one more; the other two stay validation."""
    out = assign_roles(TWO_WEIGHTS, [fitted("k1", Selector(test_weight="heavy")),
                                     fitted("k2", Selector(test_weight="light", cycle="udds", phase=2))])
    assert out["role"].tolist() == ["calibration"] * 3 + ["validation", "calibration", "validation"]
    assert out["fitted_parameters"].tolist() == ["k1", "k1", "k1", "", "k2", ""]
    both = assign_roles(TWO_WEIGHTS, [fitted("k1", Selector(cycle="udds")), fitted("k2", Selector(phase=1))])
    assert both["fitted_parameters"].tolist() == ["k1;k2", "k1", "k2", "k1;k2", "k1", "k2"]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["heavy", "light", None]), st.sampled_from(["udds", "hwfet", None]),
                          st.sampled_from([1, 2, None])), min_size=1, max_size=4))
def test_a_fitted_row_is_never_validation(raw_selectors):
    """Property: every row some selector matches is calibration; every row none matches is validation."""
    sels = [Selector(*s) for s in raw_selectors]
    fps = [fitted(f"p{i}", s) for i, s in enumerate(sels)]
    rows = TWO_WEIGHTS
    if not all(any(s.matches(*k) for k in zip(rows.test_weight, rows.cycle, rows.phase)) for s in sels):
        with pytest.raises(KitError, match="matching at least one measured result"):
            assign_roles(rows, fps)
        return
    out = assign_roles(rows, fps)
    for r in out.itertuples():
        hit = any(s.matches(r.test_weight, r.cycle, r.phase) for s in sels)
        assert r.role == ("calibration" if hit else "validation")


def test_a_phase_with_one_fitted_lab_row_is_calibration():
    """Two labs measured the same phase and only one row was fitted: the phase is a calibration target."""
    measured = pd.DataFrame({"test_weight": ["heavy", "heavy"], "cycle": ["udds", "udds"], "phase": [1, 1],
                             "lab": ["a", "b"], "role": ["validation", "calibration"],
                             "fitted_parameters": ["", "k1"]})
    results = pd.DataFrame({"test_weight": ["heavy"], "cycle": ["udds"], "phase": [1], "mpg": [25.0],
                            "mpg_avg": [24.0], "error_pct": [4.17]})
    t = V.verdict_table(results, measured)
    assert t["role"].tolist() == ["calibration"] and t["fitted_parameters"].tolist() == ["k1"]


def test_a_measured_phase_without_a_role_is_refused():
    results = pd.DataFrame({"test_weight": ["heavy"], "cycle": ["udds"], "phase": [1], "mpg": [25.0],
                            "mpg_avg": [24.0], "error_pct": [4.17]})
    empty = pd.DataFrame(columns=["test_weight", "cycle", "phase", "role", "fitted_parameters"])
    with pytest.raises(ValueError, match="heavy udds phase 1"):
        V.verdict_table(results, empty)


def write_declaration(root: Path, text: str) -> Path:
    p = root / "raw" / "epa" / VEHICLE / "provenance.yaml"
    p.write_text(text, encoding="utf-8")
    return p


GOOD = """\
files: {}
calibration:
  - parameter: fuel_scale
    value: 0.98
    method: least squares
    fitted_to: [{test_weight: light, cycle: udds}]
    applies_to: the engine map
"""

BAD = [
    ("missing fitted_to", GOOD.replace("    fitted_to: [{test_weight: light, cycle: udds}]\n", ""),
     [r"provenance\.yaml", r"line 3", r"calibration\[0\]\.fitted_to", r"the results it was fitted to"]),
    ("unknown selector key", GOOD.replace("cycle: udds", "cycel: udds"),
     [r"calibration\[0\]\.fitted_to\[0\]\.cycel", r"selector keys among test_weight, cycle, phase"]),
    ("unknown test weight", GOOD.replace("test_weight: light", "test_weight: heavy"),
     [r"calibration\[0\]\.fitted_to\[0\]\.test_weight", r"a test weight of vehicle\.yaml \(light\)", r"heavy"]),
    ("phase beyond the cycle", GOOD.replace("cycle: udds", "cycle: hwfet, phase: 2"),
     [r"calibration\[0\]\.fitted_to\[0\]\.phase", r"a phase 1\.\.1 of hwfet"]),
]


def test_a_sound_declaration_passes_the_kit_check_and_labels_the_rows(tiny_kit):
    p = write_declaration(tiny_kit, GOOD)
    kit = load_kit(VEHICLE, root=tiny_kit)
    assert validate(kit) == []
    fps = read_calibration(p, kit)
    assert [f.parameter for f in fps] == ["fuel_scale"] and fps[0].extra == {"applies_to": "the engine map"}
    out = assign_roles(read(kit, "test_results")[0], fps, p)
    assert out["role"].tolist() == ["calibration", "calibration", "validation"]  # udds 1, udds 2, hwfet


@pytest.mark.parametrize("name, text, expected", BAD, ids=[b[0] for b in BAD])
def test_a_bad_declaration_is_named_by_the_kit_check(tiny_kit, name, text, expected):
    write_declaration(tiny_kit, text)
    problems = validate(load_kit(VEHICLE, root=tiny_kit))
    assert len(problems) == 1, problems
    for pattern in expected:
        assert re.search(pattern, str(problems[0])), f"{name}: {pattern!r} not in {problems[0]}"


def test_a_selector_matching_no_measured_result_is_refused(tiny_kit):
    """A parameter declared fitted to the hwfet at ``light`` when test_results.csv has no such row."""
    csv = tiny_kit / "raw" / "epa" / VEHICLE / "test_results.csv"
    csv.write_text("\n".join(csv.read_text().splitlines()[:-1]) + "\n")  # drop the hwfet row
    write_declaration(tiny_kit, GOOD.replace("cycle: udds", "cycle: hwfet"))
    problems = validate(load_kit(VEHICLE, root=tiny_kit))
    assert len(problems) == 1
    assert re.search(r"calibration\[0\]\.fitted_to\[0\].*matching at least one measured result.*light hwfet",
                     str(problems[0]))


def test_malibu_declares_the_4000_lb_phases_and_nothing_at_3625_lb():
    """The Malibu's efficiency_scale was fitted to the seven 4,000 lb phases (BRIEF, kitgen CALIBRATION);
    the five 3,625 lb tests (BRIEF held-out table) are validation."""
    kit = load_kit("malibu", root=ROOT)
    fps = read_calibration(MALIBU / "provenance.yaml", kit)
    assert [(f.parameter, f.value) for f in fps] == [("efficiency_scale", 0.9889)]
    out = assign_roles(read(kit, "test_results")[0], fps)
    by = out.groupby("test_weight")["role"].agg(lambda r: sorted(set(r)))
    assert by["emissions"] == ["calibration"] and by["fuel_economy"] == ["validation"]
    assert (out["test_weight"] == "emissions").sum() == 7 and (out["test_weight"] == "fuel_economy").sum() == 5


# ---------------------------------------------------------------------------
# other models' error, summaries


def test_reference_error_by_hand():
    """ALPHA 29.55 mpg against a measured 29.87: 100 × (29.55 − 29.87) / 29.87 = −1.0713 %;
    30.69 against 30.40: +0.9539 %; a phase not measured has no error."""
    table = pd.DataFrame({"test_weight": ["a", "b", "b"], "cycle": ["udds"] * 3, "phase": [1, 1, 2],
                          "mpg_avg": [29.87, 30.40, float("nan")]})
    ref = pd.DataFrame({"model": ["ALPHA"] * 3, "test_weight": ["a", "b", "b"], "cycle": ["udds"] * 3,
                        "phase": [1, 1, 2], "mpg": [29.55, 30.69, 20.0], "source": ["s"] * 3})
    e = V.reference_errors(table, ref)["error_pct"].tolist()
    assert e[0] == pytest.approx(-1.0713, abs=5e-5) and e[1] == pytest.approx(0.9539, abs=5e-5)
    assert math.isnan(e[2])


def test_alpha_errors_from_the_kit_match_the_brief():
    """From the kit's files (BRIEF tables), ALPHA's error per phase is the BRIEF's stated ALPHA error
    within 0.04 points (the study divided unrounded mpg; the BRIEF gives two decimals)."""
    tr = pd.read_csv(MALIBU / "test_results.csv")
    ref = pd.read_csv(MALIBU / "reference_models.csv")
    table = tr[["test_weight", "cycle", "phase", "mpg_avg"]]
    got = V.reference_errors(table, ref).merge(ref[["test_weight", "cycle", "phase", "published_error_pct"]])
    assert len(got) == 12 and got["error_pct"].notna().all()
    assert (got["error_pct"] - got["published_error_pct"]).abs().max() <= 0.04


def test_role_summary_by_hand():
    """Calibration errors 1, −2, 2 %: 3 of 3 within ±3 %, RMS √((1 + 4 + 4)/3) = √3 = 1.7321 %;
    validation errors 8 and −0.5 %: 1 of 2, RMS √((64 + 0.25)/2) = 5.6679 %, largest 8 %."""
    t = pd.DataFrame({"role": ["calibration"] * 3 + ["validation"] * 2 + ["prediction"],
                      "error_pct": [1.0, -2.0, 2.0, 8.0, -0.5, float("nan")]})
    s = V.role_summary(t, 3.0)
    assert (s["calibration"]["n"], s["calibration"]["n_within"]) == (3, 3)
    assert s["calibration"]["rms_pct"] == pytest.approx(math.sqrt(3.0), rel=1e-12)
    assert (s["validation"]["n"], s["validation"]["n_within"]) == (2, 1)
    assert s["validation"]["rms_pct"] == pytest.approx(5.6679, abs=5e-5)
    assert s["validation"]["max_abs_pct"] == 8.0


# ---------------------------------------------------------------------------
# label-style values


def label_table():
    return pd.DataFrame({
        "test_weight": ["w"] * 4, "cycle": ["udds", "udds", "hwfet", "us06"], "phase": [1, 2, 1, 1],
        "distance_mi": [3.59, 3.86, 10.26, 8.01], "mpg": [30.0, 25.0, 40.0, 20.0],
        "mpg_avg": [29.0, 26.0, 41.0, float("nan")], "role": ["calibration", "validation", "validation", "prediction"],
    })


def test_city_highway_combined_by_hand():
    """Model: city = 7.45 / (3.59/30 + 3.86/25) = 7.45 / 0.2740667 = 27.18317 mpg
    (distance over fuel of the whole hot UDDS); highway = 40 (the HWFET); combined
    = 1 / (0.55/27.18317 + 0.45/40) = 1 / (0.0202331 + 0.01125) = 31.76306 mpg.
    Measured: city = 7.45 / (3.59/29 + 3.86/26) = 7.45 / 0.2722546 = 27.36409; highway 41;
    combined = 1 / (0.55/27.36409 + 0.45/41) = 1 / (0.0200993 + 0.0109756) = 32.18027 mpg.
    US06 is in neither."""
    lab = V.label_values(label_table()).set_index("source")
    assert lab.loc["model", "city_mpg"] == pytest.approx(27.18317, abs=5e-5)
    assert lab.loc["model", "highway_mpg"] == pytest.approx(40.0, abs=1e-12)
    assert lab.loc["model", "combined_mpg"] == pytest.approx(31.76306, abs=5e-5)
    assert lab.loc["measured", "city_mpg"] == pytest.approx(27.36409, abs=5e-5)
    assert lab.loc["measured", "combined_mpg"] == pytest.approx(32.18027, abs=5e-5)
    assert lab.loc["measured", "basis"] == "calibration"  # udds phase 1 was a fitting target


def test_label_values_need_every_phase_and_follow_reference_models():
    """A city value needs every UDDS phase: with phase 2 unmeasured the measured city and combined are
    missing but the highway stays; ALPHA's values come from its own phase mpg (35 on the HWFET)."""
    t = label_table()
    t.loc[1, "mpg_avg"] = float("nan")
    ref = pd.DataFrame({"model": ["ALPHA"], "test_weight": ["w"], "cycle": ["hwfet"], "phase": [1], "mpg": [35.0],
                        "error_pct": [0.0], "source": ["s"]})
    lab = V.label_values(t, ref).set_index("source")
    assert math.isnan(lab.loc["measured", "city_mpg"]) and math.isnan(lab.loc["measured", "combined_mpg"])
    assert lab.loc["measured", "highway_mpg"] == 41.0
    assert lab.loc["ALPHA", "highway_mpg"] == 35.0 and math.isnan(lab.loc["ALPHA", "city_mpg"])
