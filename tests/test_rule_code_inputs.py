"""The simulator's sources a rule runs are its inputs, so editing one reruns the rule.

What is checked, from the files themselves: every module of ``simulate/`` that
holds numba-compiled code (``@njit``) is in ``JIT_CODE`` (the compile job's
inputs; its machine code depends on them), and every ``simulate`` module a
simulate job imports (found by importing what ``workflow/scripts/simulate_vehicle.py``
imports, in a new process) is in ``SIMULATE_CODE``, and likewise every one a study
batch job imports (``workflow/scripts/study_batch.py``) is in ``SWEEP_CODE`` or the
``CORE_CODE`` every rule has (``workflow/rules/study.smk``, ``common.smk``). A module
missing from a list is a rule that does not rerun when that module changes
(``audit_loop.py`` was, in both).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RULES = ROOT / "workflow" / "rules" / "simulate.smk"


def _list(name: str, rules: Path = RULES) -> set[str]:
    """The string list assigned to ``name`` at the top of a rules file (simulate.smk unless told)."""
    text = rules.read_text(encoding="utf-8")
    start = text.index(f"{name} = [")
    end = text.index("]", start) + 1
    return set(ast.literal_eval(text[start + len(name) + 3:end]))


def test_every_compiled_module_is_an_input_of_the_compile_job():
    jit = {f"simulate/{p.name}" for p in (ROOT / "simulate").glob("*.py") if "@njit" in p.read_text(encoding="utf-8")}
    assert jit, "no compiled module found"
    assert jit - _list("JIT_CODE") == set()


def _simulate_modules_imported_by(script: Path) -> set[str]:
    """The ``simulate/`` files a rule script loads: its ``simulate`` imports, imported in a new process."""
    tree = ast.parse(script.read_text(encoding="utf-8"))
    mods = sorted({n.module if isinstance(n, ast.ImportFrom) else a.name
                   for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
                   for a in (n.names if isinstance(n, ast.Import) else [None])
                   if (n.module if isinstance(n, ast.ImportFrom) else a.name or "").startswith("simulate")}
                  | {f"simulate.{a.name}" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
                     and n.module == "simulate" for a in n.names})
    code = ("import importlib, sys\n"
            f"for m in {mods!r}:\n    importlib.import_module(m)\n"
            "print('\\n'.join(sorted(m for m in sys.modules if m == 'simulate' or m.startswith('simulate.'))))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    imported = {("simulate/__init__.py" if m == "simulate" else m.replace(".", "/") + ".py")
                for m in r.stdout.split()}
    assert len(imported) > 3
    return imported


def test_every_module_a_simulate_job_imports_is_its_input():
    imported = _simulate_modules_imported_by(ROOT / "workflow" / "scripts" / "simulate_vehicle.py")
    assert imported - _list("SIMULATE_CODE") == set()


def test_every_module_a_study_batch_imports_is_its_input():
    imported = _simulate_modules_imported_by(ROOT / "workflow" / "scripts" / "study_batch.py")
    rules = ROOT / "workflow" / "rules"
    assert "simulate/sweep.py" in imported
    assert imported - _list("SWEEP_CODE", rules / "study.smk") - _list("CORE_CODE", rules / "common.smk") == set()
