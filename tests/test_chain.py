"""One derivation chain (pipeline/derive/chain.py): the rule scripts and the uncertainty step build every derived
piece through the same adapters, so a change to a derivation reaches both (the issue "A house a newcomer
can change", item 2). What is checked is the code itself: no rule script and no uncertainty code calls a
derivation method around its adapter; that the two paths give the same bytes is
``tests/test_synthetic_e2e.py::test_derive_nominal_equals_the_workflow``."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: the methods each adapter wraps: only pipeline/derive/chain.py may call them
METHODS = {"fit_spindown_inertia", "converter_inertia_kgm2", "inertia_entries", "kit_engine_map",
           "transmission_tables", "converter_table", "line_pressure_fit", "accessory_part", "fuel_meter_part",
           "road_load_part", "coast_spin_force", "coast_engine_torque"}


def _calls(path: Path) -> set[str]:
    """The names a file calls, outside its resamplers (a resampler fits the method to draw residuals about it:
    it builds no derived file)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in list(tree.body):
        if isinstance(node, ast.FunctionDef) and node.name.startswith("resample_"):
            tree.body.remove(node)
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            names.add(f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", ""))
    return names


def test_the_rule_scripts_and_the_uncertainty_step_derive_through_the_chain():
    users = sorted((ROOT / "workflow" / "scripts").glob("*.py")) + [ROOT / "pipeline" / "uncertainty" / "resampling.py"]
    for path in users:
        around = _calls(path) & METHODS
        assert not around, f"{path.relative_to(ROOT)} calls {sorted(around)} itself; call pipeline.derive.chain's adapter"
    assert METHODS - {"converter_inertia_kgm2", "inertia_entries"} <= _calls(ROOT / "pipeline" / "derive" / "chain.py")
    for path in [ROOT / "pipeline" / "uncertainty" / "resampling.py", ROOT / "workflow" / "scripts" / "engine_map.py",
                 ROOT / "workflow" / "scripts" / "driveline_transmission.py"]:
        assert any(c.endswith("_piece") for c in _calls(path)), path
