"""The mutation suite: each defect is injected into the simulator and must be caught by the audit.

The energy closure of the in-loop ledger is an identity of the integrator, so
a defect in a component's physics (a turbine torque too high, a gear
efficiency above 1, a doubled fuel map) still closes at 100 %. Each mutant
below (``tests/audit_mutants.py``) is run on the synthetic car of
``tests/simfixtures.py`` over a 75 s synthetic cycle, in a subprocess with
``NUMBA_DISABLE_JIT=1`` so that a stage can be replaced, and must fail the
check named here: a check computed from something other than what it checks
(``engine.nc`` read from disk, the speed samples and the road-load
coefficients, the law that no component creates energy). The table is the one
of ``docs/simulator.md`` ("Mutants and what catches each").
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import simfixtures as fx

HERE = Path(__file__).resolve().parent

#: mutant -> the checks that must catch it (each at least)
EXPECTED = {
    "converter_turbine_x1_3": {"invariant:converter_creates_energy"},
    "gear_efficiency_1_25": {"invariant:gearbox_creates_energy", "invariant:efficiency_out_of_range"},
    "fuel_map_x2": {"fuel_side"},
    "engine_torque_30pct_over_max": {"invariant:engine_torque_above_max"},
    "aero_work_start_speed": {"recompute:road_load_C_J"},
    "shift_engagement_loss_dropped": {"recompute:shift_clutch_loss_J"},
    "pump_loss_other_shaft": {"recompute:pump_loss_J"},
    "step_1s": {"step_guard"},
}
#: mutant -> checks of which at least one must catch it once its first catch is bypassed (a 1 s step
#: run past the step guard is numerically chaotic: it either completes and fails the audit, or the
#: run's own divergence check stops it)
EXPECTED_PAST_GUARD = {"step_1s": {"fuel_side", "invariant:engine_speed_above_cap", "diverged"}}


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Every mutant and the baseline, in one subprocess without numba's compilation."""
    derived = fx.write_derived(tmp_path_factory.mktemp("derived"))
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, str(HERE / "audit_mutants.py"), str(derived)], env=env,
                         capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def test_baseline_passes_every_check(outcomes):
    """Without a defect the same run passes closure, recomputation, fuel side and every invariant."""
    assert outcomes["baseline"]["caught_by"] == []
    f = outcomes["baseline"]["figures"]
    assert abs(f["energy_conservation_pct"] - 100.0) < 1e-9
    assert abs(f["fuel_side_closure_pct"] - 100.0) < 1e-9


@pytest.mark.parametrize("mutant", sorted(EXPECTED))
def test_mutant_is_caught(outcomes, mutant):
    caught = set(outcomes[mutant]["caught_by"])
    assert EXPECTED[mutant] <= caught, f"{mutant}: caught by {sorted(caught)}"
    if mutant in EXPECTED_PAST_GUARD:
        assert EXPECTED_PAST_GUARD[mutant] & caught, f"{mutant} past its guard: caught by {sorted(caught)}"


def test_physics_mutants_close_their_ledger(outcomes):
    """Why the audit needs more than closure: components that create energy still close to rounding."""
    for mutant in ("converter_turbine_x1_3", "gear_efficiency_1_25", "fuel_map_x2", "engine_torque_30pct_over_max"):
        f = outcomes[mutant]["figures"]
        assert abs(f["energy_conservation_pct"] - 100.0) < 1e-9, mutant
        assert "energy_closure" not in outcomes[mutant]["caught_by"]


def test_fuel_map_x2_closes_at_200_pct_from_the_fuel_side(outcomes):
    """The loop's fuel through engine.nc's efficiency at each operating point: twice the engine's work."""
    assert outcomes["fuel_map_x2"]["figures"]["fuel_side_closure_pct"] == pytest.approx(200.0, rel=1e-9)
    assert outcomes["fuel_map_x2"]["figures"]["fuel_map_check_diff_pct"] == pytest.approx(100.0, rel=1e-9)


def test_every_mutant_is_in_the_docs_table():
    text = (HERE.parent / "docs" / "simulator.md").read_text(encoding="utf-8")
    for mutant in EXPECTED:
        assert f"`{mutant}`" in text, mutant
