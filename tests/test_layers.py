"""The layers of ``pipeline/`` (docs/architecture.md, "Packages and what each may import").

``pipeline/`` is four layers and a shared base: the kit layer (``pipeline/kit/``: the raw
inputs' schema, readers and checks), the derivations (``pipeline/derive/``), the uncertainty
and validation (``pipeline/uncertainty/``) and the workflow glue (``pipeline/workflow/``); the
base is the three top-level modules every layer uses (``errors``, ``units``, ``provenance``).
A layer imports the base, itself and the layers below it, never one above: the kit layer
knows nothing of the derivations, the derivations nothing of the uncertainty step or the
workflow. Checked on every import statement of every file, inside functions too (an import
deferred to a function still ties the layers). The command line (``pipeline/__main__.py``)
stands above them all.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PIPELINE = ROOT / "pipeline"

#: the shared base: top-level modules any layer may import
BASE = {"pipeline.errors", "pipeline.units", "pipeline.provenance"}
#: each layer and the layers it may import (the base is always allowed), bottom up
MAY_IMPORT = {
    "kit": {"kit"},
    "derive": {"kit", "derive"},
    "uncertainty": {"kit", "derive", "uncertainty"},
    "workflow": {"kit", "derive", "uncertainty", "workflow"},
}


def module_name(path: Path, root: Path = ROOT) -> str:
    """``pipeline/kit/readers.py`` -> ``pipeline.kit.readers`` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(path: Path, root: Path = ROOT) -> set[str]:
    """Every ``pipeline`` module a file imports, at any depth of its code.

    ``from pipeline.kit import readers`` imports ``pipeline.kit.readers`` (a module of the
    package) and ``from pipeline.kit.readers import read`` imports ``pipeline.kit.readers``;
    a relative import is resolved against the file's own package.
    """
    package = module_name(path, root).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1] + ([base] if base else []))
            out.add(base)
            for a in node.names:
                if (root.joinpath(*base.split(".")) / f"{a.name}.py").is_file() or \
                        (root.joinpath(*base.split("."), a.name) / "__init__.py").is_file():
                    out.add(f"{base}.{a.name}")
    return {m for m in out if m == "pipeline" or m.startswith("pipeline.")}


def layer_of(module: str) -> str | None:
    """The layer a ``pipeline`` module belongs to: a sub-package's name, ``base``, or ``None`` (the command line)."""
    parts = module.split(".")
    if module in BASE or module == "pipeline":  # the package itself holds only its version
        return "base"
    if len(parts) >= 2 and parts[1] in MAY_IMPORT:
        return parts[1]
    return None


def breaches(root: Path = ROOT) -> list[str]:
    """Every import of a layer's file (under ``root/pipeline``) that reaches a layer it may not, as ``file -> module``."""
    out = []
    for path in sorted((root / "pipeline").rglob("*.py")):
        here = layer_of(module_name(path, root))
        if here is None:
            continue  # pipeline/__init__.py, pipeline/__main__.py: above every layer
        allowed = MAY_IMPORT.get(here, set())  # the base may import only the base
        for module in sorted(imported_modules(path, root)):
            there = layer_of(module)
            if there == "base" or there in allowed:
                continue
            out.append(f"{path.relative_to(root).as_posix()} -> {module}")
    return out


def test_the_top_level_holds_only_the_base_and_the_command_line():
    """A new module joins a layer (a sub-package) or, if every layer needs it, the base."""
    top = {p.stem for p in PIPELINE.glob("*.py")}
    assert top == {"__init__", "__main__"} | {m.removeprefix("pipeline.") for m in BASE}
    assert {p.name for p in PIPELINE.iterdir() if (p / "__init__.py").is_file()} == set(MAY_IMPORT)


def test_no_layer_imports_a_layer_above_it():
    assert breaches() == [], "imports that run up the layers (docs/architecture.md):\n" + "\n".join(breaches())


def test_the_parser_sees_the_imports_between_layers():
    """Not vacuous: the derivations do import the kit layer, the uncertainty step the derivations, and an
    import inside a function is seen (``pipeline/derive/targets.py`` reads the traces at use)."""
    seen = {module_name(p): imported_modules(p) for p in PIPELINE.rglob("*.py")}
    assert "pipeline.kit.schema" in seen["pipeline.derive.targets"]
    assert "pipeline.kit.readers" in seen["pipeline.derive.targets"]  # imported inside kit_trace_targets
    assert "pipeline.derive.chain" in seen["pipeline.uncertainty.resampling"]
    assert "pipeline.derive.engine_map.gridding" in seen["pipeline.workflow.config"]


@pytest.mark.parametrize("layer, line, target", [
    ("kit", "    from pipeline.derive.engine_map import build\n", "pipeline.derive.engine_map.build"),
    ("derive", "from pipeline.workflow.config import DEFAULTS\n", "pipeline.workflow.config"),
    ("derive", "    from pipeline.uncertainty import sets\n", "pipeline.uncertainty.sets"),
    ("uncertainty", "from pipeline.workflow import jobs\n", "pipeline.workflow.jobs"),
])
def test_an_import_up_the_layers_is_caught(tmp_path, layer, line, target):
    """A copy of the package with one such import added (inside a function when indented) breaches."""
    root = tmp_path / "pipeline"
    for p in PIPELINE.rglob("*.py"):
        (root / p.relative_to(PIPELINE)).parent.mkdir(parents=True, exist_ok=True)
        (root / p.relative_to(PIPELINE)).write_bytes(p.read_bytes())
    victim = sorted((root / layer).glob("[!_]*.py"))[0]
    body = "def _late():\n" + line if line.startswith(" ") else line
    victim.write_text(victim.read_text(encoding="utf-8") + "\n\n" + body, encoding="utf-8")
    found = breaches(tmp_path)
    where = f"pipeline/{layer}/{victim.name} -> "
    assert where + target in found and all(f.startswith(where) for f in found), found
