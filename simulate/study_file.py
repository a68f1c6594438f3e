"""A study file (``studies/<name>.yaml``) read and checked, without the simulator.

The workflow reads studies when it parses its rules (``workflow/rules/study.smk``:
the batches of a study, its vehicle and cycles), so this module imports nothing
heavy at import time: importing :mod:`simulate.sweep` there (numba, the core,
pandas) cost every build, a no-op included, about 0.3 s. :mod:`simulate.sweep`
re-exports these names; the factors' physics is documented there.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from simulate.errors import InputError
from simulate.params import SHIFT_STRATEGIES

if TYPE_CHECKING:
    import pandas as pd

FACTORS = ("test_weight", "road_load_scale", "displacement_scale", "final_drive_ratio", "shift_strategy")


def read_study(path: str | Path) -> tuple[dict, pd.DataFrame]:
    """Read a study file; return its settings and one row per variant.

    The file holds ``vehicle``, optional ``cycles`` (default: the cycles of
    each variant's test weight), optional ``batch_size`` (default 100) and
    either ``factors`` (factor -> list of levels; the full factorial is run)
    or ``variants`` (a list of mappings). A factor left out keeps the kit's
    value (``null`` in the table).

    Raises
    ------
    InputError
        Naming the study file and the offending key.
    """
    import pandas as pd  # here, not at the top: the workflow imports this module when it parses its rules

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "a study file (vehicle, factors or variants)", found="no such file")
    spec = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    allowed = {"vehicle", "description", "cycles", "batch_size", "factors", "variants"}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise InputError(path, f"a known key ({', '.join(sorted(allowed))})", column=unknown[0], found=unknown[0])
    if "vehicle" not in spec:
        raise InputError(path, "the vehicle the study varies", column="vehicle", found="missing")
    if ("factors" in spec) == ("variants" in spec):
        raise InputError(path, "exactly one of factors (a full factorial) or variants (a list)", column="factors")
    if "factors" in spec:
        factors = spec["factors"] or {}
        bad = sorted(set(factors) - set(FACTORS))
        if bad:
            raise InputError(path, f"a factor of {', '.join(FACTORS)}", column=f"factors.{bad[0]}", found=bad[0])
        names = [f for f in FACTORS if f in factors]
        levels = [list(factors[f]) if isinstance(factors[f], list) else [factors[f]] for f in names]
        rows = [dict(zip(names, combo)) for combo in itertools.product(*levels)]
    else:
        rows = list(spec["variants"])
        for i, row in enumerate(rows):
            bad = sorted(set(row) - set(FACTORS))
            if bad:
                raise InputError(path, f"a factor of {', '.join(FACTORS)}", column=f"variants[{i}].{bad[0]}",
                               found=bad[0])
    table = pd.DataFrame(rows, columns=list(FACTORS))
    for col in ("road_load_scale", "displacement_scale", "final_drive_ratio"):
        vals = pd.to_numeric(table[col], errors="coerce")
        bad = table[col].notna() & ~(vals > 0)
        if bad.any():
            raise InputError(path, f"{col} > 0", column=col, found=table.loc[bad.idxmax(), col])
        table[col] = vals
    bad = table["shift_strategy"].notna() & ~table["shift_strategy"].isin(list(SHIFT_STRATEGIES))
    if bad.any():
        raise InputError(path, f"shift_strategy one of {', '.join(SHIFT_STRATEGIES)}", column="shift_strategy",
                       found=table.loc[bad.idxmax(), "shift_strategy"])
    table.insert(0, "variant", np.arange(len(table)))
    settings = {"vehicle": spec["vehicle"], "description": spec.get("description", ""),
                "cycles": list(spec["cycles"]) if spec.get("cycles") else None,
                "batch_size": int(spec.get("batch_size", 100))}
    if settings["batch_size"] < 1:
        raise InputError(path, "batch_size >= 1", column="batch_size", found=settings["batch_size"])
    return settings, table


def n_batches(n_variants: int, batch_size: int) -> int:
    """How many batches of at most ``batch_size`` variants a study of ``n_variants`` runs (at least one)."""
    return max(1, math.ceil(n_variants / batch_size))
