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
    each variant's test weight), optional ``batch_size`` (variants per job;
    ``None`` when the file leaves it out: the workflow then chooses it with
    :func:`default_batch_size`) and either ``factors`` (factor -> list of levels; the full factorial is run)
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
                "batch_size": None if spec.get("batch_size") is None else int(spec["batch_size"])}
    if settings["batch_size"] is not None and settings["batch_size"] < 1:
        raise InputError(path, "batch_size >= 1", column="batch_size", found=settings["batch_size"])
    return settings, table


def n_batches(n_variants: int, batch_size: int) -> int:
    """How many batches of at most ``batch_size`` variants a study of ``n_variants`` runs (at least one)."""
    return max(1, math.ceil(n_variants / batch_size))


#: Fewest variants in each batch of a local run's second and later rounds (see :func:`default_batch_size`).
MIN_ROUND_BATCH_VARIANTS = 500
#: Fewest variants in a batch at all: a smaller study runs as one batch.
MIN_BATCH_VARIANTS = 50
#: Most batches per core (rounds) in a local run's default batching.
BATCHES_PER_CORE = 4
#: Fewest variants in a batch of a cluster run's default batching.
MIN_CLUSTER_BATCH_VARIANTS = 500
#: Most batches any default batching makes.
MAX_BATCHES = 200


def default_batch_size(n_variants: int, cores: int | None, *, min_round_batch: int = MIN_ROUND_BATCH_VARIANTS,
                       min_batch: int = MIN_BATCH_VARIANTS, batches_per_core: int = BATCHES_PER_CORE,
                       min_cluster_batch: int = MIN_CLUSTER_BATCH_VARIANTS,
                       max_batches: int = MAX_BATCHES) -> int:
    r"""Variants per batch for a study whose file sets no ``batch_size``.

    Parameters
    ----------
    n_variants : int
        The study's variants [-].
    cores : int or None
        Cores of a local run (Snakemake's ``--cores``) [-]; ``None`` on a cluster executor, where each
        batch is a job of its own and the number running at once is the scheduler's.
    min_round_batch, min_batch, batches_per_core, min_cluster_batch, max_batches : int
        The rule's constants (module defaults) [-].

    Returns
    -------
    int
        The batch size [variants]; :func:`n_batches` gives the count.

    Notes
    -----
    Each batch is one job, one process: it pays a start :math:`t_0` (the interpreter, the imports,
    numba's cache, the derived inputs: about 1.0 s of CPU, and about 0.4 s more in Snakemake's own
    process, measured on a 2-core machine: ``docs/studies.md``) before its runs (10-40 ms each,
    variants times cycles). With :math:`N` variants of cost :math:`c` each, :math:`P` cores and
    :math:`B = rP` equal batches (:math:`r` rounds of the cores), the wall time is about
    :math:`r t_0 + N c / P`: one batch per core takes the least, and a count that is not a whole
    number of rounds leaves cores idle at the end. More rounds buy resilience (a core slowed by
    other work, or holding the slower variants, is caught up by the others) at one start each, so
    a round is added only while each batch keeps ``min_round_batch`` variants (the start then
    costs at most about 6 % of a batch's runs over two cycles, 3 % over four):

    .. math:: r = \min\left(\max\left(1, \lfloor N / (P\,n_{round}) \rfloor\right),\ k\right), \quad
              B = \min\left(rP,\ \max(1, \lfloor N / n_{min} \rfloor),\ B_{max}\right),

    with :math:`k` = ``batches_per_core`` and :math:`n_{min}` = ``min_batch`` (a study of fewer than
    :math:`P n_{min}` variants runs in fewer batches than cores: seconds of runs, where another
    start would cost as much as it saves). On a cluster (``cores`` ``None``) the jobs queue, each
    paying the scheduler's latency as well, so :math:`B = \min(\max(1, \lfloor N / n_{cluster}
    \rfloor), B_{max})` with :math:`n_{cluster}` = ``min_cluster_batch`` (about a minute of runs
    over four cycles, far inside the rule's runtime). The size is :math:`\lceil N / B \rceil`. The
    study's results do not depend on it (``study_summary`` sorts the rows by variant and cycle).
    """
    if n_variants < 1:
        raise ValueError(f"a study of at least one variant; found {n_variants}")
    if cores is None:
        n = n_variants // min_cluster_batch
    else:
        if cores < 1:
            raise ValueError(f"cores >= 1; found {cores}")
        rounds = min(max(1, n_variants // (cores * min_round_batch)), batches_per_core)
        n = min(rounds * cores, n_variants // min_batch)
    return math.ceil(n_variants / max(1, min(n, max_batches)))


def batch_size_of(settings: dict, n_variants: int, cores: int | None) -> int:
    """Variants per batch of a study: its own ``batch_size`` when it sets one, else
    :func:`default_batch_size` for ``n_variants`` on ``cores`` (None: a cluster executor)."""
    if settings["batch_size"] is not None:
        return settings["batch_size"]
    return default_batch_size(n_variants, cores)


def batch_rows(table: pd.DataFrame, batch: int, batch_size: int) -> pd.DataFrame:
    """The variants of batch ``batch`` (from 0) when ``table`` (:func:`read_study`'s) is cut into batches
    of ``batch_size`` in variant order."""
    return table.iloc[batch * batch_size:(batch + 1) * batch_size]


def gather_batches(batches: list[pd.DataFrame], table: pd.DataFrame, source: str = "study") -> pd.DataFrame:
    """A study's batches as one table, sorted by variant and cycle, whatever the batching.

    Parameters
    ----------
    batches : list of DataFrame
        The batches' rows (``simulate.sweep.run_batch``'s), in any order.
    table : DataFrame
        The study's variants (:func:`read_study`'s).
    source : str
        What to name in an error (the study file).

    Raises
    ------
    InputError
        When a variant of the study is missing from the batches or appears twice on a cycle (batch
        files left from another batching).
    """
    import pandas as pd

    results = pd.concat(batches, ignore_index=True)
    results = results.sort_values(["variant", "cycle"], kind="stable").reset_index(drop=True)
    twice = results.duplicated(["variant", "cycle"])
    if twice.any():
        row = results.loc[twice.idxmax()]
        raise InputError(source, "each variant once per cycle in the batches", column="variant",
                         found=f"variant {row['variant']} twice on {row['cycle']}")
    missing = sorted(set(table["variant"]) - set(results["variant"]))
    if missing:
        raise InputError(source, f"every variant of the study (0 to {len(table) - 1}) in the batches",
                         column="variant", found=f"{len(missing)} missing, the first {missing[0]}")
    return results
