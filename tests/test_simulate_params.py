"""The ``simulation:`` block model: defaults, sources, strictness."""

import pytest
from pydantic import ValidationError

from simulate.params import SimulationParameters


def test_empty_block_gets_the_issue_defaults():
    """Issue 6: default step 0.01 s, alphashift the default strategy; BRIEF: warm oil 93 °C."""
    p = SimulationParameters.model_validate({})
    assert p.step_s == 0.01
    assert p.shift_strategy == "alphashift"
    assert p.oil_temp_C == 93.0
    assert p.dynamic_mass_factor == 1.015
    assert p.idle.flare_trigger_speed_mph == 3.0


def test_every_default_names_its_source():
    """Every field's default is documented with a source or an 'assumed: why'."""
    src = SimulationParameters().sources()
    assert len(src) > 30
    for name, text in src.items():
        assert text.startswith("default: "), name
        assert len(text) > len("default: ") + 5, name


def test_value_source_form_and_bare_values():
    p = SimulationParameters.model_validate({
        "step_s": {"value": 0.005, "source": "assumed: finer"},
        "lockup": {"slip_target_rpm": {"value": 40, "source": "test 12"}, "min_gear": 2},
    })
    assert p.step_s == 0.005
    assert p.lockup.slip_target_rpm == 40.0
    s = p.sources()
    assert s["step_s"] == "assumed: finer"
    assert s["lockup.slip_target_rpm"] == "test 12"
    assert s["lockup.min_gear"].startswith("kit:")


@pytest.mark.parametrize("bad", [
    {"stepsize": 0.01},
    {"lockup": {"slip_rpm": 30}},
    {"shift_strategy": "fuzzy"},
    {"step_s": -0.01},
    {"lockup": {"slip_target_rpm": 0}},
])
def test_unknown_keys_and_bad_values_are_errors(bad):
    with pytest.raises(ValidationError):
        SimulationParameters.model_validate(bad)
