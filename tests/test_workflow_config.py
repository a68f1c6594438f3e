"""The workflow configuration model (pipeline/workflow/config.py) and the kit's converter constants.

Expected values: the study's numbers as the BRIEF gives them (converter
back-drive torque ratio 0.98, K raised 70 %, K at SR 1 = 7.5 x the highest
drive K, J = k m r^2 with k = 0.25 for 0.0585 kg m2), the shipped
config/config.yaml, and the signatures of the functions the rules call.
"""

from __future__ import annotations

import dataclasses
import inspect

import pytest
import yaml

from conftest import ROOT
from pipeline.derive.engine_map import build, gridding
from pipeline.kit.schema import TorqueConverter
from pipeline.derive.torque_converter import converter_table
from pipeline.workflow.config import DEFAULTS, WorkflowConfig, workflow_config


def _required_keywords(fn) -> set[str]:
    return {n for n, p in inspect.signature(fn).parameters.items()
            if p.kind is p.KEYWORD_ONLY and p.default is inspect.Parameter.empty}


def test_shipped_config_validates_and_sets_nothing_but_the_mirror():
    """config/config.yaml holds no second copy of a default: validated, it equals the model's defaults."""
    raw = yaml.safe_load((ROOT / "config" / "config.yaml").read_text(encoding="utf-8"))
    assert workflow_config(raw) == WorkflowConfig()


def _required_fields(record) -> set[str]:
    return {f.name for f in dataclasses.fields(record)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}


def test_grid_params_are_exactly_what_build_engine_map_requires():
    """Every workflow setting build_engine_map needs comes from the model, and nothing else does: it takes the
    kit's values and the settings as two records, and the settings' record requires exactly the model's fields."""
    assert list(inspect.signature(build.build_engine_map).parameters)[2:4] == ["engine", "grid"]
    assert set(DEFAULTS.engine.grid_params()) == _required_fields(build.GridSettings)
    assert _required_fields(build.KitEngine) == {"idle_speed_rpm", "idle_fuel_map_g_per_s", "full_load_throttle_pct",
                                                 "map_fuel_lhv_MJ_per_kg", "vehicle_fuel_lhv_MJ_per_kg"}
    build.GridSettings(**DEFAULTS.engine.grid_params())  # the rule's params make the record as they are


def test_transmission_params_are_what_transmission_tables_requires():
    from pipeline.derive.transmission import transmission_tables

    assert set(DEFAULTS.driveline.transmission_params()) == _required_keywords(transmission_tables)


def test_converter_params_and_kit_constants_are_what_converter_table_requires():
    kit_constants = {"backdrive_torque_ratio", "backdrive_k_gain", "coupling_k_multiple"}
    assert set(DEFAULTS.driveline.converter_params()) == _required_keywords(converter_table) - kit_constants
    assert kit_constants < set(TorqueConverter.model_fields)


@pytest.mark.parametrize("config, key, found", [
    ({"engine": {"speed_step_rpm": -50.0}}, "engine.speed_step_rpm", "-50.0"),
    ({"engine": {"speed_stepp_rpm": 50.0}}, "engine.speed_stepp_rpm", "50.0"),
    ({"driveline": {"tc_backdrive_k_gain": 1.7}}, "driveline.tc_backdrive_k_gain", "1.7"),
    ({"report": {"band_pct": "wide"}}, "report.band_pct", "'wide'"),
    ({"engine": {"gridding_method": "cubic_spline"}}, "engine.gridding_method", "'cubic_spline'"),
])
def test_bad_values_name_file_key_and_what_was_found(config, key, found):
    """A misspelt key, a value out of range, of the wrong type, or a key that moved to the kit all stop it."""
    with pytest.raises(ValueError) as err:
        workflow_config(config)
    msg = str(err.value)
    assert "config/config.yaml" in msg and key in msg and found in msg


def test_unknown_gridding_method_lists_the_known_ones():
    with pytest.raises(ValueError) as err:
        workflow_config({"engine": {"gridding_method": "nope"}})
    for name in gridding.GRIDDING_METHODS:
        assert name in str(err.value)


def test_every_registered_gridding_method_is_accepted():
    for name in gridding.GRIDDING_METHODS:
        assert workflow_config({"engine": {"gridding_method": name}}).engine.gridding_method == name


def test_kit_without_converter_constants_gets_the_studys_values():
    """BRIEF: back-drive TR 0.98, K raised 70 % (1.7), K at SR 1 = 7.5 x highest drive K; k = 0.25."""
    tc = TorqueConverter(mass_kg=10.0, diameter_m=0.25)
    assert (tc.inertia_k.value, tc.backdrive_torque_ratio.value, tc.backdrive_k_gain.value,
            tc.coupling_k_multiple.value) == (0.25, 0.98, 1.7, 7.5)
    for key in ("inertia_k", "backdrive_torque_ratio", "backdrive_k_gain", "coupling_k_multiple"):
        assert getattr(tc, key).source.startswith("default:"), key


def test_kit_converter_constants_are_validated():
    ok = TorqueConverter(mass_kg=10.0, diameter_m=0.25, backdrive_k_gain={"value": 2.0, "source": "assumed: x"})
    assert ok.backdrive_k_gain.value == 2.0
    with pytest.raises(ValueError):
        TorqueConverter(mass_kg=10.0, diameter_m=0.25, coupling_k_multiple=-1.0)
    with pytest.raises(ValueError):
        TorqueConverter(mass_kg=10.0, diameter_m=0.25, backdrive_gain=1.7)  # misspelt: unknown key


def test_both_example_kits_declare_the_studys_converter_constants():
    """The Malibu and synth8 kits give all four with a source, so neither relies on a default."""
    from pipeline.kit.schema import load_kit

    for vehicle in ("malibu", "synth8"):
        tc = load_kit(vehicle, root=ROOT).config.torque_converter
        for key, value in (("inertia_k", 0.25), ("backdrive_torque_ratio", 0.98), ("backdrive_k_gain", 1.7),
                           ("coupling_k_multiple", 7.5)):
            q = getattr(tc, key)
            assert q.value == value and not q.source.startswith("default:"), (vehicle, key)


@pytest.mark.parametrize("key, kit_key", [("oil_temp_C", "simulation.oil_temp_C"),
                                          ("coast_mass_factor", "simulation.dynamic_mass_factor")])
def test_a_knob_that_moved_to_the_kit_is_refused_naming_its_home(key, kit_key):
    """Each physical knob has one home: the oil temperature and the coast's mass factor are the kit's
    ``simulation:`` values (the simulator's), so a config that still sets one stops, saying where it lives."""
    with pytest.raises(ValueError) as err:
        workflow_config({"driveline": {key: 93.0}})
    msg = str(err.value)
    assert "config/config.yaml" in msg and f"driveline.{key}" in msg and kit_key in msg and "vehicle.yaml" in msg


def test_no_workflow_setting_shares_a_name_with_a_simulation_parameter():
    """No knob has two homes: no field of the engine or driveline block is also a field of the kit's
    ``simulation:`` block (simulate.params.SimulationParameters), at any depth."""
    from simulate.params import SimulationParameters

    def names(model):
        out = set()
        for name, info in model.model_fields.items():
            out.add(name)
            if isinstance(info.annotation, type) and hasattr(info.annotation, "model_fields"):
                out |= names(info.annotation)
        return out

    simulation = names(SimulationParameters)
    assert "oil_temp_C" in simulation and "dynamic_mass_factor" in simulation  # the walk sees them
    for block in (DEFAULTS.engine, DEFAULTS.driveline):
        assert not set(type(block).model_fields) & simulation, type(block).__name__
