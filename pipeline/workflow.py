"""Glue for Snakemake scripts: logging and clean failure messages.

Every script ends in ``run(snakemake, main)``: the log goes to the rule's
``log:`` file, and a :class:`~pipeline.errors.KitError` or
:class:`~pipeline.errors.PipelineError` stops the job with its one-line
message (no traceback into numpy), so the user sees which file, column and
line to fix. Outputs are written atomically, so a failed job leaves none.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from pathlib import Path

from pipeline.errors import KitError, PipelineError


def run(smk, main: Callable[[object], None]) -> None:
    """Run a script's ``main(snakemake)`` with logging to its log file."""
    log_path = Path(smk.log[0]) if len(smk.log) else None
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path is not None:
        log_path.parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_path, mode="w", encoding="utf-8"))
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s", handlers=handlers,
                        force=True)
    try:
        main(smk)
    except (KitError, PipelineError) as e:
        logging.getLogger(smk.rule).error("%s", e)
        sys.exit(1)
