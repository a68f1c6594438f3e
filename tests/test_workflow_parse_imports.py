"""The workflow imports only light modules when it parses its rules.

Every ``snakemake`` invocation, a no-op included, runs the top-level imports of
the ``Snakefile`` and ``workflow/rules/*.smk`` before it decides anything, so a
heavy module there is paid by every build: ``simulate.sweep`` (numba, the
simulator core) cost about 0.3 s of a 1.9 s no-op, the resampling code of
``pipeline.uncertainty.resampling`` about 0.6 s. Rule code imports those in its jobs;
what the rules read at parse time lives in light modules
(``pipeline.uncertainty.sets``, ``simulate.study_file``).

What is checked, from the files themselves: every top-level import statement of
the Snakefile and the rule files, run in a new process, loads none of
:data:`HEAVY`. (pandas also arrives later in a build from Snakemake itself, whose
``params`` rerun trigger imports it, but not at parse time.)
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: modules that take a tenth of a second or more to import here, none needed to parse the rules
HEAVY = ("numba", "pandas", "xarray", "scipy", "matplotlib", "netCDF4")
_IMPORT = re.compile(r"^(?:from\s+\S+\s+import\s+|import\s+)")


def parse_time_imports() -> list[str]:
    """The import statements at column 0 of the Snakefile and the rule files (continuation lines joined)."""
    statements = []
    for path in [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]:
        lines = path.read_text(encoding="utf-8").splitlines()
        i = 0
        while i < len(lines):
            if _IMPORT.match(lines[i]):
                stmt = lines[i].split("#", 1)[0]
                while stmt.count("(") > stmt.count(")") and i + 1 < len(lines):
                    i += 1
                    stmt += " " + lines[i].split("#", 1)[0].strip()
                statements.append(stmt.strip())
            i += 1
    return statements


def test_the_rules_import_no_heavy_module_at_parse_time():
    statements = parse_time_imports()
    assert any("pipeline.kit.schema" in s for s in statements), statements  # the parser found the imports
    code = "\n".join(["import sys", *statements,
                      f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"])
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split() == [], f"imported at parse time: {r.stdout.strip()}"
