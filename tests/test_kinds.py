"""The registry of kit file kinds (pipeline/kit/kinds.py) is the one place a kind is declared, and the kit layer's
modules build on it without importing each other at import time (no circle between kit, readers,
plausibility and calibration)."""

from __future__ import annotations

import ast
from pathlib import Path

from pipeline.kit import kinds, schema as kit, plausibility, readers
from pipeline.uncertainty.sets import INPUT_KINDS

ROOT = Path(__file__).resolve().parent.parent


def test_everything_about_a_kind_comes_from_its_record():
    assert kit.KIT_FILES == {k.name: (k.lab, k.file_name) for k in kinds.KINDS.values()}
    assert kit.OPTIONAL_FILES == {"test_results", "reference_models"}  # KIT.md: the two optional files
    assert readers.SPECS is kinds.SPECS and readers.STEADY_ROLES is kinds.STEADY_ROLES
    assert set(kinds.STEADY_ROLES) == {"engine_map", "trans_efficiency", "trans_spin_loss", "torque_converter"}
    assert {k.name for k in kinds.KINDS.values() if k.resampled} == set(INPUT_KINDS.values())
    for name, k in kinds.KINDS.items():
        if k.spec is not None:
            assert k.spec.kind == name
        if k.series:
            assert "time_s" in {c.name for c in k.spec.columns}
        for role in (k.steady or {}).values():  # every channel a log's finder is given is a column of the kind
            assert set(role) <= {c.name for c in k.spec.columns}
    # every plausibility bound on a raw file is filed under a kind of the registry
    where = {b.where for b in plausibility.BOUNDS.values()} - {"derived", "vehicle.yaml"}
    assert where <= set(kinds.KINDS)
    assert kinds.KINDS["engine_map"].bounds and all(b.startswith("engine_map.") for b in kinds.KINDS["engine_map"].bounds)


def _top_level_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in tree.body:  # module level only: an import inside a function runs at use
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)  # and a module taken from its package: ``from pipeline.kit import readers``
            out |= {f"{node.module}.{a.name}" for a in node.names
                    if (ROOT.joinpath(*node.module.split(".")) / f"{a.name}.py").is_file()}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m.startswith("pipeline")}


def test_the_kit_layer_has_no_import_circle():
    layer = {m: _top_level_imports(ROOT / "pipeline" / "kit" / f"{'schema' if m == 'kit' else m}.py") for m in
             ("kinds", "kit", "readers", "plausibility", "calibration")}
    assert layer["kinds"] <= {"pipeline.errors"}
    assert not layer["kit"] & {"pipeline.kit.readers", "pipeline.kit.plausibility", "pipeline.kit.calibration"}
    assert not layer["plausibility"] & {"pipeline.kit.schema", "pipeline.kit.readers", "pipeline.kit.calibration"}
    assert not layer["calibration"] & {"pipeline.kit.schema", "pipeline.kit.readers", "pipeline.kit.plausibility"}
